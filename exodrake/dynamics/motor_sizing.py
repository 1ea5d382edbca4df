"""The shaft and motor figures of a crank torque history: peaks, RMS, means and
work per cycle, at the shaft and through a gear of given ratio and efficiency.

Stage 4 (dynamics), read-out of :mod:`exodrake.dynamics.inverse_dynamics`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from exodrake.dynamics.inverse_dynamics import InverseDynamicsResult


@dataclasses.dataclass
class MotorSizing:
    """Shaft and motor figures.  Peaks over the whole run (start-up included); RMS,
    means and per-cycle work over the steady whole cycles.  At the motor (gear
    ratio R, efficiency eta): speed R phi'; torque u / (R eta) where the shaft
    takes power (u phi' >= 0, motoring), u eta / R where it gives power back
    (the load back-drives the motor through the losses); power = torque x speed."""

    gear_ratio: float  # R = motor speed / crank speed [-]
    efficiency: float  # eta of the transmission [-]
    peak_shaft_torque_Nm: float  # max |u| [N m]
    rms_shaft_torque_Nm: float  # [N m]
    peak_shaft_power_W: float  # max |u phi'| [W]
    mean_shaft_power_W: float  # mean of u phi' (net; about 0 without friction) [W]
    mean_positive_shaft_power_W: float  # mean of max(u phi', 0) [W]
    work_per_cycle_J: float  # net shaft work per revolution [J]
    positive_work_per_cycle_J: float  # work the motor delivers per revolution [J]
    startup_work_J: float  # shaft work over the start-up (0 without one) [J]
    peak_motor_torque_Nm: float
    rms_motor_torque_Nm: float
    peak_motor_speed_rad_s: float
    peak_motor_power_W: float
    mean_motor_power_W: float
    positive_work_per_cycle_motor_J: float


def motor_sizing(result: InverseDynamicsResult, steady_start: int, cycles: int,
                 gear_ratio: float = 1.0, efficiency: float = 1.0) -> MotorSizing:
    """Motor sizing from ``result`` sampled evenly in time (see
    :meth:`CrankProfile.sample_times`): samples from ``steady_start`` on are
    ``cycles`` whole revolutions."""
    u = result.crank_torque_Nm
    w = result.motion.crank_speed_rad_s
    t = result.motion.time_s
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    P = u * w
    s = slice(steady_start, None)
    motoring = P >= 0.0
    u_m = np.where(motoring, u / (gear_ratio * efficiency), u * efficiency / gear_ratio)
    P_m = u_m * w * gear_ratio
    steady_time = dt * (t.size - steady_start)
    per_cycle = steady_time / cycles if cycles else math.nan
    return MotorSizing(
        gear_ratio=gear_ratio, efficiency=efficiency,
        peak_shaft_torque_Nm=float(np.max(np.abs(u))),
        rms_shaft_torque_Nm=float(np.sqrt(np.mean(u[s] ** 2))),
        peak_shaft_power_W=float(np.max(np.abs(P))),
        mean_shaft_power_W=float(np.mean(P[s])),
        mean_positive_shaft_power_W=float(np.mean(np.maximum(P[s], 0.0))),
        work_per_cycle_J=float(np.mean(P[s]) * per_cycle),
        positive_work_per_cycle_J=float(np.mean(np.maximum(P[s], 0.0)) * per_cycle),
        startup_work_J=float(np.sum(P[:steady_start]) * dt),
        peak_motor_torque_Nm=float(np.max(np.abs(u_m))),
        rms_motor_torque_Nm=float(np.sqrt(np.mean(u_m[s] ** 2))),
        peak_motor_speed_rad_s=float(np.max(np.abs(w)) * gear_ratio),
        peak_motor_power_W=float(np.max(np.abs(P_m))),
        mean_motor_power_W=float(np.mean(P_m[s])),
        positive_work_per_cycle_motor_J=float(np.mean(np.maximum(P_m[s], 0.0)) * per_cycle),
    )
