"""The sole's and a sprung ankle's figures of a walk: how far the sole turns
while it carries load, the ankle's angle against its stops, its torque by two
routes, and the spring's and damper's share of the work-energy budget.

Stage 5 (simulation), figures.  Pure functions of a
:class:`~exodrake.walking.recorder.WalkResult` and the geometry's
:class:`~exodrake.machine.geometry.Ankle`.

The ankle's torque, two routes
------------------------------
Newton-Euler of the sole body (its mass, acceleration and the floor's wrench,
:func:`exodrake.walking.pin_forces.newton_euler_step_loads`) gives the torque the
shank puts on the sole about the ankle axis in each step: spring, damper and,
at a stop, the stop's.  Off the stops it must be the spring-damper law of the
joint alone, as Drake's discrete plant applies it in a step from (q0, v0) to
(q+, v+): the spring at the step's start, the damper on the step's end rate
(SAP treats joint damping implicitly)::

    tau_law = -k (q0 - q_n) - c v+                                        (A1)

The residual (largest |tau_NE - tau_law| over the rows off the stops, relative to
the largest |tau_NE|) is the check; and on every row, stops included, Drake's
reaction port gives the joint's torque a third way (``port_residual``: largest
|tau_NE - tau_port| at the rows where the port was read, absolute and relative
to the largest |tau_NE|).

The ankle's pin force, two routes
---------------------------------
The ankle is a pin like the others (``<leg>_ankle`` in ``peak_force_N``, its
bearing in ``bearings``): Newton-Euler of the sole gives the force on the sole
from the shank at M every step, and Drake's reaction port of the joint gives it
at the rows where the port was read.  ``force_port_residual``: the largest
in-plane component of F_NE - F_port there, absolute [N] and relative to the
ankle's peak |F| over every step [-] (the sole is a leaf body whose one other
load is the floor's: the two agree to rounding, as the torques do).

The energy the ankle holds and dissipates
-----------------------------------------
The spring's energy E_s = k (q - q_n)^2 / 2 (A2), the damper's work
W_d = -sum c v+^2 dt over the steps (A3) and the stops' work
W_stop = sum (tau_NE - tau_law) v+ dt (A4) belong in the work-energy budget beside
the shaft, harness and contact work.  (A4) is the stops' torque by Newton-Euler of
the sole (tau_NE less (A1)) at the step's end rate, as SAP applies its limit
constraints' impulses; q0 of each step is the initial angle plus dt times the
rates before it (the plant's q+ = q0 + dt v+).  Drake's SAP makes its limit
constraints near-rigid (stiffness 1e12, dissipation time scale dt), so an
impact on a stop would lose its energy mostly to the time stepping
(:meth:`exodrake.walking.row_kinematics.RowKinematics.step_energy_terms_J`), not
through (A4).
"""

from __future__ import annotations

import math

import numpy as np

#: Rows closer to a stop than this are "at the stop": there the stop's torque adds
#: to (A1) [rad] (SAP's limit constraint lets the angle pass its limit by a little).
AT_STOP_MARGIN_RAD = 2.0e-3


def stance_phases(in_contact: np.ndarray) -> list:
    """(start, stop) index pairs of the contiguous runs of True in ``in_contact``."""
    c = np.concatenate([[False], np.asarray(in_contact, bool), [False]])
    edges = np.flatnonzero(np.diff(c.astype(int)))
    return list(zip(edges[0::2], edges[1::2]))


def sole_pitch_range_in_stance_deg(sole_pitch_rad: np.ndarray, in_contact: np.ndarray
                                   ) -> float:
    """The sole's largest rotation within one stance [deg]: over every contiguous
    run of rows in contact, the range of the sole's pitch in W; the largest of
    them (NaN without contact)."""
    ranges = [float(np.ptp(sole_pitch_rad[a:b])) for a, b in stance_phases(in_contact)]
    return math.degrees(max(ranges)) if ranges else math.nan


def ankle_torque_law_Nm(ankle, q_start_rad: np.ndarray, rate_end_rad_s: np.ndarray
                        ) -> np.ndarray:
    """(A1): the spring-damper torque on the sole about the ankle axis [N m]."""
    return (-ankle.stiffness_Nm_rad * (q_start_rad - ankle.neutral_angle_rad)
            - ankle.damping_Nm_s_rad * rate_end_rad_s)


def spring_energy_J(ankle, q_rad: np.ndarray) -> np.ndarray:
    """(A2) [J]."""
    return 0.5 * ankle.stiffness_Nm_rad * (np.asarray(q_rad) - ankle.neutral_angle_rad) ** 2


def ankle_force_port_residual(result, leg: str) -> tuple[float, float, int]:
    """(largest |F_NE - F_port| in-plane component [N], that over the ankle's peak
    |F| [-], rows compared) of the leg's ankle pin force at the rows where Drake's
    reaction port was read (module docstring)."""
    loads = result.joint_loads
    name = f"{leg}_ankle"
    j = list(loads.peak).index(name)
    rows = np.asarray(loads.port_rows, dtype=int)
    keep = rows < result.reaction_F_W[name].shape[0]
    if not keep.any():
        return math.nan, math.nan, 0
    diff = result.reaction_F_W[name][rows[keep]] - loads.port_row_F_W[keep, j]
    worst = float(np.max(np.abs(diff[:, [0, 2]])))
    peak = loads.peak[name]["F_N"]
    return worst, worst / peak if peak > 0 else math.nan, int(keep.sum())


