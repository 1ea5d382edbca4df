"""Planar Newton-Euler inverse dynamics of the two-leg machine with the frame fixed,
written independently of Drake (numpy only): the check on the Drake route.

Stage 4 (dynamics), independent route.  Pure functions: a geometry, the mass
properties of the 17 bodies and arrays of crank angle, rate and acceleration in;
result dataclasses out.

Machine
-------
One shaft (both cranks and the tube) turns about A; the left leg is driven at
crank angle phi, the right leg at phi + pi; both legs have the same geometry (they
lie in the planes y = +-leg_spacing/2, which does not matter in the plane).
Bodies (17): ``shaft`` (frame at A, x along the left crank) and, per leg with
prefix ``left_`` / ``right_``, the eight links of
:data:`exodrake.machine.mass_properties.LINK_POINTS`.  The sole plate and the human foot
are rigidly part of the shank, the human thigh of the thigh
(:func:`machine_mass_properties`).  Link frames as in
:mod:`exodrake.machine.mass_properties`: origin O at the link's base point, at angle
phi_i in the x-z plane; a body-frame point (u, 0, v) is at
p_WO + R(phi_i) (u, v) with R the counter-clockwise rotation; only the x-z
components of the centre of mass and I[1, 1] (about y) are used.

Joints (25) and sign convention
-------------------------------
Each joint is (name, proximal body, distal body, point).  Its unknown is the
force F_j = (Fx, Fz) [N] in world axes ON the distal body FROM the proximal one;
the proximal body receives -F_j.  ``frame`` is not a body (its equations are not
written).  The crank torque u [N m] acts on the shaft from the frame, positive
counter-clockwise in the x-z plane (x forward, z up), i.e. about -y, the sense of
a positive crank angle.  See :data:`JOINTS`.

Equations (per body b, with origin O, angle theta, rate omega, acceleration
alpha, mass m, centre of mass r = p_cm - p_O, inertia I_cm about y)::

    sum_j s_bj F_j                  = m (a_cm + g e_z)                     (NE1)
    sum_j s_bj (p_j - p_O) x F_j + [b = shaft] u
                                    = I_O alpha + m r x (a_O + g e_z)      (NE2)
    a_cm = a_O + alpha e_y' x r - omega^2 r,   I_O = I_cm + m |r|^2

with s_bj = +1 if b is joint j's distal body, -1 if proximal, 0 otherwise, and
``x`` the planar cross product a_x b_z - a_z b_x (counter-clockwise positive).
(NE2) is the moment equation about the body-fixed origin O rather than the
centre of mass: the matrix then depends only on the kinematics, and the
right-hand side is linear in (m, m r, I_O), hence affine in patient mass, so one
factorization serves any number of mass models (:func:`planar_inverse_dynamics_many`).
51 equations, 50 force components + u = 51 unknowns: a square linear system per
sample, solved batched.  Gravity g = 9.81 m/s^2 along -z.

A sprung ankle (:class:`exodrake.machine.geometry.Ankle`) makes each leg's sole
(with the patient's foot) a body of its own, ``<leg>_sole``, held at the
ankle's neutral angle (so it moves with the shank, its frame the sole frame S),
joined to the shank by the joint ``<leg>_ankle`` at M.  Each ankle adds its
force (2 unknowns), the sole's three equations and one more unknown, the
torque tau_a on the sole from the shank (counter-clockwise, about -y: the
ankle's axis), which enters (NE2) as +tau_a on the sole and -tau_a on the shank:
what the spring must give to hold the neutral angle.  57 equations, 57 unknowns.

Energy check (:func:`mechanical_energy`, :func:`power_balance`)::

    KE = sum_b 1/2 m |v_cm|^2 + 1/2 I_cm omega^2,    PE = sum_b m g z_cm
    dE/dt = sum_b m a_cm . v_cm + I_cm omega alpha + m g v_cm,z           (PB1)

and, the pins being workless and the frame fixed, u * phi_dot = dE/dt.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from exodrake.machine.geometry import LegGeometry, y_rotation
from exodrake.machine.kinematics import LegKinematics, solve_leg
from exodrake.machine.topology import (BODY_NAMES, FRAME, JOINTS, LEG_CRANK_OFFSET_RAD,
                                       LEG_PREFIXES, LINK_ANGLE_INDEX, LINK_POINTS, SHAFT, SOLE,
                                       body_names, has_sole_body, machine_joints)
from exodrake.machine.mass_properties import (
    MassProperties, link_mass_properties,
    shaft_mass_properties, sole_mass_properties, sole_pose)

GRAVITY_M_S2 = 9.81  # [m/s^2], along -z
N_UNKNOWNS = 2 * len(JOINTS) + 1
assert N_UNKNOWNS == 3 * len(BODY_NAMES) == 51


# ---------------------------------------------------------------------------
# Mass model
def mass_properties_in_frame(mp: MassProperties, p_AoBo_A: np.ndarray, pitch_rad: float
                             ) -> MassProperties:
    """Mass properties given in frame B, expressed in frame A, where
    R_AB = R_y(pitch) and B's origin is at p_AoBo_A [m]."""
    R_AB = y_rotation(pitch_rad)
    return MassProperties(mp.mass_kg, p_AoBo_A + R_AB @ mp.p_BoBcm_B,
                          R_AB @ mp.I_Bcm_B @ R_AB.T)


