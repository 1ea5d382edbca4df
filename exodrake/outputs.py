"""Writing results so that nothing half-done is left behind and nothing of the
user's is ever lost.

Every command writes into a temporary sibling folder and renames it onto the
requested folder only when everything is written; an error or an interrupt
(SIGINT, SIGTERM) removes the temporary folder.  JSON is written with sorted
keys and a fixed float format, so the same inputs give the same bytes.

The rules for an output folder
------------------------------------------
- A folder exodrake wrote carries a manifest, :data:`MANIFEST_NAME`, listing every
  file it wrote.  Such a folder is replaced by a new run as long as it holds
  nothing else; a file or folder the manifest does not list makes it a user's
  folder.
- Any other non-empty folder is refused (:class:`OutputFolderError`, exit 2),
  unless the caller allows it on purpose (``--overwrite``,
  :func:`overwrite_allowed`); an empty folder is used.
- Every output path that cannot be written (a file in the way, no permission, a
  read-only or full file system, a parent that cannot be created) raises
  :class:`OutputFolderError` naming the path and the cause, before anything of
  the result is written when it can be seen in advance, and with every trace of
  the run removed when it is not.
- A temporary folder carries a marker, :data:`PARTIAL_MARKER`, with the process
  and host that made it.  Temporary folders of runs that were killed (their
  process is gone) are removed by the next run into the same parent; nothing
  without the marker is ever removed.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import json
import math
import os
import shutil
import signal
import socket
import tempfile
from pathlib import Path

import numpy as np

#: The file that marks a folder as a result exodrake wrote: JSON with the list of
#: the files written (relative paths).
MANIFEST_NAME = ".exodrake-manifest.json"
#: The file that marks a temporary folder of a run: JSON with its pid and host.
PARTIAL_MARKER = ".exodrake-partial"
#: The errors of a file system that cannot take the result, whatever the path.
_STORAGE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS}

_OVERWRITE = contextvars.ContextVar("exodrake_overwrite", default=False)


class UsageError(ValueError):
    """Bad input from the user: the message names the field or option, the value
    and what is allowed.  The command line turns it into exit status 2."""


class OutputFolderError(UsageError):
    """An output folder that cannot or must not be written: the message names the
    path and the cause (exit status 2)."""


class Terminated(BaseException):
    """Raised by the command line's SIGTERM handler, so that a terminated run
    cleans up exactly like an interrupted one (exit status 143)."""


class Termination:
    """Whether SIGTERM arrived (set by the command line's handler).  The handler
    raises :class:`Terminated`, but a signal handled inside a Python callback
    that Drake's C++ calls (a log sink) can be swallowed there, or reach us
    re-raised as another exception (pybind11 chains it), so this flag decides:
    :func:`atomic_output_dir` checks it before it renames."""
    requested = False


@contextlib.contextmanager
def overwrite_allowed(allowed: bool = True):
    """Within this block, :func:`atomic_output_dir` may replace a non-empty folder
    that exodrake did not write (the command line's ``--overwrite``)."""
    token = _OVERWRITE.set(bool(allowed))
    try:
        yield
    finally:
        _OVERWRITE.reset(token)


def _cause(e: OSError) -> str:
    return e.strerror or str(e)


def _foreign_entries(folder: Path) -> list[str]:
    """Relative paths in ``folder`` that its manifest does not account for (all of
    them if it has no manifest).  Folders count when no listed file lies in them."""
    listed: set[str] = set()
    manifest = folder / MANIFEST_NAME
    if manifest.is_file():
        try:
            listed = set(json.loads(manifest.read_text(encoding="utf-8"))["files"])
        except (OSError, ValueError, KeyError, TypeError):
            listed = set()  # an unreadable manifest vouches for nothing
    parents = {p for rel in listed for p in Path(rel).parents if str(p) != "."}
    foreign = []
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        if rel == MANIFEST_NAME and listed:
            continue
        if path.is_dir() and not path.is_symlink():
            if Path(rel) not in parents:
                foreign.append(rel + "/")
        elif rel not in listed:
            foreign.append(rel)
    # A folder that is foreign already names everything in it.
    return [r for r in foreign
            if not any(r != f and r.startswith(f) for f in foreign if f.endswith("/"))]


def check_output_dir(out_dir: str | Path, *, overwrite: bool | None = None) -> Path:
    """Raise :class:`OutputFolderError` if ``out_dir`` must not or cannot be
    (re)placed by a result; return it resolved.  Writes nothing.

    Parameters
    ----------
    out_dir : the requested output folder.
    overwrite : replace a non-empty folder exodrake did not write; ``None`` takes
        the setting of :func:`overwrite_allowed` (False by default).
    """
    overwrite = _OVERWRITE.get() if overwrite is None else overwrite
    out_dir = Path(out_dir).expanduser().absolute()
    where = f"output folder '{out_dir}'"
    try:
        out_dir = out_dir.resolve()
        if out_dir.exists() and not out_dir.is_dir():
            raise OutputFolderError(f"{where}: a file is in the way (not a folder); "
                                    "choose another --out")
        # The nearest existing ancestor must be a folder we can write into.
        anchor = out_dir.parent
        while not anchor.exists():
            anchor = anchor.parent
        if not anchor.is_dir():
            raise OutputFolderError(f"{where}: cannot create it: '{anchor}' is a file, "
                                    "not a folder")
        if out_dir.is_dir() and not overwrite:
            foreign = _foreign_entries(out_dir)
            if foreign:
                shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more"
                                                  if len(foreign) > 3 else "")
                raise OutputFolderError(
                    f"{where} holds files exodrake did not write ({shown}); nothing was "
                    "changed. Choose another --out, or pass --overwrite to replace that "
                    "folder and everything in it")
    except OSError as e:
        raise OutputFolderError(f"{where}: {_cause(e)}") from None
    return out_dir


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_partials(parent: str | Path) -> list[Path]:
    """Remove the temporary folders of killed runs in ``parent``: hidden folders
    named ``.<name>.partial-*`` or ``.<name>.old-*`` that carry
    :data:`PARTIAL_MARKER` naming this host and a process that is gone.  Returns
    what was removed; anything else is left alone."""
    removed = []
    parent = Path(parent)
    try:
        candidates = sorted(p for p in parent.glob(".*") if p.is_dir() and (
            ".partial-" in p.name or ".old-" in p.name))
    except OSError:
        return removed
    for folder in candidates:
        try:
            marker = json.loads((folder / PARTIAL_MARKER).read_text(encoding="utf-8"))
            pid, host = int(marker["pid"]), str(marker["host"])
        except (OSError, ValueError, KeyError, TypeError):
            continue  # no marker of ours: not ours to remove
        if host == socket.gethostname() and pid != os.getpid() and not _pid_alive(pid):
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


def _write_marker(folder: Path) -> None:
    (folder / PARTIAL_MARKER).write_text(
        json.dumps({"pid": os.getpid(), "host": socket.gethostname()}) + "\n",
        encoding="utf-8")


def write_manifest(folder: Path) -> None:
    """List every file in ``folder`` (relative paths, sorted) in its manifest.
    Names only: the manifest says whose files these are, and stays the same bytes
    when only wall-clock figures (``timing.json``) differ between runs."""
    files = [p.relative_to(folder).as_posix() for p in sorted(folder.rglob("*"))
             if p.is_file() and p.name != PARTIAL_MARKER
             and p.relative_to(folder).as_posix() != MANIFEST_NAME]
    (folder / MANIFEST_NAME).write_text(json.dumps(
        {"format": 1, "written_by": "exodrake", "files": files}, indent=1) + "\n",
        encoding="utf-8")


def _is_output_error(e: OSError, tmp: Path) -> bool:
    if e.errno in _STORAGE_ERRNOS:
        return True
    for name in (e.filename, getattr(e, "filename2", None)):
        if name is not None:
            with contextlib.suppress(ValueError, TypeError):
                Path(os.fsdecode(name)).absolute().relative_to(tmp)
                return True
    return False


@contextlib.contextmanager
def atomic_output_dir(out_dir: str | Path, *, overwrite: bool | None = None):
    """Yield a temporary folder; on success write its manifest and rename it onto
    ``out_dir``.

    The temporary folder sits beside ``out_dir`` (same file system, so the rename
    is atomic).  ``out_dir`` is checked first (:func:`check_output_dir`: a folder
    exodrake did not write is refused unless ``overwrite``), again before it is
    replaced, and replaced only at the very end.  Temporary folders of killed runs
    in the same parent are removed first (:func:`remove_stale_partials`).  An
    error, an interrupt or a termination removes the temporary folder and any
    parent folder this call created; a file-system error (full, read-only, no
    permission) on the way becomes :class:`OutputFolderError`."""
    out_dir = check_output_dir(out_dir, overwrite=overwrite)
    where = f"output folder '{out_dir}'"
    created = []  # parents made here, removed again on failure
    parent = out_dir.parent
    while not parent.exists():
        created.append(parent)
        parent = parent.parent
    tmp = None
    try:
        for folder in reversed(created):
            folder.mkdir()
        remove_stale_partials(out_dir.parent)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.partial-", dir=out_dir.parent))
        _write_marker(tmp)
        # mkdtemp makes the folder private (0700); the result is an ordinary folder.
        os.chmod(tmp, 0o777 & ~_umask())
    except OSError as e:
        _undo(tmp, created)
        raise OutputFolderError(f"{where}: cannot create it in '{out_dir.parent}': "
                                f"{_cause(e)}") from None
    try:
        yield tmp
        if Termination.requested:
            raise Terminated(signal.SIGTERM)
        (tmp / PARTIAL_MARKER).unlink()
        write_manifest(tmp)
        check_output_dir(out_dir, overwrite=overwrite)  # nothing of the user's came in
        old = None
        if out_dir.exists():
            old = out_dir.parent / f".{out_dir.name}.old-{os.getpid()}"
            _write_marker(out_dir)
            os.replace(out_dir, old)
        os.replace(tmp, out_dir)
        tmp = None
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except OSError as e:
        _undo(tmp, created)
        if tmp is None or _is_output_error(e, tmp):
            raise OutputFolderError(f"{where}: cannot write: {_cause(e)}") from None
        raise
    except BaseException:
        _undo(tmp, created)
        raise


def _undo(tmp: Path | None, created: list[Path]) -> None:
    if tmp is not None:
        shutil.rmtree(tmp, ignore_errors=True)
    for folder in created:  # deepest first
        with contextlib.suppress(OSError):
            folder.rmdir()


def write_file_atomically(path: str | Path, data: bytes) -> None:
    """Write one file by a temporary sibling and a rename (for outputs that live
    among other files, such as ``sdf/*.sdf`` and the nightly baselines); the
    folder's other files are never touched."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    except OSError as e:
        raise OutputFolderError(f"'{path}': cannot write: {_cause(e)}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise OutputFolderError(f"'{path}': cannot write: {_cause(e)}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def json_ready(obj):
    """``obj`` as summary.json holds it: string keys, lists for tuples and arrays,
    Python numbers for numpy's, floats to 12 significant digits, None for a
    non-finite float."""
    if isinstance(obj, dict):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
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
        return json_ready(obj.tolist())
    if isinstance(obj, Path):
        return str(obj)
    return obj


def json_bytes(data) -> bytes:
    """Deterministic JSON: sorted keys, floats to 12 significant digits."""
    return (json.dumps(json_ready(data), indent=2, sort_keys=True) + "\n").encode("utf-8")


def write_json(path: str | Path, data) -> None:
    """Deterministic JSON (:func:`json_bytes`) into ``path``."""
    Path(path).write_bytes(json_bytes(data))


def write_csv(path: str | Path, frame) -> None:
    """Deterministic CSV of a pandas DataFrame (fixed float format)."""
    frame.to_csv(path, index=False, float_format="%.10g", lineterminator="\n")


def write_csv_gz(path: str | Path, frame) -> None:
    """:func:`write_csv`, gzip-compressed, deterministic (no time or file name in
    the gzip header), written in pieces so that a long table is never one text."""
    import gzip
    import io

    with open(path, "wb") as raw, gzip.GzipFile(filename="", mode="wb", fileobj=raw,
                                                mtime=0) as gz, \
            io.TextIOWrapper(gz, encoding="utf-8", newline="") as text:
        frame.to_csv(text, index=False, float_format="%.10g", lineterminator="\n",
                     chunksize=50_000)


def figure_svg(fig) -> str:
    """A matplotlib figure as SVG text, reproducibly (as :func:`save_figure`)."""
    import io

    buffer = io.BytesIO()
    save_figure(fig, buffer, suffix=".svg")
    return buffer.getvalue().decode("utf-8")


def save_figure(fig, path, suffix: str | None = None) -> None:
    """Save a matplotlib figure reproducibly (no timestamps in the file)."""
    import matplotlib.pyplot as plt

    suffix = (suffix or Path(path).suffix).lower()
    metadata = {"svg": {"Date": None}, "png": {"Software": None},
                "pdf": {"CreationDate": None, "ModDate": None}}.get(suffix[1:], None)
    kwargs = {"metadata": metadata} if metadata is not None else {}
    if suffix == ".svg":
        import matplotlib

        matplotlib.rcParams["svg.hashsalt"] = "exodrake"
    fig.savefig(path, format=suffix[1:] or None, **kwargs)
    plt.close(fig)
