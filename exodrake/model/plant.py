"""The multibody model: SDFormat generated from the geometry, loaded into a
Drake ``MultibodyPlant``, and its loop constraints solved by Drake alone.

Stage 3 of the pipeline.  The geometry file is the single source of truth: the
SDF files in ``sdf/`` are generated from it (``exodrake sdf``) and a test checks
that the committed files equal a fresh generation.  The sole's contact
material is :mod:`exodrake.model.sole_contact`, the loop solve
:mod:`exodrake.model.loop_kinematics`.  (``sdf_text`` is about 100 lines: one block
per SDF element, so that it reads like the file it writes.)


Model structure (names are the ones every output uses)
------------------------------------------------------
Bodies: ``frame`` (the welded square-tube frame carrying the shaft bearing A and
the pivots E and F), ``shaft`` (both cranks on one shaft, left crank at phi1,
right crank at phi1 + pi) and, per leg ``left_``/``right_``: ``coupler_BCD``,
``rocker_EC``, ``link4_DGH``, ``thigh_FGL``, ``link6_FIJ``, ``link7_HI``,
``link8_JK``, ``shank_LKM`` (the shank carries the sole plate).  Frames are as
in :mod:`exodrake.machine.mass_properties`: a link at angle phi is W rotated by -phi
about +y; every revolute axis is -y, so a positive joint angle is a
counter-clockwise rotation in the x-z plane (x right, z up), the paper's sense.

Spanning tree (one revolute joint each; the child is the distal body):
``shaft_A`` frame->shaft (the only actuated joint); per leg ``B`` shaft->coupler,
``E`` frame->rocker, ``D`` coupler->link4, ``hip`` frame->thigh (F),
``H`` link4->link7, ``F6`` frame->link6 (at F), ``J`` link6->link8,
``knee`` thigh->shank (L).  Each of the four loops per leg is cut at one joint
and closed by a constraint between (body A, body B): ``C`` (coupler, rocker),
``G`` (link4, thigh), ``I`` (link7, link6), ``K`` (link8, shank).

Zero configuration: every joint angle zero is the assembly at crank angle
phi1 = 0 for the left leg (pi for the right) given by the closed form, i.e. the
SDF poses of the links.  The legs lie in the planes y = +s/2 (left) and -s/2.
"""

from __future__ import annotations

import dataclasses
import math
from xml.sax.saxutils import escape

import numpy as np

from exodrake.machine.geometry import LegGeometry
from exodrake.provenance import REPO_ROOT
from exodrake.machine.kinematics import solve_leg
from exodrake.machine.topology import ANKLE_JOINT, LEGS, LOOP_JOINTS, SOLE, TREE_JOINTS, \
    has_sole_body
from exodrake.machine.mass_properties import (SOLE_LENGTH_M, SOLE_THICKNESS_M, SOLE_WIDTH_M,
                                              MassProperties, ankle_point_in_sole,
                                              link_local_points,
                                              link_mass_properties,
                                              pin_bearings_mass_properties,
                                              shaft_mass_properties,
                                              sole_mass_properties, sole_pose)
from exodrake.machine.pin_bearings import load_fitted_bearings
from exodrake.machine.topology import LINK_ANGLE_INDEX, LINK_POINTS

SDF_DIR = REPO_ROOT / "sdf"
#: "ball" (drake:ball_constraint, the default), "bushing" (drake:linear_bushing_rpy),
#: or "none" (the spanning tree alone: for inverse dynamics, where the loop forces
#: are unknowns solved for, and for evaluating reaction forces in continuous mode).
CLOSURES = ("ball", "bushing", "none")

#: The welded frame: 40 x 40 x 3 mm aluminium square tube (1.20 kg/m), a cross
#: member joining the two legs' bearing plates plus two uprights; with the motor
#: and gearbox (1.5 kg, typical of a 100 W brushless motor with a planetary head)
#: lumped at the shaft.  Only walking moves it.
FRAME_TUBE_KG_PER_M = 2700.0 * (0.040 ** 2 - 0.034 ** 2)
MOTOR_GEARBOX_KG = 1.5

# Sole contact: the pad's material and its sources (exodrake.model.sole_contact);
# the SDF's sole collision carries them.
from exodrake.model.sole_contact import (SOLE_HUNT_CROSSLEY_DISSIPATION_S_M,
                                         SOLE_HYDROELASTIC_MODULUS_PA, SOLE_MU_DYNAMIC,
                                         SOLE_MU_STATIC)

