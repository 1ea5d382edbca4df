"""The walk's speed levers against the 0.125 ms reference walk (75 kg, 2 steps).

    python analyses/walk_levers.py run VARIANT --out FILE.json   # one variant, one process
    python analyses/walk_levers.py table analyses/levers/*.json  # the side-by-side table

Each variant is the default walk with one thing changed (VARIANTS).  A run records
the real-time factor of its time stepping and, for every one of the 25 joints,
the raw peak, the peak of the 20 ms mean and the 95th percentile of the per-step
Newton-Euler pin force, the largest loop gap and the distance walked.  The table
gives each figure's largest relative difference from the reference over the 25
joints.  Wall-clock figures vary with the machine's load: run variants
interleaved with the default and compare ratios (the driver, run_levers.sh).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

STEPS = 2
#: The raw peak after the walk's first 20 ms is kept beside the raw peak: an
#: initial state inconsistent with the contact is made consistent in the first
#: steps, by a force of the order of m dv / dt that scales with 1 / dt, and the
#: two peaks' difference shows it (the results in analyses/levers/ were made
#: with the foot point M, not the sole's contact patch, at rest at the start) [s].
START_TRANSIENT_S = 0.02


def _compliant_floor(resolution_hint_m: float):
    """Rigid sole (its box surface tessellated at ``resolution_hint_m``) on a
    compliant floor half-space whose pressure at a sink d equals the compliant
    sole box's: p = E_h d / (h / 2), so the floor's slab is h / 2 thick."""
    import exodrake.walking.walker as walker
    from exodrake.machine.mass_properties import SOLE_THICKNESS_M

    def sole(config):
        from pydrake.geometry import AddRigidHydroelasticProperties, ProximityProperties
        props = ProximityProperties()
        AddRigidHydroelasticProperties(resolution_hint_m, props)
        return walker.add_contact_material(props, config)

    def ground(config):
        from pydrake.geometry import (AddCompliantHydroelasticPropertiesForHalfSpace,
                                      ProximityProperties)
        props = ProximityProperties()
        AddCompliantHydroelasticPropertiesForHalfSpace(0.5 * SOLE_THICKNESS_M,
                                                       config.hydroelastic_modulus_Pa, props)
        return walker.add_contact_material(props, config)

    walker.sole_properties = sole
    walker.ground_properties = ground


def _triangles():
    from pydrake.multibody.plant import AddMultibodyPlant as add
    import pydrake.multibody.plant as mbp

    def patched(config, builder):
        config.contact_surface_representation = "triangle"
        return add(config, builder)
    mbp.AddMultibodyPlant = patched  # build_walker imports it from the module at call time


VARIANTS = {
    "reference_dt_0.125ms": ({"time_step_s": 1.25e-4}, None),
    "default_dt_0.25ms": ({}, None),
    "dt_0.5ms": ({"time_step_s": 5e-4}, None),
    "dt_1ms": ({"time_step_s": 1e-3}, None),
    "similar": ({"discrete_contact_approximation": "similar"}, None),
    "similar_dt_0.5ms": ({"discrete_contact_approximation": "similar", "time_step_s": 5e-4}, None),
    "sap": ({"discrete_contact_approximation": "sap"}, None),
    "triangle_surfaces": ({}, _triangles),
    "compliant_floor_rigid_sole_hint_20mm": ({}, lambda: _compliant_floor(0.02)),
    "compliant_floor_rigid_sole_hint_100mm": ({}, lambda: _compliant_floor(0.10)),
    "compliant_floor_rigid_sole_hint_5mm": ({}, lambda: _compliant_floor(0.005)),
    "compliant_floor_dt_0.5ms": ({"time_step_s": 5e-4}, lambda: _compliant_floor(0.10)),
    "near_rigid_0": ({"sap_near_rigid_threshold": 0.0}, None),
}


def figures(result, dt: float) -> dict:
    from exodrake.dynamics.inverse_dynamics import JOINT_NAMES
    from exodrake.walking.joint_loads import MOVING_AVERAGE_WINDOW_S, robust_figures

    loads = result.joint_loads
    window = max(1, int(round(MOVING_AVERAGE_WINDOW_S / dt)))
    out = {}
    for j, name in enumerate(JOINT_NAMES):
        m = np.asarray(loads.magnitude_N[:, j], dtype=float)
        r = robust_figures(loads.step_time_s, m, window)
        late = loads.step_time_s > START_TRANSIENT_S
        out[name] = {"raw_N": float(m.max()), "mean_20ms_N": r["F_20ms_mean_peak_N"],
                     "p95_N": r["F_p95_N"],
                     "raw_time_s": float(loads.step_time_s[int(np.argmax(m))]),
                     "raw_after_start_N": float(m[late].max())}
    return out


def run(variant: str) -> dict:
    overrides, patch = VARIANTS[variant]
    if patch is not None:
        patch()
    from exodrake.machine.anthropometry import PatientConfig
    from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
    from exodrake.stages.walk import make_config
    from exodrake.walking.simulation import simulate_walk

    config = dataclasses.replace(make_config(PatientConfig(75.0, 1.75), steps=STEPS),
                                 **overrides)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    r = simulate_walk(load_geometry(REFERENCE_GEOMETRY_FILE), config, gap_limit_m=1e-3)
    cpu_s = time.process_time() - cpu0
    return {"variant": variant, "time_step_s": config.time_step_s,
            "real_time_factor": r.real_time_factor, "wall_time_s": r.wall_time_s,
            "us_per_step": 1e6 * r.wall_time_s / r.steps_taken,
            "run_wall_s": time.perf_counter() - wall0,
            # CPU time of the whole call (standing run, build, walk): on a shared
            # machine far steadier than the wall time, so the ratios use it.
            "cpu_s": cpu_s, "cpu_real_time_factor": float(r.time_s[-1]) / cpu_s,
            "max_loop_gap_m": float(r.loop_gap_m.max()),
            "distance_m": float(r.frame_x_m[-1] - r.frame_x_m[0]),
            "joints": figures(r, config.time_step_s)}


FIGURES = ("raw_N", "raw_after_start_N", "mean_20ms_N", "p95_N")


def table(files: list[Path], reference="reference_dt_0.125ms", default="default_dt_0.25ms"):
    """The side-by-side table (markdown) of the runs in ``files``
    (``<variant>.<n>.json``: the n-th pair of the interleaved driver; a variant's
    real-time factor is over the default's of its own pair)."""
    runs, pair_default = {}, {}
    for f in files:
        d = json.loads(Path(f).read_text())
        n = Path(f).suffixes[-2] if len(Path(f).suffixes) >= 2 else ""
        d["pair"] = n
        runs.setdefault(d["variant"], []).append(d)
        if d["variant"] == default:
            pair_default[n] = d
    ref = runs[reference][0]["joints"]
    print("| variant | RTF (wall, loaded) | speed-up over the default (CPU time, each pair) | raw peak | raw peak after 20 ms "
          "| 20 ms mean peak | 95th percentile | hip / knee raw [N] | loop gap [m] "
          "| distance [mm] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, ds in sorted(runs.items()):
        d = ds[0]
        cells = []
        for fig in FIGURES:
            if fig not in d["joints"]["shaft_A"] or fig not in ref["shaft_A"]:
                cells.append("-")
                continue
            rel = {j: (d["joints"][j][fig] - ref[j][fig]) / ref[j][fig] for j in ref}
            worst = max(rel, key=lambda j: abs(rel[j]))
            cells.append(f"{100 * rel[worst]:+.1f} % ({worst})")
        hip = max(d["joints"][f"{s}_hip"]["raw_N"] for s in ("left", "right"))
        knee = max(d["joints"][f"{s}_knee"]["raw_N"] for s in ("left", "right"))
        rtf = float(np.median([x["real_time_factor"] for x in ds]))
        # CPU time where recorded (steadier on a shared machine), else wall time.
        key = "cpu_real_time_factor" if all("cpu_real_time_factor" in x for x in ds) \
            else "real_time_factor"
        ratios = [x[key] / pair_default[x["pair"]][key] for x in ds
                  if x["pair"] in pair_default and name != default]
        ratio = (", ".join(f"{r:.2f}" for r in sorted(ratios)) if ratios
                 else ("1" if name == default else "-"))
        print(f"| {name} | {rtf:.2f} | {ratio} | " + " | ".join(cells)
              + f" | {hip:.0f} / {knee:.0f} | {d['max_loop_gap_m']:.2e} "
              f"| {1e3 * d['distance_m']:.1f} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("variant", choices=sorted(VARIANTS))
    r.add_argument("--out", type=Path, required=True)
    t = sub.add_parser("table")
    t.add_argument("files", nargs="+", type=Path)
    args = ap.parse_args(argv)
    if args.cmd == "run":
        d = run(args.variant)
        args.out.write_text(json.dumps(d, indent=1, sort_keys=True))
        print(f"{args.variant}: RTF {d['real_time_factor']:.2f}, gap {d['max_loop_gap_m']:.2e}")
    else:
        table(args.files)
    return 0


if __name__ == "__main__":
    sys.exit(main())
