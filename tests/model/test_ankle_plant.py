"""A sprung ankle in the Drake model: its body, spring, damper and stops."""

import dataclasses
import warnings

import numpy as np
import pytest

from exodrake.machine.geometry import Ankle
from exodrake.machine.mass_properties import sole_pose
from exodrake.model.plant import build_plant
from tests.helpers import sprung_geometry

POSE_TOL = 1e-12  # [m] and [-]: the sole placed by two routes through the same rotations
TORQUE_TOL_NM = 1e-10  # a spring torque of a few N m evaluated by Drake vs. k (q - q0)
STOP_OVERSHOOT_RAD = 0.01  # SAP's limit constraint is stiff, not exact: allowed overshoot


@pytest.fixture(scope="module")
def sprung():
    return sprung_geometry()


def _ankle_dofs(machine):
    return [machine.joint(f"{leg}_ankle") for leg in machine.legs]


@pytest.mark.parametrize("time_step_s", (0.0, 1e-3))
def test_sprung_model_loads_without_warnings_and_has_two_more_coordinates(sprung, time_step_s):
    import logging
    records = []
    handler = logging.Handler()
    handler.emit = records.append
    logging.getLogger("drake").addHandler(handler)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            machine = build_plant(sprung, time_step_s=time_step_s)
    finally:
        logging.getLogger("drake").removeHandler(handler)
    assert not [r for r in records if r.levelno >= logging.WARNING]
    rigid = build_plant(dataclasses.replace(sprung, ankle=Ankle()))
    assert machine.plant.num_positions() == rigid.plant.num_positions() + 2
    assert machine.plant.num_actuators() == 1  # the ankles are passive
    for joint in _ankle_dofs(machine):
        assert joint.default_damping() == sprung.ankle.damping_Nm_s_rad
        low, high = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        if time_step_s > 0:
            assert (low, high) == (sprung.ankle.lower_stop_rad, sprung.ankle.upper_stop_rad)
        else:  # continuous plants hold the ankle at neutral: no limits to ignore
            assert (low, high) == (-np.inf, np.inf)


def test_the_sole_at_zero_ankle_angle_is_where_the_rigid_ankle_holds_it(sprung):
    from pydrake.math import RigidTransform, RotationMatrix

    machine = build_plant(sprung)
    plant = machine.plant
    ctx = plant.CreateDefaultContext()
    p, pitch = sole_pose(sprung)
    X_LS = RigidTransform(RotationMatrix.MakeYRotation(pitch), p)
    for leg in machine.legs:
        X_WL = machine.body(f"{leg}_shank_LKM").EvalPoseInWorld(ctx)
        X_WS = machine.body(f"{leg}_sole").EvalPoseInWorld(ctx)
        assert np.max(np.abs(X_WL.multiply(X_LS).GetAsMatrix4() - X_WS.GetAsMatrix4())) \
            <= POSE_TOL


def test_spring_torque_and_energy_are_k_times_the_angle_from_neutral(sprung):
    from pydrake.multibody.tree import MultibodyForces

    machine = build_plant(sprung)
    plant = machine.plant
    ctx = plant.CreateDefaultContext()
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    e0 = plant.CalcPotentialEnergy(ctx)
    k, q_n = sprung.ankle.stiffness_Nm_rad, sprung.ankle.neutral_angle_rad
    joint = _ankle_dofs(machine)[0]
    joint.set_angle(ctx, q_n + 0.1)
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(ctx, forces)
    tau = forces.generalized_forces()[joint.velocity_start()]
    assert tau == pytest.approx(-k * 0.1, abs=TORQUE_TOL_NM)
    assert plant.CalcPotentialEnergy(ctx) - e0 == pytest.approx(0.5 * k * 0.1 ** 2, rel=1e-12)


def test_a_stop_holds_the_sole_against_a_torque_beyond_the_spring(sprung):
    """A discrete plant with the frame fixed and the crank held: 20 N m of
    plantarflexion on the left ankle (the spring gives 7 N m at the stop) for
    0.3 s leaves the ankle at its lower stop."""
    from pydrake.systems.analysis import Simulator

    machine = build_plant(sprung, time_step_s=1e-3)
    plant = machine.plant
    sim_ctx = plant.CreateDefaultContext()
    tau = np.zeros(plant.num_velocities())
    ankle = _ankle_dofs(machine)[0]
    tau[ankle.velocity_start()] = -20.0
    plant.get_applied_generalized_force_input_port().FixValue(sim_ctx, tau)
    plant.get_actuation_input_port().FixValue(sim_ctx, np.zeros(plant.num_actuators()))
    sim = Simulator(plant, sim_ctx)
    sim.AdvanceTo(0.3)
    q = ankle.get_angle(sim.get_context())
    assert sprung.ankle.lower_stop_rad - STOP_OVERSHOOT_RAD <= q \
        <= sprung.ankle.lower_stop_rad + STOP_OVERSHOOT_RAD