def leg_mass_properties(geometry: LegGeometry, patient=None) -> dict[str, MassProperties]:
    """The eight bodies of one leg, each in its link frame: the links, with the
    sole plate (and the human foot) merged into ``shank_LKM`` and, when
    ``patient`` (an :class:`exodrake.machine.anthropometry.PatientConfig`) is given, the
    human thigh and shank merged into ``thigh_FGL`` and ``shank_LKM``.  On a
    sprung ankle the sole plate and the foot are the ninth body, ``sole``, in the
    sole frame S."""
    links = link_mass_properties(geometry)
    p_L9So, pitch = sole_pose(geometry)
    foot_side = sole_mass_properties()
    if patient is not None:
        from exodrake.machine.anthropometry import human_segments

        human = human_segments(patient, geometry)
        links["thigh_FGL"] = links["thigh_FGL"].combined(human["thigh"])
        links["shank_LKM"] = links["shank_LKM"].combined(human["shank"])
        foot_side = foot_side.combined(human["foot"])
    if has_sole_body(geometry.ankle.kind):
        links[SOLE] = foot_side
        return links
    links["shank_LKM"] = links["shank_LKM"].combined(mass_properties_in_frame(foot_side, p_L9So, pitch))
    return links


def machine_mass_properties(geometry: LegGeometry, patient=None
                            ) -> dict[str, MassProperties]:
    """The 17 bodies of :data:`BODY_NAMES` (both legs the same), each in its own
    frame; ``patient`` None for the exoskeleton alone."""
    leg = leg_mass_properties(geometry, patient)
    out = {SHAFT: shaft_mass_properties(geometry)}
    for p in LEG_PREFIXES:
        out.update({p + name: mp for name, mp in leg.items()})
    return out


# ---------------------------------------------------------------------------
# Kinematics of the 17 bodies
@dataclasses.dataclass
class BodyMotion:
    """Planar motion of a body frame at N samples: origin p_WO [m], v_WO [m/s],
    a_WO [m/s^2], each (N, 2) in W (x, z); angle theta [rad], omega [rad/s],
    alpha [rad/s^2], each (N,), counter-clockwise in the x-z plane."""

    p_WO: np.ndarray
    v_WO: np.ndarray
    a_WO: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray


