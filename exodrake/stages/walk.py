"""``exodrake walk``: the machine walking on the floor (the paper's section 4).

    exodrake walk --patient-mass KG [--patient-height M] [--steps N | --duration S]
                  [--body-weight-support PERCENT] [--mu F] [--mu-static F]
                  [--crank-speed RAD_S] [--closure ball|bushing] [--time-step S]
                  [--geometry FILE] [--limits FILE] [--hazard NAME] [--no-animation]
                  --out DIR

The physics is :mod:`exodrake.walking.simulation` (model, contact, drive, solver and
the body-weight support are documented there).  A step, as the paper counts it,
is one crank revolution, so ``--steps N`` simulates N 2 pi / omega seconds.

Writes into DIR, atomically (on any error, including a diverging simulation,
nothing is left behind):

- ``walk.csv``: a row every 5 ms from the first time step.  Columns, units in
  their names, W = x forward, z up, ground at z = 0: ``time_s``; ``frame_x_m``,
  ``frame_z_m``, ``frame_vx_m_s`` (pivot A); for each leg ``<leg>_M_*`` (foot
  point M) and ``<leg>_sole_*`` (sole plate centre of mass): ``x_m``, ``z_m``,
  ``vx_m_s``, ``vz_m_s``, ``ax_m_s2``, ``az_m_s2``; ``crank_angle_rad``,
  ``crank_speed_rad_s``, ``crank_torque_Nm`` (delivered by the speed
  controller), ``crank_power_W``; for every joint of ``dynamics.csv``
  (``shaft_A`` and each leg's ``B C D E F6 G H I J K hip knee``, as
  ``<leg>_<joint>``) the force on the distal link from the proximal:
  ``_Fx_N``, ``_Fz_N`` in world axes, ``_F_N`` its in-plane magnitude,
  ``_Fx_link_N``, ``_Fz_link_N`` along the distal link's body axes (how each is
  obtained: :mod:`exodrake.walking.joint_loads`); per leg
  ``<leg>_contact_normal_N``, ``<leg>_contact_tangential_N`` (x, on the sole
  from the ground), ``<leg>_contact_area_m2``, ``<leg>_contact_peak_pressure_Pa``,
  ``<leg>_slip_speed_m_s``; ``loop_gap_m``; ``kinetic_energy_J``,
  ``potential_energy_J``, ``shaft_work_J``, ``contact_work_J``,
  ``harness_work_J`` (cumulative from t = 0).  A sprung ankle
  (:class:`exodrake.machine.geometry.Ankle`) adds its joint ``<leg>_ankle`` (shank
  to sole, at M) to the joints and per leg ``<leg>_ankle_angle_rad``,
  ``<leg>_ankle_rate_rad_s``, ``<leg>_ankle_torque_Nm`` (on the sole, about the
  ankle axis: spring, damper and stop) and ``<leg>_sole_pitch_rad``
  (:mod:`exodrake.walking.sole_figures`).
- ``summary.json``: distance, steps, step length and height, duty factor, slip
  distance per leg (``slip_distance_m``: the sole's slip speed integrated while
  it carries more than 1 % of the weight), the frame's height range after the
  first revolution (``frame_height_range_after_first_step_m``), the hip and knee
  peaks over the weight carried (``peak_force_over_weight_carried``); for all 25
  joints ``peak_force_N.<joint>`` (raw peak over every time
  step), ``peak_force_20ms_mean_N.<joint>`` (peak of the 20 ms moving average),
  ``force_p95_N.<joint>`` (95th percentile) and ``peak_joint_forces.<joint>``
  with each one's time and the peaks of |Fx| and |Fz|; ``bearings.<joint>``
  (exodrake.walking.bearings: the bearings named in ``--limits``, ``s0``,
  ``equivalent_load_N``, ``oscillation_angle_deg``, ``L10_h`` in hours of
  walking, ...; a sprung ankle's pin ``<leg>_ankle`` too, its swing the walk's,
  ``judged`` False: reported, not judged, exodrake.results.limits); a sprung
  ankle's ``ankle.<leg>_force_port_residual_N`` (its pin force by Newton-Euler
  against Drake's port); ``momentum_balance`` (Drake's port forces against every
  body's momentum change, tolerance 1 % of the peak pin force);
  ``pin_force_routes`` (the per-step Newton-Euler pin forces that every force
  figure comes from, against Drake's reaction port at every 4th row, and the
  Newton-Euler shaft torque against the net actuation); peak contact pressure,
  largest loop gap, the energy budget, the quasi-static weight balance (nominal
  walks), the paper's figures beside ours, the resolved configuration and
  provenance; with ``--hazard``, ``hazard``: the case, where and when it acts,
  the finding (completed, or when and why it stopped), the largest pin force,
  the smallest s0 and every limited figure against ``--limits``.  Every figure
  has a stable dotted key (e.g. ``bearings.left_C.s0``).  Deterministic: two
  runs give the same bytes.
- ``timing.json``: the wall-clock figures (real-time factor, wall time, peak
  memory, the recorder's share of the wall time), kept apart because they differ
  run to run.
- ``frame_travel.svg``, ``sole_com_position.svg`` (paper Fig. 7),
  ``sole_com_velocity.svg`` (Fig. 8), ``hip_forces.svg`` (Fig. 9),
  ``knee_forces.svg`` (Fig. 10).
- ``animation.html``: the walk as a Meshcat recording, one self-contained file
  (unless ``--no-animation``): the machine with the patient's thigh, shank and
  foot drawn on it, the view following the frame (:func:`animation_html`).
- ``config.yaml``, ``geometry.yaml``: what was run, resolved.

The figures are :mod:`exodrake.walking.metrics`, the animation
:mod:`exodrake.walking.animation`, the benchmark :mod:`exodrake.stages.bench_walk`.
:func:`run` is the stage's one recipe (configure, simulate, summarize, check, write).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from pathlib import Path

import numpy as np
import pandas as pd

from exodrake.machine.anthropometry import PatientConfig, validate_patient
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, geometry_to_yaml, load_geometry
from exodrake.provenance import REPO_ROOT
from exodrake.machine.kinematics import crank_samples, solve_leg
from exodrake.machine.gait import gait_metrics
from exodrake.machine.kinematics import pin_relative_angles
from exodrake.results.limits import Limits, check_limits, load_limits
from exodrake.walking.hazards import (HAZARD_GAP_LIMIT_M, HAZARD_NAMES, HAZARDS, OBSTACLE_REVOLUTION,
                              OVERWEIGHT_FACTOR, brake_start_time_s, first_landing)
from exodrake.provenance import distribution_version, file_sha256
from exodrake.outputs import UsageError, atomic_output_dir, save_figure, write_csv, \
    write_csv_gz, write_json
from exodrake.ranges import RANGES
from exodrake.model.sole_contact import SOLE_CONTACT
from exodrake.walking.config import (DEFAULT_TIME_STEP_S, WalkConfig, WalkDiverged,
                                     steps_to_duration_s, validate_walk_config)
from exodrake.walking.recorder import WalkResult
from exodrake.walking.simulation import simulate_walk, stand_weight_balance
# The walk's figures (exodrake.walking.metrics), its animation (exodrake.walking.animation)
# and its benchmark (exodrake.stages.bench_walk) have their own modules.
from exodrake.walking.animation import animation_html
from exodrake.studies.engine import peak_rss_mb
from exodrake.machine.topology import LEGS
from exodrake.walking.metrics import STEPS_FILE, bearing_summary, walk_steps_table, walk_summary

logger = logging.getLogger(__name__)
STEPS_RANGE = (RANGES["walk_steps"].lo, RANGES["walk_steps"].hi)  # allowed --steps [-]
DEFAULT_STEPS = 5  # the paper's walk [-]
DEFAULT_LIMITS_FILE = REPO_ROOT / "analyses" / "limits.yaml"


def stderr_progress(t_s: float, duration_s: float) -> None:
    """The command's progress: through logging (the command line shows the
    ``exodrake`` loggers' INFO lines on stderr, exodrake.reporting.progress)."""
    logger.info("exodrake walk: simulated %.1f of %.1f s", t_s, duration_s)


