"""``exodrake dynamics``: crank torque and every joint's force for a patient, frame
fixed, by constraint-consistent inverse dynamics in Drake, each number checked by
an independent route.

    exodrake dynamics --patient-mass KG [--patient-height M] [--crank-speed RAD_S]
        [--startup-s S] [--anthropometry winter2009|deleva1996-male|deleva1996-female]
        [--cycles N] [--samples-per-cycle N] [--gear-ratio R] [--efficiency E]
        [--geometry FILE] --out DIR

Writes into DIR (atomically: on any error nothing is left behind)

- ``dynamics.csv``: a row per sample, evenly spaced in time (step period /
  samples-per-cycle) over the start-up and then ``--cycles`` revolutions:
  ``time_s``, ``crank_angle_rad``, ``crank_speed_rad_s``, ``crank_accel_rad_s2``,
  ``crank_torque_Nm``, ``crank_power_W``, ``kinetic_energy_J``,
  ``potential_energy_J``, and for every joint ``<joint>_Fx_N``, ``<joint>_Fz_N``
  (world axes: x forward, z up), ``<joint>_F_N`` (magnitude) and ``<joint>_Fu_N``,
  ``<joint>_Fv_N`` (the distal link's frame: u along its base line, v 90 deg
  counter-clockwise).  Every force is ON the distal body FROM the proximal one
  (:mod:`exodrake.dynamics.inverse_dynamics`); the torque acts on the shaft, counter-clockwise
  positive.
- ``summary.json``: each peak with the crank angle and time where it occurs, the
  motor sizing, every check with its residual, tolerance and pass/fail, the patient
  model (segment masses, fit warnings), provenance and versions.
- ``torque_power.svg``, ``hip_forces.svg``, ``knee_forces.svg`` (the paper's
  Figs. 9-10 analogues, both legs).
- ``scenario.yaml`` (the resolved scenario), ``patient.yaml``, ``geometry.yaml``.

Checks (each in summary.json ``checks``): loop closure; the 17 x 17 solve; power
balance against a finite difference of Drake's energies; the planar Newton-Euler
route of :mod:`exodrake.dynamics.newton_euler` (no Drake) for the torque and every joint
force; mass linearity (affine in mass, and the two-solve sweep against the direct
solve); Drake's own reaction-forces port on the tree plant (and its forward
dynamics); a discrete SAP simulation with ball constraints driven by the computed
torque (light PD on the crank), over the start-up and at most
:data:`SIMULATION_MAX_CYCLES` revolutions.

:func:`run` is the stage's one recipe (resolve the patient, solve, run each of
the five independent checks, write), one block per check with its tolerance
beside it.
"""

import dataclasses
import logging
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from exodrake.dynamics import inverse_dynamics as dyn
from exodrake.dynamics import drake_checks as dyn_checks
from exodrake.dynamics import newton_euler
from exodrake.dynamics.motor_sizing import MotorSizing, motor_sizing
from exodrake.machine.anthropometry import (DEFAULT_ANTHROPOMETRY, PatientConfig,
                                            anthropometric_table, fit_warnings, human_segments,
                                            human_segments_per_kg, validate_patient)
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, geometry_to_yaml, load_geometry
from exodrake.machine.topology import sole_body
from exodrake.provenance import distribution_version, file_sha256
from exodrake.outputs import UsageError, atomic_output_dir, save_figure, write_csv, \
    write_json
from exodrake.reporting.plots import crank_torque_power_figure, joint_force_figure
from exodrake.ranges import RANGES

logger = logging.getLogger(__name__)


def _ends(key: str) -> tuple:
    return RANGES[key].lo, RANGES[key].hi


CYCLES_RANGE = _ends("dynamics_cycles")  # --cycles [-]
SAMPLES_PER_CYCLE_RANGE = _ends("dynamics_samples_per_cycle")  # --samples-per-cycle [-]
STARTUP_RANGE_S = _ends("dynamics_startup_s")  # --startup-s [s]
GEAR_RATIO_RANGE = _ends("gear_ratio")  # --gear-ratio [-]
EFFICIENCY_RANGE = _ends("transmission_efficiency")  # --efficiency, open at 0 [-]
#: Revolutions simulated after the start-up [-].  One: the driven motion is
#: periodic and one revolution passes through every configuration; measured on
#: the reference geometry at 75 kg (analyses/dynamics_simulation_window.py), a
#: second revolution's worst joint-force error, crank angle, speed and PD share
#: are the first's to within 0.7 % of each (4.0e-3 of the peak against the 1e-2
#: tolerance), at twice the cost.
SIMULATION_MAX_CYCLES = 1
LINEARITY_MASSES_KG = (30.0, 200.0)  # ends of the affine check [kg]

