"""Mass, centre of mass and inertia of every exoskeleton body, from the geometry's
link profile and material.  One definition, used by the SDF generator
(:mod:`exodrake.model.plant`) and by the independent Newton-Euler check
(:mod:`exodrake.dynamics.newton_euler`), so the two routes model the same machine.

Link frames
-----------
Each moving link i has a frame L_i with origin at its base point (the first
point of its name: A for the crank, B for the coupler BCD, E for the rocker,
D for link 4, F for the thigh and for link 6, H for link 7, J for link 8, L for
the shank), +x along its base line (the direction whose angle is phi_i), +y
along world +y (the hinge axis), +z in the plane, 90 deg counter-clockwise of
+x.  A link at angle phi is the world frame rotated by -phi about +y.  A point
with link coordinates (u, v) (:class:`~exodrake.machine.geometry.LocalPoint`) is at
(u, 0, v) in L_i.

How the inertias are derived
----------------------------
Every link is made of solid rectangular bars of the profile's width (in the
plane, perpendicular to the bar), thickness (along y) and density, running
pin-centre to pin-centre: one bar for a binary link, two bars from the base point
for a ternary link.  A bar of length l, width w, thickness t and mass
m = rho l w t has, about its centroid, in axes (along, out of plane, in plane):
Ixx = m (w^2 + t^2) / 12, Iyy = m (l^2 + w^2) / 12, Izz = m (l^2 + t^2) / 12;
bars are combined with the parallel-axis theorem.  Every pin's fitted bearings
(:mod:`exodrake.machine.pin_bearings`) sit on the joint's distal link, centred on
the pin; bosses and fasteners are neglected.  The shaft body is both cranks plus a
steel tube between the two leg planes.  The sole is an aluminium plate fixed to
the shank at the foot point M (its frame documented in :func:`sole_pose`), or,
on a sprung ankle (:class:`exodrake.machine.geometry.Ankle`), the plate alone is
the body ``sole`` hinged to the shank at M, its body frame the sole frame S
(:func:`sole_mount`); the ankle joint's bearings are not modelled.
"""

from __future__ import annotations

import collections
import dataclasses

import numpy as np

from exodrake.machine.geometry import LegGeometry
from exodrake.machine.pin_bearings import FittedBearing, bearing_ring_inertia_kg_m2, \
    load_fitted_bearings
from exodrake.machine.topology import LEG_JOINTS, LINK_POINTS, has_sole_body, sole_body

#: Shaft between the two cranks: steel tube, 25 mm outer diameter, 3 mm wall
#: (density 7850 kg/m^3).
SHAFT_OUTER_DIAMETER_M = 0.025
SHAFT_WALL_M = 0.003
STEEL_DENSITY_KG_M3 = 7850.0
#: Sole plate: aluminium 6061, 0.26 m x 0.10 m x 12 mm (a foot of a 1.75 m adult is
#: 0.152 H = 0.266 m long and 0.055 H = 0.096 m wide, Winter 2009 Fig. 4.1).
SOLE_LENGTH_M, SOLE_WIDTH_M, SOLE_THICKNESS_M = 0.26, 0.10, 0.012
ALUMINIUM_DENSITY_KG_M3 = 2700.0


@dataclasses.dataclass
class MassProperties:
    """Rigid-body mass properties in a body frame B.

    mass_kg [kg]; p_BoBcm_B [m] (3,); I_Bcm_B [kg m^2] (3, 3) about the centre of mass,
    expressed in B."""

    mass_kg: float
    p_BoBcm_B: np.ndarray
    I_Bcm_B: np.ndarray

    def combined(self, other: "MassProperties") -> "MassProperties":
        m = self.mass_kg + other.mass_kg
        c = (self.mass_kg * self.p_BoBcm_B + other.mass_kg * other.p_BoBcm_B) / m
        return MassProperties(m, c, _shift(self, c) + _shift(other, c))

    @property
    def I_planar_kg_m2(self) -> float:
        """Moment of inertia about the hinge axis (y) through the centre of mass."""
        return float(self.I_Bcm_B[1, 1])


def _shift(mp: MassProperties, p: np.ndarray) -> np.ndarray:
    d = mp.p_BoBcm_B - p
    return mp.I_Bcm_B + mp.mass_kg * (np.dot(d, d) * np.eye(3) - np.outer(d, d))


def box_inertia(mass_kg: float, lx: float, ly: float, lz: float) -> np.ndarray:
    """Inertia of a solid box about its centroid, box axes [kg m^2]."""
    return mass_kg / 12.0 * np.diag([ly ** 2 + lz ** 2, lx ** 2 + lz ** 2, lx ** 2 + ly ** 2])


