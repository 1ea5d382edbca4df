"""The walking machine as a Drake diagram: the plant with its frame free to
translate, the floor (and a hazard's obstacle or step), the soles' contact
materials, the speed controller's set point, the harness; the patient's masses
and the initial state.

Stage 5 (simulation), the diagram; the physics (patient, support, contact,
drive, solver, initial state) is documented in :mod:`exodrake.walking.simulation`,
which re-exports everything here.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from exodrake.machine.anthropometry import PatientConfig, anthropometric_table, human_segments
from exodrake.machine.geometry import LegGeometry
from exodrake.model.loop_kinematics import LoopKinematics
from exodrake.machine.mass_properties import (SOLE_LENGTH_M, SOLE_THICKNESS_M, MassProperties,
                                              sole_pose)
from exodrake.machine.topology import ANKLE_JOINT, SOLE, has_sole_body, sole_body
from exodrake.model.plant import Machine, add_machine, build_plant
from exodrake.walking.config import GRAVITY_M_S2, WalkConfig, validate_walk_config
from exodrake.walking.recorder import Probe, add_walk_logs
from exodrake.machine.gait import start_crank_angle_rad


# ---------------------------------------------------------------------------
# Mass model of the walking machine
def upper_body_mass_kg(patient: PatientConfig) -> float:
    """Patient mass not in the two legs (head, arms, trunk) [kg]."""
    seg = anthropometric_table(patient.anthropometry).segments
    leg_fraction = sum(seg[n].mass_fraction for n in ("thigh", "shank", "foot"))
    return float(patient.patient_mass_kg) * (1.0 - 2.0 * leg_fraction)


def _in_shank_frame(mp: MassProperties, geometry: LegGeometry) -> MassProperties:
    """Mass properties given in the sole frame S, expressed in the shank frame."""
    from exodrake.dynamics.newton_euler import mass_properties_in_frame

    return mass_properties_in_frame(mp, *sole_pose(geometry))


def patient_body_masses(patient: PatientConfig, geometry: LegGeometry, machine: Machine,
                        context) -> dict[str, MassProperties]:
    """Body name -> what the patient adds to it, in that body's frame: thigh and
    shank on each leg, the foot on the body that carries the sole (the shank, or a
    sprung ankle's sole, whose frame is the sole frame S), the upper body on the
    frame."""
    human = human_segments(patient, geometry)
    out = {}
    for leg in machine.legs:
        out[f"{leg}_thigh_FGL"] = human["thigh"]
        if has_sole_body(geometry.ankle.kind):
            out[f"{leg}_shank_LKM"] = human["shank"]
            out[f"{leg}_{sole_body(geometry.ankle.kind)}"] = human["foot"]
        else:
            out[f"{leg}_shank_LKM"] = human["shank"].combined(
                _in_shank_frame(human["foot"], geometry))
    # The upper body sits over the hips; where exactly does not matter for the
    # dynamics because the frame does not rotate.  A point-like mass (small inertia).
    m_up = upper_body_mass_kg(patient)
    F = geometry.pivots.F.array()
    out["frame"] = MassProperties(m_up, np.array([F[0], 0.0, F[1] + 0.30]),
                                  1e-3 * m_up * np.eye(3))
    return out


# ---------------------------------------------------------------------------
# Diagram
@dataclasses.dataclass
class Walker:
    """The built diagram and the handles the run needs."""

    diagram: object
    plant: object
    scene_graph: object
    machine: Machine
    geometry: LegGeometry
    config: WalkConfig
    sole_geometry_ids: dict  # leg -> GeometryId of its sole
    harness_force_N: float  # constant upward force on the frame [N]
    weight_carried_N: float  # total weight minus harness force [N]
    total_mass_kg: float  # everything that moves [kg]
    obstacle_geometry_id: object = None  # GeometryId of a hazard's obstacle box, if any
    #: Per-step VectorLogSinks of the state, actuation and contact forces the
    #: recorder reads (recorder.add_walk_logs).
    logs: dict = None


def sole_properties(config: WalkConfig):
    """The sole's compliant hydroelastic proximity properties and friction of ``config``."""
    from pydrake.geometry import AddCompliantHydroelasticProperties, ProximityProperties

    props = ProximityProperties()
    # Boxes are not tessellated by resolution; the hint is required but unused.
    AddCompliantHydroelasticProperties(SOLE_THICKNESS_M, config.hydroelastic_modulus_Pa, props)
    return add_contact_material(props, config)


def add_contact_material(props, config: WalkConfig):
    """``props`` with the compliant contact's material of ``config``: Hunt-Crossley
    dissipation [s/m], the lagged model's relaxation time [s] and Coulomb
    friction (static, dynamic) [-]."""
    from pydrake.multibody.plant import CoulombFriction

    props.AddProperty("material", "hunt_crossley_dissipation",
                      config.hunt_crossley_dissipation_s_m)
    props.AddProperty("material", "relaxation_time", config.relaxation_time_s)
    props.AddProperty("material", "coulomb_friction",
                      CoulombFriction(config.mu_static, config.mu_dynamic))
    return props


def ground_properties(config: WalkConfig):
    """The floor's rigid hydroelastic proximity properties and friction of ``config``."""
    from pydrake.geometry import AddRigidHydroelasticProperties, ProximityProperties
    from pydrake.multibody.plant import CoulombFriction

    props = ProximityProperties()
    AddRigidHydroelasticProperties(props)
    props.AddProperty("material", "coulomb_friction",
                      CoulombFriction(config.mu_static, config.mu_dynamic))
    return props


def _register_floor(plant, geometry: LegGeometry, config: WalkConfig) -> None:
    """The floor: a rigid half-space z <= 0, changed by an obstacle or a step-down
    hazard (exodrake.walking.hazards; placed from the kinematics).  Returns the obstacle
    box's GeometryId (None without one)."""
    from pydrake.geometry import Box, HalfSpace
    from pydrake.math import RigidTransform

    def box(name, x0, x1, y0, y1, z_top, depth=0.05):
        props = ground_properties(config)
        pose = RigidTransform([0.5 * (x0 + x1), 0.5 * (y0 + y1), z_top - 0.5 * depth])
        return plant.RegisterCollisionGeometry(plant.world_body(), pose,
                                               Box(x1 - x0, y1 - y0, depth), name, props)

    from exodrake.walking.hazards import HAZARDS, OBSTACLE_REVOLUTION, first_landing

    hazard = HAZARDS.get(config.hazard)
    kind = hazard.kind if hazard is not None else ""
    floor_z = -hazard.height_m if kind == "step_down" else 0.0
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform([0.0, 0.0, floor_z]),
                                    HalfSpace(), "ground", ground_properties(config))
    if kind not in ("obstacle", "step_down"):
        return None
    landing = first_landing(geometry, config.crank_speed_rad_s,
                            revolution=OBSTACLE_REVOLUTION if kind == "obstacle" else 0)
    s = geometry.leg_spacing_m  # the right leg walks in the plane y = -s/2
    if kind == "obstacle":
        return box("obstacle", landing.sole_centre_x_m - SOLE_LENGTH_M / 4,
                   landing.sole_centre_x_m + SOLE_LENGTH_M / 4, -0.75 * s, -0.25 * s,
                   hazard.height_m, depth=hazard.height_m + 0.02)
    else:
        # The nominal floor level continues under the left leg, and under the
        # right leg up to an edge just behind the right sole's first footprint.
        edge = landing.sole_centre_x_m - SOLE_LENGTH_M / 2 - 0.01
        box("floor_left", -5.0, 100.0, 0.0, s, 0.0)
        box("floor_right_before_edge", -5.0, edge, -s, 0.0, 0.0)
        return None


