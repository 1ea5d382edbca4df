"""How the walk's start loads the drive (75 kg, the reference geometry, 4 rad/s).

    python analyses/walk_start_study.py --out analyses/walk_start_study.json

The shipped walk starts in its stride: the crank at 4 rad/s and the frame moving
so that the stance sole's contact patch is at rest on the floor
(exodrake.walking.walker.stance_contact_velocity_W).  A real device starts from
standing, so this study also starts it from the standing run's state (everything
at rest, the soles settled, crank held) with the drive's speed set point ramped
linearly from 0 to omega over a ramp time T (a soft start: a speed drive's
acceleration ramp, omega / T), then held:

    phi_des = phi0 + omega t^2 / (2 T),  phi_des' = omega t / T   (t < T)
    phi_des = phi0 + omega (t - T / 2),  phi_des' = omega         (t >= T)

T = 0 is the set point stepped from 0 to omega at t = 0.  Each case walks one
crank revolution after its ramp (T / 2 + 2 pi / omega of simulated time, the
crank's travel the same in every case).  Recorded for each: the shaft's peak
torque and power over every time step (and within the ramp and 50 ms after it),
the largest raw and 20 ms-mean pin force, hip and knee, the distance, the
work-energy residual and the loop gap.  The standing start is measured here, not
shipped: the walk's figures are those of the in-stride start.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

PATIENT_MASS_KG = 75.0
CRANK_SPEED_RAD_S = 4.0
RAMP_TIMES_S = (0.0, 0.1, 0.25, 0.5, 1.0)  # the soft starts measured [s]
AFTER_RAMP_S = 0.05  # the ramp's window runs this long past its end [s]


def ramp_set_point(phi0_rad: float, omega_rad_s: float, ramp_s: float, t_end_s: float):
    """The drive's set point [phi_des; phi_des'] as a PiecewisePolynomial: the
    linear speed ramp over ``ramp_s`` [s] (a step for 0), then held."""
    from pydrake.trajectories import PiecewisePolynomial

    w = omega_rad_s
    if ramp_s <= 0.0:
        return PiecewisePolynomial.FirstOrderHold(
            [0.0, t_end_s], np.array([[phi0_rad, phi0_rad + w * t_end_s], [w, w]]))
    # A cubic Hermite segment reproduces the quadratic angle and linear speed.
    ramp = PiecewisePolynomial.CubicHermite(
        [0.0, ramp_s], np.array([[phi0_rad, phi0_rad + w * ramp_s / 2], [0.0, w]]),
        np.array([[0.0, w], [w / ramp_s, w / ramp_s]]))
    ramp.ConcatenateInTime(PiecewisePolynomial.FirstOrderHold(
        [ramp_s, t_end_s], np.array([[phi0_rad + w * ramp_s / 2,
                                      phi0_rad + w * (t_end_s - ramp_s / 2)], [w, w]])))
    return ramp


def _standing_start(ramp_s: float):
    """A replacement for exodrake.walking.simulation._start: the walk from the
    standing run's state at rest, its set point ramped."""
    from pydrake.systems.primitives import TrajectorySource

    from exodrake.machine.gait import start_crank_angle_rad
    from exodrake.walking import simulation
    from exodrake.walking.config import SETTLE_TIME_S
    from exodrake.walking.walker import set_initial_state

    original = simulation._start

    def start(walker, geometry, config, desired_crank_speed_rad_s, gap_limit_m):
        if desired_crank_speed_rad_s is not None:  # the standing run itself
            return original(walker, geometry, config, desired_crank_speed_rad_s, gap_limit_m)
        stand = simulation.simulate_walk(
            geometry, dataclasses.replace(config, duration_s=SETTLE_TIME_S),
            desired_crank_speed_rad_s=0.0, gap_limit_m=gap_limit_m)
        root = walker.diagram.CreateDefaultContext()
        set_initial_state(walker, root, 0.0, frame_z_m=float(stand.frame_z_m[-1]))
        (source,) = [s for s in walker.diagram.GetSystems() if isinstance(s, TrajectorySource)]
        source.UpdateTrajectory(ramp_set_point(start_crank_angle_rad(geometry),
                                               config.crank_speed_rad_s, ramp_s,
                                               config.duration_s + 1.0))
        return root

    return original, start


