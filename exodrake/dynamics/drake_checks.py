"""The independent checks of the frame-fixed inverse dynamics that need Drake: the
power balance against Drake's energies, the plant's reaction-forces port against
our joint forces, and a forward simulation with the computed torque.

Stage 4 (dynamics), checks.  Beside :mod:`exodrake.dynamics.inverse_dynamics`:
that module computes, this one checks what it computed by other routes.  The
Newton-Euler comparison (no Drake) is :mod:`exodrake.dynamics.newton_euler`'s, called by
:mod:`exodrake.stages.dynamics`.  ``simulate_feedforward`` (about 120 lines)
builds the SAP diagram of the check and records it in one place, like
:func:`exodrake.walking.simulation.simulate_walk`.
"""

from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np

from exodrake.dynamics.inverse_dynamics import (CrankProfile, DynamicsModel, InverseDynamicsResult, LoopMotion,
                               inverse_dynamics, solve_loop_motion)
from exodrake.machine.topology import ANKLE_JOINT
from exodrake.model.loop_kinematics import loop_gap_queries, loop_gaps_W
from exodrake.machine.mass_properties import MassProperties
from exodrake.model.plant import set_patient_masses

logger = logging.getLogger(__name__)


# ---------------------------------------------------------------------------
# Checks that need Drake (the Newton-Euler comparison lives in the pipeline)
@dataclasses.dataclass
class PowerBalance:
    """Crank power against d/dt(KE + PE) by a central difference of Drake's energies."""

    crank_power_W: np.ndarray  # (N,) u phi' [W]
    energy_rate_W: np.ndarray  # (N,) d/dt (KE + PE) [W]
    max_residual_W: float  # max |crank_power - energy_rate| [W]
    peak_power_W: float  # max |crank_power| [W]
    relative_residual: float  # max_residual_W / peak_power_W [-]
    step_s: float  # finite-difference step h [s]


#: Sixth-order central difference: f'(t) ~ sum_k c_k f(t + k h) / h, k = 1..3, c_-k = -c_k.
_CENTRAL6 = {1: 3.0 / 4.0, 2: -3.0 / 20.0, 3: 1.0 / 60.0}


def power_balance(model: DynamicsModel, context, profile: CrankProfile,
                  result: InverseDynamicsResult, *, crank_step_rad: float = 0.005
                  ) -> PowerBalance:
    """u phi' against the time derivative of KE + PE, both from Drake
    (``CalcKineticEnergy``, ``CalcPotentialEnergy``), the derivative by a
    sixth-order central difference with h = crank_step_rad / omega_0, the
    kinematics at t +- k h re-solved with the loop solve; independent of (ID1)."""
    plant = model.machine.plant
    h = crank_step_rad / profile.speed_rad_s
    t = result.motion.time_s
    rate = np.zeros_like(t)
    for k, c in _CENTRAL6.items():
        for sign in (1.0, -1.0):
            shifted = profile.at(t + sign * k * h)
            loop = solve_loop_motion(model, context, shifted)
            energy = np.zeros_like(t)
            for i in range(t.size):
                plant.SetPositionsAndVelocities(context, np.concatenate([loop.q[i], loop.v[i]]))
                energy[i] = plant.CalcKineticEnergy(context) + plant.CalcPotentialEnergy(context)
            rate += sign * c * energy / h
    power = result.crank_power_W
    res = float(np.max(np.abs(power - rate)))
    peak = float(np.max(np.abs(power)))
    return PowerBalance(power, rate, res, peak, res / peak if peak > 0 else math.inf, h)


@dataclasses.dataclass
class ReactionPortCheck:
    """Our joint forces against Drake's reaction-forces port of the same tree plant
    with u as actuation and the loop forces as applied spatial forces."""

    forward_dynamics_residual: float
    """max |vdot_FD - vdot| / max |vdot| with Drake's forward dynamics [-]."""
    max_relative_difference: float
    """max over tree joints of max |F_port - F| / peak |F| (world x, z) [-]."""
    worst_joint: str


def ankle_holding_forces(model: DynamicsModel, result: InverseDynamicsResult) -> np.ndarray:
    """(N, nv) generalized forces [N m]: each sprung ankle's torque that holds it at
    its neutral angle (:attr:`InverseDynamicsResult.ankle_torque_Nm`) at its
    coordinate, zeros elsewhere.  The plant's spring gives nothing at the neutral
    angle, so a check that replays the inverse dynamics applies these beside the
    crank torque; all zeros on a rigid ankle."""
    plant = model.machine.plant
    out = np.zeros((result.crank_torque_Nm.size, plant.num_velocities()))
    for leg in model.ankle_legs:
        index = model.machine.joint(f"{leg}_{ANKLE_JOINT[0]}").velocity_start()
        out[:, index] = result.ankle_torque_Nm[leg]
    return out


