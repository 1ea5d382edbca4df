"""The walk's energy-budget residual against the time step, sole fixed to the
shank and on a sprung ankle.

    python analyses/energy_residual_study.py [--steps 2] [--out analyses/energy_residual_study.json]

Walks 75 kg, 1.75 m, the reference geometry (``analyses/reference_geometry.yaml``)
and the same with a sprung ankle (``tests/fixtures/v1_sprung.yaml``) at 0.5, 0.25
and 0.125 ms, and records for each the budget (exodrake.walking.metrics.energy_budget:
its residual, relative to the energy that flowed) beside the residual's causes
measured apart (exodrake.walking.metrics.energy_residual_terms_J: the kinetic
energy the implicit steps dissipate by themselves, 1/2 dv^T M(q0) dv summed over
the steps; the loop closures' work; gravity and the spring at each step's start)
and what is left of the residual after them, and, for the
sprung ankle, its spring's and damper's terms and the work of its stops ((A4) of
exodrake.walking.sole_figures: the sole's Newton-Euler torque less the
spring-damper law, at the ankle's rate after each step) and how close the ankle
came to them, and the share of the dissipation within the landings' windows
(50 ms before a sole takes half the weight carried to 75 ms after).  What the
residual is made of, and what the README says about it, is read from here.
The loop gap is recorded, not stopped on (the sprung walk at 0.5 ms passes
1e-5 m at a landing).  Deterministic: SAP runs are bitwise repeatable.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from exodrake.machine.anthropometry import PatientConfig  # noqa: E402
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry  # noqa: E402
from exodrake.outputs import write_json  # noqa: E402
from exodrake.stages.walk import make_config  # noqa: E402
from exodrake.walking.metrics import energy_budget, energy_residual_terms_J  # noqa: E402
from exodrake.walking.simulation import simulate_walk  # noqa: E402
from exodrake.walking.sole_figures import (  # noqa: E402
    ankle_energy_terms_J, step_stop_torques_Nm, stop_work_J)

TIME_STEPS_S = (5e-4, 2.5e-4, 1.25e-4)
GEOMETRIES = {"rigid": REFERENCE_GEOMETRY_FILE,
              "sprung": ROOT / "tests" / "fixtures" / "v1_sprung.yaml"}
STUDY_GAP_LIMIT_M = 1e-3  # only a loop coming apart stops a run [m]
OUT_FILE = Path(__file__).resolve().parent / "energy_residual_study.json"


#: A landing: a sole takes more than LANDING_FORCE_FRACTION of the weight carried
#: after MIN_SWING_S or more without (a sprung sole's grazes in swing and its
#: bounces after toe-off stay under it); its window runs from LANDING_BEFORE_S
#: before (the heel or toe touching first) to LANDING_AFTER_S after [-], [s].
LANDING_FORCE_FRACTION = 0.5
MIN_SWING_S = 0.1
LANDING_BEFORE_S, LANDING_AFTER_S = 0.05, 0.075


def dissipation_at_landings(result) -> tuple[int, float, float]:
    """(landings, the share of the time stepping's dissipation in their windows,
    the share of the walk's time they cover), from the rows."""
    t = result.time_s
    near = np.zeros(t.size, dtype=bool)
    landings = 0
    for force in result.contact_F_W.values():
        loaded = np.flatnonzero(force[:, 2] > LANDING_FORCE_FRACTION * result.weight_carried_N)
        if loaded.size == 0:
            continue
        starts = loaded[1:][np.diff(t[loaded]) >= MIN_SWING_S]
        if loaded[0] > 0:  # not a stance under way at the start
            starts = np.concatenate([[loaded[0]], starts])
        for start in starts:
            landings += 1
            near |= (t > t[start] - LANDING_BEFORE_S) & (t <= t[start] + LANDING_AFTER_S)
    per_row = np.diff(np.concatenate([[0.0], result.step_energy_terms_J["dissipation"]]))
    return landings, float(per_row[near].sum() / per_row.sum()), float(near.mean())


def one_walk(geometry_file: Path, dt: float, steps: int) -> dict:
    config = make_config(PatientConfig(75.0, 1.75), steps=steps, time_step_s=dt)
    result = simulate_walk(load_geometry(geometry_file), config,
                           gap_limit_m=STUDY_GAP_LIMIT_M)
    budget = energy_budget(result)
    flowed = budget.residual_J / budget.residual_relative
    causes = energy_residual_terms_J(result)
    row = {"time_step_s": dt, **vars(budget), "energy_flowed_J": flowed,
           "residual_causes_J": causes,
           "residual_causes_relative": {k: v / flowed for k, v in causes.items()},
           "residual_less_its_causes_relative":
               (budget.residual_J - sum(causes.values())) / flowed,
           "max_loop_gap_m": float(result.loop_gap_m.max())}
    (row["landings"], row["time_stepping_dissipation_share_at_landings"],
     row["time_share_at_landings"]) = dissipation_at_landings(result)
    if result.ankle_angle_rad:
        a = result.ankle
        d_spring, w_damper = ankle_energy_terms_J(result, a)
        peak = max(float(np.max(np.abs(tau)))
                   for tau in step_stop_torques_Nm(result, a).values())
        angles = np.concatenate(list(result.ankle_angle_rad.values()))
        row.update({"spring_energy_change_J": d_spring, "damper_work_J": w_damper,
                    "stop_work_J": stop_work_J(result, a), "peak_stop_torque_Nm": peak,
                    "closest_to_a_stop_rad": float(min(angles.min() - a.lower_stop_rad,
                                                       a.upper_stop_rad - angles.max()))})
    return row


def run_study(steps: int) -> dict:
    out = {}
    for name, path in GEOMETRIES.items():
        rows = [one_walk(path, dt, steps) for dt in TIME_STEPS_S]
        for coarse, fine in zip(rows, rows[1:]):
            fine["residual_ratio_to_twice_the_step"] = fine["residual_J"] / coarse["residual_J"]
            # Richardson's extrapolation of a first-order error to dt -> 0.
            fine["residual_relative_extrapolated_to_zero_step"] = (
                2 * fine["residual_relative"] - coarse["residual_relative"])
        for row in rows:
            print(f"{name} dt {row['time_step_s']:g} s: residual "
                  f"{row['residual_relative']:.4f}, its causes "
                  f"{row['residual_causes_relative']}, left "
                  f"{row['residual_less_its_causes_relative']:.1e}", file=sys.stderr)
        out[name] = rows
    return {"patient_mass_kg": 75.0, "patient_height_m": 1.75, "steps": steps,
            "geometries": {k: str(v.relative_to(ROOT)) for k, v in GEOMETRIES.items()},
            "walks": out}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2, help="crank revolutions per walk")
    parser.add_argument("--out", type=Path, default=OUT_FILE, help="JSON file to write")
    args = parser.parse_args(argv)
    write_json(args.out, run_study(args.steps))
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