def make_config(patient: PatientConfig, *, steps: int | None = None,
                duration_s: float | None = None, body_weight_support_percent: float = 40.0,
                mu: float | None = None, mu_static: float | None = None,
                crank_speed_rad_s: float = 4.0, closure: str = "ball",
                time_step_s: float | None = None, sole: dict | None = None) -> WalkConfig:
    """The resolved :class:`WalkConfig`, validated (:class:`UsageError` naming the
    option on bad input).  ``steps`` and ``duration_s`` are exclusive; neither
    means :data:`DEFAULT_STEPS`.  ``sole``: :class:`WalkConfig` contact fields
    to set (``hydroelastic_modulus_Pa``, ``hunt_crossley_dissipation_s_m``,
    ``relaxation_time_s``, ``discrete_contact_approximation``), for the
    scenarios of ``exodrake report`` and ``exodrake study``."""
    validate_patient(patient)
    if steps is not None and duration_s is not None:
        raise UsageError("--steps and --duration: give one of them, not both")
    if steps is not None:
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < STEPS_RANGE[0] \
                or steps > STEPS_RANGE[1]:
            raise UsageError(f"--steps = {steps!r}: allowed is a whole number in "
                             f"[{STEPS_RANGE[0]}, {STEPS_RANGE[1]}]")
    RANGES["crank_speed_rad_s"].check("--crank-speed", crank_speed_rad_s)
    if duration_s is None:
        duration_s = steps_to_duration_s(DEFAULT_STEPS if steps is None else steps,
                                         crank_speed_rad_s)
    mu_dynamic = SOLE_CONTACT["mu_dynamic"].value if mu is None else mu
    if mu_static is None:
        mu_static = max(SOLE_CONTACT["mu_static"].value, mu_dynamic) \
            if isinstance(mu_dynamic, (int, float)) else mu_dynamic
    config = WalkConfig(
        patient_mass_kg=patient.patient_mass_kg, patient_height_m=patient.patient_height_m,
        anthropometry=patient.anthropometry,
        body_weight_support_percent=body_weight_support_percent, duration_s=duration_s,
        crank_speed_rad_s=crank_speed_rad_s, closure=closure,
        time_step_s=DEFAULT_TIME_STEP_S if time_step_s is None else time_step_s,
        mu_static=mu_static, mu_dynamic=mu_dynamic)
    allowed = ("hydroelastic_modulus_Pa", "hunt_crossley_dissipation_s_m",
               "relaxation_time_s", "discrete_contact_approximation")
    for name, value in (sole or {}).items():
        if name not in allowed:
            raise UsageError(f"sole field {name!r}: allowed are {', '.join(allowed)}")
        setattr(config, name, value)
    return validate_walk_config(config)


