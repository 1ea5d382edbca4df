"""Writing results so that nothing half-done is ever left behind.

Every command writes into a temporary sibling folder and renames it onto the
requested folder only when everything is written; an error or an interrupt
removes the temporary folder.  JSON is written with sorted keys and a fixed
float format, so the same inputs give the same bytes.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np


class UsageError(ValueError):
    """Bad input from the user: the message names the field or option, the value
    and what is allowed.  The command line turns it into exit status 2."""


@contextlib.contextmanager
def atomic_output_dir(out_dir: str | Path, *, replace: bool = True):
    """Yield a temporary folder; on success rename it onto ``out_dir``.

    The temporary folder sits beside ``out_dir`` (same file system, so the
    rename is atomic).  An existing ``out_dir`` is replaced only at the very end,
    when ``replace`` is true; otherwise it is an error."""
    out_dir = Path(out_dir).resolve()
    if out_dir.exists() and not out_dir.is_dir():
        raise UsageError(f"--out '{out_dir}' exists and is not a folder")
    if out_dir.exists() and not replace:
        raise UsageError(f"--out '{out_dir}' exists; choose a new folder")
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.partial-", dir=out_dir.parent))
    # mkdtemp makes the folder private (0700); the result is an ordinary folder.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out_dir.exists():
        old = out_dir.parent / f".{out_dir.name}.old-{os.getpid()}"
        os.replace(out_dir, old)
    os.replace(tmp, out_dir)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _clean(obj):
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        if not math.isfinite(v):
            return None
        return float(f"{v:.12g}")
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path: str | Path, data) -> None:
    """Deterministic JSON: sorted keys, floats to 12 significant digits."""
    Path(path).write_text(json.dumps(_clean(data), indent=2, sort_keys=True) + "\n")


def write_csv(path: str | Path, frame) -> None:
    """Deterministic CSV of a pandas DataFrame (fixed float format)."""
    frame.to_csv(path, index=False, float_format="%.10g", lineterminator="\n")


def save_figure(fig, path: str | Path) -> None:
    """Save a matplotlib figure reproducibly (no timestamps in the file)."""
    import matplotlib.pyplot as plt

    suffix = Path(path).suffix.lower()
    metadata = {"svg": {"Date": None}, "png": {"Software": None},
                "pdf": {"CreationDate": None, "ModDate": None}}.get(suffix[1:], None)
    kwargs = {"metadata": metadata} if metadata is not None else {}
    if suffix == ".svg":
        import matplotlib

        matplotlib.rcParams["svg.hashsalt"] = "exodrake"
    fig.savefig(path, **kwargs)
    plt.close(fig)