def ankle_figures(result, ankle, in_contact: dict) -> dict:
    """A sprung ankle's figures per leg (flat, ``<leg>_<figure>``): its angle's
    range [deg], the share of rows at a stop [-], the largest torque on the sole
    [N m] and the largest in stance, and (A1)'s residual off the stops [N m] and
    relative [-]; the pin force's two routes' residual [N] and relative [-]; {}
    on a rigid ankle."""
    out = {}
    for leg, q in result.ankle_angle_rad.items():
        q0 = result.ankle_angle_step_start_rad[leg]
        tau_ne = result.ankle_torque_Nm[leg]
        tau_law = ankle_torque_law_Nm(ankle, q0, result.ankle_rate_rad_s[leg])
        at_stop = ((q <= ankle.lower_stop_rad + AT_STOP_MARGIN_RAD)
                   | (q >= ankle.upper_stop_rad - AT_STOP_MARGIN_RAD)
                   | (q0 <= ankle.lower_stop_rad + AT_STOP_MARGIN_RAD)
                   | (q0 >= ankle.upper_stop_rad - AT_STOP_MARGIN_RAD))
        free = ~at_stop
        resid = float(np.max(np.abs(tau_ne[free] - tau_law[free]))) if free.any() else math.nan
        peak = float(np.max(np.abs(tau_ne))) if tau_ne.size else math.nan
        stance = in_contact[leg]
        out.update({
            f"{leg}_angle_min_deg": math.degrees(float(np.min(q))),
            f"{leg}_angle_max_deg": math.degrees(float(np.max(q))),
            f"{leg}_angle_min_in_stance_deg": math.degrees(float(np.min(q[stance])))
            if stance.any() else math.nan,
            f"{leg}_angle_max_in_stance_deg": math.degrees(float(np.max(q[stance])))
            if stance.any() else math.nan,
            f"{leg}_share_of_rows_at_a_stop": float(np.mean(at_stop)),
            f"{leg}_peak_torque_Nm": peak,
            f"{leg}_peak_torque_in_stance_Nm": float(np.max(np.abs(tau_ne[stance])))
            if stance.any() else math.nan,
            f"{leg}_spring_law_residual_Nm": resid,
            f"{leg}_spring_law_residual_relative": resid / peak if peak > 0 else math.nan,
        })
        rows = result.ankle_port_rows.get(leg)
        if rows is not None and rows.size:
            port = float(np.max(np.abs(tau_ne[rows] - result.ankle_port_torque_Nm[leg])))
            out[f"{leg}_port_residual_Nm"] = port
            out[f"{leg}_port_residual_relative"] = port / peak if peak > 0 else math.nan
        force, force_rel, compared = ankle_force_port_residual(result, leg)
        if compared:
            out[f"{leg}_force_port_residual_N"] = force
            out[f"{leg}_force_port_residual_relative"] = force_rel
    return out


def ankle_energy_terms_J(result, ankle) -> tuple[float, float]:
    """(change of the springs' energy (A2) from the first row to the last, the
    dampers' work (A3) over every step) [J], both legs; (0, 0) on a rigid ankle."""
    if not result.ankle_angle_rad:
        return 0.0, 0.0
    d_spring = sum(float(spring_energy_J(ankle, q[-1]))
                   - float(spring_energy_J(ankle, result.ankle_initial_angle_rad[leg]))
                   for leg, q in result.ankle_angle_rad.items())
    w_damper = -sum(float(np.sum(ankle.damping_Nm_s_rad * r ** 2) * result.time_step_s)
                    for r in result.ankle_step_rate_rad_s.values())
    return d_spring, w_damper


def spring_step_share_J(result, ankle) -> float:
    """The springs' share of the energy budget's residual [J], both legs: (A1)'s
    spring acts at each step's start angle q0 while the angle moves by dt v+, so
    its work falls short of the change of (A2) by k (dt v+)^2 / 2 a step; 0 on a
    rigid ankle."""
    dt = result.time_step_s
    return sum((-0.5 * ankle.stiffness_Nm_rad * dt ** 2 * float(np.sum(rate ** 2))
                for rate in result.ankle_step_rate_rad_s.values()), 0.0)


def step_stop_torques_Nm(result, ankle) -> dict:
    """Per leg, the stops' torque on the sole about the ankle axis in every step
    [N m]: Newton-Euler of the sole less (A1), the step's start angle rebuilt from
    the rates; {} on a rigid ankle."""
    dt, out = result.time_step_s, {}
    for leg, rate in result.ankle_step_rate_rad_s.items():
        q_start = result.ankle_initial_angle_rad[leg] + dt * np.concatenate(
            [[0.0], np.cumsum(rate[:-1])])
        out[leg] = (result.joint_loads.step_ankle_torque_Nm[leg]
                    - ankle_torque_law_Nm(ankle, q_start, rate))
    return out


def stop_work_J(result, ankle) -> float:
    """(A4): the stops' work over every step, both legs [J]; 0 on a rigid ankle."""
    return sum((float(np.sum(tau * result.ankle_step_rate_rad_s[leg]) * result.time_step_s)
                for leg, tau in step_stop_torques_Nm(result, ankle).items()), 0.0)