def run(*, patient: PatientConfig, geometry: str | Path = REFERENCE_GEOMETRY_FILE,
        out_dir: str | Path, steps: int | None = None, duration_s: float | None = None,
        body_weight_support_percent: float = 40.0, mu: float | None = None,
        mu_static: float | None = None, crank_speed_rad_s: float = 4.0,
        closure: str = "ball", time_step_s: float | None = None, animation: bool = True,
        limits_file: str | Path = DEFAULT_LIMITS_FILE, hazard: str = "",
        quasi_static_check: bool | None = None, progress=None,
        sole: dict | None = None, tolerance=None, scenario=None) -> dict:
    """Simulate the walk and write ``out_dir`` (module docstring for the files).

    Parameters
    ----------
    patient : the patient (mass [kg], height [m], anthropometric table)
    geometry : path of the leg geometry YAML
    out_dir : folder to write (atomically)
    steps, duration_s : crank revolutions [-] or simulated time [s]; one at most
        (default 5 steps)
    body_weight_support_percent : harness share of the upper-body weight [%]
    mu, mu_static : dynamic and static friction coefficients [-]
    crank_speed_rad_s : shaft speed set point [rad/s]
    closure : "ball" or "bushing"
    time_step_s : discrete time step [s] (default: the study's choice)
    sole : contact fields of :class:`WalkConfig` to set (see :func:`make_config`)
    animation : write animation.html
    limits_file : limits YAML whose ``bearings`` name every pin's bearings
    hazard : "" (nominal) or a key of :data:`exodrake.walking.hazards.HAZARDS`: the run
        then never raises on the machine failing to cope; what it recorded up to
        then is written, with the finding under ``summary["hazard"]``
    quasi_static_check : run the standing weight-balance check (default: for
        the nominal walk only; a hazard changes nothing it checks)
    progress : callable(t_s, duration_s), called about once a simulated second
    tolerance : a manufacturing deviation applied to the geometry file
        (:class:`exodrake.scenario.GeometryTolerance`; None: as designed)
    scenario : the resolved :class:`exodrake.scenario.Scenario` of ``exodrake
        walk``, written as scenario.yaml (None: not written)

    Returns the summary, as written to ``summary.json`` (plus, under the key
    ``"timing"``, what ``timing.json`` holds, and under ``"frame_fixed_targets"``
    the geometry's design targets judged,
    :func:`exodrake.stages.kinematics.design_targets`).  Raises
    :class:`UsageError` on bad input and :class:`exodrake.walking.simulation.WalkDiverged` if the run diverges;
    nothing is written then.
    """
    if hazard and hazard not in HAZARDS:
        raise UsageError(f"--hazard = {hazard!r}: allowed are {', '.join(HAZARD_NAMES)}")
    rated_patient = patient
    patient = _hazard_patient(hazard, patient)
    config = make_config(patient, steps=steps, duration_s=duration_s,
                         body_weight_support_percent=body_weight_support_percent, mu=mu,
                         mu_static=mu_static, crank_speed_rad_s=crank_speed_rad_s,
                         closure=closure, time_step_s=time_step_s, sole=sole)
    from exodrake.scenario import as_built_geometry

    geometry_file = Path(geometry)
    leg, as_built = as_built_geometry(load_geometry(geometry_file), tolerance)
    limits = load_limits(limits_file)
    # Frame-fixed stroke of the foot: each leg pushes the frame on by at most
    # this much per revolution, so 2x is the no-slip advance per revolution.
    kin = gait_metrics(solve_leg(leg, crank_samples(360)))
    expected_advance_m = 2.0 * kin.step_length_m

    config = dataclasses.replace(config, hazard=hazard)
    result, stopped = _simulate(leg, config, progress, expected_advance_m)
    summary = walk_summary(result, config, kin.step_length_m, kin.step_height_m,
                           kin.ground_stroke_m)
    summary["bearings"] = bearing_summary(result, config, limits, pin_relative_angles(leg),
                                          summary["peak_joint_forces"])
    _finish_summary(summary, leg, config, result, limits, geometry_file, hazard, stopped,
                    rated_patient, not hazard if quasi_static_check is None
                    else quasi_static_check)
    timing = _timing(result)
    _write_outputs(out_dir, result, summary, timing, leg, config, as_built, animation,
                   scenario)
    return {**summary, "timing": timing, "frame_fixed_targets": _frame_fixed_targets(leg, config)}


