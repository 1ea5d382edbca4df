"""The figures of a walk: pure functions of a :class:`exodrake.walking.simulation.WalkResult`
(arrays in, numbers and dicts out; no Drake, no files).

Stage 5 (simulation), metrics.  What :func:`walk_summary` returns is the body of
``exodrake walk``'s ``summary.json`` (the keys are documented in
:mod:`exodrake.stages.walk`); the recording they are computed from is
:mod:`exodrake.walking.recorder`'s.

* Gait: distance, steps (complete crank revolutions), step height (per revolution,
  the sole's centre of mass), duty factor and slip while in contact (a sole is
  in contact while its normal force exceeds :data:`CONTACT_THRESHOLD_FRACTION`
  of the weight carried).
* Loads: every pin's raw peak over every time step and the robust figures beside
  it (:func:`joint_peaks`, :mod:`exodrake.walking.joint_loads`); the bearings
  (:func:`bearing_summary`, :mod:`exodrake.walking.bearings`).
* Checks: the work-energy budget (:func:`energy_budget`), the vertical impulse
  balance over whole revolutions after the first, the loop gap, the momentum
  balance (computed by the recorder, reported here).
* The paper's figures beside ours (:func:`paper_comparison`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from exodrake.machine.topology import LEGS
from exodrake.walking import bearings as iso281
from exodrake.machine.topology import ANKLE_JOINT
from exodrake.walking.joint_loads import MOVING_AVERAGE_WINDOW_S, robust_figures
from exodrake.walking.pin_force_recorder import (ROUTE_AGREEMENT_TOLERANCE,
                                              SHAFT_TORQUE_AGREEMENT_TOLERANCE)
from exodrake.walking.config import BALL_GAP_TOLERANCE_M
from exodrake.walking.sole_figures import (ankle_energy_terms_J, ankle_figures,
                                           sole_pitch_range_in_stance_deg,
                                           spring_step_share_J, stop_work_J)

if TYPE_CHECKING:
    from exodrake.results.limits import Limits
    from exodrake.walking.config import WalkConfig
    from exodrake.walking.recorder import WalkResult

JOINTS = ("hip", "knee")  # the joints with force plots (the paper's Figs. 9 and 10)
#: Work-energy residual allowed in a walk, relative to the energy that flowed
#: (shaft, harness and contact work): what the time stepping itself adds or
#: dissipates.  Measured at 0.25 ms: 0.03 % over 0.6 s, 0.9 % over the default
#: 5 steps; about 10 % at 1 ms [-].
ENERGY_RESIDUAL_TOLERANCE = 0.02
#: The walk's checks and their tolerances, in one table (the summary's
#: ``checks`` and exodrake.results.stage_checks both read it): the loop gap
#: (the simulation's ball-constraint tolerance), the vertical
#: contact force against the weight carried, the momentum balance and the two
#: pin-force routes when the summary does not state them, the work-energy residual.
WALK_TOLERANCES = {
    "max_loop_gap_m": BALL_GAP_TOLERANCE_M,  # largest loop-closure gap, 1e-5 [m]
    "weight_balance_relative": 0.02,  # vertical contact force vs weight carried [-]
    "momentum_balance_relative": 0.01,  # when the summary does not state it [-]
    # The per-step Newton-Euler pin forces against Drake's port / the joint's
    # peak, and the Newton-Euler shaft torque against the net actuation / the
    # largest actuation, when the summary does not state them (pin_force_recorder).
    "pin_force_routes_relative": ROUTE_AGREEMENT_TOLERANCE,  # [-]
    "shaft_torque_routes_relative": SHAFT_TORQUE_AGREEMENT_TOLERANCE,  # [-]
    "energy_residual_relative": ENERGY_RESIDUAL_TOLERANCE,  # [-]
}
#: The paper's walking figures (section 4, Fig. 7).
PAPER_FIGURES = {
    "steps": 5,  # "the exoskeleton performs 5 steps"
    "distance_m": 1.500,  # "and travels a distance of 1500 mm"
    "step_length_m": 0.300,  # "so the length of a step is 300 mm"
    "step_height_m": 0.050,  # "the height of the exoskeleton step is 50 mm"
    "source": "shared/seed paper, section 4 and Fig. 7",
}
PAPER_TOLERANCE = 0.10  # relative agreement asked of the paper comparison [-]
#: The walk's targets, in one table: (figure, what, target [unit of the figure],
#: relation): "relative": within PAPER_TOLERANCE of the target (the paper's
#: figures, judged so by the report's paper comparison too); "at most": no more.
#: ``exodrake walk`` prints each with met or not (:func:`walk_targets`); the loop
#: gap's is the report's walking check (WALK_TOLERANCES).
WALK_TARGETS = (
    ("distance_per_5_steps_m", "distance per 5 steps (the paper's)",
     PAPER_FIGURES["distance_m"], "relative"),
    ("step_height_m", "step height (the paper's)", PAPER_FIGURES["step_height_m"],
     "relative"),
    ("slip_distance_m", "slip while in contact, each leg", 0.005, "at most"),
    ("frame_height_range_after_first_step_m", "frame height range after the first step",
     0.003, "at most"),
    ("peak_force_over_weight_carried", "peak hip and knee force over the weight carried",
     1.4, "at most"),
    ("peak_crank_torque_Nm", "peak shaft torque", 12.0, "at most"),
    ("max_loop_gap_m", "largest loop-closure gap", WALK_TOLERANCES["max_loop_gap_m"],
     "at most"),
)


def walk_targets(summary: dict) -> list:
    """(what, value, target, relation, met) of every :data:`WALK_TARGETS` row for a
    walk summary; a per-leg or per-joint figure is judged at its largest value."""
    out = []
    for figure, what, target, relation in WALK_TARGETS:
        if figure == "distance_per_5_steps_m":
            value = (summary["distance_m"] / summary["steps"] * PAPER_FIGURES["steps"]
                     if summary["steps"] else math.nan)
        else:
            value = summary[figure]
            if isinstance(value, dict):
                value = max(value.values())
        met = (abs(value - target) <= PAPER_TOLERANCE * target if relation == "relative"
               else value <= target) if math.isfinite(value) else False
        out.append((what, value, target, relation, bool(met)))
    return out


#: A sole is in contact while its normal force exceeds this share of the weight
#: carried (duty factor, slip) [-].
CONTACT_THRESHOLD_FRACTION = 0.01


@dataclasses.dataclass
class EnergyBudget:
    """Work-energy balance over a run [J]: shaft + harness + contact work =
    change of kinetic + potential energy + residual.  Contact work (<= 0) is
    what the soles' damping and friction dissipate (minus the little elastic
    energy stored in the sole at the end); the residual is what the time
    stepping itself dissipates or adds (:func:`energy_residual_terms_J`): the
    kinetic energy 1/2 dv^T M dv each implicit step takes out, less the work of
    SAP's compliant loop closures, and gravity and a sprung ankle's spring
    acting at each step's start.  Each falls as dt
    (``analyses/energy_residual_study.py``): the residual is the time step's
    error, not a missing term."""

    shaft_work_J: float
    harness_work_J: float
    contact_work_J: float
    delta_kinetic_J: float
    delta_potential_J: float
    residual_J: float
    #: residual / (|shaft| + |harness| + |contact| work): the share of the energy
    #: that flowed which the balance does not account for [-].
    residual_relative: float


def energy_budget(result: WalkResult) -> EnergyBudget:
    """The budget; a sprung ankle's springs' energy and dampers' work
    (:func:`exodrake.walking.sole_figures.ankle_energy_terms_J`) and its stops' work
    (:func:`exodrake.walking.sole_figures.stop_work_J`) are in it, all zero on a
    rigid ankle."""
    dke = float(result.kinetic_energy_J[-1] - result.initial_kinetic_energy_J)
    dpe = float(result.potential_energy_J[-1] - result.initial_potential_energy_J)
    w_s, w_h, w_c = (float(result.shaft_work_J[-1]), float(result.harness_work_J[-1]),
                     float(result.contact_work_J[-1]))
    d_spring, w_damper = ankle_energy_terms_J(result, result.ankle)
    w_stop = stop_work_J(result, result.ankle)
    residual = w_s + w_h + w_c + w_damper + w_stop - dke - dpe - d_spring
    flowed = abs(w_s) + abs(w_h) + abs(w_c) + abs(w_damper) + abs(w_stop)
    return EnergyBudget(w_s, w_h, w_c, dke, dpe, residual,
                        residual / flowed if flowed > 0 else math.nan)


def energy_residual_terms_J(result: WalkResult) -> dict:
    """The budget's residual by cause, over the run [J]: the time stepping's
    shares (``WalkResult.step_energy_terms_J``: "dissipation", "gravity",
    "loop_constraints") and a sprung ankle's spring's ("spring",
    :func:`exodrake.walking.sole_figures.spring_step_share_J`).  Each is measured
    apart from the budget's terms; their sum leaves of the residual only M(q)
    changing within the steps (measured 1e-4 of the energy that flowed)."""
    terms = {name: float(values[-1]) for name, values in result.step_energy_terms_J.items()}
    terms["spring"] = spring_step_share_J(result, result.ankle)
    return terms


def _revolution_windows(result: WalkResult, crank_speed_rad_s: float):
    """Sample masks of each complete crank revolution."""
    period = 2 * math.pi / crank_speed_rad_s
    n = int(math.floor(result.time_s[-1] / period + 1e-6))
    t = result.time_s
    return [(t > k * period - 1e-9) & (t <= (k + 1) * period + 1e-9) for k in range(n)]


def walk_summary(result: WalkResult, config: WalkConfig, fixed_step_length_m: float,
                 fixed_step_height_m: float, fixed_ground_stroke_m: float) -> dict:
    """The summary figures of a walk (deterministic: no wall-clock)."""
    windows = _revolution_windows(result, config.crank_speed_rad_s)
    steps = len(windows)
    distance = float(result.frame_x_m[-1])  # the frame starts at x = 0
    heights, duty, slip = _foot_figures(result, windows, config.sample_period_s)
    step_height = float(np.mean(list(heights.values())))
    peaks = joint_peaks(result)
    p_max = {leg: float(result.contact_peak_pressure_Pa[leg].max()) for leg in LEGS}
    budget = energy_budget(result)
    threshold = CONTACT_THRESHOLD_FRACTION * result.weight_carried_N
    in_contact = {leg: result.contact_F_W[leg][:, 2] > threshold for leg in LEGS}
    sole = {"sole_pitch_range_in_stance_deg": {
        leg: sole_pitch_range_in_stance_deg(result.sole_pitch_rad[leg], in_contact[leg])
        for leg in LEGS}}
    if result.ankle_angle_rad:
        d_spring, w_damper = ankle_energy_terms_J(result, result.ankle)
        sole["ankle"] = ankle_figures(result, result.ankle, in_contact)
        sole["ankle"].update({"spring_energy_change_J": d_spring,
                              "damper_work_J": w_damper,
                              "stop_work_J": stop_work_J(result, result.ankle)})
    # Vertical impulse balance over whole revolutions after the first.
    later = np.zeros_like(result.time_s, dtype=bool)
    for w in windows[1:]:
        later |= w
    fz_total = sum(result.contact_F_W[leg][:, 2] for leg in LEGS)
    mean_fz = float(np.mean(fz_total[later])) if later.any() else math.nan
    # Frame height after the first revolution (the start from rest settles in it).
    z_later = result.frame_z_m[later] if later.any() else result.frame_z_m
    peak_over_weight = {joint: max(result.peak_reaction_N[f"{leg}_{joint}"] for leg in LEGS)
                        / result.weight_carried_N for joint in JOINTS}
    # The shaft's peaks over every time step, as the pins' (the 5 ms rows miss
    # the peak of the contact transients: 8 % of the peak torque at 75 kg).
    loads = result.joint_loads
    torque = np.abs(loads.step_crank_torque_Nm)
    power = np.abs(loads.step_crank_torque_Nm * loads.step_crank_speed_rad_s)
    paper = paper_comparison(steps, distance, step_height, fixed_step_length_m,
                             fixed_step_height_m, fixed_ground_stroke_m)
    return {
        "distance_m": distance,
        "steps": steps,
        "mean_step_length_m": distance / steps if steps else math.nan,
        "step_height_m": step_height,
        "step_height_per_leg_m": heights,
        "duty_factor": duty,
        "slip_distance_m": slip,
        "frame_height_range_after_first_step_m": float(z_later.max() - z_later.min()),
        "peak_force_over_weight_carried": peak_over_weight,
        "peak_force_N": {name: p["F_N"] for name, p in peaks.items()},
        "peak_force_20ms_mean_N": {name: p["F_20ms_mean_peak_N"] for name, p in peaks.items()},
        "force_p95_N": {name: p["F_p95_N"] for name, p in peaks.items()},
        "peak_joint_forces": peaks,
        "momentum_balance": dataclasses.asdict(result.momentum_balance),
        "pin_force_routes": dataclasses.asdict(result.joint_loads.agreement),
        "peak_crank_torque_Nm": float(torque.max()),
        "peak_crank_power_W": float(power.max()),
        "peak_contact_pressure_Pa": max(p_max.values()),
        "peak_contact_pressure_per_leg_Pa": p_max,
        "max_loop_gap_m": float(result.loop_gap_m.max()),
        "max_loop_gap_time_s": float(result.time_s[int(np.argmax(result.loop_gap_m))]),
        "crank_speed_error_max_rad_s": float(np.max(np.abs(
            result.crank_speed_rad_s - config.crank_speed_rad_s))),
        "energy_budget": dataclasses.asdict(budget),
        "revolution_mean_vertical_contact_force_N": mean_fz,
        "weight_carried_N": result.weight_carried_N,
        "harness_force_N": result.harness_force_N,
        "upper_body_mass_kg": result.upper_body_mass_kg,
        "frame_load_from_upper_body_N": result.upper_body_mass_kg * 9.81 - result.harness_force_N,
        "total_mass_kg": result.total_mass_kg,
        "simulated_time_s": float(result.time_s[-1]),
        "time_step_s": result.time_step_s,
        "time_steps_taken": result.steps_taken,
        "checks": _walk_checks(result, budget, mean_fz),
        "paper": paper,
        **sole,
    }


def _foot_figures(result: WalkResult, windows: list, dt_row_s: float
                  ) -> tuple[dict, dict, dict]:
    """Per leg: the sole's step height [m] (mean over the revolutions of its
    height range), its duty factor [-] (the share of rows carrying more than
    :data:`CONTACT_THRESHOLD_FRACTION` of the weight) and its slip distance [m]
    (the slip speed integrated over those rows)."""
    threshold = CONTACT_THRESHOLD_FRACTION * result.weight_carried_N
    heights, duty, slip = {}, {}, {}
    for leg in LEGS:
        z = result.p_WP_W[(leg, "sole")][:, 2]
        per_rev = [float(z[w].max() - z[w].min()) for w in windows if w.any()]
        heights[leg] = float(np.mean(per_rev)) if per_rev else float(z.max() - z.min())
        contact = result.contact_F_W[leg][:, 2] > threshold
        duty[leg] = float(contact.mean())
        slip[leg] = float(np.sum(result.slip_speed_m_s[leg][contact]) * dt_row_s)
    return heights, duty, slip


def _walk_checks(result: WalkResult, budget, mean_fz: float) -> dict:
    """The walk's self-checks against :data:`WALK_TOLERANCES` (True when met)."""
    tol = WALK_TOLERANCES
    return {
        "loop_gap_within_1e-5_m": bool(result.loop_gap_m.max() <= tol["max_loop_gap_m"]),
        "energy_budget_residual_within_2_percent": bool(
            abs(budget.residual_relative) <= tol["energy_residual_relative"]),
        "revolution_mean_vertical_force_within_2_percent_of_weight": bool(
            abs(mean_fz - result.weight_carried_N)
            <= tol["weight_balance_relative"] * result.weight_carried_N)
        if math.isfinite(mean_fz) else None,
        "momentum_balance_within_1_percent_of_peak_force": bool(
            result.momentum_balance.passed),
        "pin_forces_newton_euler_vs_drake_port_within_tolerance": bool(
            result.joint_loads.agreement.passed),
    }