#: Bushing closures: translational stiffness and damping; rotation about the hinge
#: axis is free.  A bushing is an explicit force element in discrete mode, so the
#: time step must stay below ~2 / sqrt(k / m) of the lightest link it joins (the
#: 30 g rocker): measured, k = 1e5 N/m with d = 20 N s/m runs at dt = 2.5e-4 s and
#: goes NaN at 5e-4 s; 2e6 N/m went NaN at 1e-3 s.  Loop gap ~ load / k, reported.
BUSHING_STIFFNESS_N_M = 1.0e5
BUSHING_DAMPING_N_S_M = 20.0
BUSHING_MAX_TIME_STEP_S = 2.5e-4  # largest discrete step measured stable [s]


def _pose_text(xyz, pitch=0.0, roll=0.0):
    return " ".join(f"{v:.17g}" for v in (*xyz, roll, pitch, 0.0))


def _inertial_text(mp: MassProperties, indent: str) -> str:
    I = mp.I_Bcm_B
    return (f"{indent}<inertial>\n"
            f"{indent}  <pose>{_pose_text(mp.p_BoBcm_B)}</pose>\n"
            f"{indent}  <mass>{mp.mass_kg:.17g}</mass>\n"
            f"{indent}  <inertia><ixx>{I[0, 0]:.17g}</ixx><iyy>{I[1, 1]:.17g}</iyy>"
            f"<izz>{I[2, 2]:.17g}</izz><ixy>{I[0, 1]:.17g}</ixy><ixz>{I[0, 2]:.17g}</ixz>"
            f"<iyz>{I[1, 2]:.17g}</iyz></inertia>\n"
            f"{indent}</inertial>\n")


def _bar_visual(name, p0, p1, geometry, y=0.0, color="0.7 0.72 0.75 1"):
    d = np.asarray(p1) - np.asarray(p0)
    length = float(np.hypot(*d))
    a = math.atan2(d[1], d[0])
    mid = 0.5 * (np.asarray(p0) + np.asarray(p1))
    prof = geometry.profile
    return (f"      <visual name=\"{name}\">\n"
            f"        <pose>{_pose_text((mid[0], y, mid[1]), pitch=-a)}</pose>\n"
            f"        <geometry><box><size>{length:.17g} {prof.thickness_m:.17g} "
            f"{prof.width_m:.17g}</size></box></geometry>\n"
            f"        <material><diffuse>{color}</diffuse></material>\n"
            f"      </visual>\n")


def frame_mass_properties(geometry: LegGeometry) -> MassProperties:
    """The frame: a cross tube along y at the shaft (leg spacing + 0.2 m), an
    upright per leg from A to F, the motor/gearbox at A (frame origin at A) and
    the shaft's fitted bearings, shared between the two bearing plates at A in
    the legs' planes (exodrake.machine.pin_bearings)."""
    s = geometry.leg_spacing_m
    F = geometry.pivots.F.array()
    cross_len = s + 0.2
    m_cross = FRAME_TUBE_KG_PER_M * cross_len
    mp = MassProperties(m_cross, np.zeros(3), np.diag(
        [m_cross * cross_len ** 2 / 12, 1e-4 * m_cross, m_cross * cross_len ** 2 / 12]))
    up_len = float(np.hypot(*F)) + 0.05
    m_up = FRAME_TUBE_KG_PER_M * up_len
    for y in (s / 2, -s / 2):
        c = np.array([F[0] / 2, y, F[1] / 2])
        I_up = m_up * up_len ** 2 / 12 * np.eye(3)
        mp = mp.combined(MassProperties(m_up, c, I_up))
    shaft = load_fitted_bearings()["shaft_A"]
    half = dataclasses.replace(shaft, count=1)
    for i in range(shaft.count):
        mp = mp.combined(pin_bearings_mass_properties(
            half, np.array([0.0, s / 2 if i % 2 == 0 else -s / 2, 0.0])))
    return mp.combined(MassProperties(MOTOR_GEARBOX_KG, np.zeros(3), 1e-3 * np.eye(3)))