def _simulate(leg, config, progress, expected_advance_m: float):
    """The walk's result, and (time [s], cause) where a hazard's run stopped
    (None if it ran to its end).  A nominal walk that diverges raises."""
    try:
        return simulate_walk(leg, config, progress=progress,
                             expected_advance_per_rev_m=expected_advance_m,
                             gap_limit_m=HAZARD_GAP_LIMIT_M if config.hazard else None), None
    except WalkDiverged as e:
        if not config.hazard or e.result is None:
            raise
        return e.result, (e.time_s, e.cause)


def _frame_fixed_targets(leg, config) -> list:
    """The geometry's frame-fixed design targets, for the command's print: they
    describe the geometry, not the walk, so summary.json leaves them to the
    kinematics stage."""
    from exodrake.stages.kinematics import SUMMARY_SAMPLES, design_targets

    _, targets = design_targets(leg, solve_leg(leg, crank_samples(SUMMARY_SAMPLES),
                                               config.crank_speed_rad_s, 0.0),
                                config.crank_speed_rad_s)
    return targets


def _hazard_patient(hazard: str, patient: PatientConfig) -> PatientConfig:
    """The patient a hazard walks: the overweight hazard's heavier patient
    (validated like any other), else the patient as given."""
    if not (hazard and HAZARDS[hazard].kind == "overweight"):
        return patient
    heavier = dataclasses.replace(
        patient, patient_mass_kg=OVERWEIGHT_FACTOR * patient.patient_mass_kg)
    try:
        validate_patient(heavier)
    except UsageError as e:
        raise UsageError(f"--hazard {hazard} with --patient-mass "
                         f"{patient.patient_mass_kg:g}: {e}") from None
    return heavier