#: Every time step's loads, beside the 5 ms rows of walk.csv.
STEPS_FILE = "walk_steps.csv.gz"


def walk_steps_table(result: WalkResult):
    """The rows of walk_steps.csv.gz (a pandas DataFrame), one per time step:
    ``time_s`` (the end of the step) [s], every joint's in-plane force magnitude
    ``<joint>_F_N`` (the names of ``peak_force_N``: the raw peaks, the 20 ms means
    and the 95th percentiles of summary.json are computed from these values) [N],
    the shaft's actuation ``crank_torque_Nm`` [N m] and speed ``crank_speed_rad_s``
    [rad/s] (the peak shaft torque and power are over these), and each sole's
    normal force from the floor ``<leg>_contact_normal_N`` (+z, from the
    generalized contact forces) [N]."""
    import pandas as pd

    loads = result.joint_loads
    c = {"time_s": loads.step_time_s}
    c.update({f"{name}_F_N": loads.magnitude_N[:, j] for j, name in enumerate(loads.peak)})
    c["crank_torque_Nm"] = loads.step_crank_torque_Nm
    c["crank_speed_rad_s"] = loads.step_crank_speed_rad_s
    c.update({f"{leg}_contact_normal_N": loads.step_contact_normal_N[leg] for leg in LEGS})
    return pd.DataFrame(c)