@dataclasses.dataclass
class LegPose:
    """Reference (zero-configuration) pose of one leg's links."""

    y_m: float  # plane of the leg [m]
    p_W: dict  # point name -> (2,) world x, z at the reference crank angle [m]
    phi: dict  # link name -> angle phi_i at the reference crank angle [rad]


def reference_poses(geometry: LegGeometry) -> dict[str, LegPose]:
    out = {}
    for leg, phi1, y in (("left", 0.0, geometry.leg_spacing_m / 2),
                         ("right", math.pi, -geometry.leg_spacing_m / 2)):
        kin = solve_leg(geometry, [phi1])
        out[leg] = LegPose(y, {k: v[0] for k, v in kin.p_AoP_W.items()},
                           {name: float(kin.phi[i][0]) for name, i in LINK_ANGLE_INDEX.items()})
    return out


def sdf_text(geometry: LegGeometry, *, legs=LEGS, closure: str = "ball",
             source: str = "") -> str:
    """The SDFormat model of the machine with the given legs (both, or one)."""
    if closure not in CLOSURES:
        raise ValueError(f"closure = {closure!r}: allowed are {CLOSURES}")
    poses = reference_poses(geometry)
    local = link_local_points(geometry)
    masses = link_mass_properties(geometry)
    sole = sole_mass_properties()
    p_LSo, sole_pitch = sole_pose(geometry)
    shaft = shaft_mass_properties(geometry) if set(legs) == set(LEGS) else None
    if shaft is None:  # one leg: its own crank only
        from exodrake.machine.mass_properties import crank_mass_properties
        shaft = crank_mass_properties(geometry, +1.0, y_m=poses[legs[0]].y_m)
    lines = []
    w = lines.append
    name = "exoskeleton" if len(legs) == 2 else f"exoskeleton_{legs[0]}_leg"
    w("<?xml version=\"1.0\"?>\n")
    w("<!--\n" + escape(_header(geometry, legs, closure, source)) + "-->\n")
    w("<sdf version=\"1.9\" xmlns:drake=\"http://drake.mit.edu\">\n")
    w(f"  <model name=\"{name}\">\n")
    w(_frame_and_shaft_text(geometry, legs, poses, shaft))
    sprung = has_sole_body(geometry.ankle.kind)
    for leg in legs:
        w(_leg_links_text(geometry, leg, poses[leg], local, masses,
                          None if sprung else sole, p_LSo, sole_pitch))
        w(_tree_joints_text(leg, local))
        if sprung:
            w(_sprung_ankle_text(geometry, leg, sole, p_LSo, sole_pitch))
        if closure != "none":
            w(_loop_closures_text(leg, local, closure))
    w("  </model>\n</sdf>\n")
    return "".join(lines)


def _frame_and_shaft_text(geometry: LegGeometry, legs, poses, shaft) -> str:
    """The frame, the shaft carrying the given legs' crank arms, and the joint
    shaft_A between them."""
    L = geometry.lengths
    lines = []
    w = lines.append
    # Frame.
    w("    <link name=\"frame\">\n")
    w(_inertial_text(frame_mass_properties(geometry), "      "))
    w("      <visual name=\"cross_tube\"><geometry><box><size>0.04 "
      f"{geometry.leg_spacing_m + 0.2:.17g} 0.04</size></box></geometry>"
      "<material><diffuse>0.3 0.3 0.35 1</diffuse></material></visual>\n")
    w("    </link>\n")
    # Shaft (both cranks).
    w("    <link name=\"shaft\">\n")
    w("      <pose>0 0 0 0 0 0</pose>\n")
    w(_inertial_text(shaft, "      "))
    for leg in legs:
        sign = 1.0 if leg == "left" else -1.0
        w(_bar_visual(f"{leg}_crank_AB", (0.0, 0.0), (sign * L.AB_m, 0.0), geometry,
                      y=poses[leg].y_m, color="0.85 0.45 0.1 1"))
    w("    </link>\n")
    w("    <joint name=\"shaft_A\" type=\"revolute\">\n"
      "      <parent>frame</parent><child>shaft</child>\n"
      "      <pose>0 0 0 0 0 0</pose>\n"
      "      <axis><xyz>0 -1 0</xyz></axis>\n"
      "    </joint>\n")
    return "".join(lines)


