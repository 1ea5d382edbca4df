"""Time-step convergence study of the walking simulation.

    python analyses/walk_timestep_study.py [--steps 2] [--out analyses/walk_timestep_study.json]

Runs the default walk (75 kg, 1.75 m, reference geometry, ball closures, default
contact and support) at time steps halving from 4 ms, and picks the largest time
step dt for which

1. halving dt changes no joint's peak force by 2 % or more: for every one of the
   25 joints (both legs' pins, the shaft) its raw peak (largest in-plane
   magnitude over every time step), the peak of its 20 ms moving mean and its
   95th percentile (:func:`exodrake.walking.metrics.joint_peaks`), and
2. the loop-closure gap stays within 1e-5 m throughout (the walk's check; the
   gap of SAP's ball constraints falls roughly as dt^2).

The hip and knee raw peaks are kept in their own columns.

The chosen dt becomes :data:`exodrake.walking.simulation.DEFAULT_TIME_STEP_S`
(tests/walking/test_walk.py checks the two agree).  Deterministic: SAP runs are
bitwise repeatable; only the wall-clock columns differ between runs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from exodrake.machine.anthropometry import PatientConfig  # noqa: E402
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry  # noqa: E402
from exodrake.outputs import write_json  # noqa: E402
from exodrake.stages.walk import make_config  # noqa: E402
from exodrake.walking.config import BALL_GAP_TOLERANCE_M, WalkDiverged
from exodrake.walking.metrics import joint_peaks
from exodrake.walking.simulation import simulate_walk

TIME_STEPS_S = (4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4)
PEAK_CHANGE_TOLERANCE = 0.02  # relative change of the peaks on halving dt [-]
#: The figures of every joint judged on halving (exodrake.walking.metrics.joint_peaks).
PEAK_KINDS = ("F_N", "F_20ms_mean_peak_N", "F_p95_N")
#: The study records the gap rather than stopping on it; only a loop coming
#: apart stops a run [m].
STUDY_GAP_LIMIT_M = 1e-3
OUT_FILE = Path(__file__).resolve().parent / "walk_timestep_study.json"


def run_study(steps: int) -> dict:
    leg = load_geometry(REFERENCE_GEOMETRY_FILE)
    rows = []
    for dt in TIME_STEPS_S:
        config = make_config(PatientConfig(75.0, 1.75), steps=steps, time_step_s=dt)
        wall0 = time.perf_counter()
        try:
            r = simulate_walk(leg, config, gap_limit_m=STUDY_GAP_LIMIT_M)
        except WalkDiverged as e:
            rows.append({"time_step_s": dt, "diverged": str(e)})
            print(f"dt {dt:g} s: {e}", file=sys.stderr)
            continue
        hip = max(r.peak_reaction_N[f"{s}_hip"] for s in ("left", "right"))
        knee = max(r.peak_reaction_N[f"{s}_knee"] for s in ("left", "right"))
        rows.append({"time_step_s": dt, "diverged": None, "peak_hip_force_N": hip,
                     "peak_knee_force_N": knee, "max_loop_gap_m": float(r.loop_gap_m.max()),
                     "distance_m": float(r.frame_x_m[-1]),
                     "joint_peaks_N": {j: {k: p[k] for k in PEAK_KINDS}
                                       for j, p in joint_peaks(r).items()},
                     "wall_time_s": time.perf_counter() - wall0,
                     "real_time_factor": r.real_time_factor})
        print(f"dt {dt:g} s: peak hip {hip:.1f} N, knee {knee:.1f} N, gap "
              f"{rows[-1]['max_loop_gap_m']:.2e} m, RTF {r.real_time_factor:.2f}",
              file=sys.stderr)
    # Relative change of each peak when dt is halved (row i against row i + 1).
    chosen = None
    for a, b in zip(rows, rows[1:]):
        if a["diverged"] or b["diverged"]:
            continue
        a["hip_change_on_halving"] = abs(a["peak_hip_force_N"] - b["peak_hip_force_N"]) \
            / b["peak_hip_force_N"]
        a["knee_change_on_halving"] = abs(a["peak_knee_force_N"] - b["peak_knee_force_N"]) \
            / b["peak_knee_force_N"]
        changes = {(j, k): abs(p[k] - b["joint_peaks_N"][j][k]) / b["joint_peaks_N"][j][k]
                   for j, p in a["joint_peaks_N"].items() for k in PEAK_KINDS}
        worst = max(changes, key=changes.get)
        a["largest_change_on_halving"] = {"joint": worst[0], "figure": worst[1],
                                          "change": changes[worst]}
        a["peaks_converged"] = changes[worst] < PEAK_CHANGE_TOLERANCE
        a["gap_within_tolerance"] = a["max_loop_gap_m"] <= BALL_GAP_TOLERANCE_M
    # The coarsest dt from which every halving down to the finest keeps the
    # figures and the gap (a coarse pair agreeing by chance does not count).
    for a in reversed(rows[:-1]):
        if not (a.get("peaks_converged") and a.get("gap_within_tolerance")):
            break
        chosen = a["time_step_s"]
    return {
        "description": __doc__.split("\n\n")[1].strip(),
        "case": {"patient_mass_kg": 75.0, "patient_height_m": 1.75, "steps": steps,
                 "geometry": "analyses/reference_geometry.yaml", "closure": "ball"},
        "peak_change_tolerance": PEAK_CHANGE_TOLERANCE,
        "loop_gap_tolerance_m": BALL_GAP_TOLERANCE_M,
        "runs": rows,
        "chosen_time_step_s": chosen,
        "note": "wall_time_s and real_time_factor are wall-clock figures of the machine "
                "the study ran on (2 shared cores) and differ run to run",
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2, help="crank revolutions per run")
    ap.add_argument("--out", type=Path, default=OUT_FILE)
    args = ap.parse_args(argv)
    study = run_study(args.steps)
    write_json(args.out, study)
    print(json.dumps({"chosen_time_step_s": study["chosen_time_step_s"]}))
    return 0 if study["chosen_time_step_s"] is not None else 1


if __name__ == "__main__":
    sys.exit(main())