def bar(p0: np.ndarray, p1: np.ndarray, geometry: LegGeometry, y_m: float = 0.0
        ) -> MassProperties:
    """A solid bar between two points (u, v) of a link frame (plane y = y_m)."""
    prof = geometry.profile
    d = np.asarray(p1, float) - np.asarray(p0, float)
    length = float(np.hypot(*d))
    m = prof.density_kg_m3 * length * prof.width_m * prof.thickness_m
    a = np.arctan2(d[1], d[0])
    # Bar axes (along, y, in-plane normal) expressed in the link frame: rotation by -a about y.
    c, s = np.cos(a), np.sin(a)
    R = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    I_bar = box_inertia(m, length, prof.thickness_m, prof.width_m)
    mid = 0.5 * (np.asarray(p0, float) + np.asarray(p1, float))
    return MassProperties(m, np.array([mid[0], y_m, mid[1]]), R @ I_bar @ R.T)


def link_local_points(geometry: LegGeometry) -> dict[str, dict[str, np.ndarray]]:
    """For every link, the (u, v) coordinates [m] of each of its points in its frame."""
    L, P = geometry.lengths, geometry.points
    return {
        "crank_AB": {"A": np.zeros(2), "B": np.array([L.AB_m, 0.0])},
        "coupler_BCD": {"B": np.zeros(2), "C": np.array([L.BC_m, 0.0]), "D": P.D_on_BC.array()},
        "rocker_EC": {"E": np.zeros(2), "C": np.array([L.CE_m, 0.0])},
        "link4_DGH": {"D": np.zeros(2), "G": np.array([L.DG_m, 0.0]), "H": P.H_on_DG.array()},
        "thigh_FGL": {"F": np.zeros(2), "G": np.array([L.FG_m, 0.0]), "L": P.L_on_FG.array()},
        "link6_FIJ": {"F": np.zeros(2), "I": np.array([L.FI_m, 0.0]), "J": P.J_on_FI.array()},
        "link7_HI": {"H": np.zeros(2), "I": np.array([L.HI_m, 0.0])},
        "link8_JK": {"J": np.zeros(2), "K": np.array([L.JK_m, 0.0])},
        "shank_LKM": {"L": np.zeros(2), "K": np.array([L.LK_m, 0.0]), "M": P.M_on_LK.array()},
    }


def link_mass_properties(geometry: LegGeometry,
                         bearings: dict[str, FittedBearing] | None = None
                         ) -> dict[str, MassProperties]:
    """Mass properties of one leg's eight links (not the crank), each in its frame:
    its bars and the bearings of the pins it is the distal body of (``bearings``:
    joint -> its fitted bearings; None: the machine's,
    :func:`exodrake.machine.pin_bearings.load_fitted_bearings`), together scaled by
    the geometry's ``link_mass_scale`` (a manufacturing tolerance of the body)."""
    bearings = load_fitted_bearings() if bearings is None else bearings
    pts = link_local_points(geometry)
    out = {}
    for name, (base, end, others) in LINK_POINTS.items():
        p = pts[name]
        mp = bar(p[base], p[end], geometry)
        for o in others:
            mp = mp.combined(bar(p[base], p[o], geometry))
        for joint, _, distal, point in LEG_JOINTS:
            if distal == name:
                uv = p[point]
                mp = mp.combined(pin_bearings_mass_properties(
                    bearings[joint], np.array([uv[0], 0.0, uv[1]])))
        out[name] = _scaled(mp, getattr(geometry.link_mass_scale, name))
    return out


def pin_bearings_mass_properties(bearing: FittedBearing, p_BoPin_B: np.ndarray
                                 ) -> MassProperties:
    """A pin's ``count`` bearings centred on the pin at ``p_BoPin_B`` [m] (3,)."""
    return MassProperties(bearing.count * bearing.mass_kg, np.asarray(p_BoPin_B, float),
                          bearing.count * bearing_ring_inertia_kg_m2(bearing))


def _scaled(mp: MassProperties, scale: float) -> MassProperties:
    """``mp`` with its mass and inertia times ``scale`` (centre of mass kept)."""
    if scale == 1.0:
        return mp
    return MassProperties(mp.mass_kg * scale, mp.p_BoBcm_B.copy(), mp.I_Bcm_B * scale)


def crank_mass_properties(geometry: LegGeometry, direction: float, y_m: float
                          ) -> MassProperties:
    """One crank arm AB in the shaft frame: a bar from A along ``direction`` x
    (+1 the left crank, -1 the right), in the plane y = y_m."""
    bar_AB = bar(np.zeros(2), np.array([direction * geometry.lengths.AB_m, 0.0]), geometry,
                 y_m=y_m)
    return _scaled(bar_AB, geometry.link_mass_scale.crank_AB)


