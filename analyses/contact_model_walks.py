"""Two walk measurements the README's known limitations quote: what the ``sap``
contact approximation does to the stance sole's friction, and how a sprung
ankle's spring moves the slip and the swing sole's clearance.

    python analyses/contact_model_walks.py [--out analyses/contact_model_walks.json]

1. The reference geometry (v7), 75 kg, 1.75 m, 2 steps, under ``lagged`` (the
   default), ``sap`` (its relaxation time, exodrake.model.sole_contact) and
   ``sap`` with a 10 ms relaxation time (a critically damped sole): each pin's
   20 ms-mean peak against ``lagged``'s, and the left sole's friction (the
   horizontal contact force) from one recorded row (2.5 ms) to the next: how
   often it jumps by more than ``JUMP_N``, and its range in late stance
   (``LATE_STANCE_S``).
2. v7 on a sprung ankle (the default stops and damping), the same patient,
   5 steps, at each of ``STIFFNESSES_NM_RAD``: distance, slip, frame height range
   after the first step, and the swing sole: its pitch (from the sole's centre
   below M, a half-thickness along the sole's normal) and its lowest corner's
   height above the floor at M's highest, each leg's least.

Deterministic: SAP runs are bitwise repeatable on one machine.  About 4 minutes
on this 2-core machine when idle.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from exodrake.machine.anthropometry import PatientConfig  # noqa: E402
from exodrake.machine.gait import gait_metrics  # noqa: E402
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry  # noqa: E402
from exodrake.machine.kinematics import crank_samples, solve_leg  # noqa: E402
from exodrake.machine.mass_properties import SOLE_LENGTH_M, SOLE_THICKNESS_M  # noqa: E402
from exodrake.outputs import write_json  # noqa: E402
from exodrake.stages.walk import make_config  # noqa: E402
from exodrake.walking.metrics import walk_summary  # noqa: E402
from exodrake.walking.simulation import simulate_walk  # noqa: E402

PATIENT = PatientConfig(75.0, 1.75)
APPROXIMATIONS = {"lagged": None, "sap": {"discrete_contact_approximation": "sap"},
                  "sap, relaxation 10 ms": {"discrete_contact_approximation": "sap",
                                            "relaxation_time_s": 0.010}}
JUMP_N = 100.0  # a row-to-row change of the friction force counted as a jump [N]
LATE_STANCE_S = (0.26, 0.33)  # the left sole's late stance in the 2-step walk [s]
STIFFNESSES_NM_RAD = (80.0, 40.0, 20.0, 10.0, 5.0)
IN_CONTACT_N = 1.0  # a sole carrying more normal force is on the floor [N]


def _walk(g, steps, sole=None):
    kin = gait_metrics(solve_leg(g, crank_samples(360)))
    config = make_config(PATIENT, steps=steps, sole=sole)
    r = simulate_walk(g, config, expected_advance_per_rev_m=2 * kin.step_length_m)
    return r, walk_summary(r, config, kin.step_length_m, kin.step_height_m, kin.ground_stroke_m)


def approximations() -> dict:
    g = load_geometry(REFERENCE_GEOMETRY_FILE)
    out, base = {}, None
    for name, sole in APPROXIMATIONS.items():
        r, s = _walk(g, 2, sole)
        means = s["peak_force_20ms_mean_N"]
        base = base or means
        change = {j: (means[j] - base[j]) / base[j] for j in base}
        fx = r.contact_F_W["left"][:, 0]
        late = (r.time_s >= LATE_STANCE_S[0]) & (r.time_s <= LATE_STANCE_S[1])
        out[name] = {
            "largest_20ms_mean_change": max(change.values(), key=abs),
            "smallest_20ms_mean_change": min(change.values(), key=abs),
            "knee_20ms_mean_change": {leg: change[f"{leg}_knee"] for leg in ("left", "right")},
            "friction_jumps_over_100N": int(np.sum(np.abs(np.diff(fx)) > JUMP_N)),
            "late_stance_friction_N": [float(fx[late].min()), float(fx[late].max())],
            "distance_m": s["distance_m"]}
        print(name, out[name], flush=True)
    return out


def _swing_sole(r, leg: str) -> dict:
    M, So = r.p_WP_W[(leg, "M")], r.p_WP_W[(leg, "sole")]
    d = So - M
    pitch = np.arctan2(-d[:, 0], -d[:, 2])  # 0 with the sole's centre straight below M
    lowest = (So[:, 2] - 0.5 * SOLE_LENGTH_M * np.abs(np.sin(pitch))
              - 0.5 * SOLE_THICKNESS_M * np.cos(pitch))
    swing = r.contact_F_W[leg][:, 2] < IN_CONTACT_N
    top = int(np.argmax(M[:, 2]))
    return {"pitch_in_swing_deg": [float(np.degrees(pitch[swing]).min()),
                                   float(np.degrees(pitch[swing]).max())],
            "lowest_corner_at_M_top_m": float(lowest[top])}


def ankle_springs() -> dict:
    out = {}
    for k in STIFFNESSES_NM_RAD:
        g = load_geometry(REFERENCE_GEOMETRY_FILE)
        g.ankle = dataclasses.replace(g.ankle, kind="sprung", stiffness_Nm_rad=k)
        r, s = _walk(g, 5)
        out[f"{k:g}"] = {"distance_m": s["distance_m"], "slip_distance_m": s["slip_distance_m"],
                         "frame_height_range_after_first_step_m":
                             s["frame_height_range_after_first_step_m"],
                         "swing_sole": {leg: _swing_sole(r, leg) for leg in ("left", "right")}}
        print(f"{k:g} N m/rad", out[f"{k:g}"], flush=True)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "analyses" / "contact_model_walks.json")
    args = parser.parse_args(argv)
    write_json(args.out, {"patient": dataclasses.asdict(PATIENT),
                          "approximations": approximations(), "ankle_springs": ankle_springs()})
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