def measure(ramp_s: float | None) -> dict:
    """One case: ``ramp_s`` [s] the soft start from standing, None the shipped
    in-stride start."""
    from exodrake.machine.anthropometry import PatientConfig
    from exodrake.machine.gait import start_crank_angle_rad
    from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
    from exodrake.stages.walk import make_config
    from exodrake.walking import simulation
    from exodrake.walking.metrics import energy_budget, joint_peaks

    geometry = load_geometry(REFERENCE_GEOMETRY_FILE)
    period_s = 2 * math.pi / CRANK_SPEED_RAD_S
    config = make_config(PatientConfig(PATIENT_MASS_KG), crank_speed_rad_s=CRANK_SPEED_RAD_S,
                         duration_s=(ramp_s or 0.0) / 2 + period_s)
    original = simulation._start
    if ramp_s is not None:
        original, simulation._start = _standing_start(ramp_s)
    try:
        result = simulation.simulate_walk(geometry, config)
    finally:
        simulation._start = original
    loads = result.joint_loads
    t = loads.step_time_s
    torque = np.abs(loads.step_crank_torque_Nm)
    power = np.abs(loads.step_crank_torque_Nm * loads.step_crank_speed_rad_s)
    window = t <= (ramp_s or 0.0) + AFTER_RAMP_S
    peaks = joint_peaks(result)
    raw = max(peaks, key=lambda n: peaks[n]["F_N"])
    mean = max(peaks, key=lambda n: peaks[n]["F_20ms_mean_peak_N"])
    return {
        "start": "in stride" if ramp_s is None else "standing, ramped",
        "ramp_time_s": ramp_s,
        "peak_crank_torque_Nm": float(torque.max()),
        "peak_crank_torque_time_s": float(t[np.argmax(torque)]),
        "peak_crank_power_W": float(power.max()),
        "peak_crank_power_time_s": float(t[np.argmax(power)]),
        "start_window_s": float((ramp_s or 0.0) + AFTER_RAMP_S),
        "start_window_peak_crank_torque_Nm": float(torque[window].max()),
        "start_window_peak_crank_power_W": float(power[window].max()),
        "peak_pin_force": [raw, float(peaks[raw]["F_N"])],
        "peak_pin_force_20ms_mean": [mean, float(peaks[mean]["F_20ms_mean_peak_N"])],
        "peak_hip_N": max(peaks[f"{leg}_hip"]["F_N"] for leg in ("left", "right")),
        "peak_knee_N": max(peaks[f"{leg}_knee"]["F_N"] for leg in ("left", "right")),
        "distance_m": float(result.frame_x_m[-1]),
        "crank_travel_rev": float((result.crank_angle_rad[-1] - start_crank_angle_rad(geometry))
                                  / (2 * math.pi)),
        "energy_residual_relative": energy_budget(result).residual_relative,
        "max_loop_gap_m": float(result.loop_gap_m.max()),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="JSON file to write")
    args = parser.parse_args(argv)
    cases = [measure(None)] + [measure(ramp_s) for ramp_s in RAMP_TIMES_S]
    Path(args.out).write_text(json.dumps({
        "patient_mass_kg": PATIENT_MASS_KG, "crank_speed_rad_s": CRANK_SPEED_RAD_S,
        "cases": cases}, indent=1) + "\n")
    for c in cases:
        print(f"{c['start']:>16} T={c['ramp_time_s']!s:>5} s: peak {c['peak_crank_torque_Nm']:6.1f} N m "
              f"{c['peak_crank_power_W']:7.1f} W; start window {c['start_window_peak_crank_torque_Nm']:6.1f} N m "
              f"{c['start_window_peak_crank_power_W']:7.1f} W; pin {c['peak_pin_force'][0]} "
              f"{c['peak_pin_force'][1]:.0f} N (20 ms {c['peak_pin_force_20ms_mean'][1]:.0f} N); "
              f"distance {c['distance_m'] * 1e3:.1f} mm; residual {c['energy_residual_relative']:.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