def joint_peaks(result: WalkResult) -> dict:
    """Every joint: the raw peak of |F| and of |Fx|, |Fz| (every time step) with
    their times, and beside them the robust figures (exodrake.walking.joint_loads): the
    peak of the 20 ms moving average and the 95th percentile, with times."""
    loads = result.joint_loads
    window = max(1, int(round(MOVING_AVERAGE_WINDOW_S / result.time_step_s)))
    out = {}
    for j, name in enumerate(loads.peak):  # the model's joints, JOINT_NAMES' order
        peak = dict(loads.peak[name])
        if loads.step_time_s.size:
            peak.update(robust_figures(loads.step_time_s,
                                       loads.magnitude_N[:, j].astype(float), window))
        out[name] = peak
    return out


def steady_revolutions(n_complete: int) -> list:
    """Revolution indices over which bearing loads are averaged: every complete
    one after the first, or the first if it is the only one."""
    return list(range(1, n_complete)) if n_complete >= 2 else [0]


def bearing_summary(result: WalkResult, config: WalkConfig, limits: Limits,
                    pin_angles: dict, peaks: dict) -> dict:
    """bearings.<joint> for every pin (exodrake.walking.bearings, equations B1-B6): the
    pin's ratings, s0 (raw peak and 20 ms mean peak), the cube-mean equivalent
    load over the steady revolutions, the swing and swept angle, the equivalent
    speed and L10h in hours of walking.

    A linkage pin's swing and swept angle are the kinematics' (``pin_angles``,
    one closed revolution).  A sprung ankle's are the walk's (the spring, not
    the linkage, sets its angle): the largest swing of its angle in a steady
    revolution and the rotation it swept per steady revolution, both over every
    time step.  The ankle's pin is reported, not judged (its entry's ``judged`` is
    False; why: :data:`exodrake.results.limits.REPORTED_JOINT_NAMES`); without a
    bearing named for it its entry is its duty alone."""
    loads = result.joint_loads
    period = loads.revolution_period_s
    n_complete = int(math.floor(float(result.time_s[-1]) / period + 1e-6))
    revs = [r for r in steady_revolutions(n_complete) if r < loads.cube_rotation_sum.shape[0]]
    crank_rpm = config.crank_speed_rad_s * 60.0 / (2.0 * math.pi)
    out = {}
    for j, name in enumerate(loads.peak):  # the model's joints, JOINT_NAMES' order
        base = name if name in limits.bearings else name.split("_", 1)[1]
        cube = float(np.sum(loads.cube_rotation_sum[revs, j])) if revs else 0.0
        rot = float(np.sum(loads.rotation_sum_rad[revs, j])) if revs else 0.0
        walking_swept = rot / len(revs) if revs else math.nan
        if base == ANKLE_JOINT[0]:
            leg = name.split("_", 1)[0]
            swing, swept = ankle_swing_rad(result, leg, revs, period), walking_swept
        else:
            swing, swept = iso281.swing_and_swept_rad(pin_angles[base])
        P = iso281.cube_mean_load_N(cube, rot)
        n_eq = iso281.equivalent_speed_rpm(swept, crank_rpm) if math.isfinite(swept) \
            else math.nan
        peak = peaks[name]
        duty = {
            "peak_load_N": peak["F_N"], "peak_load_time_s": peak["time_s"],
            "equivalent_load_N": P,
            "oscillation_angle_deg": math.degrees(swing),
            "swept_angle_per_revolution_deg": math.degrees(swept),
            "swept_angle_per_revolution_walking_deg": math.degrees(walking_swept),
            "equivalent_speed_rpm": n_eq,
            "steady_revolutions": len(revs) if n_complete >= 2 else 0,
            "fretting_may_govern": bool(name != "shaft_A"
                                        and math.degrees(swing) < iso281.FRETTING_SWING_DEG),
        }
        if base not in limits.bearings:  # only a sprung ankle may lack one (Limits)
            out[name] = {"designation": None, "judged": False, **duty}
            continue
        out[name] = {**_bearing_figures(limits.bearings[base], peak, P, n_eq), **duty}
        if base == ANKLE_JOINT[0]:
            out[name]["judged"] = False
    return out


