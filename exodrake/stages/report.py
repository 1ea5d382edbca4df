"""``exodrake report``: one self-contained HTML report for one patient.

    exodrake report --patient-mass KG [--patient-height M] [--patient-id ID]
                    [--walk | --no-walk] [--steps N] [--limits FILE]
                    [--geometry FILE] [--out DIR] [--pdf] [--hazards]
    exodrake report --scenario FILE [any option above, overriding the file]
    exodrake report ... --envelope [--envelope-study FILE] [--workers N | --scheduler A]

The configuration is one typed scenario (:class:`ReportConfig`,
:mod:`exodrake.scenario`), written beside the results as ``scenario.yaml``;
``--scenario`` of that file reproduces the same bytes.  ``--envelope`` first
runs the envelope study (default ``analyses/studies/contact_sensitivity.yaml``)
for this patient on the study engine (:mod:`exodrake.studies.study`; cases cached in
``.exodrake-cache`` beside the report folder) and adds its section: every
collected figure's study nominal, min, max, the parameter that moves it most,
tornado plots, the limits judged at the worst case, ``envelope.csv``.

Runs ``exodrake kinematics``, ``exodrake dynamics`` and (unless ``--no-walk``)
``exodrake walk`` into subfolders of a temporary folder, then writes beside them

- ``index.html``: the report (:func:`exodrake.reporting.html.render_report`), needing no
  network: a summary first (peak shaft torque, peak hip and knee force per leg,
  pass or fail against the limits with each margin), the resolved configuration,
  kinematics, dynamics, joint loads, walking, validation, the paper's figures
  beside ours, provenance;
- ``summary.json``: the report's figures (a flat ``name -> value`` map that
  ``exodrake check`` and ``exodrake nightly`` read), limit checks, validation
  checks, the paper comparison, the resolved configuration and its hash,
  provenance;
- with ``--pdf``, ``report.pdf``: the same page printed by headless Chromium
  (:mod:`exodrake.interop.pdf`): tables and figures kept whole across pages, and a
  sign-off block (reviewer, date, decision) on the last page;
- the stages' CSVs (``kinematics.csv``, ``dynamics.csv``, ``walk.csv``) and the
  walk's ``animation.html``, moved up from the stage folders ``kinematics/``,
  ``dynamics/`` and ``walk/``, which keep everything else the stages wrote.

The temporary folder is renamed onto ``--out`` (default ``reports/<id or
mass>/``) only when everything is written.  Progress is logged (on stderr from
the command line).  :func:`run` is the recipe, one comment per stage; what the
report says is in :mod:`exodrake.reporting`.

Figures (names in ``summary.json["figures"]``; peaks are of the magnitude)
--------------------------------------------------------------------------
The figures are typed, one object per stage, and flattened into these names
once (:mod:`exodrake.results.figures`).
``kinematics.<field>``: gait figures of the foot path, frame fixed
(:class:`~exodrake.results.figures.KinematicsFigures`);
``kinematics.normal_gait.<hip|knee>.<field>``: the imposed hip and knee flexion
against normal gait (:mod:`exodrake.interop.normal_gait`).  ``fixed.*``, from ``exodrake dynamics``:
``peak_crank_torque_Nm``, ``peak_crank_power_W`` and ``peak_force_N.<joint>``
(resultant, every joint) from its summary's peaks; ``peak_Fx_N.<joint>``,
``peak_Fz_N.<joint>`` (world components) from its table (what ``dynamics.csv``
holds, handed over in memory);
``motor_sizing.<field>``; the moving masses.  ``walk.*``, from ``exodrake walk``:
every number of its summary except inputs and timings
(:class:`~exodrake.results.figures.WalkFigures`),
with ``peak_force_N``, ``peak_Fx_N``, ``peak_Fz_N``, ``peak_force_20ms_mean_N``
and ``force_p95_N`` of all 25 joints and ``bearings.<joint>.<field>`` (s0,
L10_h, ...).  ``hazard.<name>.*`` (with ``--hazards``): the same figures of
each hazard run, plus ``completed`` and ``passed`` (1 or 0).  The limits
(:mod:`exodrake.results.limits`) and the nightly baselines refer to these names.
"""

