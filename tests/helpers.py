"""Shared test helpers: test legs, the command-line exit status, and the comparison
of a generated text file with its committed copy.

Imported by the test modules as ``from tests.helpers import ...``: tests/ is a
package, and pytest puts the repository root on the path.  Test legs are built with the same
:func:`exodrake.machine.geometry.geometry_from_configuration` the synthesis uses.
"""

import math
import re
from pathlib import Path

from exodrake.cli import main
from exodrake.machine.geometry import (
    REFERENCE_GEOMETRY_FILE, LegGeometry, geometry_from_configuration, load_geometry,
    validate_geometry)


#: The reference geometry with a sprung ankle at its defaults: the test geometry
#: of everything a sprung ankle changes.
SPRUNG_GEOMETRY_FILE = Path(__file__).parent / "fixtures" / "v1_sprung.yaml"


def sprung_geometry() -> LegGeometry:
    return load_geometry(SPRUNG_GEOMETRY_FILE)


def handmade_geometry() -> LegGeometry:
    """A leg that assembles over the whole revolution (smallest transmission angle
    36.9 deg, DGF), chosen by hand; it is not meant to walk well."""
    return validate_geometry(geometry_from_configuration(
        0.03, E=(-0.15, 0.05), F=(0.05, -0.25), C=(-0.05, 0.15), D=(-0.10, -0.10),
        G=(0.0, -0.40), H=(-0.20, -0.30), I=(-0.15, -0.45), J=(0.15, -0.40),
        K=(0.15, -0.70), L=(0.05, -0.67), M=(0.05, -1.10)))


def reference_geometry() -> LegGeometry:
    assert REFERENCE_GEOMETRY_FILE.is_file(), (
        f"{REFERENCE_GEOMETRY_FILE} is missing: run analyses/synthesize_geometry.py")
    return load_geometry(REFERENCE_GEOMETRY_FILE)


def exit_status(argv) -> int:
    """main()'s status, also when argparse rejects an option (it raises SystemExit)."""
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


# A decimal number as the writers print them (repr of a float, %g, %f, integers).
_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")

# How far a committed number may sit from a fresh one.  OpenBLAS chooses its
# kernels by CPU, and kernels that sum in another order give results that differ
# in the last one or two of a double's 17 significant digits (measured on the
# SDFs: 3.8e-16 relative at most, SkylakeX against Haswell, Zen and Sandybridge
# kernels, which agree with each other).  1e-12 relative is 2600 times that and
# far below any change that means something (0.1 mm on the 20 mm crank moves
# its numbers by 5e-3 relative).  The absolute floor, in the
# file's own SI units, covers values that are zero up to rounding
# (e.g. a product of inertia of 4e-19 kg m^2).
GENERATED_TEXT_REL_TOL = 1e-12
GENERATED_TEXT_ABS_TOL = 1e-15


def text_mismatch(actual: str, expected: str, *, rel_tol: float = GENERATED_TEXT_REL_TOL,
                  abs_tol: float = GENERATED_TEXT_ABS_TOL) -> str | None:
    """Where two generated texts differ in what matters, or None if they agree.

    The texts agree when everything but the numbers is the same character for
    character and every number agrees within ``abs_tol + rel_tol * max(|a|, |b|)``.
    A byte-for-byte comparison would fail on another CPU's BLAS kernels; rounding
    in the writers would not help, since a value next to a rounding boundary still
    flips its last printed digit.  The first difference is described with its line.
    """
    text_a, text_e = _NUMBER.split(actual), _NUMBER.split(expected)
    nums_a, nums_e = _NUMBER.findall(actual), _NUMBER.findall(expected)
    if text_a != text_e or len(nums_a) != len(nums_e):
        for line_no, (la, le) in enumerate(zip(actual.splitlines(), expected.splitlines()), 1):
            if _NUMBER.split(la) != _NUMBER.split(le) or len(_NUMBER.findall(la)) != len(_NUMBER.findall(le)):
                return f"line {line_no} differs in its text: {la.strip()[:120]!r} vs {le.strip()[:120]!r}"
        return (f"the texts differ in length: {len(actual.splitlines())} vs "
                f"{len(expected.splitlines())} lines")
    offset = 0
    for piece, a, e in zip(text_a, nums_a, nums_e):
        offset += len(piece)
        va, ve = float(a), float(e)
        if not math.isclose(va, ve, rel_tol=rel_tol, abs_tol=abs_tol):
            line_no = actual.count("\n", 0, offset) + 1
            return (f"line {line_no}: {a} vs {e} (relative difference "
                    f"{abs(va - ve) / max(abs(va), abs(ve)):.1e}, tolerance {rel_tol:g})")
        offset += len(a)
    return None
