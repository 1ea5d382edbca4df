"""The machine in OpenSim's formats: an ``.osim`` model, its motion as a ``.mot``
and a run's loads as ``.sto`` files.

Interop beside stage 3 (the model): the same bodies, masses, inertias, joints and
loop closures as the SDF of :mod:`exodrake.model.plant`, from the same functions
(:mod:`exodrake.machine.mass_properties`, :func:`exodrake.model.plant.reference_poses`,
:func:`exodrake.model.plant.frame_mass_properties`), written for OpenSim 4.

:func:`osim_text` writes one block per element of the ``.osim`` document in the order OpenSim reads it (ground, bodies, joints,
constraints, forces), as :func:`exodrake.model.plant.sdf_text` writes the SDF.

Why the XML is generated here, not built with the OpenSim API: the export then
needs no OpenSim installation (the ``opensim`` wheel is some 280 MB installed), its
bytes are deterministic and it carries its own frames and provenance as comments,
like the SDF.  The OpenSim package (extra ``[opensim]``) is used by the tests,
which load the file, initialize it, replay the ``.mot`` and compare the markers
with our kinematics.

Frames
------
OpenSim's ground G: origin at the crank pivot A, x forward, y up, z to the right.
Our world W (every other output): origin at A, x forward, y to the left, z up.
They share the origin and::

    R_GW = R_x(-pi/2) = [[1, 0, 0], [0, 0, 1], [0, -1, 0]],   p_G = R_GW p_W     (G1)

so (x, y, z)_G = (x_W, z_W, -y_W): the left leg (y_W = +s/2) is at z_G = -s/2.
Every body frame is the SDF's link frame (:mod:`exodrake.machine.mass_properties`), so the
masses, centres of mass and inertias are copied as they are; only the weld of the
``frame`` body to ground carries R_GW (orientation -pi/2 about x).  Each pin joint's
frames have their z axis along the SDF revolute axis -y_B (orientation
R_BJ = R_y(phi_B) R_x(pi/2) on a link at reference angle phi_B), so a coordinate's
value is the SDF joint's angle: counter-clockwise in the x-z plane of W (x right,
z up), about +z of G, zero at the SDF's zero configuration (the closed-form assembly
at crank angle 0 for the left leg, pi for the right).

Loops: each of the four loops of a leg is cut at the same joint as in the SDF (C, G,
I, K) and closed at that point between the same two bodies by a
``PointOnLineConstraint``: the point of body B stays on the line through the point
of body A along the hinge axis (y of A).  That is the two in-plane equations of
the SDF's ball constraint without its third, out-of-plane one, which the planar
chain already satisfies: with it (``PointConstraint``) the 17 coordinates would
carry 24 equations for 16 independent ones, and OpenSim's assembler (Ipopt) stops
with "not enough degrees of freedom" whenever the crank is locked or moved.  With
16 equations the model has exactly one degree of freedom, the crank.

A sprung ankle (:class:`exodrake.machine.geometry.Ankle`) is the pin joint
``<leg>_ankle`` at M from the shank to the body ``<leg>_sole`` (frame S, as the
SDF's sole link), its coordinate ``<leg>_ankle`` zero where a rigid ankle holds the
sole, clamped to the stops, its default the neutral angle; the spring and damper
are a ``SpringGeneralizedForce`` on it (stiffness, rest length = neutral angle,
viscosity).  The ankle is in no loop: it is an independent coordinate.

Markers: ``<leg>_<point>`` at every named point A ... M of each leg, on the body that
carries it (A, E, F on ``frame``; B on ``shaft``; the others on their first link in
:data:`exodrake.machine.mass_properties.LINK_POINTS`).

Loads (``.sto``): forces ON the distal body FROM the proximal one, expressed in G
(columns ``<joint>_on_<child>_in_ground_fx|fy|fz`` [N], the naming of OpenSim's
JointReaction analysis), and the shaft torque about +z_G [N m] (= about -y_W, the
counter-clockwise torque of ``exodrake dynamics``).
"""

from __future__ import annotations

import math

import numpy as np