def _leg_links_text(geometry: LegGeometry, leg: str, pose: LegPose, local, masses, sole,
                    p_LSo, sole_pitch) -> str:
    """One leg's moving links at their reference pose; the shank carries the sole
    (``sole``: its mass properties), unless ``sole`` is None (a sprung ankle's sole
    is a body of its own, :func:`_sprung_ankle_text`)."""
    lines = []
    w = lines.append
    for link, (base, end, others) in LINK_POINTS.items():
        bname = f"{leg}_{link}"
        phi = pose.phi[link]
        p = pose.p_W[base]
        w(f"    <link name=\"{bname}\">\n")
        w(f"      <pose>{_pose_text((p[0], pose.y_m, p[1]), pitch=-phi)}</pose>\n")
        mp = masses[link]
        pts = local[link]
        if link == "shank_LKM" and sole is not None:
            c, s_ = math.cos(sole_pitch), math.sin(sole_pitch)
            R = np.array([[c, 0, s_], [0, 1, 0], [-s_, 0, c]])  # R_y(pitch)
            mp = mp.combined(MassProperties(sole.mass_kg, p_LSo, R @ sole.I_Bcm_B @ R.T))
        w(_inertial_text(mp, "      "))
        w(_bar_visual(f"{base}{end}", pts[base], pts[end], geometry))
        for o in others:
            w(_bar_visual(f"{base}{o}", pts[base], pts[o], geometry))
        if link == "shank_LKM" and sole is not None:
            w(_sole_geometry(p_LSo, sole_pitch))
        w("    </link>\n")
    return "".join(lines)


def _tree_joints_text(leg: str, local) -> str:
    """One leg's spanning-tree revolute joints."""
    lines = []
    for jname, (parent, child, point) in TREE_JOINTS.items():
        pj = local[child][point]
        parent_name = parent if parent in ("frame", "shaft") else f"{leg}_{parent}"
        lines.append(
            f"    <joint name=\"{leg}_{jname}\" type=\"revolute\">\n"
            f"      <parent>{parent_name}</parent><child>{leg}_{child}</child>\n"
            f"      <pose>{_pose_text((pj[0], 0.0, pj[1]))}</pose>\n"
            "      <axis><xyz>0 -1 0</xyz><limit><effort>0</effort></limit></axis>\n"
            "    </joint>\n")
    return "".join(lines)


def _sprung_ankle_text(geometry: LegGeometry, leg: str, sole: MassProperties, p_LSo,
                       sole_pitch) -> str:
    """A sprung ankle: the sole plate as the body ``<leg>_sole`` (its frame the sole
    frame S, placed on the shank where the rigid ankle holds it, so that the ankle
    angle is zero there) and the revolute joint ``<leg>_ankle`` at M, axis -y as
    every joint's.  The spring is SDFormat's ``spring_stiffness`` about
    ``spring_reference`` (Drake's parser makes it a ``RevoluteSpring``), the damper
    the joint's ``damping``; the stops are the joint's position limits, which Drake
    enforces in discrete mode only (SAP's limit constraints; a continuous plant
    ignores them with a warning, see :func:`add_machine`)."""
    a = geometry.ankle
    p_SoM = ankle_point_in_sole(geometry)
    return (f"    <link name=\"{leg}_{SOLE}\">\n"
            f"      <pose relative_to=\"{leg}_shank_LKM\">{_pose_text(p_LSo, pitch=sole_pitch)}"
            "</pose>\n"
            + _inertial_text(sole, "      ")
            + _sole_geometry(np.zeros(3), 0.0)
            + "    </link>\n"
            f"    <joint name=\"{leg}_{ANKLE_JOINT[0]}\" type=\"revolute\">\n"
            f"      <parent>{leg}_shank_LKM</parent><child>{leg}_{SOLE}</child>\n"
            f"      <pose>{_pose_text(p_SoM)}</pose>\n"
            "      <axis><xyz>0 -1 0</xyz>\n"
            f"        <limit><lower>{a.lower_stop_rad:.17g}</lower>"
            f"<upper>{a.upper_stop_rad:.17g}</upper><effort>0</effort></limit>\n"
            f"        <dynamics><damping>{a.damping_Nm_s_rad:.17g}</damping>"
            f"<spring_reference>{a.neutral_angle_rad:.17g}</spring_reference>"
            f"<spring_stiffness>{a.stiffness_Nm_rad:.17g}</spring_stiffness></dynamics>\n"
            "      </axis>\n"
            "    </joint>\n")