@dataclasses.dataclass
class MachineKinematics:
    """Both legs and every body of the machine at N crank samples."""

    legs: dict[str, LegKinematics]  # prefix -> that leg's kinematics
    bodies: dict[str, BodyMotion]  # body_names -> motion of the body frame
    #: The moving bodies and the joints (topology.body_names, machine_joints of the
    #: geometry's ankle): BODY_NAMES and JOINTS on a rigid ankle.
    body_names: tuple = BODY_NAMES
    joints: tuple = JOINTS

    @property
    def ankle_legs(self) -> tuple:
        """Prefixes of the legs with a sole body (a sprung ankle), in order."""
        return tuple(p for p in LEG_PREFIXES if p + SOLE in self.bodies)

    @property
    def n_unknowns(self) -> int:
        """Joint force components, the crank torque and each ankle's torque."""
        return 2 * len(self.joints) + 1 + len(self.ankle_legs)


def _leg_slice(kin: LegKinematics, part: slice) -> LegKinematics:
    """The samples ``part`` of a leg's kinematics."""
    return LegKinematics(
        kin.crank_angle_rad[part], {k: v[part] for k, v in kin.p_AoP_W.items()},
        {k: v[part] for k, v in kin.v_WP.items()}, {k: v[part] for k, v in kin.a_WP.items()},
        kin.phi[:, part], kin.phi_dot[:, part], kin.phi_ddot[:, part],
        {k: v[part] for k, v in kin.transmission_angle_deg.items()})


def machine_kinematics(geometry: LegGeometry, crank_angle_rad, crank_rate_rad_s,
                       crank_accel_rad_s2) -> MachineKinematics:
    """Closed-form kinematics of both legs (right leg at phi + pi) and the
    motion of every body frame."""
    phi = np.atleast_1d(np.asarray(crank_angle_rad, dtype=float))
    n = phi.size
    w = np.broadcast_to(np.asarray(crank_rate_rad_s, float), (n,)).copy()
    al = np.broadcast_to(np.asarray(crank_accel_rad_s2, float), (n,)).copy()
    # Both legs in one closed-form solve (the right leg's samples after the left's).
    offsets = [LEG_CRANK_OFFSET_RAD[p] for p in LEG_PREFIXES]
    both = solve_leg(geometry, np.concatenate([phi + o for o in offsets]),
                     np.tile(w, len(offsets)), np.tile(al, len(offsets)))
    legs = {p: _leg_slice(both, slice(k * n, (k + 1) * n)) for k, p in enumerate(LEG_PREFIXES)}
    zero = np.zeros((n, 2))
    bodies = {SHAFT: BodyMotion(zero, zero, zero, phi, w, al)}
    for p, kin in legs.items():
        for name, (base, _, _) in LINK_POINTS.items():
            i = LINK_ANGLE_INDEX[name]
            bodies[p + name] = BodyMotion(kin.p_AoP_W[base], kin.v_WP[base], kin.a_WP[base],
                                          kin.phi[i], kin.phi_dot[i], kin.phi_ddot[i])
        if has_sole_body(geometry.ankle.kind):
            bodies[p + SOLE] = _held_sole_motion(geometry, bodies[p + "shank_LKM"])
    kind = geometry.ankle.kind
    return MachineKinematics(legs, bodies, body_names(kind), machine_joints(kind))


def _held_sole_motion(geometry: LegGeometry, shank: BodyMotion) -> BodyMotion:
    """The sole frame S of a sprung ankle held at its neutral angle q_n: fixed on
    the shank, turned about M by q_n from where the rigid ankle holds it (R_L9S =
    R_y(pitch), i.e. -pitch counter-clockwise), so its origin is
    p_So = p_M - R(theta_S) (u_M, v_M) with (u_M, v_M) the point M in S."""
    from exodrake.machine.mass_properties import ankle_point_in_sole

    _, pitch = sole_pose(geometry)
    theta = shank.theta - pitch + geometry.ankle.neutral_angle_rad
    p_SoM = ankle_point_in_sole(geometry)
    p_M = shank.p_WO + _rotate(shank.theta, geometry.points.M_on_LK.array())
    r = p_M - _rotate(theta, np.array([p_SoM[0], p_SoM[2]])) - shank.p_WO  # p_So - p_L
    return BodyMotion(shank.p_WO + r, shank.v_WO + shank.omega[:, None] * _perp(r),
                      shank.a_WO + shank.alpha[:, None] * _perp(r)
                      - (shank.omega ** 2)[:, None] * r,
                      theta, shank.omega, shank.alpha)