def build_walker(geometry: LegGeometry, config: WalkConfig, *,
                 desired_crank_speed_rad_s: float | None = None) -> Walker:
    """The diagram: plant + scene graph, ground, speed controller set point, zero
    feed-forward actuation, the harness force.  ``desired_crank_speed_rad_s``
    overrides the set point speed (0 holds the crank: the quasi-static check)."""
    from pydrake.geometry import RoleAssign
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import PdControllerGains
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    validate_walk_config(config)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=config.time_step_s,
        discrete_contact_approximation=config.discrete_contact_approximation,
        contact_model="hydroelastic",
        sap_near_rigid_threshold=config.sap_near_rigid_threshold), builder)
    machine = add_machine(plant, geometry, closure=config.closure, frame_free=True,
                          scene_graph=scene_graph, finalize=False)
    obstacle = _register_floor(plant, geometry, config)
    plant.Finalize()

    # The SDF's sole properties are replaced by the configured ones.
    soles = {}
    for leg in machine.legs:
        (gid,) = plant.GetCollisionGeometriesForBody(
            machine.body(f"{leg}_{sole_body(geometry.ankle.kind)}"))
        scene_graph.AssignRole(plant.get_source_id(), gid, sole_properties(config),
                               RoleAssign.kReplace)
        soles[leg] = gid

    # Speed controller: implicit PD on the shaft tracking omega t.
    shaft_actuator = plant.GetJointActuatorByName("shaft_A", machine.model_instance)
    shaft_actuator.set_controller_gains(
        PdControllerGains(p=config.crank_kp_Nm_rad, d=config.crank_kd_Nm_s_rad))
    w = config.crank_speed_rad_s if desired_crank_speed_rad_s is None \
        else desired_crank_speed_rad_s
    t_end = config.duration_s + 1.0
    phi0 = start_crank_angle_rad(geometry)
    if config.hazard == "blocked-crank" and desired_crank_speed_rad_s is None:
        from exodrake.walking.hazards import brake_set_point, brake_start_time_s

        times, values = brake_set_point(phi0, w, brake_start_time_s(w), t_end)
        set_point = PiecewisePolynomial.FirstOrderHold(times, values)
    else:
        set_point = PiecewisePolynomial.FirstOrderHold(
            [0.0, t_end], np.array([[phi0, phi0 + w * t_end], [w, w]]))
    source = builder.AddSystem(TrajectorySource(set_point))
    builder.Connect(source.get_output_port(),
                    plant.get_desired_state_input_port(machine.model_instance))
    feed_forward = builder.AddSystem(ConstantVectorSource(np.zeros(plant.num_actuators())))
    builder.Connect(feed_forward.get_output_port(),
                    plant.get_actuation_input_port(machine.model_instance))

    # Masses (for the harness force and the weight carried).
    patient = PatientConfig(config.patient_mass_kg, config.patient_height_m,
                            config.anthropometry)
    probe = plant.CreateDefaultContext()
    set_patient = patient_body_masses(patient, geometry, machine, probe)
    exo_mass = plant.CalcTotalMass(probe)
    total_mass = exo_mass + sum(mp.mass_kg for mp in set_patient.values())
    harness_N = config.body_weight_support_percent / 100.0 * upper_body_mass_kg(patient) \
        * GRAVITY_M_S2

    # Harness: a constant upward generalized force on frame_z.
    tau_harness = np.zeros(plant.num_velocities())
    tau_harness[plant.GetJointByName("frame_z").velocity_start()] = harness_N
    harness = builder.AddSystem(ConstantVectorSource(tau_harness))
    builder.Connect(harness.get_output_port(), plant.get_applied_generalized_force_input_port())

    logs = add_walk_logs(builder, plant, machine.model_instance)
    diagram = builder.Build()
    return Walker(diagram, plant, scene_graph, machine, geometry, config, soles, harness_N,
                  total_mass * GRAVITY_M_S2 - harness_N, total_mass, obstacle, logs)