def _bearing_figures(bearing, peak: dict, P_N: float, n_eq_rpm: float) -> dict:
    """A pin's bearing, its ratings, s0 and L10h (B1-B5) under its duty."""
    rating = iso281.BEARING_KINDS[bearing.kind]
    C = iso281.pin_dynamic_rating_N(bearing.dynamic_rating_C_N, bearing.count,
                                    rating.pair_rating_exponent)
    C0 = iso281.pin_static_rating_N(bearing.static_rating_C0_N, bearing.count)
    return {
        "designation": f"{bearing.count} x {bearing.designation}",
        "kind": bearing.kind,
        "source": bearing.source,
        "pin_dynamic_rating_C_N": C, "pin_static_rating_C0_N": C0,
        "s0": iso281.static_safety_factor(C0, peak["F_N"]),
        "s0_20ms_mean": iso281.static_safety_factor(C0, peak.get("F_20ms_mean_peak_N",
                                                                 peak["F_N"])),
        "L10_h": iso281.rating_life_h(C, P_N, n_eq_rpm, rating.life_exponent)
        if math.isfinite(P_N) and math.isfinite(n_eq_rpm) else math.nan,
    }


def ankle_step_angle_rad(result: WalkResult, leg: str) -> np.ndarray:
    """A sprung ankle's angle after every time step [rad]: the discrete plant's
    update q+ = q0 + dt v+ from its angle before the first step and its rate
    after every step (the rows' angles, Drake's positions, are these at the
    rows: tests/walking/test_ankle_walk.py)."""
    return result.ankle_initial_angle_rad[leg] + np.cumsum(
        result.ankle_step_rate_rad_s[leg]) * result.time_step_s