def reaction_port_check(model: DynamicsModel, context, loop: LoopMotion,
                        result: InverseDynamicsResult) -> ReactionPortCheck:
    """Apply u (actuation port) and +lambda on body A at P, -lambda on body B at Q
    (applied-spatial-force port) to the tree plant in ``context``; its forward
    dynamics must reproduce vdot, and its reaction-forces port (force on the child
    at the joint's child frame Jc, in Jc, rotated to W) must equal ours."""
    from pydrake.multibody.math import SpatialForce
    from pydrake.multibody.plant import ExternallyAppliedSpatialForce

    plant = model.machine.plant
    forces = []
    for _, fa, pa, fb, pb in model.loop.cuts:
        for frame, p in ((fa, pa), (fb, pb)):
            f = ExternallyAppliedSpatialForce()
            f.body_index = frame.body().index()
            f.p_BoBq_B = p
            forces.append(f)
    ctx = context.Clone()
    actuation = plant.get_actuation_input_port()
    applied = plant.get_applied_spatial_force_input_port()
    holding = ankle_holding_forces(model, result)  # (n, nv): a sprung ankle's, else zeros
    reactions = plant.get_reaction_forces_output_port()
    tree = [(name, model.machine.joint(name)) for name in model.tree_joint_names]
    n, nv = loop.q.shape
    fd_err = 0.0
    diff = {name: 0.0 for name, _ in tree}
    for i in range(n):
        plant.SetPositionsAndVelocities(ctx, np.concatenate([loop.q[i], loop.v[i]]))
        actuation.FixValue(ctx, [result.crank_torque_Nm[i]])
        if model.ankle_legs:
            plant.get_applied_generalized_force_input_port().FixValue(ctx, holding[i])
        for k in range(len(model.loop.cuts)):
            lam = np.array([result.lambda_W_N[i, k, 0], 0.0, result.lambda_W_N[i, k, 1]])
            forces[2 * k].F_Bq_W = SpatialForce(np.zeros(3), lam)
            forces[2 * k + 1].F_Bq_W = SpatialForce(np.zeros(3), -lam)
        applied.FixValue(ctx, forces)
        vdot = plant.EvalTimeDerivatives(ctx).CopyToVector()[nv:]
        fd_err = max(fd_err, float(np.max(np.abs(vdot - loop.vdot[i]))))
        F = reactions.Eval(ctx)
        for name, joint in tree:
            R_WJc = joint.frame_on_child().CalcPoseInWorld(ctx).rotation()
            F_W = R_WJc.multiply(F[int(joint.index())].translational())
            diff[name] = max(diff[name], float(np.max(np.abs(
                F_W[[0, 2]] - result.joint_force_W_N[name][i]))))
    rel = {name: diff[name] / max(float(np.max(np.abs(result.joint_force_W_N[name]))), 1e-300)
           for name in diff}
    worst = max(rel, key=rel.get)
    return ReactionPortCheck(fd_err / max(float(np.max(np.abs(loop.vdot))), 1e-300),
                             rel[worst], worst)


# ---------------------------------------------------------------------------
# Forward simulation with the computed torque
@dataclasses.dataclass
class SimulationCheck:
    """The computed crank torque fed forward into a discrete SAP simulation of the
    machine with its loops closed by ball constraints."""

    time_step_s: float  # SAP time step [s]
    duration_s: float  # simulated time [s]
    compare_after_s: float  # forces compared from this time on [s]
    pd_gains: tuple  # (kp [N m/rad], kd [N m s/rad]) on the crank, (0, 0) for none
    max_crank_angle_error_rad: float  # max |phi_sim - phi| [rad]
    max_crank_speed_error_rel: float  # max |phi'_sim - phi'| / omega_0 [-]
    max_joint_force_error_rel: float  # max over joints of max |F_sim - F| / peak |F| [-]
    worst_joint: str
    max_loop_gap_m: float  # largest ball-constraint gap seen [m]
    max_pd_torque_rel: float  # max |kp e + kd e'| / peak |u|: how light the feedback was [-]


#: Defaults of the simulation check.  Open loop, the crank speed drifts (2 % after
#: 1 s at dt = 1e-3 s on a test leg: the error accumulates, it does not fall with
#: dt); light PD on the crank keeps it on the prescribed motion, and what remains
#: is a lag of the simulated crank behind the prescribed one that falls linearly
#: with dt.  The forces follow the crank with that lag: on the reference geometry,
#: 75 kg, 4 rad/s, the worst joint (D) is off by 1.9 % of its peak at dt = 5e-4 s
#: and 0.94 % at 2.5e-4 s (the crank lags 3.5e-3 and 1.7e-3 rad).
SIMULATION_TIME_STEP_S = 2.5e-4
SIMULATION_PD_GAINS = (10.0, 1.0)  # kp [N m/rad], kd [N m s/rad]