def set_initial_state(walker: Walker, root_context, crank_speed_rad_s: float,
                      frame_z_m: float | None = None) -> None:
    """Crank at the start angle with its closed-chain rates, patient masses, the frame at
    ``frame_z_m`` (default: the lowest sole corner touching the ground) with the
    lower foot at rest (see the module docstring); on a sprung ankle that foot's sole
    level and not turning (:func:`_level_sole_at_rest`)."""
    from pydrake.multibody.tree import JointIndex

    plant, machine, geometry = walker.plant, walker.machine, walker.geometry
    config = walker.config
    ctx = plant.GetMyMutableContextFromRoot(root_context)
    patient = PatientConfig(config.patient_mass_kg, config.patient_height_m,
                            config.anthropometry)
    from exodrake.model.plant import set_patient_masses
    set_patient_masses(machine, ctx, patient_body_masses(patient, geometry, machine, ctx))

    fixed = build_plant(geometry)
    solution = LoopKinematics(fixed, geometry).solve([start_crank_angle_rad(geometry)],
                                                     crank_speed_rad_s, 0.0)
    for i in range(fixed.plant.num_joints()):
        joint = fixed.plant.get_joint(JointIndex(i))
        if joint.num_positions() != 1:
            continue
        target = plant.GetJointByName(joint.name(), machine.model_instance)
        target.set_angle(ctx, solution.q[0][joint.position_start()])
        target.set_angular_rate(ctx, solution.v[0][joint.velocity_start()])

    probe = Probe(walker)
    if has_sole_body(geometry.ankle.kind):
        # The sole turns on its ankle: the leg whose ankle M is lowest stands, its
        # sole laid level.  The other sole hangs at the spring's neutral angle and
        # may reach lower than the standing one (a swing sole that would strike the
        # floor): the frame then stands on whichever point is lowest, so that no
        # sole starts inside the floor.
        low_leg = min(machine.legs, key=lambda leg: probe.point_motion_W(
            probe.shank_motion(ctx, leg), probe.p_L9M)[0][2])
        _level_sole_at_rest(walker, ctx, low_leg)
        z_low = min(probe.sole_lowest_z_m(ctx, leg) for leg in machine.legs)
    else:
        low_leg, z_low = min(((leg, probe.sole_lowest_z_m(ctx, leg)) for leg in machine.legs),
                             key=lambda item: item[1])
    v_WC = stance_contact_velocity_W(probe, ctx, low_leg)
    plant.GetJointByName("frame_z").set_translation(ctx, -z_low if frame_z_m is None
                                                    else frame_z_m)
    if not config.start_frame_at_rest:
        plant.GetJointByName("frame_x").set_translation_rate(ctx, -v_WC[0])
        plant.GetJointByName("frame_z").set_translation_rate(ctx, -v_WC[2])


