"""Output folders: nothing of the user's is ever removed without
``--overwrite``; every bad output path exits 2 with one line naming the path and
the cause; SIGTERM cleans up like SIGINT; killed runs' temporary folders, and only
those, are removed by the next run.

Root ignores permission bits, so the read-only and full file systems are real
ones: small tmpfs mounts (root, as CI runs), and RLIMIT_FSIZE for a full disk that
needs no mount.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import pytest

from exodrake.outputs import (
    MANIFEST_NAME, PARTIAL_MARKER, OutputFolderError, atomic_output_dir, check_output_dir,
    remove_stale_partials)
from tests.helpers import exit_status

EXODRAKE = [sys.executable, "-m", "exodrake.cli"]
QUICK = ["kinematics", "--samples", "36"]  # a command that writes a folder in ~1 s


def tree(folder: Path) -> dict:
    """Every file below ``folder`` with its bytes (hidden files too)."""
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def users_folder(path: Path) -> Path:
    (path / "sub").mkdir(parents=True)
    (path / "thesis.docx").write_bytes(b"four years of work")
    (path / "sub" / "data.csv").write_text("t,x\n0,1\n")
    return path


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    return lines[0]


# ---------------------------------------------------------------------------
# Whose folder it is
@pytest.mark.parametrize("command", [
    QUICK,
    ["dynamics", "--patient-mass", "75"],
    ["walk", "--patient-mass", "75", "--steps", "1"],
    ["report", "--patient-mass", "75", "--no-walk"],
    ["sweep", "--patient-masses", "60:80:20"],
    ["nightly"],
])
def test_a_users_folder_is_refused_before_any_work_and_left_whole(tmp_path, capsys, command):
    out = users_folder(tmp_path / "Documents")
    before = tree(out)
    assert exit_status(command + ["--out", str(out)]) == 2
    # One line, the error: refused at the edge, before any stage printed progress.
    line = one_error_line(capsys)
    assert f"'{out}'" in line and "--overwrite" in line
    assert "thesis.docx" in line and "sub/" in line
    assert tree(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["Documents"]  # no partial folder


def test_a_previous_result_is_replaced_and_carries_a_manifest(tmp_path):
    out = tmp_path / "out"
    assert exit_status(QUICK + ["--out", str(out)]) == 0
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["written_by"] == "exodrake"
    # Every file the run wrote, and nothing else (the manifest itself aside).
    assert manifest["files"] == sorted(set(tree(out)) - {MANIFEST_NAME})
    assert {"kinematics.csv", "summary.json", "geometry.yaml"} <= set(manifest["files"])
    first = tree(out)
    assert exit_status(QUICK + ["--out", str(out)]) == 0
    assert tree(out) == first  # replaced by the same bytes
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_file_the_user_added_to_a_result_makes_it_theirs(tmp_path, capsys):
    out = tmp_path / "out"
    assert exit_status(QUICK + ["--out", str(out)]) == 0
    (out / "my notes.txt").write_text("patient 12 looked tired")
    assert exit_status(QUICK + ["--out", str(out)]) == 2
    assert "my notes.txt" in one_error_line(capsys)
    assert (out / "my notes.txt").read_text() == "patient 12 looked tired"


def test_overwrite_replaces_a_users_folder_on_purpose(tmp_path):
    out = users_folder(tmp_path / "scratch")
    assert exit_status(QUICK + ["--out", str(out), "--overwrite"]) == 0
    assert not (out / "thesis.docx").exists() and (out / "summary.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scratch"]


def test_an_empty_folder_is_used(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    assert exit_status(QUICK + ["--out", str(out)]) == 0
    assert (out / "summary.json").is_file()


def test_a_manifest_vouches_only_for_the_files_it_lists(tmp_path):
    out = tmp_path / "forged"
    out.mkdir()
    (out / MANIFEST_NAME).write_text(json.dumps({"files": {"summary.json": "0"}}))
    (out / "summary.json").write_text("{}")
    (out / "thesis.docx").write_text("mine")
    with pytest.raises(OutputFolderError, match=r"thesis\.docx"):
        check_output_dir(out)
    (out / MANIFEST_NAME).write_text("not json")
    with pytest.raises(OutputFolderError, match=r"summary\.json"):
        check_output_dir(out)


def test_sdf_writes_its_files_and_leaves_the_folders_others_alone(tmp_path):
    folder = tmp_path / "sdf"
    folder.mkdir()
    (folder / "README.md").write_text("the models' provenance")
    assert exit_status(["sdf", "--out", str(folder)]) == 0
    assert (folder / "README.md").read_text() == "the models' provenance"
    assert sorted(p.name for p in folder.iterdir()) == [
        "README.md", "exoskeleton.sdf", "exoskeleton_bushing.sdf", "leg.sdf"]


def test_a_result_folder_changed_during_the_run_is_not_replaced(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(OutputFolderError, match=r"late\.txt"):
        with atomic_output_dir(out) as tmp:
            (tmp / "result.txt").write_text("done")
            (out / "late.txt").write_text("the user saved this meanwhile")
    assert tree(out) == {"late.txt": b"the user saved this meanwhile"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


# ---------------------------------------------------------------------------
# Paths that cannot be written
def test_a_file_in_the_way(tmp_path, capsys):
    path = tmp_path / "report.pdf"
    path.write_bytes(b"%PDF")
    assert exit_status(QUICK + ["--out", str(path)]) == 2
    line = one_error_line(capsys)
    assert f"'{path}'" in line and "a file is in the way" in line
    assert path.read_bytes() == b"%PDF"


def test_a_parent_that_is_a_file(tmp_path, capsys):
    blocker = tmp_path / "notes.txt"
    blocker.write_text("x")
    assert exit_status(QUICK + ["--out", str(blocker / "out")]) == 2
    line = one_error_line(capsys)
    assert f"'{blocker}' is a file" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_a_parent_that_cannot_be_created(capsys):
    assert exit_status(QUICK + ["--out", "/proc/nope"]) == 2
    line = one_error_line(capsys)
    assert "'/proc/nope'" in line and "cannot create it in '/proc'" in line


def test_missing_parents_are_created_and_removed_again_on_failure(tmp_path):
    out = tmp_path / "a" / "b" / "out"
    with pytest.raises(RuntimeError):
        with atomic_output_dir(out) as tmp:
            (tmp / "x").write_text("half")
            raise RuntimeError("a stage failed")
    assert list(tmp_path.iterdir()) == []
    assert exit_status(QUICK + ["--out", str(out)]) == 0
    assert (out / "summary.json").is_file()


@contextmanager
def tmpfs(path: Path, options: str):
    path.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root, as CI runs): {done.stderr}")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], check=True)


def test_a_read_only_file_system(tmp_path, capsys):
    with tmpfs(tmp_path / "ro", "ro,size=1m") as mount:
        assert exit_status(QUICK + ["--out", str(mount / "out")]) == 2
        line = one_error_line(capsys)
        assert f"'{mount / 'out'}'" in line and "Read-only file system" in line
        assert list(mount.iterdir()) == []


def test_a_full_file_system(tmp_path, capsys):
    # 720 samples make a kinematics.csv of about 400 kB: it cannot fit in 64 kB.
    with tmpfs(tmp_path / "full", "size=64k") as mount:
        assert exit_status(["kinematics", "--out", str(mount / "out")]) == 2
        line = one_error_line(capsys)
        assert f"'{mount / 'out'}'" in line and "No space left on device" in line
        assert list(mount.iterdir()) == []  # the partial folder went with the error


def _limit_file_size():
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes then fail with EFBIG
    resource.setrlimit(resource.RLIMIT_FSIZE, (32_000, 32_000))


def test_a_file_size_limit_is_a_full_disk_too(tmp_path):
    out = tmp_path / "out"
    done = subprocess.run(EXODRAKE + ["kinematics", "--out", str(out)], capture_output=True,
                          text=True, preexec_fn=_limit_file_size, timeout=300)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr and "File too large" in done.stderr
    assert str(out) in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------
# Interrupted and killed runs
def _start_report(out: Path, delay_s: float = 0.5) -> subprocess.Popen:
    """A report run (tens of seconds), ``delay_s`` after its temporary folder
    appeared (0.5 s lands in Drake's import, later ones in the stages)."""
    proc = subprocess.Popen(EXODRAKE + ["report", "--patient-mass", "75", "--no-walk",
                                        "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list(out.parent.glob(f".{out.name}.partial-*")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no temporary folder appeared"
        time.sleep(0.05)
    time.sleep(delay_s)
    return proc


@pytest.mark.slow
@pytest.mark.parametrize("delay_s", [0.0, 0.5, 3.0])
def test_sigterm_cleans_up_like_sigint(tmp_path, delay_s):
    out = tmp_path / "out"
    proc = _start_report(out, delay_s)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "terminated; nothing was written" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_killed_runs_partial_folder_is_removed_by_the_next_run(tmp_path):
    out = tmp_path / "out"
    proc = _start_report(out)
    proc.kill()
    proc.communicate(timeout=60)
    (partial,) = tmp_path.glob(".out.partial-*")
    assert (partial / PARTIAL_MARKER).is_file()
    # A look-alike without our marker, and a live run's folder, are not ours to remove.
    lookalike = tmp_path / ".thesis.partial-draft"
    lookalike.mkdir()
    (lookalike / "chapter1.tex").write_text("mine")
    assert exit_status(QUICK + ["--out", str(tmp_path / "other")]) == 0
    assert not partial.exists()
    assert (lookalike / "chapter1.tex").read_text() == "mine"


def test_a_live_runs_partial_folder_is_kept(tmp_path):
    live = tmp_path / ".out.partial-live"
    live.mkdir()
    (live / PARTIAL_MARKER).write_text(json.dumps({"pid": os.getppid(),
                                                   "host": os.uname().nodename}))
    dead_pid = subprocess.run(["sh", "-c", "echo $$"], capture_output=True,
                              text=True).stdout.strip()
    dead = tmp_path / ".out.partial-dead"
    dead.mkdir()
    (dead / PARTIAL_MARKER).write_text(json.dumps({"pid": int(dead_pid),
                                                   "host": os.uname().nodename}))
    assert remove_stale_partials(tmp_path) == [dead]
    assert live.is_dir() and not dead.exists()


def test_a_termination_swallowed_on_the_way_still_writes_nothing(tmp_path, monkeypatch):
    # A SIGTERM handled inside a callback Drake's C++ calls (a log sink) can lose
    # its exception there; the flag the handler set still stops the rename.
    from exodrake.outputs import Terminated, Termination, atomic_output_dir

    monkeypatch.setattr(Termination, "requested", False)
    with pytest.raises(Terminated):
        with atomic_output_dir(tmp_path / "out") as tmp:
            (tmp / "summary.json").write_text("{}")
            Termination.requested = True  # as the handler sets it; its exception lost
    assert list(tmp_path.iterdir()) == []
