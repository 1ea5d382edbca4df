"""The stages of a report, run for its scenario: each writes its folder (as the
stage's own command does) and returns its results in memory, typed.

``config`` is the report's scenario (:class:`exodrake.stages.report.ReportConfig`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import signal
import sys
import threading
from pathlib import Path

from exodrake.results.figures import DynamicsFigures, HazardFigures, \
    KinematicsFigures, WalkFigures

logger = logging.getLogger(__name__)
PREFIX = "exodrake report"


class StageFailed(RuntimeError):
    """A stage could not produce its results (e.g. the walk diverged): the
    report is not written, rather than written without them."""


@dataclasses.dataclass
class StageResult:
    status: str  # "done", or "not run: --no-walk"
    summary: dict | None  # the stage's summary.json, as the stage returned it
    folder: Path | None  # where it wrote
    figures: object = None  # its typed figures (exodrake.results.figures)
    kind: str = ""  # the scenario kind its figures are of (SCENARIO_KINDS), if any


class StageInSecondProcess:
    """A stage run in a second process while this one runs the others: the
    report's dynamics beside its kinematics and walk, which do not need it, one
    core each.  Spawned, not forked (nothing of this process's Drake state is
    copied): the child imports exodrake afresh and computes exactly what this
    process would; its progress lines go to stderr when this process's exodrake
    logger writes there.  :meth:`result` returns the stage's result or raises
    its exception; :meth:`close` stops the child if it still runs (a report
    that fails elsewhere does not wait for it)."""

    def __init__(self, stage, *args, **kwargs):
        import multiprocessing

        to_stderr = any(getattr(h, "stream", None) is sys.stderr
                        for h in logging.getLogger("exodrake").handlers)
        context = multiprocessing.get_context("spawn")
        self._receive, send = context.Pipe(duplex=False)
        self._process = context.Process(target=_run_stage, daemon=True,
                                        args=(send, to_stderr, stage, args, kwargs))
        with _interruptions_held():
            self._process.start()
        send.close()  # the child holds the sending end now

    def result(self):
        try:
            ok, value = self._receive.recv()
        except EOFError:
            self._process.join()
            raise StageFailed("the stage's second process ended without a result "
                              f"(exit code {self._process.exitcode})") from None
        except Exception as e:  # noqa: BLE001 - what was sent does not unpickle here
            self._process.join()
            raise StageFailed(f"the stage's second process sent what cannot be read: {e!r}") \
                from None
        self._process.join()
        if not ok:
            raise value
        return value

    def close(self) -> None:
        if self._process.is_alive():
            self._process.terminate()
        self._process.join()
        self._receive.close()


@contextlib.contextmanager
def _interruptions_held():
    """SIGINT and SIGTERM wait until the block ends, then act as they would
    have.  Starting a spawned child writes its start-up data down a pipe after
    the child exists; an interruption between the two would leave the child
    reading a closed pipe, and its traceback would land on our stderr."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    arrived = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {}
    try:
        for s in held:
            previous[s] = signal.signal(s, lambda signum, frame: arrived.append((signum, frame)))
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    for signum, frame in arrived[:1]:
        handler = previous[signum]
        if callable(handler):
            handler(signum, frame)
        elif handler == signal.SIG_DFL:
            signal.raise_signal(signum)


def _run_stage(send, to_stderr: bool, stage, args, kwargs) -> None:
    """The second process: ``stage(*args, **kwargs)``, sent back as (True,
    result), or (False, the exception) for the first process to raise.  It ends
    itself if the first process dies (killed, it cannot stop this one), rather
    than write on into a folder that is no longer anyone's."""
    import threading
    import time

    first = os.getppid()

    def end_with_the_first_process():
        while os.getppid() == first:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=end_with_the_first_process, daemon=True).start()
    if to_stderr:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(message)s"))
        root = logging.getLogger("exodrake")
        root.handlers, root.propagate = [handler], False
        root.setLevel(logging.INFO)
    try:
        out = (True, stage(*args, **kwargs))
    except BaseException as e:  # noqa: BLE001 - raised again in the first process
        out = (False, e)
    try:
        send.send(out)
    except Exception as e:  # noqa: BLE001 - the result or the exception does not pickle
        send.send((False, StageFailed(f"the second process could not send back "
                                      f"{out[1]!r}: {e!r}")))
    send.close()


def run_kinematics_stage(config, folder: Path) -> StageResult:
    """``exodrake kinematics``, frame fixed, into ``folder``."""
    from exodrake.stages import kinematics

    summary = kinematics.run(geometry=config.geometry_file, samples=config.kinematics_samples,
                             crank_speed_rad_s=config.crank_speed_rad_s, out_dir=folder)
    return StageResult("done", summary, folder, KinematicsFigures.from_summary(summary))