def _level_sole_at_rest(walker: Walker, ctx, leg: str) -> None:
    """A sprung ankle's start: the leg that stands first gets its sole level (S
    parallel to W) and not turning, as the floor will hold it, by its ankle angle
    and rate; the other ankle stays at its neutral angle.  The sole's pitch about
    +y is the shank's less the ankle angle (axis -y), so the angle moves by the
    sole's pitch and the rate equals the shank's pitch rate."""
    plant, machine = walker.plant, walker.machine
    ankle = machine.joint(f"{leg}_{ANKLE_JOINT[0]}")
    R_WS = plant.EvalBodyPoseInWorld(ctx, machine.body(f"{leg}_{SOLE}")).rotation().matrix()
    theta_S = float(np.arctan2(R_WS[0, 2], R_WS[0, 0]))
    ankle.set_angle(ctx, ankle.get_angle(ctx) + theta_S)
    w_shank = plant.EvalBodySpatialVelocityInWorld(
        ctx, machine.body(f"{leg}_shank_LKM")).rotational()[1]
    ankle.set_angular_rate(ctx, float(w_shank))


def stance_contact_velocity_W(probe: Probe, ctx, leg: str) -> np.ndarray:
    """v_WC_W [m/s]: the velocity in W of the leg's sole contact point C, the
    centre of the sole's bottom face, with the frame at rest.

    The walk starts at the middle of the stance window, where the sole is level
    (:func:`exodrake.machine.mass_properties.sole_pose`; a sprung ankle's sole
    is made level, :func:`_level_sole_at_rest`), so its contact patch is
    centred on C.  Setting the frame's velocity to -v_WC puts the patch at rest
    on the floor, as static friction holds it.  The foot point M would not do
    on a sole fixed to the shank: it lies a sole thickness (12 mm) above C and
    the shank turns (0.61 rad/s at 4 rad/s on the reference leg), so with M at
    rest the patch slides back at about 7 mm/s, and friction then brings the
    whole frame up to speed through the legs and the drive within the first
    5 ms (a 29 N m, 116 W shaft peak at 75 kg that no later part of the walk
    reaches).  (A sprung ankle's level sole does not turn, so there C and M
    move alike.)"""
    from exodrake.machine.geometry import y_rotation

    R_BS = y_rotation(probe.sole_pitch)
    p_BC = probe.p_BSo + R_BS @ np.array([0.0, 0.0, -0.5 * SOLE_THICKNESS_M])
    return probe.point_motion_W(probe.sole_motion(ctx, leg), p_BC)[1]