# No "from __future__ import annotations": Drake's yaml_load_typed reads the
# dataclass field types (ReportConfig is the typed scenario).

import dataclasses
import shlex
import subprocess
from pathlib import Path

from exodrake.machine.anthropometry import fit_warnings, validate_patient
from exodrake.machine.geometry import load_geometry
from exodrake.provenance import REPO_ROOT
from exodrake.results.limits import load_limits
from exodrake.outputs import UsageError, atomic_output_dir, write_json
from exodrake.ranges import RANGES
from exodrake.reporting import html
from exodrake.stages import report_stages as stages
from exodrake.reporting.content import build_report
from exodrake.studies.envelope import Envelope, add_envelope
from exodrake.reporting.progress import Steps, drake_log_to, progress_to
from exodrake.stages.report_stages import StageFailed, StageResult
from exodrake.scenario import Scenario

#: The study --envelope runs.
DEFAULT_ENVELOPE_STUDY = REPO_ROOT / "analyses" / "studies" / "contact_sensitivity.yaml"
DEFAULT_REPORTS_DIR = Path("reports")
STEPS_RANGE = (RANGES["walk_steps"].lo, RANGES["walk_steps"].hi)

#: The report's configuration is the one typed scenario (exodrake.scenario).
ReportConfig = Scenario


def default_out_dir(config: ReportConfig) -> Path:
    """``reports/<safe id>`` or, without an id, ``reports/<mass>kg``."""
    if config.patient_id:
        name = html.safe_name(config.patient_id)
        if not name:
            raise UsageError(
                f"--patient-id = {config.patient_id!r}: allowed is text with at least one "
                "letter or digit (it names the report folder)")
    else:
        name = f"{config.patient.patient_mass_kg:g}kg"
    return DEFAULT_REPORTS_DIR / name


def command_line(config: ReportConfig, out_dir: Path) -> str:
    """The command that reproduces this report (explicit options, resolved)."""
    argv = ["exodrake", "report", "--patient-mass", f"{config.patient.patient_mass_kg:g}",
            "--patient-height", f"{config.patient.patient_height_m:g}"]
    if config.patient_id:
        argv += ["--patient-id", config.patient_id]
    argv += ["--walk", "--steps", str(config.walk_steps)] if config.walk else ["--no-walk"]
    argv += ["--hazards"] if config.hazards else []
    argv += ["--limits", config.limits_file, "--geometry", config.geometry_file,
             "--out", str(out_dir)]
    # Settings the command line does not offer (a caller such as a test set them).
    default = ReportConfig()
    extra = [f"{f}={getattr(config, f)!r}" for f in
             ("crank_speed_rad_s", "kinematics_samples", "dynamics_cycles",
              "dynamics_samples_per_cycle", "hazard_steps", "walk_settings", "tolerance")
             if getattr(config, f) != getattr(default, f)]
    if config.patient.anthropometry != default.patient.anthropometry:
        extra.append(f"anthropometry={config.patient.anthropometry!r}")
    text = shlex.join(argv)
    return text + (f"  # and, not on the command line: {', '.join(extra)} (all of it is "
                   "in scenario.yaml: exodrake report --scenario scenario.yaml)"
                   if extra else "")