def _finish_summary(summary: dict, leg, config, result: WalkResult, limits, geometry_file,
                    hazard: str, stopped, rated_patient, quasi_static_check: bool) -> None:
    """Add to the walk's summary what is not the walk's own figures: the
    standing weight-balance check, the hazard's finding, the configuration and
    the provenance."""
    if quasi_static_check:
        balance = stand_weight_balance(leg, config)
        summary["quasi_static_weight_balance"] = dataclasses.asdict(balance)
        summary["checks"]["quasi_static_weight_balance_within_2_percent"] = \
            abs(balance.relative_error) <= 0.02
    else:
        summary["quasi_static_weight_balance"] = None
        summary["checks"]["quasi_static_weight_balance_within_2_percent"] = None
    if hazard:
        summary["hazard"] = hazard_summary(hazard, leg, config, result, summary, limits,
                                           stopped, rated_patient)
    summary["configuration"] = dataclasses.asdict(config)
    summary["provenance"] = {
        "geometry_file": _repo_relative(geometry_file),
        "geometry_sha256": file_sha256(geometry_file),
        "exodrake_version": distribution_version("exodrake", "0+unknown"),
        "drake_version": distribution_version("drake"),
    }


def _timing(result: WalkResult) -> dict:
    """The wall-clock figures of the run (timing.json, kept out of summary.json)."""
    return {
        "real_time_factor": result.real_time_factor,
        "wall_time_s": result.wall_time_s,
        "simulated_time_s": float(result.time_s[-1]),
        "peak_rss_mb": peak_rss_mb(),
        "recorder_share": result.recorder_share,
        "note": "wall-clock figures of the time stepping; they differ run to run, so "
                "they are kept out of summary.json; recorder_share: the recorder's "
                "callbacks over the run's wall time (exodrake.walking.recorder)",
    }


def _write_outputs(out_dir, result: WalkResult, summary: dict, timing: dict, leg, config,
                   as_built: str, animation: bool, scenario) -> None:
    """Every output file, all or none (a temporary folder renamed into place)."""
    from exodrake.reporting import plots
    with atomic_output_dir(out_dir) as tmp:
        write_csv(tmp / "walk.csv", walk_table(result))
        write_csv_gz(tmp / STEPS_FILE, walk_steps_table(result))
        write_json(tmp / "summary.json", summary)
        write_json(tmp / "timing.json", timing)
        save_figure(plots.walk_frame_travel_figure(result), tmp / "frame_travel.svg")
        save_figure(plots.walk_sole_position_figure(result), tmp / "sole_com_position.svg")
        save_figure(plots.walk_sole_velocity_figure(result), tmp / "sole_com_velocity.svg")
        save_figure(plots.walk_joint_force_figure(result, "hip"), tmp / "hip_forces.svg")
        save_figure(plots.walk_joint_force_figure(result, "knee"), tmp / "knee_forces.svg")
        if animation:
            (tmp / "animation.html").write_text(animation_html(leg, config, result),
                                                encoding="utf-8")
        from pydrake.common.yaml import yaml_dump_typed
        (tmp / "config.yaml").write_text(yaml_dump_typed(config))
        (tmp / "geometry.yaml").write_text(geometry_to_yaml(
            leg, f"Geometry used by `exodrake walk`, resolved from "
                 f"{summary['provenance']['geometry_file']}\n"
                 f"(sha256 {summary['provenance']['geometry_sha256']}){as_built}."))
        if scenario is not None:
            from exodrake.scenario import dump_scenario

            (tmp / "scenario.yaml").write_text(dump_scenario(scenario, "walk"),
                                               encoding="utf-8")


