"""``exodrake bench``: cost measurements, honest about targets.

    exodrake bench dynamics [--json] [--geometry FILE] [--samples N]
    exodrake bench walk [--json]
    exodrake bench study [--json]

``bench dynamics`` measures, in one process on one plant (the tree-only plant of
:mod:`exodrake.dynamics.inverse_dynamics`, 75 kg Winter patient, constant 4 rad/s, ``--samples``
crank angles over one revolution):

- ``id_cost_ratio``: seconds per crank sample of the full solve
  (:func:`exodrake.dynamics.inverse_dynamics.inverse_dynamics` from the prescribed crank motion:
  Drake loop solve for q, v, vdot, the 17 x 17 solve for torque and loop forces,
  every joint force) divided by one bare ``CalcInverseDynamics`` call (setting
  the sample's state, then the call, no applied forces; the same call with the
  state cached is reported too).  Target <= 3.
- ``batch_id_cost_ratio``: seconds per crank sample of the batch planar
  Newton-Euler solve (:func:`exodrake.dynamics.newton_euler.dyad_inverse_dynamics`:
  closed-form kinematics of both legs, then the torque and every joint force
  dyad by dyad, all samples at once, and the residual of every equation; the
  mass model, which depends on the geometry and patient only, built once
  outside the timing) divided by one bare ``CalcInverseDynamics`` call.  The
  dense (N, 51, 51) batched solve of the same equations is timed beside it
  (``dense_newton_euler_per_sample_s``).  Target <= 1 (cheap enough to sit
  inside a geometry optimizer).
- ``sweep_cost_ratio``: a 100-mass :func:`exodrake.dynamics.inverse_dynamics.mass_sweep` divided
  by one single-mass direct solve.  Target <= 1.5.
- ``peak_rss_mb``: peak resident memory of the process (``ru_maxrss``) [MB].

Each time is the fastest of :data:`REPEATS` runs (the least disturbed by the
machine).  A missed target is printed as missed; nothing is tuned to the
measurement.  ``bench walk`` is :mod:`exodrake.stages.bench_walk` (the
real-time factor and the recorder's share of a walk's wall time).

``bench study`` runs one 8-case study (:data:`BENCH_STUDY`: the smoke study's
frame-fixed scenario at 8 patient masses) twice from an empty cache, on a
LocalCluster of 1 worker and of 2 workers; each time is the study's wall
clock, cluster start-up included (what a user waits for):

- ``parallel_speedup``: 1-worker time / 2-worker time.  Target >= 1.7.  On a
  shared machine the cases themselves may run at different speeds in the two
  runs, so ``parallel_speedup_per_case_compute`` gives the ratio in units of
  each run's mean case compute time too.
- ``overhead_per_case_s``: ((2-worker time - engine start-up) x 2 - the cases'
  own compute time, measured inside each task) / cases: scheduling, transfer,
  result storage, idle workers at the end.  Target <= 5 % of the mean case
  compute.  The engine's start-up (``engine_start_2_workers_s``: the cluster,
  its workers and their imports of pydrake and the pipelines, paid once per
  study whatever its size) is reported apart, and
  ``overhead_per_case_with_start_s`` counts it in as well.
- ``peak_rss_mb_per_worker``: the largest ``ru_maxrss`` of a worker process
  after its cases [MB].

:func:`benchmark_dynamics` keeps its eight timed closures beside the figures
they produce.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
from exodrake.studies import engine

ID_COST_TARGET = 3.0  # full solve per sample / bare CalcInverseDynamics [-]
BATCH_ID_COST_TARGET = 1.0  # batch Newton-Euler per sample / bare CalcInverseDynamics [-]
SWEEP_COST_TARGET = 1.5  # 100-mass sweep / single solve [-]
SWEEP_MASSES = 100
REPEATS = 5


def _fastest(fn, repeats=REPEATS) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def benchmark_dynamics(*, geometry: str | Path = REFERENCE_GEOMETRY_FILE,
                       samples: int = 360) -> dict:
    """The measurements of ``bench dynamics`` (module docstring) as a dict; times [s]."""
    from exodrake.dynamics import inverse_dynamics as dyn
    from exodrake.machine.anthropometry import (PatientConfig, human_segments,
                                                human_segments_per_kg)

    leg = load_geometry(geometry)
    patient = PatientConfig(75.0, 1.75, "winter2009")
    model = dyn.build_dynamics_model(leg)
    plant = model.machine.plant
    ctx = dyn.mass_context(model, human_segments(patient, leg))
    per_kg = human_segments_per_kg(patient.patient_height_m, patient.anthropometry, leg)
    profile = dyn.CrankProfile(4.0, 0.0)
    motion = profile.at(profile.sample_times(1, samples)[0])
    loop = dyn.solve_loop_motion(model, ctx, motion)  # states for the bare calls

    def full_solve():
        dyn.inverse_dynamics(model, ctx, motion)

    def kinematics_only():
        dyn.solve_loop_motion(model, ctx, motion)

    def forces_given_kinematics():
        dyn.inverse_dynamics(model, ctx, motion, loop=loop)

    masses = np.linspace(30.0, 200.0, SWEEP_MASSES)

    def sweep():
        dyn.mass_sweep(model, per_kg, motion, masses)

    t_id, t_id_cached = _bare_inverse_dynamics_s(plant, ctx, loop, samples)
    t_full = _fastest(full_solve)
    t_kin = _fastest(kinematics_only)
    # Timed on its own, not as t_full - t_kin: a difference of two noisy minima can
    # come out negative on a busy machine.
    t_forces = _fastest(forces_given_kinematics)
    t_sweep = _fastest(sweep)
    t_batch, t_dense = _newton_euler_s(leg, patient, motion)
    peak_rss_mb = engine.peak_rss_mb()
    id_ratio = t_full / samples / t_id
    sweep_ratio = t_sweep / t_full
    batch_ratio = t_batch / samples / t_id
    return {
        "id_cost_ratio": id_ratio,
        "id_cost_target": ID_COST_TARGET,
        "id_cost_target_met": bool(id_ratio <= ID_COST_TARGET),
        "batch_id_cost_ratio": batch_ratio,
        "batch_id_cost_target": BATCH_ID_COST_TARGET,
        "batch_id_cost_target_met": bool(batch_ratio <= BATCH_ID_COST_TARGET),
        "batch_newton_euler_per_sample_s": t_batch / samples,
        "dense_newton_euler_per_sample_s": t_dense / samples,
        "sweep_cost_ratio": sweep_ratio,
        "sweep_cost_target": SWEEP_COST_TARGET,
        "sweep_cost_target_met": bool(sweep_ratio <= SWEEP_COST_TARGET),
        "peak_rss_mb": peak_rss_mb,
        "samples": samples,
        "sweep_masses": SWEEP_MASSES,
        "bare_inverse_dynamics_s": t_id,
        "bare_inverse_dynamics_cached_state_s": t_id_cached,
        "id_cost_ratio_vs_cached_call": t_full / samples / t_id_cached,
        "full_solve_per_sample_s": t_full / samples,
        "loop_kinematics_per_sample_s": t_kin / samples,
        "forces_given_kinematics_per_sample_s": t_forces / samples,
        "id_cost_ratio_given_kinematics": t_forces / samples / t_id,
        "sweep_s": t_sweep,
        "single_solve_s": t_full,
        "geometry_file": str(geometry),
    }


def _bare_inverse_dynamics_s(plant, ctx, loop, samples: int) -> tuple[float, float]:
    """The fastest time [s] of one bare ``CalcInverseDynamics`` per sample: with
    the state set before each call, and with the state left cached."""
    from pydrake.multibody.tree import MultibodyForces

    x = np.concatenate([loop.q, loop.v], axis=1)
    no_forces = MultibodyForces(plant)

    def with_state():
        for i in range(samples):
            plant.SetPositionsAndVelocities(ctx, x[i])
            plant.CalcInverseDynamics(ctx, loop.vdot[i], no_forces)

    def cached():
        for i in range(samples):
            plant.CalcInverseDynamics(ctx, loop.vdot[i], no_forces)

    t_id = _fastest(with_state) / samples
    plant.SetPositionsAndVelocities(ctx, x[0])
    return t_id, _fastest(cached) / samples


def _newton_euler_s(leg, patient, motion) -> tuple[float, float]:
    """The fastest time [s] of the planar Newton-Euler route over ``motion``:
    batched dyad by dyad, and as one dense system per sample."""
    from exodrake.dynamics import newton_euler as ne

    ne_mass = ne.machine_mass_properties(leg, patient)

    def batch():
        ne.dyad_inverse_dynamics(leg, ne_mass, motion.crank_angle_rad,
                                 motion.crank_speed_rad_s, motion.crank_accel_rad_s2)

    def dense():
        ne.planar_inverse_dynamics(leg, ne_mass, motion.crank_angle_rad,
                                   motion.crank_speed_rad_s, motion.crank_accel_rad_s2)

    return _fastest(batch), _fastest(dense)


def format_report(r: dict) -> str:
    def verdict(met):
        return "target met" if met else "TARGET MISSED"

    us = 1e6
    return "\n".join([
        f"exodrake bench dynamics: {r['samples']} crank samples, one plant, fastest of "
        f"{REPEATS} runs",
        f"  bare CalcInverseDynamics: {r['bare_inverse_dynamics_s'] * us:.1f} us per call "
        f"(state set each call; {r['bare_inverse_dynamics_cached_state_s'] * us:.1f} us "
        "with the state cached)",
        f"  full solve: {r['full_solve_per_sample_s'] * us:.1f} us per sample (timed apart: "
        f"loop kinematics {r['loop_kinematics_per_sample_s'] * us:.1f}, torque and forces "
        f"given the kinematics {r['forces_given_kinematics_per_sample_s'] * us:.1f})",
        f"  id_cost_ratio = {r['id_cost_ratio']:.2f} (target <= {r['id_cost_target']:g}): "
        f"{verdict(r['id_cost_target_met'])}; given the kinematics "
        f"{r['id_cost_ratio_given_kinematics']:.2f}; against the cached call "
        f"{r['id_cost_ratio_vs_cached_call']:.2f}",
        f"  batch_id_cost_ratio = {r['batch_id_cost_ratio']:.3f} (target <= "
        f"{r['batch_id_cost_target']:g}): {verdict(r['batch_id_cost_target_met'])} (planar "
        f"Newton-Euler dyad by dyad, torque and every joint force, "
        f"{r['batch_newton_euler_per_sample_s'] * us:.1f} us per sample; the dense "
        f"51 x 51 batched solve {r['dense_newton_euler_per_sample_s'] * us:.1f} us)",
        f"  sweep_cost_ratio = {r['sweep_cost_ratio']:.3f} (target <= "
        f"{r['sweep_cost_target']:g}): {verdict(r['sweep_cost_target_met'])} "
        f"({r['sweep_masses']} masses in {r['sweep_s']:.3f} s, one mass "
        f"{r['single_solve_s']:.3f} s)",
        f"  peak memory (ru_maxrss): {r['peak_rss_mb']:.1f} MB",
    ])


PARALLEL_SPEEDUP_TARGET = 1.7  # 2 workers vs 1 [-]
OVERHEAD_TARGET_FRACTION = 0.05  # overhead per case / mean case compute [-]
BENCH_STUDY = """
name: bench
description: the smoke study's frame-fixed scenario at 8 patient masses
base:
  walk: false
  dynamics_cycles: 1
  dynamics_samples_per_cycle: 36
  patient: {patient_mass_kg: 75.0}