from exodrake.machine.geometry import LegGeometry, y_rotation
from exodrake.machine.kinematics import POINT_NAMES, crank_samples, solve_leg
from exodrake.machine.mass_properties import (SOLE_LENGTH_M, SOLE_THICKNESS_M, SOLE_WIDTH_M,
                                              MassProperties, link_local_points,
                                              link_mass_properties, shaft_mass_properties,
                                              sole_mass_properties, sole_pose)
from exodrake.machine.topology import LINK_ANGLE_INDEX, LINK_POINTS
from exodrake.machine.topology import ANKLE_JOINT, LEGS, LOOP_JOINTS, SOLE, TREE_JOINTS, \
    has_sole_body
from exodrake.model.plant import frame_mass_properties, reference_poses

#: R_GW of eq. (G1): OpenSim ground from our world frame.
R_GW = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
GRAVITY_M_S2 = 9.81  # Drake's default, as in every other stage [m/s^2]
#: Points fixed to the frame (the pivots); every other point rides on a link.
FRAME_POINTS = ("A", "E", "F")
#: The one independent coordinate: the crank.  Every other coordinate is marked free
#: to satisfy the constraints, so OpenSim's assembler (``Model.assemble``, which a
#: script or viewer calls after setting coordinates) keeps the crank where it was
#: set and moves the others onto the loops.  Without the mark every coordinate is a
#: goal of equal weight and the assembler, which tracks from its previous solution,
#: can trade crank angle for the others and land on another crank angle.
INDEPENDENT_COORDINATE = "shaft_A"
#: Allowed range of every coordinate: wide, unclamped (the shaft turns fully) [rad].
COORDINATE_RANGE_RAD = (-4.0 * math.pi, 4.0 * math.pi)


def R_y(a: float) -> np.ndarray:
    """The rotation by ``a`` [rad] about +y (exodrake.machine.geometry.y_rotation)."""
    return y_rotation(a)


def R_x(a: float) -> np.ndarray:
    """The rotation by ``a`` [rad] about +x (Drake's RotationMatrix.MakeXRotation)."""
    from pydrake.math import RotationMatrix

    return RotationMatrix.MakeXRotation(float(a)).matrix()


def body_fixed_xyz(R: np.ndarray) -> np.ndarray:
    """Angles (a, b, c) [rad] with R = R_x(a) R_y(b) R_z(c): OpenSim's frame-fixed
    x-y-z ``orientation`` of a PhysicalOffsetFrame."""
    b = math.asin(max(-1.0, min(1.0, R[0, 2])))
    a = math.atan2(-R[1, 2], R[2, 2])
    c = math.atan2(-R[0, 1], R[0, 0])
    return np.array([a, b, c])


def _vec(v) -> str:
    return " ".join(f"{float(x):.17g}" for x in v)


def leg_joint_names(leg: str, ankle_kind: str = "rigid") -> list[str]:
    return [f"{leg}_{j}" for j in TREE_JOINTS] + (
        [f"{leg}_{ANKLE_JOINT[0]}"] if has_sole_body(ankle_kind) else [])


def coordinate_names(legs=LEGS, ankle_kind: str = "rigid") -> list[str]:
    """The model's coordinates, in the order of the .mot columns: the SDF joint names."""
    return ["shaft_A"] + [name for leg in legs for name in leg_joint_names(leg, ankle_kind)]


