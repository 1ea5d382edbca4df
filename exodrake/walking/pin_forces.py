"""Every pin force of a walk at every time step: the planar Newton-Euler route
from Drake's logged vectors.  Its recorder, and its comparison with Drake's
reaction port, are :mod:`exodrake.walking.pin_force_recorder`.

Stage 5 (simulation), read-out.  The machine's joint-load model, its
tree kinematics and Drake's port route are :mod:`exodrake.walking.joint_loads`; here:

* :func:`newton_euler_joint_forces` (NE1-NE2): every joint's force at every step
  from the states, the generalized contact forces and the shaft's actuation,
  the 17 bodies balanced exactly (no torque about a free pin's axis), solved
  block by block (:func:`build_newton_euler_model`'s plan);
* :class:`~exodrake.walking.pin_force_recorder.JointLoadRecorder`: those forces
  a chunk of steps at a time, the peaks, 20 ms means, percentiles and bearing
  sums, and at the rows both routes;
* :class:`~exodrake.walking.pin_force_recorder.RouteAgreement`: the two routes
  against each other.  They differ by
  SAP's convergence residual, which the port carries as torques about the free
  pin axes (up to 2e-2 N m at the hip): about 1e-4 of the peaks
  (analyses/recorder_posthoc_check.py shows that, given those torques, the two
  agree to 1e-14);
* :class:`LoopGaps`: every closure's gap from the positions, for the rows' live
  check.

The route, its recorder and the check of one against the other share
:class:`NewtonEulerModel` and are read together.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from exodrake.machine.topology import ANKLE_JOINT, SOLE, has_sole_body
from exodrake.walking.joint_loads import JointLoadModel, tree_kinematics


# ---------------------------------------------------------------------------
# Every pin force from vectors alone (planar Newton-Euler of the 17 bodies)
@dataclasses.dataclass
class NewtonEulerModel:
    """What :func:`newton_euler_joint_forces` needs beyond a
    :class:`JointLoadModel`, taken once from the plant (the closures' points from
    :func:`exodrake.model.loop_kinematics.loop_cut_points`)."""

    I_cm_y_kg_m2: np.ndarray  # (17,) rotational inertia about the y axis through Bcm
    p_AP_A_m: np.ndarray  # (n_cut, 3) each closure's point on its proximal body A
    p_BQ_B_m: np.ndarray  # (n_cut, 3) ... and on its distal body B
    frame_q_index: tuple  # position indices of frame_x, frame_z
    #: Per leg: (column of the body carrying the sole, its parent's column, the
    #: velocity indices of their joints): the shank, thigh, knee and hip on a
    #: rigid ankle; the sole, shank, ankle and knee on a sprung one.  The contact
    #: wrench on that body comes from the generalized contact forces.
    contact_path: dict
    shaft_column: int
    #: Constant parts of the solve (translational equations, module docstring NE1).
    tree_joints: np.ndarray  # (17,) joint indices of the tree joints, body order
    cut_joints: np.ndarray  # (n_cut,) joint indices of the cuts
    T_inv: np.ndarray  # (34, 34) inverse of the tree's incidence (x and z)
    K: np.ndarray  # (34, 2 n_cut) T_inv @ C, C the cuts' incidence
    #: The order (NE2) is solved in: (body a, body b, cut k) per cut, each pair of
    #: moment equations holding only that cut's two components beside cuts
    #: solved before (the system is block triangular, one 2 x 2 block per cut);
    #: the shaft's equation then gives its torque.  None: solve densely.
    plan: tuple | None = None
    #: A sprung ankle's torque unknowns, per leg: (sole column, shank column), in
    #: the columns after the shaft torque of (NE2).  Empty on a rigid ankle.
    ankles: dict = dataclasses.field(default_factory=dict)


def build_newton_euler_model(plant, machine, context, model: JointLoadModel,
                             cuts: list) -> NewtonEulerModel:
    """From the plant, a context with the patient's masses, the joint-load model
    and ``cuts`` (``loop_cut_points``: name, frame of A, p_AP, frame of B, p_BQ)."""
    col = {n: k for k, n in enumerate(model.body_names)}
    I_y = []
    for name in model.body_names:
        M = machine.body(name).CalcSpatialInertiaInBodyFrame(context)
        I_y.append(M.Shift(M.get_com()).CalcRotationalInertia().get_moments()[1])
    index = {n: j for j, n in enumerate(model.joint_names)}
    by_name = {c[0]: c for c in cuts}
    p_AP, p_BQ = [], []
    for name in model.cut_names:
        _, frame_a, pa, frame_b, pb = by_name[name]
        j = index[name]
        if (col[frame_a.body().name()], col[frame_b.body().name()]) != \
                (model.proximal[j], model.distal[j]):
            raise ValueError(f"cut {name}: its point P is not on the joint's proximal body")
        p_AP.append(pa)
        p_BQ.append(pb)
    nb = len(model.body_names)
    tree = np.array([index[n] for n in model.tree_names])
    by_body = np.full(nb, -1)
    for j in tree:
        by_body[model.distal[j]] = j
    if np.any(by_body < 0):
        raise ValueError("every moving body needs one tree joint to its parent")
    cut = np.array([index[n] for n in model.cut_names])
    # Translational equations (x and z apart, body b's rows 2b, 2b + 1):
    # sum_j s_bj F_j = rhs_b, tree part T (34 x 34), cut part C (34 x 2 n_cut).
    T = np.zeros((2 * nb, 2 * nb))
    C = np.zeros((2 * nb, 2 * len(cut)))
    for k, j in enumerate(by_body):
        for b, s in ((model.distal[j], 1.0), (model.proximal[j], -1.0)):
            if b >= 0:
                T[2 * b, 2 * k] = T[2 * b + 1, 2 * k + 1] = s
    for k, j in enumerate(cut):
        for b, s in ((model.distal[j], 1.0), (model.proximal[j], -1.0)):
            C[2 * b, 2 * k] = C[2 * b + 1, 2 * k + 1] = s
    T_inv = np.linalg.inv(T)
    sprung = has_sole_body(machine.ankle_kind)
    ankles = {leg: (col[f"{leg}_{SOLE}"], col[f"{leg}_shank_LKM"]) for leg in machine.legs} \
        if sprung else {}
    plan = _block_plan(model, by_body, cut, T_inv @ C, col["shaft"],
                       {sole for sole, _ in ankles.values()})
    carrier, parent, joint, parent_joint = (
        (SOLE, "shank_LKM", ANKLE_JOINT[0], "knee") if sprung
        else ("shank_LKM", "thigh_FGL", "knee", "hip"))
    path = {leg: (col[f"{leg}_{carrier}"], col[f"{leg}_{parent}"],
                  machine.joint(f"{leg}_{joint}").velocity_start(),
                  machine.joint(f"{leg}_{parent_joint}").velocity_start())
            for leg in machine.legs}
    return NewtonEulerModel(
        I_cm_y_kg_m2=np.array(I_y), p_AP_A_m=np.array(p_AP, dtype=float),
        p_BQ_B_m=np.array(p_BQ, dtype=float),
        frame_q_index=tuple(plant.GetJointByName(n).position_start()
                            for n in ("frame_x", "frame_z")),
        contact_path=path, shaft_column=col["shaft"], tree_joints=by_body, cut_joints=cut,
        T_inv=T_inv, K=T_inv @ C, plan=plan, ankles=ankles)


def _block_plan(model: JointLoadModel, tree_joints, cut_joints, K, shaft: int,
                soles: set = frozenset()):
    """:attr:`NewtonEulerModel.plan` from the structure of (NE2): which cut
    components each body's moment equation holds (its own cuts, and through
    F_tree = F0 - K F_cut those its tree joints' forces depend on).  A sprung
    ankle's sole (``soles``) holds no cut: its equation gives the ankle torque
    before the plan starts (:func:`_solve_moments`)."""
    nb, n_cut = len(model.body_names), len(cut_joints)
    holds = [set() for _ in range(nb)]
    tree_slot = {int(j): t for t, j in enumerate(tree_joints)}
    cut_slot = {int(j): c for c, j in enumerate(cut_joints)}
    for j in range(model.n_joints):
        for b in (model.proximal[j], model.distal[j]):
            if b < 0:
                continue
            if j in cut_slot:
                holds[b].add(cut_slot[j])
            else:
                t = tree_slot[j]
                holds[b] |= {c for c in range(n_cut)
                             if K[2 * t, 2 * c: 2 * c + 2].any() or K[2 * t + 1, 2 * c: 2 * c + 2].any()}
    solved, used, plan = set(), {shaft} | set(soles), []
    while len(solved) < n_cut:
        open_rows = {b: holds[b] - solved for b in range(nb) if b not in used}
        step = None
        for c in range(n_cut):
            if c in solved:
                continue
            rows = [b for b, h in open_rows.items() if h == {c}]
            if len(rows) >= 2:
                step = (rows[0], rows[1], c)
                break
        if step is None:
            return None
        plan.append(step)
        used.update(step[:2])
        solved.add(step[2])
    return tuple(plan) if len(used) == nb else None


def _sole_wrenches(model: JointLoadModel, ne: NewtonEulerModel, k: dict,
                   tau_contact: np.ndarray) -> dict:
    """Per leg (M_y, F_x, F_z), each (n,): the floor's wrench on the shank (M_y
    about the shank's origin [N m], F_x, F_z [N]) in W, from the machine's
    generalized contact forces ``tau_contact`` (n, nv), with
    :func:`exodrake.walking.joint_loads.tree_kinematics`' body-major arrays ``k`` of the same states: each
    leg's knee and hip components and the frame's x and z components are six
    equations for the six unknowns (the soles are the only bodies in contact)."""
    legs = tuple(ne.contact_path)
    n = tau_contact.shape[0]
    nl = 3 * len(legs)
    A, b = np.zeros((n, nl, nl)), np.zeros((n, nl))
    ox, oz, cos_t, sin_t = k["ox"], k["oz"], k["cos"], k["sin"]
    row = 0
    for i, leg in enumerate(legs):
        shank, thigh, knee_v, hip_v = ne.contact_path[leg]
        for body, vi in ((shank, knee_v), (thigh, hip_v)):
            pJ = model.p_BJ_B_m[body]  # the joint of ``body`` to its parent
            jx = ox[body] + cos_t[body] * pJ[0] + sin_t[body] * pJ[2]
            jz = oz[body] - sin_t[body] * pJ[0] + cos_t[body] * pJ[2]
            s = model.G[shank, vi]
            A[:, row, 3 * i] = s
            A[:, row, 3 * i + 1] = s * (oz[shank] - jz)
            A[:, row, 3 * i + 2] = -s * (ox[shank] - jx)
            b[:, row] = tau_contact[:, vi]
            row += 1
    for c, vi in ((1, model.frame_v_index[0]), (2, model.frame_v_index[1])):
        A[:, row, [c + 3 * i for i in range(len(legs))]] = 1.0
        b[:, row] = tau_contact[:, vi]
        row += 1
    x = np.linalg.solve(A, b[..., None])[..., 0]
    return {leg: (x[:, 3 * i], x[:, 3 * i + 1], x[:, 3 * i + 2]) for i, leg in enumerate(legs)}


def _moment_system(model: JointLoadModel, ne: NewtonEulerModel, k: dict, cx: np.ndarray,
                   cz: np.ndarray, F0: np.ndarray, rhs_r: np.ndarray) -> tuple:
    """(S (17, 2 n_cut + 1, n), rhs (17, n)) of (NE2) in the cut forces and the
    shaft torque, body-major: ``k`` the states' :func:`tree_kinematics` (with
    origins), (cx, cz) the bodies' centres of mass [m], F0 (34, n) the tree
    forces without cut forces [N], rhs_r (17, n) I alpha less the contact moments
    [N m]."""
    # (NE2)'s moment arms: (r x F)_y = r_z F_x - r_x F_z of each joint's force on
    # each of its two bodies, r from the body's centre of mass; with
    # F_tree = F0 - K F_cut (F0 = T^-1 rhs_t: the tree forces without cut
    # forces) this leaves S [F_cut; tau] = rhs.
    nb, nj, n = len(model.body_names), model.n_joints, F0.shape[1]
    ox, oz, cos_t, sin_t = k["ox"], k["oz"], k["cos"], k["sin"]

    def at(b, p):  # p_WP [m], x and z, of the point p (3,) of body b
        return (ox[b] + cos_t[b] * p[0] + sin_t[b] * p[2],
                oz[b] - sin_t[b] * p[0] + cos_t[b] * p[2])

    n_cut = len(ne.cut_joints)
    S = np.zeros((nb, 2 * n_cut + 1 + len(ne.ankles), n))
    rhs = rhs_r.copy()
    tree_slot = {int(j): t for t, j in enumerate(ne.tree_joints)}
    cut_slot = {int(j): c for c, j in enumerate(ne.cut_joints)}
    for j in range(nj):
        pr, d = model.proximal[j], model.distal[j]
        if j in cut_slot:
            c = cut_slot[j]
            ends = ((d, 1.0, at(d, ne.p_BQ_B_m[c])), (pr, -1.0, at(pr, ne.p_AP_A_m[c])))
        else:
            pin = at(d, model.p_BJ_B_m[d])
            ends = ((d, 1.0, pin), (pr, -1.0, pin))
        for b, sign, (px, pz) in ends:
            if b < 0:
                continue
            rx, rz = px - cx[b], pz - cz[b]
            if j in cut_slot:
                S[b, 2 * c] += sign * rz
                S[b, 2 * c + 1] -= sign * rx
                continue
            t = tree_slot[j]
            rhs[b] -= sign * (rz * F0[2 * t] - rx * F0[2 * t + 1])
            Kx, Kz = ne.K[2 * t], ne.K[2 * t + 1]
            for col in np.flatnonzero((Kx != 0.0) | (Kz != 0.0)):
                S[b, col] -= sign * (Kx[col] * rz - Kz[col] * rx)
    S[ne.shaft_column, 2 * n_cut] = 1.0
    # A sprung ankle's torque about +y: on the sole from the shank, and back.
    for i, (sole, shank) in enumerate(ne.ankles.values()):
        S[sole, 2 * n_cut + 1 + i] = 1.0
        S[shank, 2 * n_cut + 1 + i] = -1.0
    return S, rhs


def _solve_moments(ne: NewtonEulerModel, S: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """[F_cut; tau] (n, 2 n_cut + 1) of S [F_cut; tau] = rhs, S body-major
    (17, 2 n_cut + 1, n), rhs (17, n): block by block along ``ne.plan`` (one
    2 x 2 block per cut, Cramer's rule, then the shaft's equation for its
    torque), or densely without a plan.  A sprung ankle's sole balances its
    ankle torque alone (the sole has no cut), so the ankles come first."""
    if ne.plan is None:
        return np.linalg.solve(S.transpose(2, 0, 1), rhs.T[..., None])[..., 0]
    n_cut = len(ne.cut_joints)
    x = np.zeros((S.shape[1], rhs.shape[1]))
    done = []
    for i, (sole, _) in enumerate(ne.ankles.values()):
        x[2 * n_cut + 1 + i] = rhs[sole]
        done.append(2 * n_cut + 1 + i)
    for a, b, c in ne.plan:
        ra, rb = rhs[a].copy(), rhs[b].copy()
        for col in done:
            ra -= S[a, col] * x[col]
            rb -= S[b, col] * x[col]
        i, j = 2 * c, 2 * c + 1
        det = S[a, i] * S[b, j] - S[a, j] * S[b, i]
        x[i] = (ra * S[b, j] - S[a, j] * rb) / det
        x[j] = (S[a, i] * rb - ra * S[b, i]) / det
        done += [i, j]
    sh = ne.shaft_column
    x[2 * n_cut] = rhs[sh] - sum(S[sh, col] * x[col] for col in done)
    return x.T


def newton_euler_joint_forces(model: JointLoadModel, ne: NewtonEulerModel, q0: np.ndarray,
                              v0: np.ndarray, vdot: np.ndarray, tau_contact: np.ndarray
                              ) -> tuple[np.ndarray, np.ndarray]:
    """Every joint's force at n time steps from vectors alone: (F_W (n, 25, 3) on
    the distal body from the proximal, in W [N]; the shaft torque on the shaft
    about +y (n,) [N m]).  :func:`newton_euler_step_loads` with the soles' wrenches."""
    F_W, tau, _, _ = newton_euler_step_loads(model, ne, q0, v0, vdot, tau_contact)
    return F_W, tau