def run_dynamics_stage(config, folder: Path, scenario=None) -> StageResult:
    """``exodrake dynamics`` for the report's patient, into ``folder``;
    ``scenario`` (the report's own, before any toleranced geometry file was
    written for the stages) is what its scenario.yaml records, so
    ``exodrake dynamics --scenario`` of it reruns the stage."""
    from exodrake.stages import dynamics

    def progress(message):
        logger.info("%s:       dynamics: %s", PREFIX, message)

    from exodrake.scenario import dynamics_arguments

    result = dynamics.run(**dynamics_arguments(config), out_dir=folder, progress=progress,
                          scenario=scenario)
    table = as_written(dynamics.dynamics_table(result.result))
    figures = DynamicsFigures.from_run(result.summary, table)
    return StageResult("done", result.summary, folder, figures, kind="fixed")


#: The significant digits of a stage CSV (exodrake.outputs.write_csv).
CSV_DIGITS = 10


def as_written(table):
    """A stage table's numbers as its CSV holds them (:data:`CSV_DIGITS`
    significant digits): the peaks taken from it, and the instant of each, are
    then the ones a reader recomputes from the file (at equal peaks in two
    revolutions the rounding decides which one is first)."""
    out = table.copy()
    for column in out.columns:
        if out[column].dtype.kind == "f":
            out[column] = [float(f"{v:.{CSV_DIGITS}g}") for v in out[column]]
    return out


def run_walk_stage(config, folder: Path) -> StageResult:
    """``exodrake walk`` for the report's patient, into ``folder``."""
    from exodrake.stages import walk
    from exodrake.scenario import walk_arguments
    from exodrake.walking.config import WalkDiverged

    def progress(t_s, duration_s):
        logger.info("%s:       walking: %.1f of %.1f s simulated", PREFIX, t_s, duration_s)

    try:
        summary = walk.run(steps=config.walk_steps, out_dir=folder, progress=progress,
                           **walk_arguments(config))
    except WalkDiverged as e:
        # A report without its walking loads would pass a limits check it never
        # faced: fail instead (--no-walk asks for the frame-fixed report explicitly).
        raise StageFailed(f"walking: {e} (--no-walk gives the frame-fixed report)") from e
    return StageResult("done", summary, folder, WalkFigures.from_summary(summary), kind="walk")


def run_hazard_stage(config, folder: Path) -> dict:
    """``exodrake walk --hazard NAME`` for every hazard, into ``folder/NAME``:
    name -> StageResult (a run the machine could not finish is a result too)."""
    from exodrake.walking.hazards import HAZARD_NAMES
    from exodrake.stages import walk
    from exodrake.scenario import walk_arguments

    out = {}
    for name in HAZARD_NAMES:
        logger.info("%s:       hazard %s ...", PREFIX, name)
        summary = walk.run(steps=config.hazard_steps, hazard=name, animation=False,
                           out_dir=folder / name, **walk_arguments(config))
        out[name] = StageResult("done", summary, folder / name,
                                HazardFigures.from_summary(summary))
    return out


# ---------------------------------------------------------------------------
# The report folder's files
#: What the files of a report folder are.
LISTED = {
    "summary.json": "the report's figures, checks, limits, configuration, provenance",
    "report.pdf": "this page printed to PDF, with the reviewer's sign-off block",
    "scenario.yaml": "the resolved scenario: exodrake report --scenario scenario.yaml "
                     "reproduces this report",
    "geometry.yaml": "the geometry file with the scenario's tolerance applied",
    "envelope.csv": "the uncertainty-envelope study: one row per case (--envelope)",
    "kinematics.csv": "kinematics, frame fixed (exodrake kinematics)",
    "dynamics.csv": "torque, power, energies and every joint force, frame fixed "
                    "(exodrake dynamics)",
    "walk.csv": "walking on the floor, a row every 5 ms (exodrake walk); the peaks are over "
                "every time step: walk/walk_steps.csv.gz",
    "walk/walk_steps.csv.gz": "every time step of the walk: each pin's force magnitude, the "
                              "shaft torque and speed, each sole's normal force (the "
                              "reported peaks, 20 ms means and 95th percentiles come from "
                              "these values)",
    "animation.html": "the walk as a Meshcat recording (self-contained; opens offline)",
}
#: Moved up from the stage folders to the report folder.
MOVED_UP = ("kinematics/kinematics.csv", "dynamics/dynamics.csv", "walk/walk.csv",
            "walk/animation.html")


def move_up(tmp: Path, relative_paths=MOVED_UP) -> None:
    for rel in relative_paths:
        src = tmp / rel
        if src.is_file():
            os.replace(src, tmp / src.name)


def listing(folder: Path) -> list:
    """(relative href, description) of every file in the report folder."""
    out = [("summary.json", LISTED["summary.json"])]
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        # Hidden files (the manifest, the temporary folder's marker) are bookkeeping.
        hidden = any(part.startswith(".") for part in Path(rel).parts)
        if path.is_file() and not hidden and rel not in ("summary.json", "index.html"):
            out.append((rel, LISTED.get(rel, f"written by the {rel.split('/')[0]} stage"
                                        if "/" in rel else "")))
    return out