def _rotate(theta: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """R(theta) (u, v) for each sample: (N, 2)."""
    c, s = np.cos(theta), np.sin(theta)
    out = np.empty(np.shape(theta) + (2,))
    out[..., 0], out[..., 1] = c * uv[0] - s * uv[1], s * uv[0] + c * uv[1]
    return out


def _perp(r: np.ndarray) -> np.ndarray:
    """e_y' x r: r rotated +90 deg in the x-z plane."""
    out = np.empty_like(r)
    out[..., 0], out[..., 1] = -r[..., 1], r[..., 0]
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _planar(mp: MassProperties) -> tuple[float, np.ndarray, float]:
    """(m [kg], centre of mass (u, v) in the body frame [m], I_cm about y [kg m^2])."""
    return float(mp.mass_kg), np.array([mp.p_BoBcm_B[0], mp.p_BoBcm_B[2]]), mp.I_planar_kg_m2


def _com_motion(motion: BodyMotion, uv: np.ndarray):
    """r = p_cm - p_O, p_cm, v_cm, a_cm in W, each (N, 2)."""
    r = _rotate(motion.theta, uv)
    v = motion.v_WO + motion.omega[:, None] * _perp(r)
    a = motion.a_WO + motion.alpha[:, None] * _perp(r) - (motion.omega ** 2)[:, None] * r
    return r, motion.p_WO + r, v, a


# ---------------------------------------------------------------------------
# Inverse dynamics
@dataclasses.dataclass
class PlanarInverseDynamicsResult:
    """Planar Newton-Euler inverse dynamics at N crank samples, frame fixed."""

    crank_angle_rad: np.ndarray
    """(N,) left crank angle phi [rad]; the right crank is at phi + pi."""
    crank_rate_rad_s: np.ndarray
    """(N,) crank rate [rad/s]."""
    crank_accel_rad_s2: np.ndarray
    """(N,) crank acceleration [rad/s^2]."""
    crank_torque_Nm: np.ndarray
    """(N,) torque on the shaft from the frame [N m], counter-clockwise in x-z (about -y)."""
    joint_force_W_N: dict[str, np.ndarray]
    """joint name (:data:`JOINTS`) -> (N, 2) [Fx, Fz] [N] in W, on the distal body
    from the proximal one."""
    solve_residual_abs: float
    """max over samples and equations of |A x - b| [N or N m]."""
    solve_residual_rel: float
    """solve_residual_abs / max |b| [-]."""
    ankle_torque_Nm: dict = dataclasses.field(default_factory=dict)
    """leg -> (N,) a sprung ankle's torque on the sole from the shank,
    counter-clockwise (about -y, the ankle's axis), holding it at its neutral
    angle [N m]; {} on a rigid ankle."""


def _system_matrix(kin: MachineKinematics) -> np.ndarray:
    """A (N, 51, 51) of (NE1-NE2) (57 with a sprung ankle): depends on the
    kinematics only."""
    n = kin.bodies[SHAFT].theta.size
    nu = kin.n_unknowns
    A = np.zeros((n, nu, nu))
    row = {name: 3 * k for k, name in enumerate(kin.body_names)}
    for j, (_, prox, dist, point, prefix) in enumerate(kin.joints):
        p_WP = kin.legs[prefix].p_AoP_W[point]
        for body, sign in ((dist, 1.0), (prox, -1.0)):
            if body == FRAME:
                continue
            b = row[body]
            r = p_WP - kin.bodies[body].p_WO
            A[:, b, 2 * j] += sign
            A[:, b + 1, 2 * j + 1] += sign
            A[:, b + 2, 2 * j] += -sign * r[:, 1]
            A[:, b + 2, 2 * j + 1] += sign * r[:, 0]
    A[:, row[SHAFT] + 2, 2 * len(kin.joints)] = 1.0
    for i, p in enumerate(kin.ankle_legs):
        A[:, row[p + SOLE] + 2, 2 * len(kin.joints) + 1 + i] = 1.0
        A[:, row[p + "shank_LKM"] + 2, 2 * len(kin.joints) + 1 + i] = -1.0
    return A


def _right_hand_side(kin: MachineKinematics, mass_properties: dict[str, MassProperties],
                     external_forces=None) -> np.ndarray:
    """b (N, 51) of (NE1-NE2) for one mass model (and the applied forces of
    :func:`planar_inverse_dynamics_many`, moved to the left-hand side's sum)."""
    n = kin.bodies[SHAFT].theta.size
    b = np.zeros((n, kin.n_unknowns))
    g = np.array([0.0, GRAVITY_M_S2])
    for k, name in enumerate(kin.body_names):
        m, uv, I_cm = _planar(mass_properties[name])
        motion = kin.bodies[name]
        r, _, _, a_cm = _com_motion(motion, uv)
        b[:, 3 * k:3 * k + 2] = m * (a_cm + g)
        I_O = I_cm + m * float(uv @ uv)
        b[:, 3 * k + 2] = I_O * motion.alpha + m * _cross(r, motion.a_WO + g)
    for name, (p_WP, F_W) in (external_forces or {}).items():
        k = kin.body_names.index(name)
        b[:, 3 * k:3 * k + 2] -= F_W
        b[:, 3 * k + 2] -= _cross(p_WP - kin.bodies[name].p_WO, F_W)
    return b


def planar_inverse_dynamics_many(geometry: LegGeometry,
                                 mass_models: list[dict[str, MassProperties]],
                                 crank_angle_rad, crank_rate_rad_s=4.0,
                                 crank_accel_rad_s2=0.0, external_forces=None
                                 ) -> list[PlanarInverseDynamicsResult]:
    """Planar inverse dynamics for several mass models of the same machine and
    motion, sharing one kinematics evaluation and one batched solve.

    Parameters
    ----------
    geometry : LegGeometry
    mass_models : list of dict
        Each maps every name of :data:`BODY_NAMES` to its
        :class:`~exodrake.machine.mass_properties.MassProperties` in the body frame
        (:func:`machine_mass_properties`).
    crank_angle_rad : array_like (N,)
        Left crank angle phi [rad].
    crank_rate_rad_s, crank_accel_rad_s2 : float or array_like (N,)
        phi' [rad/s] and phi'' [rad/s^2].
    external_forces : dict, optional
        Forces applied to bodies from outside the machine (e.g. the floor on a
        sole), the same for every mass model: body name (:data:`BODY_NAMES`) ->
        (p_WP (N, 2) [m], F_W (N, 2) [N]), the point of application and the force
        on the body, both in W (x, z).  They enter (NE1) and (NE2) like the joint
        forces (the power balance then no longer holds: they do work).

    Every sample is solved at once (numpy batched ``solve`` of the (N, 51, 51)
    system; no Python loop over samples).
    """
    kin = machine_kinematics(geometry, crank_angle_rad, crank_rate_rad_s, crank_accel_rad_s2)
    A = _system_matrix(kin)
    rhs = np.stack([_right_hand_side(kin, mp, external_forces) for mp in mass_models],
                   axis=-1)  # (N, 51, K)
    x = np.linalg.solve(A, rhs)
    resid = np.einsum("nij,njk->nik", A, x) - rhs
    body0 = kin.bodies[SHAFT]
    out = []
    nj = len(kin.joints)
    for k in range(len(mass_models)):
        abs_res = float(np.max(np.abs(resid[..., k])))
        out.append(PlanarInverseDynamicsResult(
            crank_angle_rad=body0.theta.copy(),
            crank_rate_rad_s=body0.omega.copy(),
            crank_accel_rad_s2=body0.alpha.copy(),
            crank_torque_Nm=x[:, 2 * nj, k].copy(),
            joint_force_W_N={name: x[:, 2 * j:2 * j + 2, k].copy()
                             for j, (name, *_) in enumerate(kin.joints)},
            solve_residual_abs=abs_res,
            solve_residual_rel=abs_res / float(np.max(np.abs(rhs[..., k]))),
            ankle_torque_Nm={p.rstrip("_"): x[:, 2 * nj + 1 + i, k].copy()
                             for i, p in enumerate(kin.ankle_legs)},
        ))
    return out


# ---------------------------------------------------------------------------
# The same equations solved dyad by dyad (the batch route of the synthesis)
def _dyad_solve(P1, Q, P2, O1, R1, M1, O2, R2, M2):
    """Forces of one dyad (bodies 1 and 2 pinned together at Q, body 1 pinned to
    the outside at P1, body 2 at P2), every sample at once.

    R_i, M_i are what the still-unknown forces on body i must add up to: force
    (N, 2) [N] and moment about its origin O_i (N,) [N m].  Returns (X1, Y, X2):
    the force on body 1 at P1, on body 1 from body 2 at Q, on body 2 at P2 [N].
    From the moments of each body about Q and the force of the pair::

        (P1 - Q) x X1 = M1 - (Q - O1) x R1 =: k1
        (P2 - Q) x X2 = M2 - (Q - O2) x R2 =: k2,     X1 + X2 = R1 + R2        (DY1)

    a 2 x 2 system in X1 whose determinant (P1 - Q) x (P2 - Q) vanishes only
    where the dyad is at a dead point (transmission angle 0)."""
    a, c = P1 - Q, P2 - Q
    k1 = M1 - _cross(Q - O1, R1)
    R = R1 + R2
    b2 = _cross(c, R) - (M2 - _cross(Q - O2, R2))
    det = _cross(a, c)
    X1 = np.stack([(k1 * c[:, 0] - a[:, 0] * b2) / det,
                   (c[:, 1] * k1 - a[:, 1] * b2) / det], axis=-1)
    return X1, R1 - X1, R - X1


def _equation_residual(kin: MachineKinematics, F: dict, torque: np.ndarray, b: np.ndarray,
                       ankle_torque: dict | None = None) -> np.ndarray:
    """(NE1-NE2) left minus right-hand side (N, 51) for joint forces ``F`` (joint
    name -> (N, 2)), crank torque and a sprung ankle's torques (leg prefix -> (N,)),
    summed joint by joint (no dense matrix)."""
    lhs = np.zeros_like(b)
    row = {name: 3 * k for k, name in enumerate(kin.body_names)}
    for p, tau in (ankle_torque or {}).items():
        lhs[:, row[p + SOLE] + 2] += tau
        lhs[:, row[p + "shank_LKM"] + 2] -= tau
    for name, prox, dist, point, prefix in kin.joints:
        p_WP = kin.legs[prefix].p_AoP_W[point]
        for body, sign in ((dist, 1.0), (prox, -1.0)):
            if body != FRAME:
                k = row[body]
                lhs[:, k:k + 2] += sign * F[name]
                lhs[:, k + 2] += sign * _cross(p_WP - kin.bodies[body].p_WO, F[name])
    lhs[:, row[SHAFT] + 2] += torque
    return lhs - b


def dyad_inverse_dynamics(geometry: LegGeometry, mass_properties: dict[str, MassProperties],
                          crank_angle_rad, crank_rate_rad_s=4.0, crank_accel_rad_s2=0.0,
                          external_forces=None) -> PlanarInverseDynamicsResult:
    """The equations (NE1-NE2) of :func:`planar_inverse_dynamics` solved in closed
    form, dyad by dyad from the foot back to the crank (JKL, FIH, DGF, ECB, then
    the shaft), every sample at once (numpy arrays, no loop over samples, no
    matrix factorization): eq. (DY1) of :func:`_dyad_solve` per dyad.  Same
    parameters and result as :func:`planar_inverse_dynamics`; the residual
    fields are those of (NE1-NE2) with the forces found here."""
    kin = machine_kinematics(geometry, crank_angle_rad, crank_rate_rad_s, crank_accel_rad_s2)
    b = _right_hand_side(kin, mass_properties, external_forces)
    row = {name: 3 * k for k, name in enumerate(kin.body_names)}
    F, ankle = {}, {}

    def load(body, known=(), torque=None):
        """(O, R, M) of a body less the known joint forces (force on it, point)
        and a known torque on it."""
        k = row[body]
        O, R, M = kin.bodies[body].p_WO, b[:, k:k + 2].copy(), b[:, k + 2].copy()
        for force, point in known:
            R -= force
            M -= _cross(point - O, force)
        if torque is not None:
            M -= torque
        return O, R, M

    for p in LEG_PREFIXES:
        P = kin.legs[p].p_AoP_W
        shank_known, shank_torque = (), None
        if p in kin.ankle_legs:
            # A sprung ankle's sole hangs on M alone: its force and torque first.
            O, R, M = load(p + SOLE)
            F[p + "ankle"], ankle[p] = R, M - _cross(P["M"] - O, R)
            shank_known, shank_torque = [(-R, P["M"])], -ankle[p]
        # JKL: link 8 (J, K) and the shank (K, knee L).
        X1, Y, X2 = _dyad_solve(P["J"], P["K"], P["L"], *load(p + "link8_JK"),
                                *load(p + "shank_LKM", shank_known, shank_torque))
        F[p + "J"], F[p + "K"], F[p + "knee"] = X1, -Y, X2
        # FIH: link 6 (F6, I, J) and link 7 (H, I); link 6 gets -F_J at J.
        X1, Y, X2 = _dyad_solve(P["F"], P["I"], P["H"],
                                *load(p + "link6_FIJ", [(-F[p + "J"], P["J"])]),
                                *load(p + "link7_HI"))
        F[p + "F6"], F[p + "I"], F[p + "H"] = X1, Y, X2
        # DGF: link 4 (D, G, H) and the thigh (hip F, G, knee L).
        X1, Y, X2 = _dyad_solve(P["D"], P["G"], P["F"],
                                *load(p + "link4_DGH", [(-F[p + "H"], P["H"])]),
                                *load(p + "thigh_FGL", [(-F[p + "knee"], P["L"])]))
        F[p + "D"], F[p + "G"], F[p + "hip"] = X1, -Y, X2
        # ECB: the coupler (B, C, D) and the rocker (E, C).
        X1, Y, X2 = _dyad_solve(P["B"], P["C"], P["E"],
                                *load(p + "coupler_BCD", [(-F[p + "D"], P["D"])]),
                                *load(p + "rocker_EC"))
        F[p + "B"], F[p + "C"], F[p + "E"] = X1, -Y, X2
    # The shaft: pivot A (its origin) and both cranks' pins B.
    k = row[SHAFT]
    F["shaft_A"] = b[:, k:k + 2] + sum(F[p + "B"] for p in LEG_PREFIXES)
    torque = b[:, k + 2] + sum(_cross(kin.legs[p].p_AoP_W["B"], F[p + "B"])
                               for p in LEG_PREFIXES)
    abs_res = float(np.max(np.abs(_equation_residual(kin, F, torque, b, ankle))))
    body0 = kin.bodies[SHAFT]
    return PlanarInverseDynamicsResult(
        crank_angle_rad=body0.theta.copy(), crank_rate_rad_s=body0.omega.copy(),
        crank_accel_rad_s2=body0.alpha.copy(), crank_torque_Nm=torque,
        joint_force_W_N={j[0]: F[j[0]] for j in kin.joints},
        solve_residual_abs=abs_res, solve_residual_rel=abs_res / float(np.max(np.abs(b))),
        ankle_torque_Nm={p.rstrip("_"): t for p, t in ankle.items()})


def planar_inverse_dynamics(geometry: LegGeometry, mass_properties: dict[str, MassProperties],
                            crank_angle_rad, crank_rate_rad_s=4.0, crank_accel_rad_s2=0.0,
                            external_forces=None) -> PlanarInverseDynamicsResult:
    """Crank torque and all 25 joint forces for one mass model
    (:func:`planar_inverse_dynamics_many` for the parameters)."""
    return planar_inverse_dynamics_many(geometry, [mass_properties], crank_angle_rad,
                                        crank_rate_rad_s, crank_accel_rad_s2,
                                        external_forces)[0]


# ---------------------------------------------------------------------------
# Energy and power balance
@dataclasses.dataclass
class MechanicalEnergy:
    """Energy of the whole machine at N samples (eq. PB1)."""

    kinetic_energy_J: np.ndarray
    """(N,) sum of 1/2 m |v_cm|^2 + 1/2 I_cm omega^2 [J]."""
    potential_energy_J: np.ndarray
    """(N,) sum of m g z_cm, zero at the height of A [J]."""
    energy_rate_W: np.ndarray
    """(N,) d/dt (kinetic + potential), analytic [W]."""


def mechanical_energy(geometry: LegGeometry, mass_properties: dict[str, MassProperties],
                      crank_angle_rad, crank_rate_rad_s=4.0, crank_accel_rad_s2=0.0
                      ) -> MechanicalEnergy:
    """Kinetic and potential energy and their analytic rate (eq. PB1)."""
    kin = machine_kinematics(geometry, crank_angle_rad, crank_rate_rad_s, crank_accel_rad_s2)
    n = kin.bodies[SHAFT].theta.size
    ke, pe, rate = np.zeros(n), np.zeros(n), np.zeros(n)
    for name in kin.body_names:
        m, uv, I_cm = _planar(mass_properties[name])
        motion = kin.bodies[name]
        _, p_cm, v_cm, a_cm = _com_motion(motion, uv)
        ke += 0.5 * m * np.sum(v_cm * v_cm, axis=1) + 0.5 * I_cm * motion.omega ** 2
        pe += m * GRAVITY_M_S2 * p_cm[:, 1]
        rate += (m * np.sum(a_cm * v_cm, axis=1) + I_cm * motion.omega * motion.alpha
                 + m * GRAVITY_M_S2 * v_cm[:, 1])
    return MechanicalEnergy(ke, pe, rate)


@dataclasses.dataclass
class PowerBalance:
    """Crank power against the rate of mechanical energy."""

    crank_power_W: np.ndarray
    """(N,) u * phi_dot [W]."""
    energy_rate_W: np.ndarray
    """(N,) d/dt (KE + PE) [W]."""
    max_residual_W: float
    """max |crank_power_W - energy_rate_W| [W]."""
    peak_power_W: float
    """max |crank_power_W| [W]."""
    relative_residual: float
    """max_residual_W / peak_power_W [-] (0 if both are 0, inf if only the power is)."""


def power_balance(result: PlanarInverseDynamicsResult, energy: MechanicalEnergy
                  ) -> PowerBalance:
    """Compare the crank power of ``result`` with ``energy.energy_rate_W`` (same samples)."""
    power = result.crank_torque_Nm * result.crank_rate_rad_s
    res = float(np.max(np.abs(power - energy.energy_rate_W)))
    peak = float(np.max(np.abs(power)))
    rel = res / peak if peak > 0.0 else (0.0 if res == 0.0 else float("inf"))
    return PowerBalance(power, energy.energy_rate_W.copy(), res, peak, rel)