def newton_euler_step_loads(model: JointLoadModel, ne: NewtonEulerModel, q0: np.ndarray,
                            v0: np.ndarray, vdot: np.ndarray, tau_contact: np.ndarray
                            ) -> tuple[np.ndarray, np.ndarray, dict, dict]:
    """Every joint's force at n time steps from vectors alone: (F_W (n, 25, 3) on
    the distal body from the proximal, in W [N]; the shaft torque on the shaft
    about +y (n,) [N m]; per leg the floor's wrench on the sole (M_y [N m], F_x,
    F_z [N]) in W, each (n,), from the generalized contact forces; per leg a
    sprung ankle's torque on the sole from the shank about the ankle's axis -y
    (n,) [N m]: spring, damper and stop together, {} on a rigid ankle).

    Each step from its start state (q0, v0) with vdot = (v+ - v0) / dt and the
    step's generalized contact forces (n, nv): what Drake's discrete plant uses
    for its reaction-forces port.  The planar Newton-Euler equations of the 17
    bodies, with the body accelerations of :func:`body_accelerations_W` (JL3)::

        sum_j s_bj F_j + F_contact,b = m_b (a_Bcm + g e_z)                    (NE1)
        sum_j s_bj (p_j - p_Bcm) x F_j + M_contact,b + tau_b = I_b alpha_B    (NE2)

    51 equations for the 25 joints' x and z and the shaft torque.  A closure's
    force acts at its point P on the proximal body and Q on the distal one.  The
    tree joints' incidence in (NE1) is constant and invertible (one tree joint
    per body): F_tree = T^-1 (rhs - C F_cut), so (NE2) leaves 17 equations for
    the 16 cut components and the shaft torque, solved per step.

    Exact rigid-body balance: no torque about a free pin's axis.  Drake's port
    differs from it by the SAP solver's residual at each step, which the port
    carries as such torques (about 1e-4 of the peak forces;
    analyses/recorder_posthoc_check.py, tests/walking/test_joint_loads.py)."""
    n, nb, nj = q0.shape[0], len(model.body_names), model.n_joints
    # Body-major (17, n) throughout: contiguous rows (the solves at the end).
    k = tree_kinematics(model, q0, v0, vdot, ne.frame_q_index)
    cos_t, sin_t, w, alpha = k["cos"], k["sin"], k["w"], k["alpha"]
    ox, oz = k["ox"], k["oz"]
    com = model.p_BoBcm_B_m
    rcx = cos_t * com[:, 0:1] + sin_t * com[:, 2:3]  # p_BoBcm_W, x and z
    rcz = -sin_t * com[:, 0:1] + cos_t * com[:, 2:3]
    cx, cz = ox + rcx, oz + rcz
    acx = k["ax"] + alpha * rcz - w ** 2 * rcx  # a_WBcm
    acz = k["az"] - alpha * rcx - w ** 2 * rcz
    m = model.mass_kg[:, None]
    rhs_t = np.empty((2 * nb, n))  # (NE1), rows 2b (x) and 2b + 1 (z)
    rhs_t[0::2] = m * acx
    rhs_t[1::2] = m * (acz + model.gravity_m_s2)
    rhs_r = ne.I_cm_y_kg_m2[:, None] * alpha  # (NE2)
    wrenches = _sole_wrenches(model, ne, k, tau_contact)
    for leg, (My, Fx, Fz) in wrenches.items():
        b = ne.contact_path[leg][0]
        rhs_t[2 * b] -= Fx
        rhs_t[2 * b + 1] -= Fz
        rhs_r[b] -= My + (oz[b] - cz[b]) * Fx - (ox[b] - cx[b]) * Fz
    # (NE2) with F_tree = F0 - K F_cut (F0 = T^-1 rhs_t: the tree forces without
    # cut forces): S [F_cut; tau] = rhs.
    F0 = ne.T_inv @ rhs_t  # (34, n)
    S, rhs = _moment_system(model, ne, k, cx, cz, F0, rhs_r)
    n_cut = len(ne.cut_joints)
    x = _solve_moments(ne, S, rhs)  # (n, 2 n_cut + 1)
    F_cut = x[:, :2 * n_cut]
    F_tree = F0.T - F_cut @ ne.K.T
    F_W = np.zeros((n, nj, 3))
    F_W[:, ne.tree_joints, 0], F_W[:, ne.tree_joints, 2] = F_tree[:, 0::2], F_tree[:, 1::2]
    F_W[:, ne.cut_joints, 0], F_W[:, ne.cut_joints, 2] = F_cut[:, 0::2], F_cut[:, 1::2]
    ankle_Nm = {leg: -x[:, 2 * n_cut + 1 + i] for i, leg in enumerate(ne.ankles)}
    return F_W, x[:, 2 * n_cut], wrenches, ankle_Nm