def _loop_closures_text(leg: str, local, closure: str) -> str:
    """One leg's loop closures: ball constraints, or stiff bushings."""
    lines = []
    w = lines.append
    for cname, (body_a, body_b, point) in LOOP_JOINTS.items():
        pa, pb = local[body_a][point], local[body_b][point]
        if closure == "ball":
            w(f"    <!-- loop {leg}_{cname}: point {point} of {body_a} on {body_b} -->\n"
              "    <drake:ball_constraint>\n"
              f"      <drake:ball_constraint_body_A>{leg}_{body_a}</drake:ball_constraint_body_A>\n"
              f"      <drake:ball_constraint_body_B>{leg}_{body_b}</drake:ball_constraint_body_B>\n"
              f"      <drake:ball_constraint_p_AP>{pa[0]:.17g} 0 {pa[1]:.17g}</drake:ball_constraint_p_AP>\n"
              f"      <drake:ball_constraint_p_BQ>{pb[0]:.17g} 0 {pb[1]:.17g}</drake:ball_constraint_p_BQ>\n"
              "    </drake:ball_constraint>\n")
            continue
        # Bushing frames with z along the hinge axis (roll pi/2), so the free
        # planar rotation is yaw and never meets the roll-pitch-yaw gimbal lock.
        for body, pp in ((body_a, pa), (body_b, pb)):
            w(f"    <frame name=\"{leg}_{cname}_on_{body}\" attached_to=\"{leg}_{body}\">\n"
              f"      <pose>{_pose_text((pp[0], 0.0, pp[1]), roll=math.pi / 2)}</pose>\n"
              "    </frame>\n")
        k, d = BUSHING_STIFFNESS_N_M, BUSHING_DAMPING_N_S_M
        w("    <drake:linear_bushing_rpy>\n"
          f"      <drake:bushing_frameA>{leg}_{cname}_on_{body_a}</drake:bushing_frameA>\n"
          f"      <drake:bushing_frameC>{leg}_{cname}_on_{body_b}</drake:bushing_frameC>\n"
          "      <drake:bushing_torque_stiffness>0 0 0</drake:bushing_torque_stiffness>\n"
          "      <drake:bushing_torque_damping>0 0 0</drake:bushing_torque_damping>\n"
          f"      <drake:bushing_force_stiffness>{k:g} {k:g} {k:g}</drake:bushing_force_stiffness>\n"
          f"      <drake:bushing_force_damping>{d:g} {d:g} {d:g}</drake:bushing_force_damping>\n"
          "    </drake:linear_bushing_rpy>\n")
    return "".join(lines)


def _sole_geometry(p_LSo, pitch) -> str:
    pose = _pose_text(p_LSo, pitch=pitch)
    size = f"{SOLE_LENGTH_M:g} {SOLE_WIDTH_M:g} {SOLE_THICKNESS_M:g}"
    return (f"      <visual name=\"sole\"><pose>{pose}</pose><geometry><box><size>{size}"
            "</size></box></geometry><material><diffuse>0.15 0.15 0.15 1</diffuse>"
            "</material></visual>\n"
            f"      <collision name=\"sole\"><pose>{pose}</pose><geometry><box><size>{size}"
            "</size></box></geometry>\n"
            "        <drake:proximity_properties>\n"
            "          <drake:compliant_hydroelastic/>\n"
            f"          <drake:hydroelastic_modulus>{SOLE_HYDROELASTIC_MODULUS_PA:g}</drake:hydroelastic_modulus>\n"
            f"          <drake:hunt_crossley_dissipation>{SOLE_HUNT_CROSSLEY_DISSIPATION_S_M:g}</drake:hunt_crossley_dissipation>\n"
            f"          <drake:mu_dynamic>{SOLE_MU_DYNAMIC:g}</drake:mu_dynamic>\n"
            f"          <drake:mu_static>{SOLE_MU_STATIC:g}</drake:mu_static>\n"
            "        </drake:proximity_properties>\n"
            "      </collision>\n")