design:
  kind: grid
  parameters:
    - {field: patient.patient_mass_kg, values: [40, 55, 70, 85, 100, 115, 130, 145]}
figures: [fixed.peak_crank_torque_Nm]
"""


def benchmark_study() -> dict:
    import tempfile

    from exodrake.stages.study import run as run_study
    from exodrake.studies.study import load_study

    with tempfile.TemporaryDirectory(prefix="exodrake-bench-study-") as root:
        root = Path(root)
        (root / "bench.yaml").write_text(BENCH_STUDY)
        study = load_study(root / "bench.yaml")
        runs = {}
        for workers in (1, 2):
            cache = root / f"cache-{workers}"
            t0 = time.perf_counter()
            summary = run_study(study, out_dir=root / f"out-{workers}", cache_dir=cache,
                                workers=workers)
            wall = time.perf_counter() - t0
            timings = [json.loads(p.read_text()) for p in sorted(cache.glob("*/timing.json"))]
            engine_start_s = json.loads((root / f"out-{workers}" / "timing.json").read_text()
                                        )["engine_start_s"]
            runs[workers] = {"wall_s": wall, "cases": summary["cases"],
                             "engine_start_s": engine_start_s,
                             "ok": summary["ok"],
                             "case_compute_s": [t["wall_time_s"] for t in timings],
                             "peak_rss_mb": [t["peak_rss_mb"] for t in timings]}
        same = (root / "out-1" / "results.csv").read_bytes() == \
            (root / "out-2" / "results.csv").read_bytes()
    two = runs[2]
    n = two["cases"]
    compute = float(np.sum(two["case_compute_s"]))
    # The engine's start-up (cluster, workers, their imports) is paid once per
    # study, not per case: it is reported apart, and the per-case overhead is
    # what the rest of the wall clock adds to the cases' own compute.
    overhead = ((two["wall_s"] - two["engine_start_s"]) * 2 - compute) / n
    overhead_with_start = (two["wall_s"] * 2 - compute) / n
    mean_case = compute / n
    speedup = runs[1]["wall_s"] / two["wall_s"]
    return {
        "cases": n,
        "wall_1_worker_s": runs[1]["wall_s"],
        "wall_2_workers_s": two["wall_s"],
        "parallel_speedup": speedup,
        "parallel_speedup_target": PARALLEL_SPEEDUP_TARGET,
        "parallel_speedup_target_met": bool(speedup >= PARALLEL_SPEEDUP_TARGET),
        # The machine is shared: a case may run faster in one run than in the
        # other.  In units of each run's own mean case compute time:
        "parallel_speedup_per_case_compute": (runs[1]["wall_s"] / float(np.mean(
            runs[1]["case_compute_s"]))) / (two["wall_s"] / mean_case),
        "mean_case_compute_s": mean_case,
        "mean_case_compute_1_worker_s": float(np.mean(runs[1]["case_compute_s"])),
        "engine_start_2_workers_s": two["engine_start_s"],
        "overhead_per_case_s": overhead,
        "overhead_per_case_with_start_s": overhead_with_start,
        "overhead_with_start_fraction_of_case": overhead_with_start / mean_case,
        "overhead_fraction_of_case": overhead / mean_case,
        "overhead_target_fraction": OVERHEAD_TARGET_FRACTION,
        "overhead_target_met": bool(overhead / mean_case <= OVERHEAD_TARGET_FRACTION),
        "peak_rss_mb_per_worker": float(max(two["peak_rss_mb"])),
        "results_identical_1_vs_2_workers": bool(same),
        "cpu_count": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
    }


def format_study(r: dict) -> str:
    def verdict(met):
        return "met" if met else "MISSED"

    return "\n".join([
        f"exodrake bench study: {r['cases']} frame-fixed cases, LocalCluster of 1 then 2 "
        f"workers, empty cache ({r['cpu_count']} cores, load average "
        f"{r['load_average_1min']:.1f})",
        f"  wall: 1 worker {r['wall_1_worker_s']:.1f} s, 2 workers {r['wall_2_workers_s']:.1f}"
        f" s; results.csv identical: {r['results_identical_1_vs_2_workers']}",
        f"  parallel_speedup = {r['parallel_speedup']:.2f} (target >= "
        f"{r['parallel_speedup_target']:g}): {verdict(r['parallel_speedup_target_met'])}; "
        f"in units of each run's mean case compute (a shared machine: cases took "
        f"{r['mean_case_compute_1_worker_s']:.1f} s alone, {r['mean_case_compute_s']:.1f} s "
        f"in pairs): {r['parallel_speedup_per_case_compute']:.2f}",
        f"  overhead_per_case_s = {r['overhead_per_case_s']:.2f} s = "
        f"{100 * r['overhead_fraction_of_case']:.1f} % of a case's compute "
        f"({r['mean_case_compute_s']:.1f} s; target <= "
        f"{100 * r['overhead_target_fraction']:g} %): {verdict(r['overhead_target_met'])}",
        f"  engine start-up (cluster, workers, their imports; once per study) "
        f"{r['engine_start_2_workers_s']:.1f} s; with it spread over the {r['cases']} cases "
        f"the overhead is {r['overhead_per_case_with_start_s']:.2f} s = "
        f"{100 * r['overhead_with_start_fraction_of_case']:.1f} % of a case",
        f"  peak memory per worker (ru_maxrss): {r['peak_rss_mb_per_worker']:.0f} MB",
    ])
