"""Constraint-consistent inverse dynamics (exodrake.dynamics.inverse_dynamics), each number against
an independent route with an explicit tolerance: power balance against a finite
difference of Drake's energies, the Drake-free planar Newton-Euler solution,
affinity in patient mass and the two-solve sweep, Drake's reaction port on the
tree plant, static weight at a crawl, and a discrete SAP simulation with ball
constraints driven by the computed torque.

Geometries: the reference (analyses/reference_geometry.yaml) when it exists, and
the hand-made test leg of tests/machine/test_kinematics.py always; the simulation test
runs on the reference, or on the hand-made leg with a warning when the reference
is missing.
"""

import dataclasses
import warnings

import numpy as np
import pytest

from exodrake.dynamics import inverse_dynamics as dyn
from exodrake.dynamics import drake_checks as dyn_checks
from exodrake.dynamics import newton_euler as ne
from exodrake.dynamics.motor_sizing import motor_sizing
from exodrake.machine.anthropometry import PatientConfig, human_segments, human_segments_per_kg
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
from tests.helpers import handmade_geometry

POWER_TOL = 1e-6  # |u phi' - dE/dt| / peak |u phi'| [-]
NE_TOL = 1e-9  # relative to each quantity's peak (the requirement was 1e-6) [-]
LINEARITY_TOL = 1e-9  # relative to each quantity's peak (round-off only) [-]
PORT_TOL = 1e-9  # Drake's reaction port against ours, relative to peak [-]
SIM_FORCE_TOL = 1e-2  # simulation against inverse dynamics, relative to peak [-]
WEIGHT_TOL = 1e-6  # frame reactions against weight at a crawl, relative [-]
SAMPLES = 48  # crank samples per revolution in these tests (fast; not a resolution test)

GEOMETRIES = (["reference"] if REFERENCE_GEOMETRY_FILE.is_file() else []) + ["handmade"]
PATIENT = PatientConfig(75.0, 1.75, "winter2009")


def _geometry(name):
    return load_geometry(REFERENCE_GEOMETRY_FILE) if name == "reference" else handmade_geometry()


@pytest.fixture(scope="module", params=GEOMETRIES)
def setup(request):
    leg = _geometry(request.param)
    model = dyn.build_dynamics_model(leg)
    ctx = dyn.mass_context(model, human_segments(PATIENT, leg))
    return leg, model, ctx


@pytest.fixture(scope="module")
def primary():
    """The reference geometry, or (visibly) the hand-made leg when it is missing."""
    if not REFERENCE_GEOMETRY_FILE.is_file():
        warnings.warn(f"{REFERENCE_GEOMETRY_FILE} is missing: simulation test on the "
                      "hand-made leg instead", UserWarning)
        leg = handmade_geometry()
    else:
        leg = load_geometry(REFERENCE_GEOMETRY_FILE)
    model = dyn.build_dynamics_model(leg)
    return leg, model, dyn.mass_context(model, human_segments(PATIENT, leg))


PROFILES = {"constant": dyn.CrankProfile(4.0, 0.0), "startup": dyn.CrankProfile(4.0, 0.6)}


def _motion(profile, cycles=1, samples=SAMPLES):
    return profile.at(profile.sample_times(cycles, samples)[0])


def _peak_rel(a, b):
    peak = np.max(np.abs(b))
    return float(np.max(np.abs(a - b)) / peak)


# ---------------------------------------------------------------------------
def test_crank_profile_is_consistent_and_smooth():
    p = dyn.CrankProfile(4.0, 0.5)
    t = np.linspace(0.0, 1.0, 20001)
    m = p.at(t)
    dt = t[1] - t[0]
    # Angle integrates speed, speed integrates acceleration (trapezoid, O(dt^2)).
    angle = np.concatenate([[0.0], np.cumsum(0.5 * (m.crank_speed_rad_s[1:]
                                                    + m.crank_speed_rad_s[:-1]) * dt)])
    speed = np.concatenate([[0.0], np.cumsum(0.5 * (m.crank_accel_rad_s2[1:]
                                                    + m.crank_accel_rad_s2[:-1]) * dt)])
    assert np.max(np.abs(angle - m.crank_angle_rad)) < 1e-7
    assert np.max(np.abs(speed - m.crank_speed_rad_s)) < 1e-7
    # C2 speed: acceleration and its slope are continuous at 0 and at T (both zero).
    for t_edge in (0.0, 0.5):
        e = p.at([t_edge - 1e-6, t_edge + 1e-6])
        assert np.max(np.abs(e.crank_accel_rad_s2)) < 1e-8
    assert p.at([0.0]).crank_speed_rad_s[0] == 0.0 and p.at([0.7]).crank_speed_rad_s[0] == 4.0
    times, first = p.sample_times(2, 36)
    assert times.size - first == 72 and times[first] >= 0.5 > times[first - 1]