def _header(geometry: LegGeometry, legs, closure, source) -> str:
    L = geometry.lengths
    masses = link_mass_properties(geometry)
    lines = [
        f"  exodrake model: {' and '.join(legs)} leg{'s' if len(legs) > 1 else ''}, "
        "loops closed by " + {"ball": "drake:ball_constraint", "bushing": "drake:linear_bushing_rpy",
                              "none": "nothing (spanning tree only)"}[closure] + ".",
        "  GENERATED by `exodrake sdf` from " + (source or "a geometry file") + "; do not edit.",
        "",
        "  Frames: W has its origin at the crank pivot A, x forward, z up, y to the left.",
        "  Every link frame has its origin at the link's base point and +x along its base",
        "  line (the link at angle phi is W rotated by -phi about +y); every revolute axis",
        "  is -y, so positive joint angles are counter-clockwise in the x-z plane.",
        "  Zero configuration: the closed-form assembly at crank angle 0 (left leg) and",
        "  pi (right leg); legs in the planes y = +/- leg_spacing/2 = "
        f"+/-{geometry.leg_spacing_m / 2:g} m.",
        "",
        "  Loops (4 per leg) are cut at C (coupler-rocker), G (link4-thigh),",
        "  I (link7-link6) and K (link8-shank) and closed by a constraint between the",
        "  named bodies at that point; only shaft_A is actuated (passive joints have",
        "  effort limit 0).",
        "",
        f"  Lengths [m]: AB {L.AB_m:.6f}  BC {L.BC_m:.6f}  CE {L.CE_m:.6f}  DG {L.DG_m:.6f}",
        f"  FG {L.FG_m:.6f}  FI {L.FI_m:.6f}  HI {L.HI_m:.6f}  JK {L.JK_m:.6f}  LK {L.LK_m:.6f}",
        "  Inertias: solid bars pin-to-pin, profile "
        f"{geometry.profile.width_m * 1e3:g} x {geometry.profile.thickness_m * 1e3:g} mm, "
        f"density {geometry.profile.density_kg_m3:g} kg/m^3, with each pin's fitted",
        "  bearings on the joint's distal link and the shaft's in the frame",
        "  (analyses/fitted_bearings.yaml: " + ", ".join(
            f"{j} {b.count} x {b.designation}" for j, b in load_fitted_bearings().items())
        + ")",
        "  (exodrake/machine/mass_properties.py); link masses [kg]: "
        + ", ".join(f"{k} {v.mass_kg:.3f}" for k, v in masses.items()) + ".",
        *_sole_header_lines(geometry),
        "  The human leg's segment masses are not in this file: they are set per patient",
        "  as parameters of the plant's context (exodrake.model.plant.set_patient_masses).",
        "",
    ]
    return "\n".join(lines)


def _sole_header_lines(geometry: LegGeometry) -> list:
    size = f"{SOLE_LENGTH_M:g} x {SOLE_WIDTH_M:g} x {SOLE_THICKNESS_M:g} m"
    if not has_sole_body(geometry.ankle.kind):
        return [f"  The shank carries a {size} "
                "aluminium sole plate with a compliant hydroelastic contact box."]
    a = geometry.ankle
    return [
        f"  Sprung ankle: a {size} aluminium sole plate with a compliant hydroelastic",
        "  contact box is the body <leg>_sole (frame S: origin at the plate's centroid, x",
        "  along it), on the revolute joint <leg>_ankle at M (angle 0 where a rigid ankle",
        "  holds the sole, + dorsiflexion): spring "
        f"{a.stiffness_Nm_rad:g} N m/rad to {a.neutral_angle_rad:g} rad, damping "
        f"{a.damping_Nm_s_rad:g} N m s/rad,",
        f"  stops (joint limits) [{a.lower_stop_rad:g}, {a.upper_stop_rad:g}] rad.",
    ]


def sdf_files(geometry: LegGeometry, source: str = "") -> dict[str, str]:
    """File name -> text of every model file in sdf/."""
    return {
        "exoskeleton.sdf": sdf_text(geometry, closure="ball", source=source),
        "exoskeleton_bushing.sdf": sdf_text(geometry, closure="bushing", source=source),
        "leg.sdf": sdf_text(geometry, legs=("left",), closure="ball", source=source),
    }