# ---------------------------------------------------------------------------
# The report
def run(*, config: ReportConfig, out_dir: str | Path, progress_stream=None,
        pdf: bool = False, envelope: Envelope | None = None, paper: str = "a4",
        stage_processes: int = 1) -> dict:
    """Run the stages for ``config`` and write the report folder ``out_dir``;
    with ``pdf``, also ``report.pdf`` (:mod:`exodrake.interop.pdf`) on ``paper`` ("a4" or
    "letter", :data:`exodrake.reporting.html.PAPER_SIZES`).

    Returns the report summary (as written to ``summary.json``).  Raises
    :class:`UsageError` on bad input and :class:`StageFailed` if a stage cannot
    produce its results; nothing is written then.  ``envelope``: an
    :class:`Envelope` (:func:`run_envelope`) to show beside the figures.
    Progress is logged (:mod:`exodrake.reporting.progress`); ``progress_stream``:
    send it to that stream only, for this run.  ``stage_processes = 2`` runs the
    dynamics stage in a second process beside the kinematics and the walk, which
    do not need it (one core each; the same bytes as with 1)."""
    if progress_stream is not None:
        # A run on a worker (a sweep, a study, the nightly): its progress and
        # Drake's errors to that stream, Drake's other log lines nowhere.
        with progress_to(progress_stream), drake_log_to(progress_stream):
            return run(config=config, out_dir=out_dir, pdf=pdf, envelope=envelope,
                       paper=paper, stage_processes=stage_processes)
    from exodrake.interop import pdf as pdf_printer
    from exodrake.scenario import dump_scenario

    out_dir = Path(out_dir)
    # Validate every input before anything is created on disk.
    if paper not in html.PAPER_SIZES:
        raise UsageError(f"--paper = {paper!r}: allowed are "
                         + ", ".join(html.PAPER_SIZES))
    chromium = pdf_printer.find_chromium() if pdf else None
    config, geometry, limits = resolve(config)
    warnings = fit_warnings(config.patient, geometry)
    steps = Steps((4 if config.walk else 3) + (1 if config.hazards else 0), stages.PREFIX)

    with atomic_output_dir(out_dir) as tmp:
        (tmp / "scenario.yaml").write_text(dump_scenario(config), encoding="utf-8")
        # The stages read the geometry from a file: a toleranced one is written.
        stage_config = with_stage_geometry(config, geometry, tmp)
        kin, dyn, walk = _run_frame_fixed_and_walk(stage_config, config, tmp, steps,
                                                   stage_processes)

        # Stage 3b: foreseeable misuse.
        hazards = {}
        if config.hazards:
            from exodrake.walking.hazards import HAZARD_NAMES

            steps.start(f"hazards ({len(HAZARD_NAMES)} cases, {config.hazard_steps} "
                        "steps each)")
            hazards = stages.run_hazard_stage(stage_config, tmp / "hazards")
            steps.done()

        # Stage 4: figures, checks, limits, the uncertainty envelope, and the pages.
        steps.start("report")
        summary = _write_report(tmp, out_dir, config, geometry, limits, kin, dyn, walk,
                                warnings, hazards, envelope, paper, pdf, chromium)
        steps.done(f"wrote {out_dir}")
    return summary


def _run_frame_fixed_and_walk(stage_config: ReportConfig, config: ReportConfig, tmp: Path,
                              steps: Steps, stage_processes: int):
    """Stages 1-3 (kinematics, dynamics, walk) into ``tmp``: their results."""
    # Stage 2 needs nothing of stages 1 and 3: with two processes it starts
    # in the second one now and is collected after stage 3.
    beside = None
    if stage_processes > 1:
        beside = stages.StageInSecondProcess(stages.run_dynamics_stage, stage_config,
                                             tmp / "dynamics", scenario=config)
    try:
        # Stage 1: kinematics, frame fixed.
        steps.start("kinematics (frame fixed)")
        kin = stages.run_kinematics_stage(stage_config, tmp / "kinematics")
        steps.done()

        # Stage 2: inverse dynamics, frame fixed (here, unless in the second process).
        if beside is None:
            steps.start("dynamics (frame fixed)")
            dyn = stages.run_dynamics_stage(stage_config, tmp / "dynamics", scenario=config)
            steps.done(dyn.status)

        # Stage 3: walking on the floor.
        walk = StageResult("not run: --no-walk", None, None)
        if config.walk:
            steps.start(f"walking ({config.walk_steps} steps)")
            walk = stages.run_walk_stage(stage_config, tmp / "walk")
            steps.done(walk.status)

        if beside is not None:
            steps.start("dynamics (frame fixed), from the second process")
            dyn = beside.result()
            steps.done(dyn.status)
    finally:
        if beside is not None:
            beside.close()
    return kin, dyn, walk