@pytest.mark.parametrize("profile", PROFILES)
def test_power_balance_against_drake_energies(setup, profile):
    _, model, ctx = setup
    result = dyn.inverse_dynamics(model, ctx, _motion(PROFILES[profile]))
    balance = dyn_checks.power_balance(model, ctx, PROFILES[profile], result)
    assert balance.relative_residual <= POWER_TOL, balance.max_residual_W


@pytest.mark.parametrize("route", ["dense", "dyad"])
@pytest.mark.parametrize("profile", PROFILES)
def test_newton_euler_agrees_on_torque_and_every_joint_force(setup, profile, route):
    """Both Newton-Euler solves (the dense 51 x 51 one and the batch dyad-by-dyad
    one of the synthesis) against Drake, to 1e-9 of each quantity's peak."""
    leg, model, ctx = setup
    motion = _motion(PROFILES[profile])
    result = dyn.inverse_dynamics(model, ctx, motion)
    solve = ne.planar_inverse_dynamics if route == "dense" else ne.dyad_inverse_dynamics
    ref = solve(leg, ne.machine_mass_properties(leg, PATIENT), motion.crank_angle_rad,
                motion.crank_speed_rad_s, motion.crank_accel_rad_s2)
    assert _peak_rel(result.crank_torque_Nm, ref.crank_torque_Nm) <= NE_TOL
    assert set(ref.joint_force_W_N) == set(dyn.JOINT_NAMES)
    for name in dyn.JOINT_NAMES:
        err = _peak_rel(result.joint_force_W_N[name], ref.joint_force_W_N[name])
        assert err <= NE_TOL, f"{name}: {err:.2e}"


def test_link_frame_components_are_the_world_force_rotated(setup):
    _, model, ctx = setup
    result = dyn.inverse_dynamics(model, ctx, _motion(PROFILES["constant"], samples=36))
    loop = dyn.solve_loop_motion(model, ctx, result.motion)
    plant = model.machine.plant
    for i in (0, 17):
        plant.SetPositions(ctx, loop.q[i])
        for name, _, distal, _ in dyn.JOINTS:
            R_WL = model.machine.body(distal).body_frame().CalcPoseInWorld(ctx).rotation()
            F_W = np.array([result.joint_force_W_N[name][i, 0], 0.0,
                            result.joint_force_W_N[name][i, 1]])
            F_L = R_WL.inverse().multiply(F_W)
            np.testing.assert_allclose(F_L[[0, 2]], result.joint_force_L_N[name][i],
                                       rtol=0, atol=1e-9 * max(1.0, np.linalg.norm(F_W)))


def test_frame_carries_the_weight_at_a_crawl(setup):
    """Sign convention: at a crawl the frame's joints push the machine up with its
    whole weight (force on the distal body, +z up)."""
    leg, model, ctx = setup
    motion = dyn.CrankProfile(1e-4, 0.0).at(np.linspace(0.0, 6e4, 7))
    result = dyn.inverse_dynamics(model, ctx, motion)
    weight = 9.81 * sum(mp.mass_kg for mp in ne.machine_mass_properties(leg, PATIENT).values())
    frame_joints = [j[0] for j in dyn.JOINTS if j[1] == "frame"]
    Fz = sum(result.joint_force_W_N[j][:, 1] for j in frame_joints)
    Fx = sum(result.joint_force_W_N[j][:, 0] for j in frame_joints)
    assert np.max(np.abs(Fz - weight)) <= WEIGHT_TOL * weight
    assert np.max(np.abs(Fx)) <= WEIGHT_TOL * weight