class LoopGaps:
    """Every loop closure's gap from the plant's positions alone, in plain Python
    floats (one state at a time: the rows' live check, without a Drake query per
    body frame): |p_WP - p_WQ| in the x-z plane of the closure's point P on its
    proximal body and Q on its distal one [m].  Agrees with
    :func:`exodrake.model.loop_kinematics.loop_gaps_W` (Drake's kinematics) to
    rounding (tests/walking/test_joint_loads.py)."""

    def __init__(self, model: JointLoadModel, ne: NewtonEulerModel):
        G = model.G
        self.names = tuple(model.cut_names)
        self.theta0 = model.theta0_rad.tolist()
        self.q0 = model.q0.tolist()
        self.pitch_terms = [[(int(k), float(G[b, k])) for k in np.flatnonzero(G[b])]
                            for b in range(G.shape[0])]
        self.tree = [(int(b), int(model.parent[b]),
                      float(model.p_PJ_P_m[b, 0]), float(model.p_PJ_P_m[b, 2]),
                      float(model.p_BJ_B_m[b, 0]), float(model.p_BJ_B_m[b, 2]))
                     for b in model.tree_order]
        self.frame_q = ne.frame_q_index
        self.cuts = [(int(model.proximal[j]), float(pa[0]), float(pa[2]),
                      int(model.distal[j]), float(pb[0]), float(pb[2]))
                     for j, pa, pb in zip(ne.cut_joints, ne.p_AP_A_m, ne.p_BQ_B_m)]

    def __call__(self, q) -> list[float]:
        """The gaps [m] (in :attr:`names` order) at positions ``q`` (nq,)."""
        q = q.tolist() if hasattr(q, "tolist") else list(q)
        q0 = self.q0
        c, s = [], []
        for th0, terms in zip(self.theta0, self.pitch_terms):
            th = th0
            for k, g in terms:
                th += g * (q[k] - q0[k])
            c.append(math.cos(th))
            s.append(math.sin(th))
        nb = len(c)
        ox, oz = [0.0] * nb, [0.0] * nb
        fx, fz = q[self.frame_q[0]], q[self.frame_q[1]]
        for b, P, px, pz, bx, bz in self.tree:
            if P < 0:
                x, z = fx + px, fz + pz
            else:
                x = ox[P] + c[P] * px + s[P] * pz
                z = oz[P] - s[P] * px + c[P] * pz
            ox[b] = x - (c[b] * bx + s[b] * bz)
            oz[b] = z - (-s[b] * bx + c[b] * bz)
        out = []
        for a, ax_, az_, b, bx, bz in self.cuts:
            dx = (ox[a] + c[a] * ax_ + s[a] * az_) - (ox[b] + c[b] * bx + s[b] * bz)
            dz = (oz[a] - s[a] * ax_ + c[a] * az_) - (oz[b] - s[b] * bx + c[b] * bz)
            out.append(math.hypot(dx, dz))
        return out