# ---------------------------------------------------------------------------
# Plant
@dataclasses.dataclass
class Machine:
    """A finalized plant of the machine and the handles every stage needs."""

    plant: object  # pydrake MultibodyPlant
    scene_graph: object
    model_instance: object
    legs: tuple
    frame_free: bool  # True when the frame translates (walking)
    ankle_kind: str = "rigid"  # the geometry's ankle.kind: "sprung" adds each leg's sole body

    def body(self, name):
        return self.plant.GetBodyByName(name, self.model_instance)

    def joint(self, name):
        return self.plant.GetJointByName(name, self.model_instance)


def add_machine(builder_or_plant, geometry: LegGeometry, *, legs=LEGS, closure="ball",
                frame_free=False, scene_graph=None, finalize=True) -> Machine:
    """Parse the generated SDF into a plant (frame welded, or free to translate in x
    and z without rotating), optionally finalize, and return the handles."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.tree import PrismaticJoint, SpatialInertia, UnitInertia

    plant = builder_or_plant
    parser = Parser(plant)
    parser.SetAutoRenaming(False)
    text = sdf_text(geometry, legs=legs, closure=closure)
    (instance,) = parser.AddModelsFromString(text, "sdf")
    frame = plant.GetBodyByName("frame", instance)
    if not frame_free:
        plant.WeldFrames(plant.world_frame(), frame.body_frame())
    else:
        # x then z prismatic pair through a massless-ish carriage; no rotation.
        carriage = plant.AddRigidBody(
            "carriage", instance,
            SpatialInertia(1e-3, np.zeros(3), UnitInertia.SolidSphere(0.01)))
        plant.AddJoint(PrismaticJoint("frame_x", plant.world_frame(),
                                      carriage.body_frame(), [1.0, 0.0, 0.0]))
        plant.AddJoint(PrismaticJoint("frame_z", carriage.body_frame(),
                                      frame.body_frame(), [0.0, 0.0, 1.0]))
    if has_sole_body(geometry.ankle.kind) and plant.time_step() == 0.0:
        # Drake enforces joint limits in discrete mode only and warns about every
        # continuous plant that has some.  The continuous plants are the frame-fixed
        # analyses, which hold the ankle at its neutral angle inside its stops.
        for leg in legs:
            ankle = plant.GetJointByName(f"{leg}_{ANKLE_JOINT[0]}", instance)
            ankle.set_position_limits([-np.inf], [np.inf])
    if finalize:
        plant.Finalize()
    return Machine(plant, scene_graph, instance, tuple(legs), frame_free, geometry.ankle.kind)


def build_plant(geometry: LegGeometry, *, legs=LEGS, closure="ball", frame_free=False,
                time_step_s=0.0, discrete_contact_approximation="sap"):
    """A standalone finalized plant (no diagram) for kinematics and inverse dynamics."""
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(time_step_s)
    if time_step_s > 0:
        plant.set_discrete_contact_approximation(
            _approximation(discrete_contact_approximation))
    return add_machine(plant, geometry, legs=legs, closure=closure, frame_free=frame_free)


def _approximation(name):
    from pydrake.multibody.plant import DiscreteContactApproximation

    return {"sap": DiscreteContactApproximation.kSap,
            "lagged": DiscreteContactApproximation.kLagged,
            "similar": DiscreteContactApproximation.kSimilar}[name]


def set_patient_masses(machine: Machine, context, extra: dict[str, MassProperties]) -> None:
    """Add mass properties (e.g. the human segments, in the body frames) to bodies as
    parameters of ``context``: body name -> MassProperties in that body's frame.
    Replaces any earlier call (starts from the default, exoskeleton-only inertia)."""
    from pydrake.multibody.tree import RotationalInertia, SpatialInertia

    plant = machine.plant
    default = plant.CreateDefaultContext()
    for name, mp in extra.items():
        body = machine.body(name)
        M0 = body.CalcSpatialInertiaInBodyFrame(default)  # about Bo, in B
        c0 = np.array(M0.get_com())
        base = MassProperties(M0.get_mass(), c0,
                              M0.Shift(c0).CalcRotationalInertia().CopyToFullMatrix3())
        total = base.combined(mp)
        I = RotationalInertia(*np.diag(total.I_Bcm_B), total.I_Bcm_B[0, 1],
                              total.I_Bcm_B[0, 2], total.I_Bcm_B[1, 2])
        M = SpatialInertia.MakeFromCentralInertia(total.mass_kg, total.p_BoBcm_B, I)
        body.SetSpatialInertiaInBodyFrame(context, M)