def simulate_feedforward(model: DynamicsModel, context, profile: CrankProfile,
                         duration_s: float, *, time_step_s: float = SIMULATION_TIME_STEP_S,
                         pd_gains: tuple = SIMULATION_PD_GAINS, compare_after_s: float = 0.05,
                         on_progress=None) -> SimulationCheck:
    """Simulate with the torque of :func:`inverse_dynamics` (for the mass model of
    ``context``) held over each step at its value at the step's midpoint, from the
    exact initial state; compare the crank motion, and each tree joint's force from
    the plant's reaction-forces port (discrete: the last step's values, so the
    port read at t_n+1 is compared with our force at t_n + dt/2), in the distal
    link frame (the port's Jc frame, no rotation needed).

    ``pd_gains`` adds Drake's PD actuator control (PdControllerGains) on the crank
    towards the prescribed phi, phi'.  ``on_progress(t_s)`` is called about every
    0.5 s of simulated time."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import EventStatus

    dt = float(time_step_s)
    n_steps = int(round(duration_s / dt))
    mid = profile.at((np.arange(n_steps) + 0.5) * dt)
    result = inverse_dynamics(model, context, mid)

    kp, kd = (float(g) for g in pd_gains)
    diagram, plant, machine = _feedforward_diagram(model, profile, result.crank_torque_Nm,
                                                   dt, n_steps, duration_s, kp, kd,
                                                   ankle_holding_forces(model, result))
    root = diagram.CreateDefaultContext()
    plant_ctx = plant.GetMyMutableContextFromRoot(root)
    segments_on_bodies = _extra_masses_of(model, context)
    if segments_on_bodies:
        set_patient_masses(machine, plant_ctx, segments_on_bodies)
    start = solve_loop_motion(model, model.machine.plant.CreateDefaultContext(),
                              profile.at([0.0]))
    plant.SetPositions(plant_ctx, start.q[0])
    plant.SetVelocities(plant_ctx, start.v[0])

    crank = machine.joint("shaft_A")
    tree = [(name, machine.joint(name)) for name in model.tree_joint_names]
    cut_frames = [(name, machine.body(fa.body().name()).body_frame(), pa,
                   machine.body(fb.body().name()).body_frame(), pb)
                  for name, fa, pa, fb, pb in model.loop.cuts]
    gap_queries = loop_gap_queries(cut_frames)
    records = []
    next_report = [0.5]

    def monitor(root_context):
        t = root_context.get_time()
        k = int(round(t / dt))
        if k >= 1:
            ctx = plant.GetMyContextFromRoot(root_context)
            F = plant.get_reaction_forces_output_port().Eval(ctx)
            forces = np.array([np.asarray(F[int(j.index())].translational())[[0, 2]]
                               for _, j in tree])
            gap = float(np.max(np.abs(loop_gaps_W(plant, ctx, cut_frames, gap_queries))))
            records.append((k, crank.get_angle(ctx), crank.get_angular_rate(ctx), forces, gap))
        if t >= next_report[0]:
            logger.debug("simulated %.1f of %.2f s", t, n_steps * dt)
            if on_progress is not None:
                on_progress(t)
            next_report[0] += 0.5
        return EventStatus.Succeeded()

    simulator = Simulator(diagram, root)
    simulator.set_monitor(monitor)
    simulator.Initialize()
    simulator.AdvanceTo(n_steps * dt)

    return _compare_simulation(records, result, profile, tree, dt, n_steps, compare_after_s,
                               kp, kd)


def _feedforward_diagram(model: DynamicsModel, profile: CrankProfile, torque_Nm: np.ndarray,
                         dt: float, n_steps: int, duration_s: float, kp: float, kd: float,
                         holding_Nm: np.ndarray):
    """The discrete (SAP) plant of the machine with ball closures, the crank
    torque ``torque_Nm`` (one value per step, at its midpoint) held over each
    step, and, if ``kp`` or ``kd`` > 0, Drake's PD control of the crank towards
    the prescribed motion: (diagram, plant, machine).  A sprung ankle's holding
    torques ``holding_Nm`` (n_steps, nv) (:func:`ankle_holding_forces`) are held
    over each step the same way."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from exodrake.model.plant import add_machine

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=dt, discrete_contact_approximation="sap"), builder)
    machine = add_machine(plant, model.geometry, closure="ball", scene_graph=scene_graph,
                          finalize=False)
    if kp > 0.0 or kd > 0.0:
        # (GetJointActuatorIndices is empty before Finalize: go by the joint.)
        for i in range(plant.num_actuators()):
            actuator = plant.get_joint_actuator(JointActuatorIndex(i))
            if actuator.joint().name() == "shaft_A":
                actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))
    plant.Finalize()
    # Zero-order hold: the value for step n (u at t_n + dt/2) held over
    # [t_n - dt/2, t_n + dt/2), so rounding of the step times cannot pick a neighbour.
    breaks = (np.arange(n_steps + 1) - 0.5) * dt
    breaks[0] = -dt  # PiecewisePolynomial needs t = 0 strictly inside
    torque = np.append(torque_Nm, torque_Nm[-1])[None, :]
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, torque)))
    builder.Connect(source.get_output_port(), plant.get_actuation_input_port())
    if model.ankle_legs:
        held = np.vstack([holding_Nm, holding_Nm[-1:]]).T
        hold = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, held)))
        builder.Connect(hold.get_output_port(), plant.get_applied_generalized_force_input_port())
    if kp > 0.0 or kd > 0.0:
        fine = np.linspace(-dt, duration_s + dt, n_steps * 4 + 9)
        ref = profile.at(fine)
        desired = builder.AddSystem(TrajectorySource(PiecewisePolynomial.CubicHermite(
            fine, np.vstack([ref.crank_angle_rad, ref.crank_speed_rad_s]),
            np.vstack([ref.crank_speed_rad_s, ref.crank_accel_rad_s2]))))
        builder.Connect(desired.get_output_port(),
                        plant.get_desired_state_input_port(machine.model_instance))
    diagram = builder.Build()
    return diagram, plant, machine