def shaft_mass_properties(geometry: LegGeometry) -> MassProperties:
    """The shaft body: left crank along +x at y = +s/2, right crank along -x at
    y = -s/2, and the steel tube between them along y; frame at A, x along the
    left crank."""
    s = geometry.leg_spacing_m
    left = crank_mass_properties(geometry, +1.0, y_m=+s / 2)
    right = crank_mass_properties(geometry, -1.0, y_m=-s / 2)
    ro, ri = SHAFT_OUTER_DIAMETER_M / 2, SHAFT_OUTER_DIAMETER_M / 2 - SHAFT_WALL_M
    m = STEEL_DENSITY_KG_M3 * np.pi * (ro ** 2 - ri ** 2) * s
    ia = 0.5 * m * (ro ** 2 + ri ** 2)  # about the tube axis (y)
    it = m * (3 * (ro ** 2 + ri ** 2) + s ** 2) / 12.0
    tube = MassProperties(m, np.zeros(3), np.diag([it, ia, it]))
    return left.combined(right).combined(tube)


def sole_mass_properties() -> MassProperties:
    """The sole plate in its own frame S (origin at its centroid, x along its length)."""
    m = ALUMINIUM_DENSITY_KG_M3 * SOLE_LENGTH_M * SOLE_WIDTH_M * SOLE_THICKNESS_M
    return MassProperties(m, np.zeros(3),
                          box_inertia(m, SOLE_LENGTH_M, SOLE_WIDTH_M, SOLE_THICKNESS_M))


#: Sole poses already solved, by the geometry's repr (exact: its fields are floats
#: and ints); the model, the dynamics and the walk each ask for the same few.
_SOLE_POSES: collections.OrderedDict = collections.OrderedDict()
_SOLE_POSES_KEPT = 32


def sole_pose(geometry: LegGeometry) -> tuple[np.ndarray, float]:
    """Pose of the sole frame S in the shank frame L_9: (p_L9oSo_L9 [m] (3,), pitch [rad]).

    S has its origin at the sole plate's centroid and +x along the plate.  The
    plate's top face is at the foot point M, centred under it, and the plate is
    level (S parallel to W) at the middle of the stance window of the foot path
    (:mod:`exodrake.machine.gait`), so R_L9S = R_y(pitch) with pitch = phi9 there.
    Solved once per geometry (a 360-sample revolution and its gait figures);
    each call gets its own copy of the position."""
    key = repr(geometry)
    if key in _SOLE_POSES:
        _SOLE_POSES.move_to_end(key)
    else:
        _SOLE_POSES[key] = _solve_sole_pose(geometry)
        while len(_SOLE_POSES) > _SOLE_POSES_KEPT:
            _SOLE_POSES.popitem(last=False)
    p_L9oSo_L9, pitch_rad = _SOLE_POSES[key]
    return p_L9oSo_L9.copy(), pitch_rad


def _solve_sole_pose(geometry: LegGeometry) -> tuple[np.ndarray, float]:
    from exodrake.machine.kinematics import crank_samples, solve_leg
    from exodrake.machine.gait import gait_metrics

    kin = solve_leg(geometry, crank_samples(360))
    m = gait_metrics(kin)
    i = (m.stance_start_index + m.stance_window_samples // 2) % 360
    phi9 = float(kin.phi[9][i])
    d_W = kin.p_AoP_W["M"][i] - kin.p_AoP_W["L"][i] + np.array([0.0, -SOLE_THICKNESS_M / 2])
    c, s = np.cos(phi9), np.sin(phi9)
    # Express the in-plane vector d_W in L9 (x along phi9, z 90 deg CCW of it).
    u, v = c * d_W[0] + s * d_W[1], -s * d_W[0] + c * d_W[1]
    return np.array([u, 0.0, v]), phi9


def sole_mount(geometry: LegGeometry) -> tuple[str, np.ndarray, float]:
    """(body, p_BoSo_B [m] (3,), pitch [rad]): the leg's body B that carries the sole
    plate and the pose of the sole frame S in B (R_BS = R_y(pitch)).  A rigid ankle:
    the shank and :func:`sole_pose`; a sprung ankle: the sole body, whose frame is S
    (origin 0, pitch 0).  Everything that places the sole (its contact box, corners,
    the patient's foot) reads it here."""
    if has_sole_body(geometry.ankle.kind):
        return sole_body(geometry.ankle.kind), np.zeros(3), 0.0
    p_L9So, pitch = sole_pose(geometry)
    return sole_body(geometry.ankle.kind), p_L9So, pitch


def ankle_point_in_sole(geometry: LegGeometry) -> np.ndarray:
    """p_SoM_S [m] (3,): the foot point M (the ankle's axis) in the sole frame S,
    from the shank's M and :func:`sole_pose`: (0, 0, t/2) by construction (the
    plate's top face is centred under M)."""
    from exodrake.machine.geometry import y_rotation

    uv = link_local_points(geometry)["shank_LKM"]["M"]
    p_L9So, pitch = sole_pose(geometry)
    return y_rotation(pitch).T @ (np.array([uv[0], 0.0, uv[1]]) - p_L9So)
