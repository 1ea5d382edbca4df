"""Frame-fixed inverse dynamics of a sprung ankle held at its neutral angle: the
machine is then the rigid one, and the ankle's torque (what the spring must
give) is the same by Drake, by the planar Newton-Euler system, dyad by dyad,
and, at rest, by the sole's statics."""

import dataclasses

import numpy as np
import pytest

from exodrake.dynamics import inverse_dynamics as idm
from exodrake.dynamics import newton_euler as ne
from exodrake.machine.anthropometry import PatientConfig, human_segments
from exodrake.machine.geometry import Ankle
from exodrake.machine.mass_properties import ankle_point_in_sole
from tests.helpers import sprung_geometry

PATIENT = PatientConfig(75.0, 1.75)
SAME_MACHINE_REL = 1e-9  # held ankle vs rigid ankle: crank torque and pin forces [-]
ROUTES_ABS_NM = 1e-12  # the ankle torque by two routes, about 0.2 N m at 75 kg [N m]
STATICS_REL = 1e-5  # at 1e-3 rad/s the dynamic terms are ~1e-6 of gravity's [-]


@pytest.fixture(scope="module")
def routes():
    sprung = sprung_geometry()
    motion = idm.CrankProfile(4.0).at(np.linspace(0.0, 1.5, 40))
    out = {}
    for geometry in (dataclasses.replace(sprung, ankle=Ankle()), sprung):
        model = idm.build_dynamics_model(geometry)
        ctx = idm.mass_context(model, human_segments(PATIENT, geometry))
        out[geometry.ankle.kind] = idm.inverse_dynamics(model, ctx, motion)
    mass = ne.machine_mass_properties(sprung, PATIENT)
    args = (motion.crank_angle_rad, motion.crank_speed_rad_s, motion.crank_accel_rad_s2)
    out["matrix"] = ne.planar_inverse_dynamics(sprung, mass, *args)
    out["dyad"] = ne.dyad_inverse_dynamics(sprung, mass, *args)
    out["energy"] = ne.mechanical_energy(sprung, mass, *args)
    return out


def test_a_held_ankle_is_the_rigid_machine(routes):
    rigid, sprung = routes["rigid"], routes["sprung"]
    peak = np.max(np.abs(rigid.crank_torque_Nm))
    assert np.max(np.abs(sprung.crank_torque_Nm - rigid.crank_torque_Nm)) <= SAME_MACHINE_REL * peak
    for name, F in rigid.joint_force_W_N.items():
        assert np.max(np.abs(sprung.joint_force_W_N[name] - F)) \
            <= SAME_MACHINE_REL * np.max(np.abs(F))
    assert {"left_ankle", "right_ankle"} <= set(sprung.joint_force_W_N)
    assert sprung.solve_residual_rel <= 1e-12


def test_ankle_torque_and_force_agree_by_drake_and_both_newton_euler_routes(routes):
    drake = routes["sprung"]
    for route in ("matrix", "dyad"):
        other = routes[route]
        assert other.solve_residual_rel <= 1e-12
        for leg, tau in drake.ankle_torque_Nm.items():
            assert np.max(np.abs(other.ankle_torque_Nm[leg] - tau)) <= ROUTES_ABS_NM
            F = drake.joint_force_W_N[f"{leg}_ankle"]
            assert np.max(np.abs(other.joint_force_W_N[f"{leg}_ankle"] - F)) \
                <= 1e-9 * np.max(np.abs(F))
        assert max(np.max(np.abs(t)) for t in drake.ankle_torque_Nm.values()) > 0.01


def test_the_held_ankle_does_no_work(routes):
    balance = ne.power_balance(routes["matrix"], routes["energy"])
    assert balance.relative_residual <= 1e-10


def test_at_rest_the_ankle_holds_the_weight_of_sole_and_foot_about_M():
    """tau = m g (x_cm - x_M) on the sole, counter-clockwise, x in W."""
    geometry = sprung_geometry()
    mass = ne.machine_mass_properties(geometry, PATIENT)
    phi = np.linspace(0.0, 2 * np.pi, 7)[:-1]
    result = ne.planar_inverse_dynamics(geometry, mass, phi, 1e-3, 0.0)
    kin = ne.machine_kinematics(geometry, phi, 1e-3, 0.0)
    sole = mass["left_sole"]
    p_M = ankle_point_in_sole(geometry)
    motion = kin.bodies["left_sole"]
    c, s = np.cos(motion.theta), np.sin(motion.theta)
    dx_cm = c * sole.p_BoBcm_B[0] - s * sole.p_BoBcm_B[2]  # R(theta) (u, v), x part
    dx_M = c * p_M[0] - s * p_M[2]
    expected = sole.mass_kg * ne.GRAVITY_M_S2 * (dx_cm - dx_M)
    scale = sole.mass_kg * ne.GRAVITY_M_S2 * 0.01
    assert np.max(np.abs(result.ankle_torque_Nm["left"] - expected)) <= STATICS_REL * scale


def test_a_turned_neutral_angle_is_the_same_by_drake_and_newton_euler():
    """Neutral 0.08 rad (toes up): Drake's plant turns the sole about M by the
    joint, the planar route by its own rotation of the sole frame; the two must
    agree on the held ankle's torque and force."""
    geometry = sprung_geometry()
    geometry = dataclasses.replace(geometry, ankle=dataclasses.replace(
        geometry.ankle, neutral_angle_rad=0.08))
    motion = idm.CrankProfile(4.0).at(np.linspace(0.0, 1.5, 20))
    model = idm.build_dynamics_model(geometry)
    drake = idm.inverse_dynamics(model, idm.mass_context(
        model, human_segments(PATIENT, geometry)), motion)
    planar = ne.planar_inverse_dynamics(geometry, ne.machine_mass_properties(geometry, PATIENT),
                                        motion.crank_angle_rad, motion.crank_speed_rad_s,
                                        motion.crank_accel_rad_s2)
    for leg, tau in drake.ankle_torque_Nm.items():
        assert np.max(np.abs(planar.ankle_torque_Nm[leg] - tau)) <= ROUTES_ABS_NM
        F = drake.joint_force_W_N[f"{leg}_ankle"]
        assert np.max(np.abs(planar.joint_force_W_N[f"{leg}_ankle"] - F)) \
            <= 1e-9 * np.max(np.abs(F))