# ---------------------------------------------------------------------------
# Tables and figures from a result
def walk_table(result: WalkResult) -> pd.DataFrame:
    """The rows of walk.csv (module docstring for the columns)."""
    c = {"time_s": result.time_s, "frame_x_m": result.frame_x_m,
         "frame_z_m": result.frame_z_m, "frame_vx_m_s": result.frame_vx_m_s}
    for leg in LEGS:
        for point in ("M", "sole"):
            p, v, a = (result.p_WP_W[(leg, point)], result.v_WP_W[(leg, point)],
                       result.a_WP_W[(leg, point)])
            c.update({f"{leg}_{point}_x_m": p[:, 0], f"{leg}_{point}_z_m": p[:, 2],
                      f"{leg}_{point}_vx_m_s": v[:, 0], f"{leg}_{point}_vz_m_s": v[:, 2],
                      f"{leg}_{point}_ax_m_s2": a[:, 0], f"{leg}_{point}_az_m_s2": a[:, 2]})
    c.update({"crank_angle_rad": result.crank_angle_rad,
              "crank_speed_rad_s": result.crank_speed_rad_s,
              "crank_torque_Nm": result.crank_torque_Nm,
              "crank_power_W": result.crank_torque_Nm * result.crank_speed_rad_s})
    for name in result.reaction_F_W:  # JOINT_NAMES, and a sprung ankle's after each knee
        F_W, F_L = result.reaction_F_W[name], result.reaction_F_link[name]
        c.update({f"{name}_Fx_N": F_W[:, 0], f"{name}_Fz_N": F_W[:, 2],
                  f"{name}_F_N": np.hypot(F_W[:, 0], F_W[:, 2]),
                  f"{name}_Fx_link_N": F_L[:, 0], f"{name}_Fz_link_N": F_L[:, 2]})
    for leg in LEGS:
        F = result.contact_F_W[leg]
        c.update({f"{leg}_contact_normal_N": F[:, 2], f"{leg}_contact_tangential_N": F[:, 0],
                  f"{leg}_contact_area_m2": result.contact_area_m2[leg],
                  f"{leg}_contact_peak_pressure_Pa": result.contact_peak_pressure_Pa[leg],
                  f"{leg}_slip_speed_m_s": result.slip_speed_m_s[leg]})
    c.update({"loop_gap_m": result.loop_gap_m, "kinetic_energy_J": result.kinetic_energy_J,
              "potential_energy_J": result.potential_energy_J,
              "shaft_work_J": result.shaft_work_J, "contact_work_J": result.contact_work_J,
              "harness_work_J": result.harness_work_J})
    for leg, q in result.ankle_angle_rad.items():  # a sprung ankle's (none if rigid)
        c.update({f"{leg}_ankle_angle_rad": q, f"{leg}_ankle_rate_rad_s": result.ankle_rate_rad_s[leg],
                  f"{leg}_ankle_torque_Nm": result.ankle_torque_Nm[leg],
                  f"{leg}_sole_pitch_rad": result.sole_pitch_rad[leg]})
    return pd.DataFrame(c)