def test_affine_in_patient_mass_and_the_two_solve_sweep(setup):
    leg, model, _ = setup
    motion = _motion(PROFILES["startup"], samples=36)
    masses = (30.0, 90.0, 200.0)
    direct = [dyn.inverse_dynamics(model, dyn.mass_context(model, human_segments(
        dataclasses.replace(PATIENT, patient_mass_kg=m), leg)), motion) for m in masses]
    # Affine: the middle solve lies on the line through the two ends.
    line = dyn.combine_affine(direct[0], direct[2], (masses[1] - masses[0]) / (masses[2] - masses[0]))
    d = dyn.max_relative_difference(line, direct[1])
    assert d["crank_torque"] <= LINEARITY_TOL and d["joints"] <= LINEARITY_TOL, d
    assert _peak_rel(line.lambda_W_N, direct[1].lambda_W_N) <= LINEARITY_TOL
    # The two-solve sweep equals each direct solve.
    per_kg = human_segments_per_kg(PATIENT.patient_height_m, PATIENT.anthropometry, leg)
    swept = dyn.mass_sweep(model, per_kg, motion, masses)
    for m, s, r in zip(masses, swept, direct):
        d = dyn.max_relative_difference(s, r)
        assert d["crank_torque"] <= LINEARITY_TOL and d["joints"] <= LINEARITY_TOL, (m, d)
        assert _peak_rel(s.kinetic_energy_J, r.kinetic_energy_J) <= LINEARITY_TOL


def test_drake_reaction_port_agrees_and_forward_dynamics_reproduces_vdot(setup):
    _, model, ctx = setup
    motion = _motion(PROFILES["startup"], samples=36)
    loop = dyn.solve_loop_motion(model, ctx, motion)
    result = dyn.inverse_dynamics(model, ctx, motion, loop)
    check = dyn_checks.reaction_port_check(model, ctx, loop, result)
    assert check.forward_dynamics_residual <= PORT_TOL
    assert check.max_relative_difference <= PORT_TOL, check.worst_joint
    assert result.solve_residual_rel <= 1e-12 and result.max_loop_gap_m <= 1e-12


def test_forward_simulation_reproduces_motion_and_joint_forces(primary):
    """SAP with ball constraints, the computed torque fed forward, light PD on the
    crank (a short run: the errors are a lag of O(dt), they do not grow)."""
    _, model, ctx = primary
    check = dyn_checks.simulate_feedforward(model, ctx, PROFILES["constant"], 0.4)
    assert check.max_joint_force_error_rel <= SIM_FORCE_TOL, check
    assert check.max_crank_angle_error_rad <= 1e-2
    assert check.max_crank_speed_error_rel <= 2e-2
    assert check.max_pd_torque_rel <= 0.1  # the feedback stays light
    assert check.max_loop_gap_m <= 1e-5


def test_motor_sizing_through_a_gear():
    leg = handmade_geometry()
    model = dyn.build_dynamics_model(leg)
    ctx = dyn.mass_context(model, human_segments(PATIENT, leg))
    profile = dyn.CrankProfile(4.0, 0.0)
    times, first = profile.sample_times(2, 36)
    result = dyn.inverse_dynamics(model, ctx, profile.at(times))
    shaft = motor_sizing(result, first, 2)
    geared = motor_sizing(result, first, 2, gear_ratio=20.0, efficiency=0.8)
    # Frictionless at constant speed: the net work per revolution vanishes.
    assert abs(shaft.work_per_cycle_J) <= 1e-9 * shaft.positive_work_per_cycle_J
    assert shaft.peak_motor_torque_Nm == shaft.peak_shaft_torque_Nm
    assert geared.peak_motor_speed_rad_s == pytest.approx(80.0)
    assert geared.positive_work_per_cycle_motor_J == pytest.approx(
        shaft.positive_work_per_cycle_J / 0.8, rel=1e-12)
    assert shaft.peak_shaft_torque_Nm / (20 * 0.8) >= geared.peak_motor_torque_Nm \
        >= shaft.peak_shaft_torque_Nm * 0.8 / 20
    assert shaft.rms_shaft_torque_Nm == pytest.approx(
        np.sqrt(np.mean(result.crank_torque_Nm ** 2)), rel=1e-12)