#: Tolerances of the checks (the specification's where it gives one).
TOLERANCES = {
    "loop_closure_gap_m": 1e-10,  # [m]
    "linear_solve_residual": 1e-10,  # relative to max |rhs| [-]
    "power_balance": 1e-6,  # relative to peak |power| [-]
    "newton_euler_torque": 1e-6,  # relative to peak |u| [-]
    "newton_euler_joint_forces": 1e-6,  # worst joint, relative to its peak [-]
    "mass_affine": 1e-9,  # relative to peak, per quantity [-]
    "mass_sweep_vs_direct": 1e-9,  # relative to peak, per quantity [-]
    "reaction_port_forward_dynamics": 1e-9,  # relative to max |vdot| [-]
    "reaction_port_joint_forces": 1e-9,  # worst joint, relative to its peak [-]
    "simulation_joint_forces": 1e-2,  # worst joint, relative to its peak [-]
    "simulation_crank_angle_rad": 1e-2,  # [rad]
    "simulation_crank_speed": 2e-2,  # relative to the steady speed [-]
    "simulation_pd_torque": 0.1,  # PD share of peak |u|: "light" feedback [-]
}


@dataclasses.dataclass
class DynamicsScenario:
    """Everything ``exodrake dynamics`` was asked to do (saved as scenario.yaml)."""

    patient: PatientConfig = dataclasses.field(default_factory=PatientConfig)
    crank_speed_rad_s: float = 4.0  # steady crank speed [rad/s]
    startup_s: float = 0.0  # smooth start-up from rest; 0: constant speed from t = 0 [s]
    cycles: int = 2  # revolutions at speed after the start-up [-]
    samples_per_cycle: int = 360  # samples per revolution at speed [-]
    gear_ratio: float = 1.0  # motor speed / crank speed [-]
    efficiency: float = 1.0  # transmission efficiency [-]
    geometry_file: str = str(REFERENCE_GEOMETRY_FILE)
    # SAP time step as the crank rotation per step: the simulation's lag behind the
    # prescribed crank is about one step, so its force error scales with omega dt.
    # Measured on the reference geometry, 75 kg, 8 rad/s: worst joint error 1.15 %
    # of peak at 1e-3 rad per step, 0.58 % at 5e-4 rad (first order in dt), against
    # the 1 % tolerance; 5e-4 rad is dt = 1.25e-4 s at 4 rad/s.
    simulation_crank_step_rad: float = 5e-4  # [rad]
    simulation_kp_Nm_rad: float = dyn_checks.SIMULATION_PD_GAINS[0]  # crank PD [N m/rad]
    simulation_kd_Nm_s_rad: float = dyn_checks.SIMULATION_PD_GAINS[1]  # crank PD [N m s/rad]


@dataclasses.dataclass
class DynamicsRunResult:
    """What :func:`run` computed (also written to ``out_dir``)."""

    scenario: DynamicsScenario
    """The resolved scenario."""
    result: dyn.InverseDynamicsResult
    """The direct solve for the patient: torque [N m], every joint force [N] in W and
    in the distal link frame, energies [J], along ``result.motion``."""
    sizing: MotorSizing
    """Motor sizing (peaks over the run; RMS, means, work over the steady cycles)."""
    checks: dict
    """check name -> {"residual", "tolerance", "passed", "detail"}."""
    summary: dict
    """Exactly what summary.json holds."""
    out_dir: Path
    """The folder written."""

    @property
    def all_passed(self) -> bool:
        return all(c["passed"] for c in self.checks.values())


def stderr_progress(message: str) -> None:
    """The command's progress: through logging (the command line shows the
    ``exodrake`` loggers' INFO lines on stderr, exodrake.reporting.progress)."""
    logger.info("exodrake dynamics: %s", message)