def _compare_simulation(records: list, result, profile: CrankProfile, tree: list, dt: float,
                        n_steps: int, compare_after_s: float, kp: float,
                        kd: float) -> SimulationCheck:
    """The simulation's monitor records (step, crank angle, rate, tree-joint
    forces in the distal frame, loop gap) against the inverse dynamics."""
    steps = np.array([r[0] for r in records])
    ref = profile.at(steps * dt)
    e_angle = ref.crank_angle_rad - np.array([r[1] for r in records])
    e_speed = ref.crank_speed_rad_s - np.array([r[2] for r in records])
    angle_err, speed_err = float(np.max(np.abs(e_angle))), float(np.max(np.abs(e_speed)))
    pd_rel = float(np.max(np.abs(kp * e_angle + kd * e_speed))
                   / np.max(np.abs(result.crank_torque_Nm)))
    sim_forces = np.stack([r[3] for r in records])  # (n, joints, 2) in the distal frame
    use = steps * dt >= compare_after_s
    ours = np.stack([result.joint_force_L_N[name][steps - 1] for name, _ in tree], axis=1)
    rel = {}
    for c, (name, _) in enumerate(tree):
        peak = float(np.max(np.abs(ours[:, c])))
        rel[name] = float(np.max(np.abs(sim_forces[use, c] - ours[use, c]))) / peak
    worst = max(rel, key=rel.get)
    return SimulationCheck(
        time_step_s=dt, duration_s=n_steps * dt, compare_after_s=compare_after_s,
        pd_gains=(kp, kd), max_crank_angle_error_rad=angle_err,
        max_crank_speed_error_rel=speed_err / profile.speed_rad_s,
        max_joint_force_error_rel=rel[worst], worst_joint=worst,
        max_loop_gap_m=max(r[4] for r in records), max_pd_torque_rel=pd_rel)


def _extra_masses_of(model: DynamicsModel, context) -> dict[str, MassProperties]:
    """What ``context`` adds to the default inertia of each body (the patient),
    as MassProperties in the body frame, to set on another plant of the machine."""
    plant = model.machine.plant
    default = plant.CreateDefaultContext()
    out = {}
    for bi, name in zip(model.body_indices, model.body_names):
        body = plant.get_body(bi)
        M1, M0 = (body.CalcSpatialInertiaInBodyFrame(c) for c in (context, default))
        dm = M1.get_mass() - M0.get_mass()
        if dm == 0.0:
            continue
        # Mass, first moment and inertia about Bo are additive; back to the extra's
        # own centre of mass and central inertia.
        c1, c0 = np.asarray(M1.get_com()), np.asarray(M0.get_com())
        first = M1.get_mass() * c1 - M0.get_mass() * c0
        I_Bo = (M1.CalcRotationalInertia().CopyToFullMatrix3()
                - M0.CalcRotationalInertia().CopyToFullMatrix3())
        com = first / dm
        I_cm = I_Bo - dm * (np.dot(com, com) * np.eye(3) - np.outer(com, com))
        out[name] = MassProperties(dm, com, I_cm)
    return out