def reference_body_poses(geometry: LegGeometry) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Body name -> (R_WB, p_WoBo_W) at the zero configuration, as in the SDF."""
    out = {"frame": (np.eye(3), np.zeros(3)), "shaft": (np.eye(3), np.zeros(3))}
    for leg, pose in reference_poses(geometry).items():
        for link, (base, _, _) in LINK_POINTS.items():
            p = pose.p_W[base]
            out[f"{leg}_{link}"] = (R_y(-pose.phi[link]), np.array([p[0], pose.y_m, p[1]]))
        if has_sole_body(geometry.ankle.kind):
            R_WL, p_WL = out[f"{leg}_shank_LKM"]
            p_LSo, pitch = sole_pose(geometry)
            out[f"{leg}_{SOLE}"] = (R_WL @ R_y(pitch), p_WL + R_WL @ p_LSo)
    return out


def _leg_y_m(geometry: LegGeometry, leg: str) -> float:
    return geometry.leg_spacing_m / 2 if leg == "left" else -geometry.leg_spacing_m / 2


def point_carriers(geometry: LegGeometry, leg: str) -> dict[str, tuple[str, np.ndarray]]:
    """Point name -> (body, p_BoP_B [m]) of the body carrying each marker of ``leg``."""
    local = link_local_points(geometry)
    y = _leg_y_m(geometry, leg)
    out = {}
    for name in FRAME_POINTS:
        p = getattr(geometry.pivots, name).array()
        out[name] = ("frame", np.array([p[0], y, p[1]]))
    sign = 1.0 if leg == "left" else -1.0
    out["B"] = ("shaft", np.array([sign * geometry.lengths.AB_m, y, 0.0]))
    for link in LINK_POINTS:
        for pname, uv in local[link].items():
            out.setdefault(pname, (f"{leg}_{link}", np.array([uv[0], 0.0, uv[1]])))
    return {p: out[p] for p in POINT_NAMES}


def body_mass_properties(geometry: LegGeometry, extra: dict[str, MassProperties] | None = None
                         ) -> dict[str, MassProperties]:
    """Every body's mass properties in its frame, as the SDF has them (the shank
    with its sole plate), plus ``extra`` (body name -> MassProperties in that body's
    frame, e.g. the patient's segments from
    :func:`exodrake.dynamics.inverse_dynamics.human_body_masses`)."""
    masses = link_mass_properties(geometry)
    sole = sole_mass_properties()
    p_LSo, pitch = sole_pose(geometry)
    R = R_y(pitch)
    out = {"frame": frame_mass_properties(geometry), "shaft": shaft_mass_properties(geometry)}
    sprung = has_sole_body(geometry.ankle.kind)
    for leg in LEGS:
        for link in LINK_POINTS:
            mp = masses[link]
            if link == "shank_LKM" and not sprung:
                mp = mp.combined(MassProperties(sole.mass_kg, p_LSo, R @ sole.I_Bcm_B @ R.T))
            out[f"{leg}_{link}"] = mp
        if sprung:
            out[f"{leg}_{SOLE}"] = sole
    for name, mp in (extra or {}).items():
        out[name] = out[name].combined(mp)
    return out


def osim_text(geometry: LegGeometry, *, extra_masses: dict[str, MassProperties] | None = None,
              source: str = "", patient: str = "") -> str:
    """The OpenSim 4 model (``.osim`` XML) of the two-leg machine, frame welded to
    ground (module docstring for frames, joints, constraints and markers)."""
    masses = body_mass_properties(geometry, extra_masses)
    local = link_local_points(geometry)
    return "".join([
        '<?xml version="1.0" encoding="UTF-8" ?>\n',
        "<!--\n" + _header(geometry, source, patient, masses) + "-->\n",
        '<OpenSimDocument Version="40000">\n',
        '  <Model name="exoskeleton">\n',
        f"    <gravity>0 {-GRAVITY_M_S2:.17g} 0</gravity>\n",
        '    <Ground name="ground"/>\n',
        _body_set_xml(masses, display_boxes(geometry)),
        _joint_set_xml(reference_body_poses(geometry), local, geometry),
        _constraint_set_xml(local),
        _ankle_spring_xml(geometry),
        _marker_set_xml(geometry),
        "  </Model>\n</OpenSimDocument>\n"])


def _body_set_xml(masses: dict[str, MassProperties], shapes: dict[str, list]) -> str:
    """Every body with its mass, centre of mass and inertia about it in its own
    frame [kg, m, kg m^2], and its display boxes."""
    lines = ['    <BodySet name="bodyset">\n      <objects>\n']
    w = lines.append
    for name, mp in masses.items():
        I = mp.I_Bcm_B
        w(f'        <Body name="{name}">\n')
        if shapes.get(name):
            w("          <components>\n")
            for box in shapes[name]:
                w(f'            <PhysicalOffsetFrame name="{box[0]}">\n'
                  "              <socket_parent>..</socket_parent>\n"
                  f"              <translation>{_vec(box[1])}</translation>\n"
                  f"              <orientation>0 {box[2]:.17g} 0</orientation>\n"
                  f'              <attached_geometry><Brick name="{box[0]}_geometry">'
                  f"<Appearance><color>{box[4]}</color></Appearance>"
                  f"<half_lengths>{_vec(np.asarray(box[3]) / 2)}</half_lengths></Brick>"
                  "</attached_geometry>\n"
                  "            </PhysicalOffsetFrame>\n")
            w("          </components>\n")
        w(f"          <mass>{mp.mass_kg:.17g}</mass>\n"
          f"          <mass_center>{_vec(mp.p_BoBcm_B)}</mass_center>\n"
          f"          <inertia>{_vec([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])}"
          "</inertia>\n"
          "        </Body>\n")
    w("      </objects>\n    </BodySet>\n")
    return "".join(lines)


def _joint_set_xml(poses: dict[str, tuple[np.ndarray, np.ndarray]], local: dict,
                   geometry: LegGeometry) -> str:
    """The frame's weld to ground (the only place R_GW appears) and a pin joint per
    tree joint, its frames' z along -y_W at the reference pose; every coordinate
    but the crank free to satisfy the constraints (INDEPENDENT_COORDINATE)."""
    R_x90 = R_x(math.pi / 2)

    def offset(name, body, p_W):
        """A joint frame at point p_W [m] of ``body``, z along -y_W, at reference."""
        R_WB, p_WoBo_W = poses[body]
        return (f'            <PhysicalOffsetFrame name="{name}">\n'
                f"              <socket_parent>/bodyset/{body}</socket_parent>\n"
                f"              <translation>{_vec(R_WB.T @ (p_W - p_WoBo_W))}</translation>\n"
                f"              <orientation>{_vec(body_fixed_xyz(R_WB.T @ R_x90))}"
                "</orientation>\n"
                "            </PhysicalOffsetFrame>\n")

    lines = ['    <JointSet name="jointset">\n      <objects>\n']
    w = lines.append
    w('        <WeldJoint name="frame_weld">\n'
      "          <socket_parent_frame>ground_offset</socket_parent_frame>\n"
      "          <socket_child_frame>frame_offset</socket_child_frame>\n"
      "          <frames>\n"
      '            <PhysicalOffsetFrame name="ground_offset">\n'
      "              <socket_parent>/ground</socket_parent>\n"
      "              <translation>0 0 0</translation>\n"
      f"              <orientation>{_vec(body_fixed_xyz(R_GW))}</orientation>\n"
      "            </PhysicalOffsetFrame>\n"
      '            <PhysicalOffsetFrame name="frame_offset">\n'
      "              <socket_parent>/bodyset/frame</socket_parent>\n"
      "              <translation>0 0 0</translation>\n"
      "              <orientation>0 0 0</orientation>\n"
      "            </PhysicalOffsetFrame>\n"
      "          </frames>\n"
      "        </WeldJoint>\n")
    joints = [("shaft_A", "frame", "shaft", np.zeros(3))]
    for leg in LEGS:
        for jname, (parent, child, point) in TREE_JOINTS.items():
            parent_name = parent if parent in ("frame", "shaft") else f"{leg}_{parent}"
            R_WC, p_WC = poses[f"{leg}_{child}"]
            uv = local[child][point]
            joints.append((f"{leg}_{jname}", parent_name, f"{leg}_{child}",
                           p_WC + R_WC @ np.array([uv[0], 0.0, uv[1]])))
        if has_sole_body(geometry.ankle.kind):
            uv = local["shank_LKM"]["M"]
            R_WL, p_WL = poses[f"{leg}_shank_LKM"]
            joints.append((f"{leg}_{ANKLE_JOINT[0]}", f"{leg}_shank_LKM", f"{leg}_{SOLE}",
                           p_WL + R_WL @ np.array([uv[0], 0.0, uv[1]])))
    for jname, parent, child, p_W in joints:
        ankle = jname.endswith("_" + ANKLE_JOINT[0])
        a = geometry.ankle
        lo, hi = (a.lower_stop_rad, a.upper_stop_rad) if ankle else COORDINATE_RANGE_RAD
        free = jname != INDEPENDENT_COORDINATE and not ankle
        w(f'        <PinJoint name="{jname}">\n'
          f"          <socket_parent_frame>{parent}_offset</socket_parent_frame>\n"
          f"          <socket_child_frame>{child}_offset</socket_child_frame>\n"
          "          <coordinates>\n"
          f'            <Coordinate name="{jname}">\n'
          f"              <default_value>{a.neutral_angle_rad if ankle else 0:.17g}</default_value>\n"
          f"              <range>{lo:.17g} {hi:.17g}</range>\n"
          f"              <clamped>{str(ankle).lower()}</clamped>\n"
          f"              <is_free_to_satisfy_constraints>{str(free).lower()}"
          "</is_free_to_satisfy_constraints>\n"
          "            </Coordinate>\n"
          "          </coordinates>\n"
          "          <frames>\n")
        w(offset(f"{parent}_offset", parent, p_W))
        w(offset(f"{child}_offset", child, p_W))
        w("          </frames>\n        </PinJoint>\n")
    w("      </objects>\n    </JointSet>\n")
    return "".join(lines)


def _ankle_spring_xml(geometry: LegGeometry) -> str:
    """A sprung ankle's spring and damper: a SpringGeneralizedForce on each
    ankle coordinate (nothing on a rigid ankle)."""
    if not has_sole_body(geometry.ankle.kind):
        return ""
    a = geometry.ankle
    lines = ['    <ForceSet name="forceset">\n      <objects>\n']
    for leg in LEGS:
        lines.append(
            f'        <SpringGeneralizedForce name="{leg}_ankle_spring">\n'
            f"          <coordinate>{leg}_{ANKLE_JOINT[0]}</coordinate>\n"
            f"          <stiffness>{a.stiffness_Nm_rad:.17g}</stiffness>\n"
            f"          <rest_length>{a.neutral_angle_rad:.17g}</rest_length>\n"
            f"          <viscosity>{a.damping_Nm_s_rad:.17g}</viscosity>\n"
            "        </SpringGeneralizedForce>\n")
    lines.append("      </objects>\n    </ForceSet>\n")
    return "".join(lines)


def _constraint_set_xml(local: dict) -> str:
    """Each loop closed at its cut point by a PointOnLineConstraint along the hinge
    axis (the two in-plane equations of the SDF's ball constraint)."""
    lines = ['    <ConstraintSet name="constraintset">\n      <objects>\n']
    for leg in LEGS:
        for cname, (body_a, body_b, point) in LOOP_JOINTS.items():
            pa, pb = local[body_a][point], local[body_b][point]
            lines.append(
                f'        <PointOnLineConstraint name="{leg}_{cname}">\n'
                f"          <socket_line_body>/bodyset/{leg}_{body_a}</socket_line_body>\n"
                f"          <socket_follower_body>/bodyset/{leg}_{body_b}</socket_follower_body>\n"
                "          <line_direction_vec>0 1 0</line_direction_vec>\n"
                f"          <point_on_line>{_vec([pa[0], 0.0, pa[1]])}</point_on_line>\n"
                f"          <point_on_follower>{_vec([pb[0], 0.0, pb[1]])}</point_on_follower>\n"
                "        </PointOnLineConstraint>\n")
    lines.append("      </objects>\n    </ConstraintSet>\n")
    return "".join(lines)


def _marker_set_xml(geometry: LegGeometry) -> str:
    """A marker ``<leg>_<point>`` at every named point, on the body that carries it."""
    lines = ['    <MarkerSet name="markerset">\n      <objects>\n']
    for leg in LEGS:
        for pname, (body, p_B) in point_carriers(geometry, leg).items():
            lines.append(f'        <Marker name="{leg}_{pname}">\n'
                         f"          <socket_parent_frame>/bodyset/{body}</socket_parent_frame>\n"
                         f"          <location>{_vec(p_B)}</location>\n"
                         "        </Marker>\n")
    lines.append("      </objects>\n    </MarkerSet>\n")
    return "".join(lines)


LINK_COLOR = "0.7 0.72 0.75"
CRANK_COLOR = "0.85 0.45 0.1"
FRAME_COLOR = "0.3 0.3 0.35"
SOLE_COLOR = "0.15 0.15 0.15"


def display_boxes(geometry: LegGeometry) -> dict[str, list]:
    """Body -> boxes drawn in OpenSim, as the SDF's visuals: (name, p_BoBox_B [m],
    pitch [rad] (the box is B rotated by pitch about y), size (x, y, z) [m], colour).
    Every bar runs pin to pin in the profile's width (in the plane) and thickness
    (along y).  For display only; the inertias are :func:`body_mass_properties`."""
    prof = geometry.profile
    local = link_local_points(geometry)
    s = geometry.leg_spacing_m

    def bar(name, p0, p1, y, color):
        d = np.asarray(p1, float) - np.asarray(p0, float)
        mid = 0.5 * (np.asarray(p0, float) + np.asarray(p1, float))
        return (name, np.array([mid[0], y, mid[1]]), -math.atan2(d[1], d[0]),
                (float(np.hypot(*d)), prof.thickness_m, prof.width_m), color)

    L = geometry.lengths.AB_m
    out = {"frame": [("cross_tube", np.zeros(3), 0.0, (0.04, s + 0.2, 0.04), FRAME_COLOR)],
           "shaft": [bar("left_crank_AB", (0.0, 0.0), (L, 0.0), s / 2, CRANK_COLOR),
                     bar("right_crank_AB", (0.0, 0.0), (-L, 0.0), -s / 2, CRANK_COLOR)]}
    p_LSo, sole_pitch = sole_pose(geometry)
    for leg in LEGS:
        for link, (base, end, others) in LINK_POINTS.items():
            pts = local[link]
            boxes = [bar(f"{base}{o}", pts[base], pts[o], 0.0, LINK_COLOR)
                     for o in [end, *others]]
            out[f"{leg}_{link}"] = boxes
        sole_box = ("sole", np.zeros(3), 0.0, (SOLE_LENGTH_M, SOLE_WIDTH_M, SOLE_THICKNESS_M),
                    SOLE_COLOR)
        if has_sole_body(geometry.ankle.kind):
            out[f"{leg}_{SOLE}"] = [sole_box]
        else:
            out[f"{leg}_shank_LKM"].append(("sole", p_LSo, sole_pitch, *sole_box[3:]))
    return out


def _header(geometry: LegGeometry, source: str, patient: str, masses: dict) -> str:
    s = geometry.leg_spacing_m
    out = [
        "  exodrake model of the two-leg exoskeleton for OpenSim 4, frame welded to ground.",
        "  GENERATED by `exodrake export opensim` from " + (source or "a geometry file")
        + "; do not edit.",
        "  Same bodies, masses, inertias, joints and loop cuts as sdf/exoskeleton.sdf",
        "  (exodrake/model/plant.py, exodrake/machine/mass_properties.py).",
        "",
        "  Frames: OpenSim ground G has its origin at the crank pivot A, x forward, y up,",
        "  z to the right.  exodrake's world W: origin at A, x forward, y to the left,",
        "  z up.  p_G = R_GW p_W with R_GW = R_x(-pi/2) = [[1,0,0],[0,0,1],[0,-1,0]]:",
        "  (x, y, z)_G = (x_W, z_W, -y_W).  The left leg is in the plane",
        f"  z_G = {-s / 2:g} m, the right leg in z_G = {s / 2:g} m.",
        "  Every body frame is the SDF's link frame; the weld frame_weld carries R_GW.",
        "  Pin joints rotate about the SDF axis -y_B (+z of G): positive is",
        "  counter-clockwise seen from the right side, OpenSim's default view (from",
        "  +z of G: x forward to the right, y up).",
        "  Coordinate zero: the SDF zero configuration (closed-form assembly at crank",
        "  angle 0 for the left leg, pi for the right).  Angles in rad.",
        "",
        "  Loops (4 per leg) are cut at C (coupler-rocker), G (link4-thigh), I",
        "  (link7-link6) and K (link8-shank) and closed by PointOnLineConstraints: the",
        "  point of the second body on the hinge-axis line through the point of the",
        "  first (the two in-plane equations; 16 in all, so one degree of freedom).",
        "  Markers <leg>_A ... <leg>_M at every named point of each leg.",
        "",
        "  Masses [kg]: " + ", ".join(f"{k} {v.mass_kg:.4f}" for k, v in masses.items()) + ".",
        "  " + (patient or "Exoskeleton only (no patient segments)."),
        "",
    ]
    return "\n".join(out)


# ---------------------------------------------------------------------------
# Motion and loads
def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def coordinates_over_revolution(geometry: LegGeometry, samples: int,
                                crank_speed_rad_s: float) -> tuple[np.ndarray, dict]:
    """(time_s (N,), coordinate name -> (N,) value [rad]) over one revolution on the
    samples of ``exodrake kinematics`` (crank angles :func:`crank_samples`, constant
    speed from phi1 = 0 at t = 0), from the closed form: a pin's angle is its child's
    link angle minus its parent's, less the same at the zero configuration."""
    phi1 = crank_samples(samples)
    time_s = phi1 / crank_speed_rad_s
    coords = {"shaft_A": phi1.copy()}
    for leg, offset in (("left", 0.0), ("right", math.pi)):
        kin = solve_leg(geometry, phi1 + offset, crank_speed_rad_s, 0.0)
        ref = solve_leg(geometry, [offset])

        def angle(body, k):
            if body == "frame":
                return np.zeros(samples) if k is kin else np.zeros(1)
            if body == "shaft":
                return (phi1 if k is kin else np.zeros(1))
            return k.phi[LINK_ANGLE_INDEX[body]]

        for jname, (parent, child, _) in TREE_JOINTS.items():
            q = (angle(child, kin) - angle(parent, kin)) - (angle(child, ref) - angle(parent, ref))
            coords[f"{leg}_{jname}"] = _wrap(q)
        if has_sole_body(geometry.ankle.kind):  # held at its neutral angle, frame fixed
            coords[f"{leg}_{ANKLE_JOINT[0]}"] = np.full(samples, geometry.ankle.neutral_angle_rad)
    return time_s, coords


def markers_over_revolution_G(geometry: LegGeometry, samples: int) -> dict[str, np.ndarray]:
    """Marker name -> (N, 3) p_GoP_G [m] from the closed form, for the same samples."""
    phi1 = crank_samples(samples)
    out = {}
    for leg, offset in (("left", 0.0), ("right", math.pi)):
        kin = solve_leg(geometry, phi1 + offset)
        y = _leg_y_m(geometry, leg)
        for p in POINT_NAMES:
            xz = kin.p_AoP_W[p]
            p_W = np.column_stack([xz[:, 0], np.full(samples, y), xz[:, 1]])
            out[f"{leg}_{p}"] = p_W @ R_GW.T
    return out


def storage_text(name: str, time_s: np.ndarray, columns: dict, *, in_degrees: bool = False,
                 comment: str = "") -> str:
    """An OpenSim Storage file (``.mot`` / ``.sto``, version 1, tab separated)."""
    names = list(columns)
    data = np.column_stack([np.asarray(time_s, float)] + [np.asarray(columns[c], float)
                                                          for c in names])
    head = [name, "version=1", f"nRows={data.shape[0]}", f"nColumns={data.shape[1]}",
            f"inDegrees={'yes' if in_degrees else 'no'}"]
    if comment:
        head += [line for line in comment.splitlines()]
    head.append("endheader")
    body = ["\t".join(["time"] + names)]
    body += ["\t".join(f"{v:.15g}" for v in row) for row in data]
    return "\n".join(head + body) + "\n"


def loads_in_ground(table, joint_children: dict[str, str]) -> dict[str, np.ndarray]:
    """Columns ``<joint>_on_<child>_in_ground_fx|fy|fz`` [N] from a stage table's
    ``<joint>_Fx_N``, ``<joint>_Fz_N`` (W; the planar model has no y force)."""
    out = {}
    for joint, child in joint_children.items():
        fx = table[f"{joint}_Fx_N"].to_numpy(float)
        fz = table[f"{joint}_Fz_N"].to_numpy(float)
        F_W = np.column_stack([fx, np.zeros_like(fx), fz])
        F_G = F_W @ R_GW.T
        for k, axis in enumerate("xyz"):
            out[f"{joint}_on_{child}_in_ground_f{axis}"] = F_G[:, k]
    return out


def joint_children() -> dict[str, str]:
    """Every joint of a stage table -> the distal body its force acts on (a sprung
    ankle's too: a table without it leaves it out)."""
    out = {"shaft_A": "shaft"}
    for leg in LEGS:
        out[f"{leg}_{ANKLE_JOINT[0]}"] = f"{leg}_{SOLE}"
        for j, (_, child, _) in TREE_JOINTS.items():
            out[f"{leg}_{j}"] = f"{leg}_{child}"
        for j, (_, body_b, _) in LOOP_JOINTS.items():
            out[f"{leg}_{j}"] = f"{leg}_{body_b}"
    return out
