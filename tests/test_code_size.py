"""Every function of exodrake/ reads on a screen and every module in a sitting:
no function over :data:`MAX_FUNCTION_LINES` lines, no module over
:data:`MAX_MODULE_LINES` (docstrings and comments count: they are read too).

Read from the source with :mod:`ast`; a nested function counts in its own right
and inside the one that holds it.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parents[1] / "exodrake"
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 600


def _sources():
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        yield path.relative_to(PACKAGE_DIR.parent), path.read_text(encoding="utf-8")


def long_functions(source: str, limit: int = MAX_FUNCTION_LINES) -> list[tuple[str, int]]:
    """(name, lines) of every function in ``source`` longer than ``limit`` lines,
    its decorators excluded."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            lines = node.end_lineno - node.lineno + 1
            if lines > limit:
                out.append((node.name, lines))
    return out


def test_no_function_is_longer_than_the_limit():
    found = [f"{path}: {name} ({lines} lines)" for path, text in _sources()
             for name, lines in long_functions(text)]
    assert not found, f"functions over {MAX_FUNCTION_LINES} lines: " + "; ".join(found)


def test_no_module_is_longer_than_the_limit():
    found = [f"{path} ({len(text.splitlines())} lines)" for path, text in _sources()
             if len(text.splitlines()) > MAX_MODULE_LINES]
    assert not found, f"modules over {MAX_MODULE_LINES} lines: " + "; ".join(found)


def test_the_function_measure_counts_a_long_body():
    """The measure itself: a 90-line function is found, an 80-line one is not,
    and a long function nested in a short-looking one is found."""
    def source(n_body: int, nested: bool = False) -> str:
        body = "".join(f"    x{i} = {i}\n" for i in range(n_body))
        if nested:
            return "def outer():\n    def inner():\n" + body.replace("    ", "        ") + \
                "    return inner\n"
        return "def f():\n" + body
    assert long_functions(source(89)) == [("f", 90)]
    assert long_functions(source(79)) == []
    assert ("inner", 90) in long_functions(source(89, nested=True))