def hazard_summary(name: str, leg, config: WalkConfig, result: WalkResult, summary: dict,
                   limits: Limits, stopped, rated_patient: PatientConfig) -> dict:
    """The finding of a hazard run: what was done where and when, whether the
    run completed (else when and why it stopped), its largest pin force and
    smallest bearing s0, and every limited figure against ``limits``."""
    from exodrake.results.figures import walk_figures

    hazard = HAZARDS[name]
    where = {}
    if hazard.kind in ("obstacle", "step_down", "slippery"):
        landing = first_landing(leg, config.crank_speed_rad_s,
                                revolution=OBSTACLE_REVOLUTION if hazard.kind == "obstacle"
                                else 0)
        where = {"predicted_right_landing_time_s": landing.time_s,
                 "predicted_right_lift_off_time_s": landing.lift_off_time_s,
                 "predicted_right_sole_centre_x_m": landing.sole_centre_x_m}
    if hazard.kind == "brake":
        t_brake = brake_start_time_s(config.crank_speed_rad_s)
        # Over every time step, as the walk's peak shaft torque.
        step_t = result.joint_loads.step_time_s
        after = step_t >= t_brake
        torque = np.abs(result.joint_loads.step_crank_torque_Nm[after])
        where = {"brake_start_time_s": t_brake,
                 "brake_peak_torque_Nm": float(torque.max()) if torque.size else math.nan,
                 "brake_peak_torque_time_s": float(step_t[after][np.argmax(torque)])
                 if torque.size else math.nan,
                 "crank_speed_at_end_rad_s": float(result.crank_speed_rad_s[-1])}
    if hazard.kind == "obstacle":
        F = result.obstacle_contact_F_W
        magnitude = np.linalg.norm(F, axis=1)
        touched = np.flatnonzero(magnitude > 0.0)
        where["obstacle_first_contact_time_s"] = \
            float(result.time_s[touched[0]]) if touched.size else None
        where["obstacle_peak_force_N"] = float(magnitude.max()) if magnitude.size else 0.0
        # A toe that catches is pushed backwards (-x) by the box's face.
        where["obstacle_peak_backward_force_N"] = float(max(0.0, -F[:, 0].min())) \
            if magnitude.size else 0.0
    # Each revolution can push the frame on by about twice the ground stroke
    # (exodrake.machine.gait); a caught foot or a stall shows as much less.
    kin = gait_metrics(solve_leg(leg, crank_samples(360)))
    revolutions = float(result.time_s[-1]) * config.crank_speed_rad_s / (2 * math.pi)
    advance = float(result.frame_x_m[-1]) / (2 * kin.ground_stroke_m * revolutions) \
        if revolutions > 0 else math.nan
    figures, _ = walk_figures(summary)
    checks = check_limits(figures, limits)
    failed = [c for c in checks if not c.passed]
    peaks = summary["peak_force_N"]
    # The pins the limits judge (a sprung ankle's is reported, not judged).
    s0 = {j: b["s0"] for j, b in summary["bearings"].items() if b.get("judged", True)}
    finding = ("completed" if stopped is None else
               f"stopped at t = {stopped[0]:.4f} s: {stopped[1]}")
    first = where.get("obstacle_first_contact_time_s")
    if first is not None and "predicted_right_landing_time_s" in where and \
            first < where["predicted_right_landing_time_s"] - 0.1:
        finding += (f"; the right sole struck the obstacle in its swing at t = {first:.3f} s "
                    f"(backward force up to {where['obstacle_peak_backward_force_N']:.0f} N)")
    if math.isfinite(advance) and advance < 0.75:
        finding += (f"; the frame advanced {advance * 100:.0f} % of twice the ground stroke "
                    "per revolution (the nominal walk about 100 %)")
    return {
        "name": name, "description": hazard.description,
        "rated_patient_mass_kg": rated_patient.patient_mass_kg,
        "patient_mass_kg": config.patient_mass_kg,
        "completed": stopped is None,
        "stopped_at_s": None if stopped is None else stopped[0],
        "stop_cause": None if stopped is None else stopped[1],
        "finding": finding,
        "advance_fraction_of_twice_ground_stroke": advance,
        **where,
        "max_peak_force_N": max(peaks.values()),
        "max_peak_force_pin": max(peaks, key=peaks.get),
        "min_s0": min(s0.values()), "min_s0_pin": min(s0, key=s0.get),
        "passed": bool(stopped is None and not failed),
        "accuracy_checks_failed": [k for k, v in summary["checks"].items() if v is False],
        "limit_checks_failed": [
            {"figure": c.figure, "value": c.value, "limit": c.limit, "unit": c.unit,
             "sense": c.sense} for c in failed],
        "limit_checks": len(checks),
    }


def _repo_relative(path: Path) -> str:
    path = Path(path).resolve()
    try:
        return str(path.relative_to(REPO_ROOT))
    except ValueError:
        return path.name