def ankle_swing_rad(result: WalkResult, leg: str, revolutions: list, period_s: float
                    ) -> float:
    """A sprung ankle's largest swing (max - min of its angle, every time step,
    :func:`ankle_step_angle_rad`) within one of ``revolutions`` (indices, each
    ``period_s`` long) [rad]; the 5 ms rows miss the extremes of the landing
    (by 2.5 % of the swing in the test walk)."""
    t, q = result.joint_loads.step_time_s, ankle_step_angle_rad(result, leg)
    swings = [float(np.ptp(q[sel])) for r in revolutions
              if (sel := (t > r * period_s - 1e-9) & (t <= (r + 1) * period_s + 1e-9)).any()]
    return max(swings) if swings else math.nan


def paper_comparison(steps: int, distance_m: float, step_height_m: float,
                     fixed_step_length_m: float, fixed_step_height_m: float,
                     fixed_ground_stroke_m: float) -> dict:
    """Ours beside the paper's, scaled to its 5 steps, with a reason if we are
    more than 10 % off."""
    per5 = distance_m / steps * PAPER_FIGURES["steps"] if steps else math.nan
    out = {"paper": PAPER_FIGURES, "ours_distance_per_5_steps_m": per5,
           "ours_step_height_m": step_height_m, "tolerance": PAPER_TOLERANCE,
           "frame_fixed_ground_stroke_m": fixed_ground_stroke_m}
    d_rel = (per5 - PAPER_FIGURES["distance_m"]) / PAPER_FIGURES["distance_m"]
    h_rel = (step_height_m - PAPER_FIGURES["step_height_m"]) / PAPER_FIGURES["step_height_m"]
    out["distance_relative_difference"] = d_rel
    out["step_height_relative_difference"] = h_rel
    out["distance_within_tolerance"] = bool(abs(d_rel) <= PAPER_TOLERANCE)
    out["step_height_within_tolerance"] = bool(abs(h_rel) <= PAPER_TOLERANCE)
    reasons = []
    if not out["distance_within_tolerance"]:
        reasons.append(
            f"distance: the frame can advance at most twice the foot's frame-fixed stroke "
            f"per revolution, here 2 x {fixed_step_length_m * 1e3:.1f} mm = "
            f"{2 * fixed_step_length_m * 1e3:.1f} mm (the paper's 300 mm needs a 150 mm "
            f"stroke); we advanced {distance_m / max(steps, 1) * 1e3:.1f} mm per revolution, "
            f"{distance_m / max(steps, 1) / (2 * fixed_step_length_m) * 100:.0f} % of it. "
            f"The geometry's ground stroke (backward travel within 5 mm of the path's "
            f"lowest point, exodrake.machine.gait) is only {fixed_ground_stroke_m * 1e3:.1f} mm: "
            "the foot drifts forward near the floor before it lifts, so a revolution can "
            f"push the frame on by about 2 x {fixed_ground_stroke_m * 1e3:.1f} mm = "
            f"{2 * fixed_ground_stroke_m * 1e3:.1f} mm; the rest is lost where both feet "
            "touch, to slip, and in the first revolution's start from rest")
    if not out["step_height_within_tolerance"]:
        reasons.append(
            f"step height: the sole's lift follows the frame-fixed foot path of this "
            f"geometry ({fixed_step_height_m * 1e3:.1f} mm vertical extent) plus the "
            "frame's bounce and the sole's tilt (we measure the sole centre of mass, the "
            "paper's quantity)")
    out["explanation"] = "; ".join(reasons) if reasons else "within 10 %"
    return out