def _check_range(option, value, lo, hi, unit="", lo_open=False):
    ok = isinstance(value, (int, float)) and math.isfinite(value) and (
        value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        b = "(" if lo_open else "["
        raise UsageError(f"{option} = {value!r}: allowed is a number in {b}{lo:g}, {hi:g}]"
                         + (f" {unit}" if unit else ""))


def validate_scenario(sc: DynamicsScenario) -> DynamicsScenario:
    """Check every field; :class:`UsageError` names the option, value and range."""
    validate_patient(sc.patient)
    RANGES["crank_speed_rad_s"].check("--crank-speed", sc.crank_speed_rad_s)
    _check_range("--startup-s", sc.startup_s, *STARTUP_RANGE_S, "s")
    for option, value, (lo, hi) in (("--cycles", sc.cycles, CYCLES_RANGE),
                                    ("--samples-per-cycle", sc.samples_per_cycle,
                                     SAMPLES_PER_CYCLE_RANGE)):
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise UsageError(f"{option} = {value!r}: allowed is a whole number in [{lo}, {hi}]")
    _check_range("--gear-ratio", sc.gear_ratio, *GEAR_RATIO_RANGE)
    _check_range("--efficiency", sc.efficiency, *EFFICIENCY_RANGE, lo_open=True)
    _check_range("simulation_crank_step_rad", sc.simulation_crank_step_rad, 0.0, 1e-2, "rad",
                 lo_open=True)
    return sc


def _check(residual, tolerance, detail):
    residual = float(residual)
    return {"residual": residual, "tolerance": float(tolerance),
            "passed": bool(math.isfinite(residual) and residual <= tolerance),
            "detail": detail}


def _max_rel(a: dyn.InverseDynamicsResult, b: dyn.InverseDynamicsResult) -> float:
    d = dyn.max_relative_difference(a, b)
    lam_peak = float(np.max(np.abs(b.lambda_W_N)))
    lam = float(np.max(np.abs(a.lambda_W_N - b.lambda_W_N))) / lam_peak
    return max(d["crank_torque"], d["joints"], lam)


def run(*, patient_mass_kg: float = math.nan, patient_height_m: float = 1.75,
        anthropometry: str = DEFAULT_ANTHROPOMETRY, patient: PatientConfig | None = None,
        crank_speed_rad_s: float = 4.0,
        startup_s: float = 0.0, cycles: int = 2, samples_per_cycle: int = 360,
        gear_ratio: float = 1.0, efficiency: float = 1.0,
        geometry: str | Path = REFERENCE_GEOMETRY_FILE, out_dir: str | Path,
        progress=None, tolerance=None, scenario=None) -> DynamicsRunResult:
    """Inverse dynamics of the machine worn by the patient, checked, written to
    ``out_dir`` (module docstring).  Stage messages are logged (``logging``, logger
    ``exodrake.stages.dynamics``, INFO) and passed to ``progress(message)`` if
    given (the command line prints them on stderr).  The patient is ``patient`` if given,
    else (patient_mass_kg, patient_height_m, anthropometry).  Returns a
    :class:`DynamicsRunResult` (``.summary`` is summary.json's content).
    Raises :class:`~exodrake.outputs.UsageError` (nothing written) on bad input.
    ``tolerance``: a manufacturing deviation applied to the geometry file
    (:class:`exodrake.scenario.GeometryTolerance`); ``scenario``: the resolved
    :class:`exodrake.scenario.Scenario` of ``exodrake dynamics``, written as
    scenario.yaml (None: the run's own settings are written there)."""
    def say(message):
        logger.debug("%s", message)
        if progress is not None:
            progress(message)

    clock = time.perf_counter()
    if patient is None:
        patient = PatientConfig(patient_mass_kg, patient_height_m, anthropometry)
    stage_scenario = scenario
    scenario = validate_scenario(DynamicsScenario(
        patient=dataclasses.replace(patient),
        crank_speed_rad_s=crank_speed_rad_s, startup_s=startup_s, cycles=cycles,
        samples_per_cycle=samples_per_cycle, gear_ratio=gear_ratio, efficiency=efficiency,
        geometry_file=str(geometry)))
    geometry_file = Path(geometry)
    from exodrake.scenario import as_built_geometry

    leg, as_built = as_built_geometry(load_geometry(geometry_file), tolerance)
    patient = scenario.patient

    # One tree plant; the patient, the exoskeleton alone and the 1 kg patient are
    # three contexts of it.
    model = dyn.build_dynamics_model(leg)
    segments = human_segments(patient, leg)
    per_kg = human_segments_per_kg(patient.patient_height_m, patient.anthropometry, leg)
    ctx_patient = dyn.mass_context(model, segments)

    # The prescribed motion and the direct solve.
    profile = dyn.CrankProfile(scenario.crank_speed_rad_s, scenario.startup_s)
    times, steady_start = profile.sample_times(scenario.cycles, scenario.samples_per_cycle)
    motion = profile.at(times)
    say(f"inverse dynamics at {times.size} samples over {times[-1]:.2f} s")
    loop = dyn.solve_loop_motion(model, ctx_patient, motion)
    result = dyn.inverse_dynamics(model, ctx_patient, motion, loop)
    sizing = motor_sizing(result, steady_start, scenario.cycles, scenario.gear_ratio,
                          scenario.efficiency)

    checks = {
        "loop_closure_gap_m": _check(
            result.max_loop_gap_m, TOLERANCES["loop_closure_gap_m"],
            "largest |p_WP - p_WQ| of the 8 cuts after the Drake loop solve [m]"),
        "linear_solve_residual": _check(
            result.solve_residual_rel, TOLERANCES["linear_solve_residual"],
            "max |[B Jc^T][u; lambda] - (M vdot + C - tau_g)| / max |rhs| [-]"),
    }
    # The independent routes: energy, Newton-Euler, mass linearity, Drake's port
    # and a forward simulation.
    checks.update(_energy_and_newton_euler_checks(model, ctx_patient, profile, result, leg,
                                                  patient, motion, say))
    checks.update(_mass_checks(model, leg, patient, per_kg, motion, loop, result, say))
    checks.update(_drake_checks(model, ctx_patient, loop, result, scenario, profile, times,
                                say))

    summary = _summary(scenario, leg, geometry_file, result, sizing, checks, segments,
                       fit_warnings(patient, leg), steady_start, profile)
    say("writing outputs")
    _write_outputs(out_dir, result, summary, stage_scenario, scenario, patient, leg,
                   geometry_file, as_built)
    say(f"done in {time.perf_counter() - clock:.1f} s")
    return DynamicsRunResult(scenario, result, sizing, checks, summary, Path(out_dir))


def _energy_and_newton_euler_checks(model, ctx_patient, profile, result, leg, patient,
                                    motion, say) -> dict:
    """The power balance (u phi' against Drake's energies) and the independent
    planar Newton-Euler route (closed-form kinematics, no Drake)."""
    out = {}
    # Power balance: u phi' against a finite difference of Drake's energies.
    say("power balance (6th-order central difference of Drake's KE + PE)")
    pb = dyn_checks.power_balance(model, ctx_patient, profile, result)
    out["power_balance"] = _check(
        pb.relative_residual, TOLERANCES["power_balance"],
        f"max |u phi' - d/dt(KE + PE)| = {pb.max_residual_W:.3e} W over peak |u phi'| = "
        f"{pb.peak_power_W:.4g} W; derivative of Drake's CalcKineticEnergy + "
        f"CalcPotentialEnergy by a 6th-order central difference, h = {pb.step_s:.3g} s")

    # The independent planar Newton-Euler route (closed-form kinematics, no Drake).
    say("planar Newton-Euler check (exodrake.dynamics.newton_euler, no Drake)")
    ne = newton_euler.planar_inverse_dynamics(
        leg, newton_euler.machine_mass_properties(leg, patient), motion.crank_angle_rad,
        motion.crank_speed_rad_s, motion.crank_accel_rad_s2)
    ne_as_result = dataclasses.replace(result, crank_torque_Nm=ne.crank_torque_Nm,
                                       joint_force_W_N=ne.joint_force_W_N)
    ne_diff = dyn.max_relative_difference(result, ne_as_result)
    if result.ankle_torque_Nm:
        worst = max(float(np.max(np.abs(result.ankle_torque_Nm[leg] - ne.ankle_torque_Nm[leg])))
                    for leg in result.ankle_torque_Nm)
        peak = max(float(np.max(np.abs(t))) for t in ne.ankle_torque_Nm.values())
        out["newton_euler_ankle_torque"] = _check(
            worst / peak, TOLERANCES["newton_euler_torque"],
            f"max |tau_Drake - tau_NE| / peak |tau_NE| = {worst:.3e} / {peak:.4g} N m of the "
            "sprung ankles' holding torque (the sole's own Newton-Euler balance)")
    out["newton_euler_torque"] = _check(
        ne_diff["crank_torque"], TOLERANCES["newton_euler_torque"],
        "max |u_Drake - u_NE| / peak |u_NE|; NE: exodrake.dynamics.newton_euler (closed-form "
        "kinematics, 51 x 51 planar system per sample)")
    out["newton_euler_joint_forces"] = _check(
        ne_diff["joints"], TOLERANCES["newton_euler_joint_forces"],
        f"worst joint ({ne_diff['worst_joint']}) of max |F_Drake - F_NE| / peak |F_NE|, "
        f"all {len(ne.joint_force_W_N)} joints, world x and z")
    return out


def _mass_checks(model, leg, patient, per_kg, motion, loop, result, say) -> dict:
    """Mass linearity: the direct solve against the straight line through two
    others, and against the two-solve sweep."""
    out = {}
    # Mass linearity: affine in mass (direct solves), and the two-solve sweep.
    say("mass linearity (direct solves at 30 and 200 kg, and the two-solve sweep)")
    ends = [dyn.inverse_dynamics(model, dyn.mass_context(
        model, human_segments(dataclasses.replace(patient, patient_mass_kg=m), leg)),
        motion, loop) for m in LINEARITY_MASSES_KG]
    m0, m1 = LINEARITY_MASSES_KG
    w = (patient.patient_mass_kg - m0) / (m1 - m0)
    interpolated = dyn.combine_affine(ends[0], ends[1], w)
    out["mass_affine"] = _check(
        _max_rel(interpolated, result), TOLERANCES["mass_affine"],
        f"direct solve at {patient.patient_mass_kg:g} kg against the straight line through "
        f"direct solves at {m0:g} and {m1:g} kg; worst of torque, lambda, every joint force")
    (swept,) = dyn.mass_sweep(model, per_kg, motion, [patient.patient_mass_kg])
    out["mass_sweep_vs_direct"] = _check(
        _max_rel(swept, result), TOLERANCES["mass_sweep_vs_direct"],
        "r_exo + m (r_1kg - r_exo) against the direct solve; worst of torque, lambda, "
        "every joint force")
    return out


def _drake_checks(model, ctx_patient, loop, result, scenario, profile, times, say) -> dict:
    """Drake's reaction-forces port on the tree plant, and the forward
    simulation with the torque fed forward."""
    out = {}
    # Drake's own reaction-forces port on the tree plant.
    say("Drake reaction-forces port on the tree plant")
    port = dyn_checks.reaction_port_check(model, ctx_patient, loop, result)
    out["reaction_port_forward_dynamics"] = _check(
        port.forward_dynamics_residual, TOLERANCES["reaction_port_forward_dynamics"],
        "tree plant with u as actuation and the loop forces as applied spatial forces: "
        "max |vdot_forward_dynamics - vdot| / max |vdot|")
    out["reaction_port_joint_forces"] = _check(
        port.max_relative_difference, TOLERANCES["reaction_port_joint_forces"],
        f"worst tree joint ({port.worst_joint}) of max |F_port - F| / peak |F|")

    # Forward simulation: discrete SAP, ball constraints, the torque fed forward.
    sim_s = scenario.startup_s + SIMULATION_MAX_CYCLES * profile.period_s
    sim_s = min(sim_s, float(times[-1]) + profile.period_s / scenario.samples_per_cycle)
    sim_dt = min(1e-3, scenario.simulation_crank_step_rad / scenario.crank_speed_rad_s)
    say(f"forward simulation (SAP, ball constraints, dt = {sim_dt:.3g} s) over {sim_s:.2f} s")
    sim = dyn_checks.simulate_feedforward(
        model, ctx_patient, profile, sim_s, time_step_s=sim_dt,
        pd_gains=(scenario.simulation_kp_Nm_rad, scenario.simulation_kd_Nm_s_rad),
        on_progress=lambda t: say(f"  simulated {t:.1f} of {sim_s:.2f} s"))
    sim_where = (f"SAP, dt = {sim.time_step_s:g} s, {sim.duration_s:.3f} s simulated, "
                 f"PD kp = {sim.pd_gains[0]:g} N m/rad, kd = {sim.pd_gains[1]:g} N m s/rad")
    out["simulation_joint_forces"] = _check(
        sim.max_joint_force_error_rel, TOLERANCES["simulation_joint_forces"],
        f"worst tree joint ({sim.worst_joint}) of max |F_port - F| / peak |F| after "
        f"t = {sim.compare_after_s:g} s, distal link frame; {sim_where}")
    out["simulation_crank_angle_rad"] = _check(
        sim.max_crank_angle_error_rad, TOLERANCES["simulation_crank_angle_rad"],
        f"max |phi_sim - phi| [rad]; {sim_where}")
    out["simulation_crank_speed"] = _check(
        sim.max_crank_speed_error_rel, TOLERANCES["simulation_crank_speed"],
        "max |phi'_sim - phi'| / steady speed; largest ball-constraint gap "
        f"{sim.max_loop_gap_m:.2e} m")
    out["simulation_pd_torque"] = _check(
        sim.max_pd_torque_rel, TOLERANCES["simulation_pd_torque"],
        "max |kp e + kd e'| / peak |u|: the feedback is light beside the feedforward torque")
    return out


def _write_outputs(out_dir, result, summary, stage_scenario, scenario, patient, leg,
                   geometry_file, as_built) -> None:
    """Every output file, all or none (a temporary folder renamed into place)."""
    with atomic_output_dir(out_dir) as tmp:
        write_csv(tmp / "dynamics.csv", dynamics_table(result))
        write_json(tmp / "summary.json", summary)
        save_figure(crank_torque_power_figure(result), tmp / "torque_power.svg")
        save_figure(joint_force_figure(result, "hip"), tmp / "hip_forces.svg")
        save_figure(joint_force_figure(result, "knee"), tmp / "knee_forces.svg")
        if stage_scenario is not None:
            from exodrake.scenario import dump_scenario

            (tmp / "scenario.yaml").write_text(dump_scenario(stage_scenario, "dynamics"),
                                               encoding="utf-8")
        else:
            _write_yaml(tmp / "scenario.yaml", scenario,
                        "Scenario of `exodrake dynamics`, resolved.")
        _write_yaml(tmp / "patient.yaml", patient, "Patient of `exodrake dynamics`, resolved.")
        (tmp / "geometry.yaml").write_text(geometry_to_yaml(
            leg, f"Geometry used by `exodrake dynamics`, resolved from {geometry_file}\n"
                 f"(sha256 {summary['provenance']['geometry_sha256']}){as_built}."))


def _write_yaml(path: Path, obj, header: str) -> None:
    from pydrake.common.yaml import yaml_dump_typed

    path.write_text(f"# {header}\n" + yaml_dump_typed(obj))


def dynamics_table(result: dyn.InverseDynamicsResult) -> pd.DataFrame:
    """One row per sample; columns named with their unit (module docstring)."""
    m = result.motion
    columns = {
        "time_s": m.time_s, "crank_angle_rad": m.crank_angle_rad,
        "crank_speed_rad_s": m.crank_speed_rad_s, "crank_accel_rad_s2": m.crank_accel_rad_s2,
        "crank_torque_Nm": result.crank_torque_Nm, "crank_power_W": result.crank_power_W,
        "kinetic_energy_J": result.kinetic_energy_J,
        "potential_energy_J": result.potential_energy_J,
    }
    for name in result.joint_force_W_N:  # JOINT_NAMES, and a sprung ankle's after each knee
        F_W, F_L = result.joint_force_W_N[name], result.joint_force_L_N[name]
        columns[f"{name}_Fx_N"] = F_W[:, 0]
        columns[f"{name}_Fz_N"] = F_W[:, 1]
        columns[f"{name}_F_N"] = np.hypot(F_W[:, 0], F_W[:, 1])
        columns[f"{name}_Fu_N"] = F_L[:, 0]
        columns[f"{name}_Fv_N"] = F_L[:, 1]
    for leg, tau in result.ankle_torque_Nm.items():
        columns[f"{leg}_ankle_torque_Nm"] = tau
    return pd.DataFrame(columns)


def _peak(values: np.ndarray, motion: dyn.CrankMotion) -> dict:
    i = int(np.argmax(np.abs(values)))
    return {"value": float(values[i]), "abs_value": float(abs(values[i])),
            "crank_angle_rad": float(motion.crank_angle_rad[i]),
            "crank_angle_deg_mod_360": float(np.degrees(motion.crank_angle_rad[i]) % 360.0),
            "time_s": float(motion.time_s[i])}


SIGN_CONVENTION = (
    "Every joint force is the force ON the distal body FROM the proximal body, at the "
    "joint point [N]: Fx, Fz in world axes (x forward, z up, origin at the crank pivot A); "
    "Fu, Fv in the distal body's link frame (u along its base line, v 90 deg "
    "counter-clockwise in the x-z plane). Distal/proximal pairs: exodrake.dynamics.inverse_dynamics.JOINTS. "
    "The crank torque acts on the shaft from the frame, positive counter-clockwise in x-z "
    "(about -y), the sense of a positive crank angle; the right crank is at phi + pi.")


def _summary(scenario, leg, geometry_file, result, sizing, checks, segments, warnings,
             steady_start, profile) -> dict:
    table = anthropometric_table(scenario.patient.anthropometry)
    motion = result.motion
    return {
        "scenario": dataclasses.asdict(scenario),
        "sign_convention": SIGN_CONVENTION,
        "motion": {
            "kind": "start-up then constant speed" if scenario.startup_s > 0 else
                    "constant speed from t = 0",
            "startup_law": "speed = omega_0 * smootherstep(t / startup_s), "
                           "smootherstep(x) = 10x^3 - 15x^4 + 6x^5 (C2 speed)",
            "samples": int(motion.time_s.size),
            "steady_first_sample": int(steady_start),
            "time_step_s": float(motion.time_s[1] - motion.time_s[0]),
            "duration_s": float(motion.time_s[-1]),
            "period_s": profile.period_s,
        },
        "peaks": {
            "crank_torque_Nm": _peak(result.crank_torque_Nm, motion),
            "crank_power_W": _peak(result.crank_power_W, motion),
            "joint_force_N": {name: _peak(np.hypot(*result.joint_force_W_N[name].T), motion)
                              for name in result.joint_force_W_N},
            # A sprung ankle held at its neutral angle: the torque its spring must give.
            **({"ankle_torque_Nm": {leg: _peak(tau, motion)
                                    for leg, tau in result.ankle_torque_Nm.items()}}
               if result.ankle_torque_Nm else {}),
        },
        "motor_sizing": dataclasses.asdict(sizing),
        "checks": checks,
        "all_checks_passed": all(c["passed"] for c in checks.values()),
        "patient_model": {
            "patient_mass_kg": scenario.patient.patient_mass_kg,
            "patient_height_m": scenario.patient.patient_height_m,
            "anthropometry": scenario.patient.anthropometry,
            "citation": table.citation,
            "note": table.note,
            "segments_per_leg": {
                name: {"mass_kg": s.mass_kg, "p_BoBcm_B_m": s.p_BoBcm_B,
                       "I_yy_about_com_kg_m2": s.I_planar_kg_m2,
                       "body": {"thigh": "thigh_FGL", "shank": "shank_LKM",
                                "foot": "sole frame S on " + sole_body(leg.ankle.kind)}[name]}
                for name, s in segments.items()},
            "human_mass_both_legs_kg": 2.0 * sum(s.mass_kg for s in segments.values()),
            "fit_warnings": warnings,
        },
        "exoskeleton_moving_mass_kg": sum(
            mp.mass_kg for mp in newton_euler.machine_mass_properties(leg).values()),
        "provenance": {
            "geometry_file": str(geometry_file),
            "geometry_sha256": file_sha256(geometry_file),
            "exodrake_version": distribution_version("exodrake", "0+unknown"),
            "drake_version": distribution_version("drake"),
            "numpy_version": np.__version__,
            "python_version": ".".join(map(str, sys.version_info[:3])),
        },
    }
