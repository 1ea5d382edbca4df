"""``exodrake kinematics``: one leg's kinematics with the frame fixed (the paper's
section 3), closed form against Drake.

    exodrake kinematics --out DIR [--samples N] [--geometry FILE] [--crank-speed RAD_S]

Writes into DIR (atomically: on any error nothing is left behind)

- ``kinematics.csv``: a row per crank angle, ``--samples`` of them evenly over one
  revolution, crank turning at ``--crank-speed`` from phi1 = 0 at t = 0: time, link
  angles phi1..phi9, foot M position, velocity and acceleration, hip and knee angles,
  and x, z of every joint point.  W: origin at the crank pivot A, x forward, z up.
- ``summary.json``: the gait figures (:class:`exodrake.machine.gait.GaitMetrics`), the
  design targets' figures (:func:`exodrake.machine.gait.frame_fixed_figures`: the
  frame's advance per half revolution by two routes, the ground point's stance, the
  machine's envelope about the hip, the ovoid's length and why it is not the
  advance) and ``targets``, each judged met / missed against
  :data:`exodrake.machine.gait.FRAME_FIXED_TARGETS`; the assembly margins and
  transmission angles of each dyad, Drake against the closed form, the paper's
  figures beside ours, and the provenance (geometry file and its sha256, exodrake
  and Drake versions).
- ``foot_path.svg`` (the paper's Fig. 2) and ``joint_angles.svg`` (its Fig. 6).
- ``normal_gait.svg``: our hip and knee flexion over the gait cycle on normal
  gait's mean +/- 1 SD; the figures are the summary's ``normal_gait``
  (:mod:`exodrake.interop.normal_gait`).
- ``geometry.yaml``: the geometry that was used, resolved.

The summary and the plots do not depend on ``--samples``: they are computed at
:data:`SUMMARY_SAMPLES` crank angles (the Drake check at :data:`DRAKE_CHECK_SAMPLES`),
so they describe the geometry and crank speed, not the output resolution.  (Also,
:func:`exodrake.machine.gait.gait_metrics` needs memory quadratic in the sample count.)
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from exodrake.ranges import RANGES
from exodrake.machine.geometry import LegGeometry, geometry_to_yaml, \
    load_geometry
from exodrake.machine.kinematics import POINT_NAMES, LegKinematics, crank_samples, solve_leg
from exodrake.machine.gait import frame_fixed_figures, gait_metrics, judge_targets
from exodrake.machine.mass_properties import SOLE_LENGTH_M, SOLE_THICKNESS_M, sole_pose
from exodrake.interop.normal_gait import load_normal_gait, normal_gait_comparison
from exodrake.provenance import distribution_version, file_sha256
from exodrake.outputs import atomic_output_dir, save_figure, write_csv, write_json
from exodrake.reporting.plots import foot_path_figure, joint_angles_figure, normal_gait_figure

SAMPLES_RANGE = (RANGES["kinematics_samples"].lo,
                 RANGES["kinematics_samples"].hi)  # allowed --samples [-]
DEFAULT_SAMPLES = 720  # rows of kinematics.csv without --scenario [-]
SUMMARY_SAMPLES = 720  # crank angles for the gait figures and plots [-]
DRAKE_CHECK_SAMPLES = 360  # crank angles for Drake vs closed form (at least 360, so that no crank degree goes unchecked) [-]

#: What the paper reports for its mechanism, frame fixed (section 3, from its Fig. 3).
PAPER_FIGURES = {
    "step_height_m": 0.050,  # "pitch height is 50 mm"
    "step_length_m": 0.150,  # "pitch length is 150 mm"
    "crank_speed_rad_s": 4.0,  # "angular velocity of the shaft ... of 4 rad/s"
    "source": "shared/seed paper, section 3",
}

#: The two known points and lengths of each dyad, as exodrake.machine.kinematics.solve_leg
#: solves it: (P1, l1, P2, l2), the middle joint Q at |Q-P1| = l1, |Q-P2| = l2.
DYAD_ENDS = {
    "ECB": ("B", "BC_m", "E", "CE_m"),
    "DGF": ("F", "FG_m", "D", "DG_m"),
    "FIH": ("F", "FI_m", "H", "HI_m"),
    "JKL": ("J", "JK_m", "L", "LK_m"),
}


def run(*, geometry: str | Path, samples: int, crank_speed_rad_s: float,
        out_dir: str | Path, tolerance=None, scenario=None) -> dict:
    """Kinematics of the leg in ``geometry`` (a YAML file), written to ``out_dir``.

    Parameters
    ----------
    geometry : path of the geometry YAML file
    samples : crank angles over one revolution in kinematics.csv [-]
    crank_speed_rad_s : constant crank rate [rad/s]
    out_dir : folder to write
    tolerance : a manufacturing deviation applied to the geometry file
        (:class:`exodrake.scenario.GeometryTolerance`; None: as designed)
    scenario : the resolved :class:`exodrake.scenario.Scenario`, written as
        scenario.yaml (None: not written; the report writes its own)

    Returns the summary (as written to summary.json).
    """
    geometry_file = Path(geometry)
    # Load and validate the geometry before anything is created on disk.
    leg = load_geometry(geometry_file)
    from exodrake.scenario import as_built_geometry

    leg, as_built = as_built_geometry(leg, tolerance)

    # Closed-form kinematics at the output resolution, crank at constant speed.
    kin = solve_leg(leg, crank_samples(samples), crank_speed_rad_s, 0.0)

    # Gait figures, dyad margins and plots at a fixed resolution.
    kin_summary = solve_leg(leg, crank_samples(SUMMARY_SAMPLES), crank_speed_rad_s, 0.0)
    metrics = gait_metrics(kin_summary)
    design, targets = design_targets(leg, kin_summary, crank_speed_rad_s, metrics)
    normal = load_normal_gait()
    normal_gait = normal_gait_comparison(kin_summary, metrics.stance_start_index, normal)

    # Drake against the closed form.
    drake_check = drake_vs_closed_form_figures(
        leg, crank_samples(DRAKE_CHECK_SAMPLES), crank_speed_rad_s)

    summary = {
        **dataclasses.asdict(metrics),
        **design,
        "targets": targets,
        **drake_check,
        "dyad_assembly_margin_m": dyad_assembly_margins_m(kin_summary, leg),
        "dyad_min_transmission_angle_deg": {
            name: float(np.min(mu)) for name, mu in kin_summary.transmission_angle_deg.items()},
        "thigh_FL_m": float(np.linalg.norm(leg_vector(kin_summary, "F", "L")[0])),
        "shank_LM_m": float(np.linalg.norm(leg_vector(kin_summary, "L", "M")[0])),
        "normal_gait": normal_gait,
        "crank_speed_rad_s": crank_speed_rad_s,
        "samples": samples,
        "summary_samples": SUMMARY_SAMPLES,
        "drake_check_samples": DRAKE_CHECK_SAMPLES,
        "geometry_file": str(geometry_file),
        "geometry_sha256": file_sha256(geometry_file),
        "exodrake_version": distribution_version("exodrake", "0+unknown"),
        "drake_version": distribution_version("drake"),
        "paper": PAPER_FIGURES,
    }

    # Write everything into a temporary folder, renamed onto out_dir at the end.
    with atomic_output_dir(out_dir) as tmp:
        write_csv(tmp / "kinematics.csv", kinematics_table(kin))
        write_json(tmp / "summary.json", summary)
        save_figure(foot_path_figure(kin_summary, metrics), tmp / "foot_path.svg")
        save_figure(joint_angles_figure(kin_summary, metrics), tmp / "joint_angles.svg")
        save_figure(normal_gait_figure(kin_summary, metrics.stance_start_index, normal,
                                       normal_gait), tmp / "normal_gait.svg")
        (tmp / "geometry.yaml").write_text(geometry_to_yaml(
            leg, f"Geometry used by `exodrake kinematics`, resolved from {geometry_file}\n"
                 f"(sha256 {summary['geometry_sha256']}){as_built}."))
        if scenario is not None:
            from exodrake.scenario import dump_scenario

            (tmp / "scenario.yaml").write_text(dump_scenario(scenario, "kinematics"), encoding="utf-8")
    return summary


def design_targets(geometry: LegGeometry, kin: LegKinematics, crank_speed_rad_s: float,
                   metrics=None) -> tuple[dict, list[dict]]:
    """The design targets' figures of ``kin`` (one revolution, evenly sampled) for
    the geometry's ankle (a rigid sole, its pitch from
    :func:`exodrake.machine.mass_properties.sole_pose`, measured at its lowest
    point; a sprung one at M), and every target of
    :data:`exodrake.machine.gait.FRAME_FIXED_TARGETS` judged on them."""
    metrics = gait_metrics(kin) if metrics is None else metrics
    _, sole_level_phi9_rad = sole_pose(geometry)
    ankle = geometry.ankle
    design = frame_fixed_figures(kin, crank_speed_rad_s, SOLE_LENGTH_M, SOLE_THICKNESS_M,
                                 sole_level_phi9_rad, ankle.kind,
                                 (ankle.lower_stop_rad, ankle.upper_stop_rad))
    return design, judge_targets({**dataclasses.asdict(metrics), **design})


def kinematics_table(kin: LegKinematics) -> pd.DataFrame:
    """One row per crank sample; columns named with their unit (see module doc)."""
    p_AoM_W, v_WM, a_WM = kin.p_AoP_W["M"], kin.v_WP["M"], kin.a_WP["M"]
    columns = {
        # Crank at constant speed from phi1 = 0 at t = 0.
        "time_s": kin.crank_angle_rad / kin.phi_dot[1],
        "crank_angle_rad": kin.crank_angle_rad,
        **{f"phi{i}_rad": kin.phi[i] for i in range(1, 10)},
        "foot_x_m": p_AoM_W[:, 0], "foot_z_m": p_AoM_W[:, 1],
        "foot_vx_m_s": v_WM[:, 0], "foot_vz_m_s": v_WM[:, 1],
        "foot_ax_m_s2": a_WM[:, 0], "foot_az_m_s2": a_WM[:, 1],
        "hip_angle_deg": kin.hip_angle_deg,
        "knee_angle_deg": kin.knee_angle_deg,
    }
    for name in POINT_NAMES:
        columns[f"{name}_x_m"] = kin.p_AoP_W[name][:, 0]
        columns[f"{name}_z_m"] = kin.p_AoP_W[name][:, 1]
    return pd.DataFrame(columns)


def leg_vector(kin: LegKinematics, a: str, b: str) -> np.ndarray:
    """p_AoB_W - p_AoA_W at every sample (N, 2) [m]."""
    return kin.p_AoP_W[b] - kin.p_AoP_W[a]


def dyad_assembly_margins_m(kin: LegKinematics, geometry: LegGeometry) -> dict[str, float]:
    """Smallest distance of each dyad from not closing, over the samples [m].

    A dyad closes while the distance d = |P2 - P1| of its known points stays in
    [|l1 - l2|, l1 + l2]; the margin is min(l1 + l2 - d, d - |l1 - l2|)."""
    margins = {}
    for name, (p1, l1_field, p2, l2_field) in DYAD_ENDS.items():
        l1, l2 = getattr(geometry.lengths, l1_field), getattr(geometry.lengths, l2_field)
        d = np.linalg.norm(leg_vector(kin, p1, p2), axis=1)
        margins[name] = float(np.min(np.minimum(l1 + l2 - d, d - abs(l1 - l2))))
    return margins


def drake_vs_closed_form_figures(geometry: LegGeometry, crank_angles_rad: np.ndarray,
                                 crank_rate_rad_s: float) -> dict:
    """The Drake-vs-closed-form figures for the summary
    (:func:`exodrake.model.loop_kinematics.drake_vs_closed_form`) and the loop gap Drake's Newton
    solve leaves."""
    from exodrake.model.loop_kinematics import drake_vs_closed_form

    check = drake_vs_closed_form(geometry, crank_angles_rad, crank_rate_rad_s)
    return {
        "max_drake_vs_closed_form_error_m": check["max_position_error_m"],
        "max_drake_vs_closed_form_velocity_rel_error": check["max_velocity_rel_error"],
        "max_drake_vs_closed_form_acceleration_rel_error": check["max_acceleration_rel_error"],
        # Largest loop-closure gap left by Drake's Newton solve.
        "max_drake_loop_gap_m": check["max_loop_gap_m"],
        "drake_check": "done: Newton solve of the loop constraints in Drake "
                       "(exodrake.model.loop_kinematics.drake_vs_closed_form)",
    }