def _write_report(tmp: Path, out_dir: Path, config: ReportConfig, geometry, limits, kin, dyn,
                  walk, warnings, hazards, envelope, paper: str, pdf: bool, chromium) -> dict:
    """Stage 4 into ``tmp``: the figures, checks, limits, the uncertainty envelope
    and the pages (and the PDF); the report summary."""
    from exodrake.interop import pdf as pdf_printer

    summary, data = build_report(config=config, geometry=geometry, limits=limits,
                                 kin=kin, dyn=dyn, walk=walk, warnings=warnings,
                                 command=command_line(config, out_dir), hazards=hazards)
    data.paper_size = html.PAPER_SIZES[paper]
    if envelope is not None:
        add_envelope(summary, data, envelope, limits, tmp)
    stages.move_up(tmp)
    data.files = stages.listing(tmp)
    if pdf:
        data.files.insert(1, ("report.pdf", stages.LISTED["report.pdf"]))
    write_json(tmp / "summary.json", summary)
    (tmp / "index.html").write_text(html.render_report(data), encoding="utf-8")
    if pdf:
        try:
            pdf_printer.print_to_pdf(tmp / "index.html", tmp / "report.pdf", chromium)
        except (RuntimeError, OSError, subprocess.SubprocessError) as e:
            raise StageFailed(f"--pdf: {e}") from e
    return summary


def resolve(config: ReportConfig):
    """(config, geometry, limits): every input validated; the paths made absolute,
    so that scenario.yaml reproduces this run from any folder; the geometry with
    the scenario's tolerance applied.  :class:`UsageError` on bad input."""
    from exodrake.scenario import is_toleranced, toleranced_geometry, validate_scenario

    validate_patient(config.patient)
    geometry = load_geometry(config.geometry_file)
    limits = load_limits(config.limits_file)
    config = dataclasses.replace(config, geometry_file=str(Path(config.geometry_file).resolve()),
                                 limits_file=str(Path(config.limits_file).resolve()))
    validate_scenario(config)
    if is_toleranced(config.tolerance):
        geometry = toleranced_geometry(geometry, config.tolerance)
    if config.patient_id and not html.safe_name(config.patient_id):
        default_out_dir(config)  # raises the --patient-id error
    return config, geometry, limits


def with_stage_geometry(config: ReportConfig, geometry, tmp: Path) -> ReportConfig:
    """The scenario as the stages run it: a toleranced geometry is written to
    ``tmp/geometry.yaml`` and named instead of the geometry file."""
    from exodrake.scenario import is_toleranced

    if not is_toleranced(config.tolerance):
        return config
    from exodrake.machine.geometry import geometry_to_yaml

    geometry_file = tmp / "geometry.yaml"
    geometry_file.write_text(geometry_to_yaml(
        geometry, "the scenario's geometry file with its tolerance applied"))
    return dataclasses.replace(config, geometry_file=str(geometry_file))


# ---------------------------------------------------------------------------
# Reports as tasks of the study engine (exodrake sweep, nightly, study, --envelope)
def warm_up() -> None:
    """Import what a report runs (pydrake through the stages, matplotlib) in a
    worker before its first case, so that no case pays for it: it is the engine's
    start-up, timed as such (``engine_start_s``)."""
    import exodrake.reporting.plots  # noqa: F401


def run_report_task(config: ReportConfig, out_dir: str):
    """:func:`run` of ``config`` into ``out_dir``, on a worker: its summary, or the
    exception it raised (returned, so that the caller raises it in order)."""
    import os

    with open(os.devnull, "w") as quiet:
        try:
            return run(config=config, out_dir=out_dir, progress_stream=quiet)
        except Exception as e:
            return e


def run_reports(jobs: list, *, workers=None, scheduler=None, on_done=None) -> list:
    """``[(config, out_dir), ...]`` -> each report's summary or exception, in order,
    computed in parallel (:func:`exodrake.studies.engine.parallel_map`; ``workers =
    0``: in this process).  ``on_done(index, value)`` as each finishes."""
    from exodrake.studies.engine import parallel_map

    return parallel_map(run_report_task, [(c, str(d)) for c, d in jobs], workers=workers,
                        scheduler=scheduler, on_result=on_done)
