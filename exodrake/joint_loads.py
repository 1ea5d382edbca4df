"""Every pin force of the walking machine at every time step, from vectors
alone, and the checks of them against Drake's reaction port.

Stage 5 (simulation), read-out.  :func:`build_joint_load_model` and
:func:`build_newton_euler_model` take what they need from the plant once; after
that everything is numpy on recorded arrays (:class:`JointLoadRecorder`, a chunk
of steps at a time, vectorised): from the states Drake's ``VectorLogSink``s keep
at every step (no Python per step), the generalized contact forces and the
shaft's actuation, the bodies' accelerations (JL3) and the planar Newton-Euler
equations of the 17 bodies give every joint's force (:func:`newton_euler_joint_forces`,
NE1-NE2), then the peaks, 20 ms means, percentiles and bearing sums.

Two routes, compared at the rows (issue #12):

* **Newton-Euler from vectors** (every step; the figures reported): exact
  rigid-body balance of every body, no torque about any free pin's axis.
* **Drake's reaction-forces port** (read at every ``PORT_ROWS``-th row, below):
  the same forces from SAP's own impulses.  They differ by SAP's convergence
  residual, which the port carries as torques about the free pin axes (up to
  2e-2 N m at the hip): about 1e-4 of the peaks (:class:`RouteAgreement`,
  tolerance :data:`ROUTE_AGREEMENT_TOLERANCE`; analyses/recorder_posthoc_check.py
  shows that, given those torques, the two agree to 1e-14).

Joints (25, the names of ``dynamics.csv``: :data:`exodrake.dynamics.JOINT_NAMES`)
--------------------------------------------------------------------------------
The port's route, joint by joint:

* **Tree joints** (``shaft_A`` and each leg's B, E, D, hip, H, F6, J, knee):
  Drake's reaction-forces output port, the force on the joint's child (distal)
  body at the child frame Jc, expressed in Jc.  The model's joint frames are not
  rotated from their bodies (checked when the model is built), so these are the
  link-frame components; the world components are ``R_WB F_Jc``.  In discrete
  mode the port holds the last step's values and includes every constraint and
  contact impulse of that step (Drake PR 19920, "Pipes constraints forces through
  and fixes reaction forces computation", and PR 19940, which made the ball
  constraint report its forces).
* **Loop cut points** (C, G, I, K of each leg: ``drake:ball_constraint``).
  Drake 1.51.1 folds the ball constraints' impulses into the tree joints'
  reactions but exposes no per-constraint force (``MultibodyPlant`` has no
  constraint-force output port; the SAP impulses stay inside the solver).  So a
  cut force is obtained by Newton's second law on one of the two bodies the cut
  joins, using the plant's own discrete accelerations (what the body
  spatial-accelerations port reports for the same step, computed from the
  states, :func:`body_accelerations_W`, JL3)::

      m_X (a_XScm_W + g e_z) = sum_j s_Xj F_j                                  (JL1)
      F_cut = s_X,cut (m_X (a_XScm_W + g e_z) - sum_{j != cut} s_Xj F_j)      (JL2)
      a_XScm_W = a_WXo + alpha_WX x p_XoXcm_W + w_WX x (w_WX x p_XoXcm_W)

  with s_Xj = +1 if X is joint j's distal body, -1 if its proximal one.  X is
  the body whose every other pin is a tree joint and which touches nothing: the
  one with fewer pins, the lighter one on a tie (:func:`cut_defining_bodies`:
  C from the rocker EC, G from link 4, I from link 7, K from link 8).
* **Check** (:func:`momentum_balance`): (JL1) on every other body (shaft,
  couplers, thighs, link 6s, shanks with their contact force): the residual,
  relative to the largest pin force of the run, must be within
  :data:`MOMENTUM_BALANCE_TOLERANCE`.  A cut force that disagreed with the
  constraint impulse Drake applied would show on the body across the cut (the
  coupler for C, the thigh for G, link 6 for I, the shank for K).  All of it at
  the step's start state (q0, v0), where the discrete plant evaluates the port
  and its accelerations: so evaluated, the port balances every body to rounding
  (6e-16 of the peak; rotating it with the state after the step, as the
  recorder did before issue #12, left 1.1e-3 and moved the cut forces G by
  2e-4).

Sign convention: the force ON the distal body FROM the proximal one, at the pin
(as :mod:`exodrake.dynamics`); world axes x forward, z up; link frame: the
distal body's axes (x along its base line, z 90 deg counter-clockwise of it).

Rotations: the frame does not rotate and every revolute axis is -y, so a body's
pitch is affine in the positions, theta_B(q) = theta_B(q0) + G_B (q - q0) with
G_B the y row of its angular-velocity Jacobian (constant; v = qdot for these
joints), and R_WB = R_y(theta_B).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from exodrake.dynamics import JOINTS, _moving_body_names

#: Largest momentum-balance residual of any body, relative to the largest pin
#: force of the run (issue #9) [-].
MOMENTUM_BALANCE_TOLERANCE = 0.01
#: Window of the moving average beside every raw peak [s] (issue #9).
MOVING_AVERAGE_WINDOW_S = 0.020
#: Percentile reported beside every raw peak [%].
ROBUST_PERCENTILE = 95.0
#: Steps processed at a time (memory of the raw buffers ~ 1 kB a step) [-].
CHUNK_STEPS = 4096


@dataclasses.dataclass
class JointLoadModel:
    """What the recorder needs from the plant, taken once."""

    joint_names: tuple  # the 25 joints, dynamics.JOINT_NAMES order
    tree_names: tuple  # tree joints, in the order recorded
    tree_port_index: tuple  # their indices in the reaction-forces port's list
    cut_names: tuple
    body_names: tuple  # the 17 moving bodies of the machine
    body_port_index: tuple  # their BodyIndex (body lists of the plant's ports)
    mass_kg: np.ndarray  # (17,) including the patient [kg]
    p_BoBcm_B_m: np.ndarray  # (17, 3) centre of mass in the body frame [m]
    theta0_rad: np.ndarray  # (17,) pitch about +y at q0 [rad]
    q0: np.ndarray  # (nq,) the positions theta0 was taken at
    G: np.ndarray  # (17, nv) pitch rate map: w_y = G v [-]
    proximal: np.ndarray  # (25,) body column of each joint's proximal body, -1 frame
    distal: np.ndarray  # (25,) body column of the distal body
    cut_body: dict  # cut name -> body column that defines it (JL2)
    recorded_bodies: tuple  # body columns whose accelerations are kept every step
    contact_body: dict  # leg -> body column of its shank (carries the sole)
    gravity_m_s2: float
    #: The tree, for the bodies' accelerations (:func:`body_accelerations_W`):
    #: body columns parents first; each one's parent column (-1: the frame, which
    #: translates only); the position of its revolute joint in the parent's and
    #: in its own frame [m] (the latter about zero: the link frames sit at their
    #: joints); the velocity indices of frame_x and frame_z.
    tree_order: tuple = ()
    parent: np.ndarray = None
    p_PJ_P_m: np.ndarray = None
    p_BJ_B_m: np.ndarray = None
    frame_v_index: tuple = ()

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)


def _pitch(R: np.ndarray) -> float:
    """theta of R = R_y(theta) [rad]."""
    return math.atan2(R[0, 2], R[0, 0])


def cut_defining_bodies(proximal, distal, masses, kinds, names, contact_cols) -> dict:
    """Cut name -> the body column whose balance (JL2) gives the cut force: of the
    two bodies it joins, one with no other cut and no contact; fewer pins first,
    then the lighter."""
    out = {}
    for j, name in enumerate(names):
        if kinds[j] != "loop":
            continue
        candidates = []
        for body in (proximal[j], distal[j]):
            pins = [k for k in range(len(names)) if body in (proximal[k], distal[k])]
            other_cuts = [k for k in pins if k != j and kinds[k] == "loop"]
            if body < 0 or other_cuts or body in contact_cols:
                continue
            candidates.append((len(pins), masses[body], body))
        if not candidates:
            raise ValueError(f"cut {name}: neither body it joins can define its force")
        out[name] = min(candidates)[2]
    return out


def build_joint_load_model(plant, machine, context) -> JointLoadModel:
    """From a finalized plant of the walking machine and a context carrying the
    patient's masses (parameters) and a configuration."""
    from pydrake.multibody.tree import JacobianWrtVariable

    names = tuple(j[0] for j in JOINTS)
    kinds = tuple(j[3] for j in JOINTS)
    body_names = _moving_body_names()
    col = {n: k for k, n in enumerate(body_names)}
    bodies = [machine.body(n) for n in body_names]
    proximal = np.array([col.get(j[1], -1) for j in JOINTS])
    distal = np.array([col[j[2]] for j in JOINTS])
    masses, coms, theta0, G = [], [], [], []
    W = plant.world_frame()
    for b in bodies:
        M = b.CalcSpatialInertiaInBodyFrame(context)
        masses.append(M.get_mass())
        coms.append(np.asarray(M.get_com()))
        theta0.append(_pitch(plant.EvalBodyPoseInWorld(context, b).rotation().matrix()))
        J = plant.CalcJacobianAngularVelocity(context, JacobianWrtVariable.kV,
                                              b.body_frame(), W, W)
        G.append(J[1])
    assert plant.num_positions() == plant.num_velocities()  # revolute and prismatic only
    tree_names, tree_port = [], []
    for name, _, _, kind in JOINTS:
        if kind != "tree":
            continue
        joint = machine.joint(name)
        R_BJc = joint.frame_on_child().CalcPoseInBodyFrame(context).rotation().matrix()
        if not np.allclose(R_BJc, np.eye(3), atol=1e-12):
            raise ValueError(f"joint {name}: its child frame is rotated from its body; "
                             "the link-frame read-out assumes it is not")
        tree_names.append(name)
        tree_port.append(int(joint.index()))
    contact = {leg: col[f"{leg}_shank_LKM"] for leg in machine.legs}
    masses = np.array(masses)
    tree_order, parent, p_PJ, p_BJ = _tree_of(plant, bodies, col, context)
    frame_v = tuple(plant.GetJointByName(n).velocity_start() for n in ("frame_x", "frame_z"))
    cut_body = cut_defining_bodies(proximal, distal, masses, kinds, names,
                                   set(contact.values()))
    g = -float(np.asarray(plant.gravity_field().gravity_vector())[2])
    return JointLoadModel(
        joint_names=names, tree_names=tuple(tree_names), tree_port_index=tuple(tree_port),
        cut_names=tuple(n for n, k in zip(names, kinds) if k == "loop"),
        body_names=body_names, body_port_index=tuple(int(b.index()) for b in bodies),
        mass_kg=masses, p_BoBcm_B_m=np.array(coms), theta0_rad=np.array(theta0),
        q0=plant.GetPositions(context).copy(), G=np.array(G), proximal=proximal,
        distal=distal, cut_body=cut_body,
        recorded_bodies=tuple(sorted(set(cut_body.values()))), contact_body=contact,
        gravity_m_s2=g, tree_order=tree_order, parent=parent, p_PJ_P_m=p_PJ, p_BJ_B_m=p_BJ,
        frame_v_index=frame_v)


def _tree_of(plant, bodies, col, context):
    """(order, parent, p_PJ_P) of the machine's revolute tree below the frame (see
    :class:`JointLoadModel`)."""
    from pydrake.multibody.tree import JointIndex

    parent = np.full(len(bodies), -1)
    p_PJ = np.zeros((len(bodies), 3))
    p_BJ = np.zeros((len(bodies), 3))
    index = {int(b.index()): k for k, b in enumerate(bodies)}
    for i in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(i))
        child = index.get(int(joint.child_body().index()))
        if child is None:
            continue
        if joint.type_name() != "revolute":
            raise ValueError(f"joint {joint.name()}: the acceleration recursion assumes "
                             "revolute joints below the frame")
        parent[child] = index.get(int(joint.parent_body().index()), -1)
        p_PJ[child] = joint.frame_on_parent().CalcPoseInBodyFrame(context).translation()
        p_BJ[child] = joint.frame_on_child().CalcPoseInBodyFrame(context).translation()
    order, placed = [], {-1}
    while len(order) < len(bodies):
        ready = [b for b in range(len(bodies)) if b not in placed and parent[b] in placed]
        if not ready:
            raise ValueError("the machine's bodies do not form a tree below the frame")
        order += ready
        placed.update(ready)
    return tuple(order), parent, p_PJ, p_BJ


# ---------------------------------------------------------------------------
# Pure numpy on recorded arrays
def times_G_T(model: JointLoadModel, x: np.ndarray, rows=None) -> np.ndarray:
    """x @ G[rows].T for (n, nv) x: (n, len(rows)) (default all 17 bodies).

    G's entries are 0 and -1 (every revolute axis is -y), so each column is a
    signed sum of a few columns of x, added in ascending order: the same
    operations as BLAS's dot product (bit for bit), without BLAS, whose thread
    pool took 30 times as long on a loaded 2-core machine (10 ms for 4800
    rows)."""
    rows = range(model.G.shape[0]) if rows is None else rows
    out = np.zeros((x.shape[0], len(rows)))
    for r, j in enumerate(rows):
        acc = None
        for k in np.flatnonzero(model.G[j]):
            term = model.G[j, k] * x[:, k]
            acc = term if acc is None else acc + term
        if acc is not None:
            out[:, r] = acc
    return out


def pitch_rad(model: JointLoadModel, q: np.ndarray) -> np.ndarray:
    """(n, 17) body pitches from (n, nq) positions [rad]."""
    return model.theta0_rad + times_G_T(model, q - model.q0)


def rotate_y(theta: np.ndarray, F: np.ndarray) -> np.ndarray:
    """R_y(theta) F for (...,) angles and (..., 3) vectors."""
    c, s = np.cos(theta), np.sin(theta)
    out = np.empty(np.broadcast_shapes(np.shape(theta) + (3,), F.shape))
    out[..., 0] = c * F[..., 0] + s * F[..., 2]
    out[..., 1] = F[..., 1]
    out[..., 2] = -s * F[..., 0] + c * F[..., 2]
    return out


def _tree_kinematics(model: JointLoadModel, q0: np.ndarray, v0: np.ndarray,
                     vdot: np.ndarray, frame_q_index: tuple | None = None) -> dict:
    """Body-major (17, n) planar kinematics of the tree at n states (JL3,
    :func:`body_accelerations_W`): "theta", "cos", "sin" (pitch [rad]), "w",
    "alpha" (pitch rate [rad/s] and acceleration [rad/s^2]), "ax", "az" (a_WBo
    [m/s^2]) and, given the frame's position indices, "ox", "oz" (p_WBo [m],
    the frame at (q_frame_x, 0, q_frame_z)) and "vx", "vz" (v_WBo [m/s])."""
    n = q0.shape[0]
    # Body-major copies (17, n): every operation below runs on contiguous rows
    # (the same arithmetic, element by element, as on the (n, 17) columns).
    theta = np.ascontiguousarray(pitch_rad(model, q0).T)
    w = np.ascontiguousarray(times_G_T(model, v0).T)
    alpha = np.ascontiguousarray(times_G_T(model, vdot).T)
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    nb = len(model.body_names)
    ax = np.zeros((nb, n))  # a_WBo x and z; y stays 0
    az = np.zeros((nb, n))
    origins = frame_q_index is not None
    ox, oz = (np.zeros((nb, n)), np.zeros((nb, n))) if origins else (None, None)
    vx, vz = (np.zeros((nb, n)), np.zeros((nb, n))) if origins else (None, None)
    for b in model.tree_order:
        P = model.parent[b]
        p, pB = model.p_PJ_P_m[b], model.p_BJ_B_m[b]
        c, s_ = cos_t[b], sin_t[b]
        rB0, rB2 = c * pB[0] + s_ * pB[2], -s_ * pB[0] + c * pB[2]
        if P < 0:
            ax[b], az[b] = vdot[:, model.frame_v_index[0]], vdot[:, model.frame_v_index[1]]
            if origins:
                ox[b] = q0[:, frame_q_index[0]] + p[0] - rB0
                oz[b] = q0[:, frame_q_index[1]] + p[2] - rB2
                vx[b] = v0[:, model.frame_v_index[0]] - w[b] * rB2
                vz[b] = v0[:, model.frame_v_index[1]] + w[b] * rB0
            continue
        # r = R_y(theta_P) p_PJ_P and r_B = R_y(theta_B) p_BJ_B, x and z (rotate_y).
        c, s_ = cos_t[P], sin_t[P]
        r0, r2 = c * p[0] + s_ * p[2], -s_ * p[0] + c * p[2]
        a0, a2 = ax[P].copy(), az[P].copy()
        a0 += alpha[P] * r2 - w[P] ** 2 * r0
        a2 += -alpha[P] * r0 - w[P] ** 2 * r2
        a0 -= alpha[b] * rB2 - w[b] ** 2 * rB0
        a2 -= -alpha[b] * rB0 - w[b] ** 2 * rB2
        ax[b], az[b] = a0, a2
        if origins:  # v_WBo = v_WPo + w_P x r - w_B x r_B, (w x r) = (w r_z, -w r_x)
            ox[b] = ox[P] + r0 - rB0
            oz[b] = oz[P] + r2 - rB2
            vx[b] = vx[P] + w[P] * r2 - w[b] * rB2
            vz[b] = vz[P] - w[P] * r0 + w[b] * rB0
    return {"theta": theta, "cos": cos_t, "sin": sin_t, "w": w, "alpha": alpha,
            "ax": ax, "az": az, "ox": ox, "oz": oz, "vx": vx, "vz": vz}


def body_accelerations_W(model: JointLoadModel, q0: np.ndarray, v0: np.ndarray,
                         vdot: np.ndarray, cols=None) -> np.ndarray:
    """(n, len(cols), 6) spatial accelerations [alpha; a_Bo] in W of the bodies
    ``cols`` (default all) at n states (q0, v0) with accelerations vdot: what
    Drake's body-accelerations port of the discrete plant reports for a step from
    (q0, v0) (it evaluates the kinematics at the step's start, with
    vdot = (v+ - v0) / dt; tests/test_joint_loads.py compares the two).

    Planar recursion down the tree, every revolute axis along y, the frame only
    translating (the pitch map of :func:`pitch_rad`: omega_B = G_B v,
    alpha_B = G_B vdot); r = R_y(theta_P) p_PJ_P is the joint's position from
    the parent's origin, r_B = R_y(theta_B) p_BJ_B the joint's from the body's
    origin, both in W::

        a_WJ = a_WPo + alpha_P x r + omega_P x (omega_P x r)               (JL3)
        a_WBo = a_WJ - (alpha_B x r_B + omega_B x (omega_B x r_B))
    """
    k = _tree_kinematics(model, q0, v0, vdot)
    n, alpha, ax, az = q0.shape[0], k["alpha"], k["ax"], k["az"]
    cols = list(range(len(model.body_names))) if cols is None else list(cols)
    out = np.zeros((n, len(cols), 6))
    out[..., 1] = alpha[cols].T
    out[..., 3] = ax[cols].T
    out[..., 5] = az[cols].T
    return out


def cm_acceleration_W(model: JointLoadModel, cols, A_W: np.ndarray, theta: np.ndarray,
                      v: np.ndarray) -> np.ndarray:
    """(n, len(cols), 3) centre-of-mass accelerations in W [m/s^2] from the
    bodies' spatial accelerations A_W (n, len(cols), 6: [alpha; a_Bo]), pitches
    (n, 17) and velocities (n, nv)."""
    cols = list(cols)
    r = rotate_y(theta[:, cols], model.p_BoBcm_B_m[cols][None, :, :])  # p_BoBcm_W
    w = np.zeros_like(r)
    w[..., 1] = times_G_T(model, v, cols)
    alpha, a_o = A_W[..., :3], A_W[..., 3:]
    return a_o + np.cross(alpha, r) + np.cross(w, np.cross(w, r))


def joint_forces(model: JointLoadModel, F_tree_Jc: np.ndarray, A_cut_W: np.ndarray,
                 q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every joint's force at n steps: (F_W, F_link), each (n, 25, 3) [N].

    ``F_tree_Jc`` (n, n_tree, 3): the reaction port's translational parts;
    ``A_cut_W`` (n, len(recorded_bodies), 6): spatial accelerations of the
    cut-defining bodies; ``q``, ``v``: the states of the same steps."""
    n = q.shape[0]
    theta = pitch_rad(model, q)
    F_W = np.zeros((n, model.n_joints, 3))
    index = {name: k for k, name in enumerate(model.joint_names)}
    for r, name in enumerate(model.tree_names):
        j = index[name]
        F_W[:, j] = rotate_y(theta[:, model.distal[j]], F_tree_Jc[:, r])
    a_cm = cm_acceleration_W(model, model.recorded_bodies, A_cut_W, theta, v)
    slot = {b: k for k, b in enumerate(model.recorded_bodies)}
    for name, body in model.cut_body.items():
        c = index[name]
        need = model.mass_kg[body] * a_cm[:, slot[body]]
        need[:, 2] += model.mass_kg[body] * model.gravity_m_s2
        for j in range(model.n_joints):
            if j == c:
                continue
            if model.distal[j] == body:
                need = need - F_W[:, j]
            elif model.proximal[j] == body:
                need = need + F_W[:, j]
        F_W[:, c] = need if model.distal[c] == body else -need
    F_link = rotate_y(-theta[:, model.distal], F_W)  # R_WB^T F_W
    return F_W, F_link


def relative_rates_rad_s(model: JointLoadModel, v: np.ndarray) -> np.ndarray:
    """(n, 25) pitch rate of each joint's distal body relative to its proximal
    one (the frame does not rotate) [rad/s]."""
    w = times_G_T(model, v)  # (n, 17)
    prox = np.where(model.proximal[None, :] >= 0, w[:, np.maximum(model.proximal, 0)], 0.0)
    return w[:, model.distal] - prox


def moving_average(x: np.ndarray, window: int) -> np.ndarray:
    """Means of ``window`` consecutive samples (length n - window + 1)."""
    window = max(1, min(int(window), x.size))
    c = np.concatenate([[0.0], np.cumsum(x, dtype=float)])
    return (c[window:] - c[:-window]) / window


def robust_figures(time_s: np.ndarray, magnitude_N: np.ndarray, window_steps: int) -> dict:
    """Beside a raw peak: the peak of the moving average over ``window_steps``
    samples (time: the window's centre) and the :data:`ROBUST_PERCENTILE`
    percentile (an actual sample, the order statistic; time: when it occurs)."""
    mean = moving_average(magnitude_N, window_steps)
    i = int(np.argmax(mean))
    w = max(1, min(int(window_steps), magnitude_N.size))
    centre = 0.5 * (time_s[i] + time_s[i + w - 1])
    p = float(np.percentile(magnitude_N, ROBUST_PERCENTILE, method="inverted_cdf"))
    k = int(np.flatnonzero(magnitude_N == p)[0])
    return {"F_20ms_mean_peak_N": float(mean[i]), "F_20ms_mean_peak_time_s": float(centre),
            "F_p95_N": p, "F_p95_time_s": float(time_s[k])}


# ---------------------------------------------------------------------------
# Every pin force from vectors alone (planar Newton-Euler of the 17 bodies)
@dataclasses.dataclass
class NewtonEulerModel:
    """What :func:`newton_euler_joint_forces` needs beyond a
    :class:`JointLoadModel`, taken once from the plant (the closures' points from
    :func:`exodrake.loop_kinematics.loop_cut_points`)."""

    I_cm_y_kg_m2: np.ndarray  # (17,) rotational inertia about the y axis through Bcm
    p_AP_A_m: np.ndarray  # (n_cut, 3) each closure's point on its proximal body A
    p_BQ_B_m: np.ndarray  # (n_cut, 3) ... and on its distal body B
    frame_q_index: tuple  # position indices of frame_x, frame_z
    #: Per leg: (shank column, thigh column, knee velocity index, hip velocity
    #: index): the contact wrench on the shank from the generalized contact forces.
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
    plan = _block_plan(model, by_body, cut, T_inv @ C, col["shaft"])
    path = {leg: (col[f"{leg}_shank_LKM"], col[f"{leg}_thigh_FGL"],
                  machine.joint(f"{leg}_knee").velocity_start(),
                  machine.joint(f"{leg}_hip").velocity_start()) for leg in machine.legs}
    return NewtonEulerModel(
        I_cm_y_kg_m2=np.array(I_y), p_AP_A_m=np.array(p_AP, dtype=float),
        p_BQ_B_m=np.array(p_BQ, dtype=float),
        frame_q_index=tuple(plant.GetJointByName(n).position_start()
                            for n in ("frame_x", "frame_z")),
        contact_path=path, shaft_column=col["shaft"], tree_joints=by_body, cut_joints=cut,
        T_inv=T_inv, K=T_inv @ C, plan=plan)


def _block_plan(model: JointLoadModel, tree_joints, cut_joints, K, shaft: int):
    """:attr:`NewtonEulerModel.plan` from the structure of (NE2): which cut
    components each body's moment equation holds (its own cuts, and through
    F_tree = F0 - K F_cut those its tree joints' forces depend on)."""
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
    solved, used, plan = set(), {shaft}, []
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


def body_origins_W(model: JointLoadModel, ne: NewtonEulerModel, q: np.ndarray,
                   theta: np.ndarray | None = None) -> np.ndarray:
    """(n, 17, 3) body origins in W [m] at positions q (n, nq): down the tree,
    p_WBo = p_WPo + R_WP p_PJ_P - R_WB p_BJ_B, the frame (not rotating) at
    (q_frame_x, 0, q_frame_z)."""
    theta = pitch_rad(model, q) if theta is None else theta
    n = q.shape[0]
    p = np.zeros((n, len(model.body_names), 3))
    frame = np.zeros((n, 3))
    frame[:, 0], frame[:, 2] = q[:, ne.frame_q_index[0]], q[:, ne.frame_q_index[1]]
    for b in model.tree_order:
        P = model.parent[b]
        base = frame + model.p_PJ_P_m[b] if P < 0 else \
            p[:, P] + rotate_y(theta[:, P], model.p_PJ_P_m[b][None, :])
        p[:, b] = base - rotate_y(theta[:, b], model.p_BJ_B_m[b][None, :])
    p[..., 1] = 0.0
    return p


def sole_contact_wrench(model: JointLoadModel, ne: NewtonEulerModel, q: np.ndarray,
                        tau_contact: np.ndarray, theta=None, p_o=None) -> dict:
    """Per leg (n, 3): the floor's wrench on the shank, (M_y about the shank's
    origin [N m], F_x, F_z [N]) in W, from the machine's generalized contact
    forces ``tau_contact`` (n, nv) at positions q: each leg's knee and hip
    components and the frame's x and z components are six equations for the six
    unknowns (the soles are the only bodies in contact)."""
    theta = pitch_rad(model, q) if theta is None else theta
    p_o = body_origins_W(model, ne, q, theta) if p_o is None else p_o
    legs = tuple(ne.contact_path)
    n = q.shape[0]
    A, b = np.zeros((n, 3 * len(legs), 3 * len(legs))), np.zeros((n, 3 * len(legs)))
    row = 0
    for k, leg in enumerate(legs):
        shank, thigh, knee_v, hip_v = ne.contact_path[leg]
        p_knee = p_o[:, shank] + rotate_y(theta[:, shank], model.p_BJ_B_m[shank][None, :])
        p_hip = p_o[:, thigh] + rotate_y(theta[:, thigh], model.p_BJ_B_m[thigh][None, :])
        for p_J, vi in ((p_knee, knee_v), (p_hip, hip_v)):
            s, r = model.G[shank, vi], p_o[:, shank] - p_J
            A[:, row, 3 * k], A[:, row, 3 * k + 1], A[:, row, 3 * k + 2] = \
                s, s * r[:, 2], -s * r[:, 0]
            b[:, row] = tau_contact[:, vi]
            row += 1
    for c, vi in ((1, model.frame_v_index[0]), (2, model.frame_v_index[1])):
        A[:, row, [c + 3 * k for k in range(len(legs))]] = 1.0
        b[:, row] = tau_contact[:, vi]
        row += 1
    x = np.linalg.solve(A, b[..., None])[..., 0]
    return {leg: x[:, 3 * k:3 * k + 3] for k, leg in enumerate(legs)}


def _sole_wrenches(model: JointLoadModel, ne: NewtonEulerModel, k: dict,
                   tau_contact: np.ndarray) -> dict:
    """:func:`sole_contact_wrench` on :func:`_tree_kinematics`' body-major
    arrays ``k``: per leg (M_y, F_x, F_z), each (n,)."""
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


def newton_euler_joint_forces(model: JointLoadModel, ne: NewtonEulerModel, q0: np.ndarray,
                              v0: np.ndarray, vdot: np.ndarray, tau_contact: np.ndarray
                              ) -> tuple[np.ndarray, np.ndarray]:
    """Every joint's force at n time steps from vectors alone: (F_W (n, 25, 3) on
    the distal body from the proximal, in W [N]; the shaft torque on the shaft
    about +y (n,) [N m]).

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
    analyses/recorder_posthoc_check.py, tests/test_joint_loads.py)."""
    n, nb, nj = q0.shape[0], len(model.body_names), model.n_joints
    # Body-major (17, n) throughout: contiguous rows (the solves at the end).
    k = _tree_kinematics(model, q0, v0, vdot, ne.frame_q_index)
    cos_t, sin_t, w, alpha = k["cos"], k["sin"], k["w"], k["alpha"]
    ox, oz = k["ox"], k["oz"]

    def at(b, p):  # p_WP [m], x and z, of the point p (3,) of body b
        return (ox[b] + cos_t[b] * p[0] + sin_t[b] * p[2],
                oz[b] - sin_t[b] * p[0] + cos_t[b] * p[2])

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
    for leg, (My, Fx, Fz) in _sole_wrenches(model, ne, k, tau_contact).items():
        b = ne.contact_path[leg][0]
        rhs_t[2 * b] -= Fx
        rhs_t[2 * b + 1] -= Fz
        rhs_r[b] -= My + (oz[b] - cz[b]) * Fx - (ox[b] - cx[b]) * Fz
    # (NE2)'s moment arms: (r x F)_y = r_z F_x - r_x F_z of each joint's force on
    # each of its two bodies, r from the body's centre of mass; with
    # F_tree = F0 - K F_cut (F0 = T^-1 rhs_t: the tree forces without cut
    # forces) this leaves S [F_cut; tau] = rhs.
    n_cut = len(ne.cut_joints)
    S = np.zeros((nb, 2 * n_cut + 1, n))
    F0 = ne.T_inv @ rhs_t  # (34, n)
    rhs = rhs_r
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
    if ne.plan is None:
        x = np.linalg.solve(S.transpose(2, 0, 1), rhs.T[..., None])[..., 0]  # (n, 17)
    else:  # block triangular: one 2 x 2 block (Cramer's rule) per cut, in order
        x = np.zeros((2 * n_cut + 1, n))
        done = []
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
        x = x.T
    F_cut = x[:, :2 * n_cut]
    F_tree = F0.T - F_cut @ ne.K.T
    F_W = np.zeros((n, nj, 3))
    F_W[:, ne.tree_joints, 0], F_W[:, ne.tree_joints, 2] = F_tree[:, 0::2], F_tree[:, 1::2]
    F_W[:, ne.cut_joints, 0], F_W[:, ne.cut_joints, 2] = F_cut[:, 0::2], F_cut[:, 1::2]
    return F_W, x[:, 2 * n_cut]


class LoopGaps:
    """Every loop closure's gap from the plant's positions alone, in plain Python
    floats (one state at a time: the rows' live check, without a Drake query per
    body frame): |p_WP - p_WQ| in the x-z plane of the closure's point P on its
    proximal body and Q on its distal one [m].  Agrees with
    :func:`exodrake.loop_kinematics.loop_gaps_W` (Drake's kinematics) to
    rounding (tests/test_joint_loads.py)."""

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


# ---------------------------------------------------------------------------
# Recording during a run
@dataclasses.dataclass
class JointLoads:
    """What a run recorded about its pin forces."""

    step_time_s: np.ndarray  # (n,) every time step [s]
    magnitude_N: np.ndarray  # (n, 25) float32 in-plane |F| every step [N] (Newton-Euler)
    row_F_W: np.ndarray  # (rows, 25, 3) at the rows of the result (Newton-Euler) [N]
    row_F_link: np.ndarray  # (rows, 25, 3) [N]
    #: (rows, 17, 6) every body's spatial acceleration [alpha; a_Bo] in W at the
    #: rows (JL3, what the discrete plant's accelerations port reports).
    row_A_W: np.ndarray
    peak: dict  # joint -> {"F_N", "time_s", "Fx_N", "Fx_time_s", "Fz_N", "Fz_time_s"}
    #: Per revolution r (rows) and joint: sum |F|^3 |dtheta| [N^3 rad] and sum
    #: |dtheta| [rad] of the pin's relative rotation (the bearing sums).
    cube_rotation_sum: np.ndarray
    rotation_sum_rad: np.ndarray
    revolution_period_s: float
    #: The two routes at the rows (:class:`RouteAgreement`).
    agreement: "RouteAgreement" = None
    #: The rows (indices) where Drake's port was read, and its forces there
    #: (tree joints from the port, cuts by JL2), (len(port_rows), 25, 3) [N].
    port_rows: np.ndarray = None
    port_row_F_W: np.ndarray = None


#: Largest difference at the rows between the Newton-Euler pin forces and Drake's
#: reaction port, relative to the joint's peak; and between the Newton-Euler
#: shaft torque and the net actuation, relative to the largest actuation [-].
#: Measured: 1.1e-4 and about 1e-3 (SAP's residual, issue #12); 10x that allowed.
ROUTE_AGREEMENT_TOLERANCE = 1.0e-3
SHAFT_TORQUE_AGREEMENT_TOLERANCE = 1.0e-2


@dataclasses.dataclass
class RouteAgreement:
    """The per-step Newton-Euler pin forces against Drake's reaction port (read at
    the rows), and the Newton-Euler shaft torque against the net actuation (every
    step)."""

    max_difference_relative: float  # max |F_NE - F_port| / peak of the joint [-]
    worst_joint: str
    worst_time_s: float
    rows_compared: int
    tolerance_relative: float
    shaft_torque_max_difference_Nm: float  # max |tau_NE - u| over the steps [N m]
    shaft_torque_max_difference_relative: float  # ... / max |u| [-]
    shaft_torque_tolerance_relative: float
    passed: bool


class JointLoadRecorder:
    """Every pin's force at every time step from vectors alone, a chunk of steps
    at a time: the states [q; v] after each step, the machine's generalized
    contact forces and the shaft's actuation (Drake's ``VectorLogSink``s, no
    Python per step), by Newton-Euler (:func:`newton_euler_joint_forces`).

    At the rows of the result Drake's reaction port is read as well
    (:meth:`row_port`): the rows' forces are the port's (the tree joints') with
    the cut forces from (JL2), and the two routes are compared there
    (:class:`RouteAgreement`)."""

    def __init__(self, model: JointLoadModel, ne: NewtonEulerModel, time_step_s: float,
                 revolution_period_s: float, initial_q: np.ndarray, initial_v: np.ndarray,
                 chunk_steps: int = CHUNK_STEPS):
        """``initial_q``, ``initial_v``: the state before the first step."""
        self.m, self.ne = model, ne
        self.dt, self.period = float(time_step_s), float(revolution_period_s)
        nq, nv = model.q0.size, model.G.shape[1]
        self.nq = nq
        self.size = int(chunk_steps)
        self.n = 0  # steps buffered
        self._q_before = np.array(initial_q, dtype=float)  # before the chunk's first step
        self._v_before = np.array(initial_v, dtype=float)
        self.x = np.zeros((self.size, nq + nv))  # [q; v] after each step
        self.tau_c = np.zeros((self.size, nv))
        self.u = np.zeros(self.size)
        self.t = np.zeros(self.size)
        self.total = 0  # steps pushed so far
        self.rows = []  # (global step index, port tree forces (n_tree, 3) in Jc)
        self._times, self._mags, self._rows_W, self._rows_L, self._rows_A = [], [], [], [], []
        self._diff = (0.0, "", 0.0)  # worst NE-port difference [N], joint, time
        self._rows_x0 = []  # (rows, nq + nv): the state at the start of each row's step
        self._row_index = []  # global step index of every row flushed
        self._port_rows = []  # the rows (indices into the rows) where the port was read
        self._port_W, self._port_NE = [], []  # there: the port's route, Newton-Euler
        self._u_diff, self._u_max = 0.0, 0.0
        nj = model.n_joints
        self.peak_F, self.peak_t = np.zeros(nj), np.zeros(nj)
        self.peak_x, self.peak_xt = np.zeros(nj), np.zeros(nj)
        self.peak_z, self.peak_zt = np.zeros(nj), np.zeros(nj)
        self.cube, self.rot = [], []
        self._velocities = []  # every step's v, chunk by chunk (work integrals)

    def push(self, t: np.ndarray, x: np.ndarray, tau_contact: np.ndarray,
             shaft_torque_Nm: np.ndarray) -> None:
        """A block of consecutive time steps: their times (k,) [s], the states
        [q; v] after them (k, nq + nv), the generalized contact forces (k, nv)
        and the shaft's actuation about its joint axis (k,) [N m] of each step."""
        i, k = 0, len(t)
        while i < k:
            if self.n == self.size:
                self.flush()
            take = min(k - i, self.size - self.n)
            sl = slice(self.n, self.n + take)
            self.t[sl], self.x[sl] = t[i:i + take], x[i:i + take]
            self.tau_c[sl], self.u[sl] = tau_contact[i:i + take], shaft_torque_Nm[i:i + take]
            self.n += take
            self.total += take
            i += take

    def row_port(self, F_tree_Jc) -> None:
        """The step pushed last is a row of the result; ``F_tree_Jc`` (n_tree, 3)
        the reaction port's translational parts of its tree joints (in Jc), or
        None where the port was not read."""
        self.rows.append((self.total - 1, None if F_tree_Jc is None
                          else np.array(F_tree_Jc, dtype=float)))

    def flush(self) -> None:
        n = self.n
        if n == 0:
            return
        m = self.m
        q, v = self.x[:n, :self.nq], self.x[:n, self.nq:]
        q0 = np.vstack([self._q_before[None, :], q[:-1]])
        v0 = np.vstack([self._v_before[None, :], v[:-1]])
        vdot = (v - v0) / self.dt
        self._q_before, self._v_before = q[-1].copy(), v[-1].copy()
        F_W, tau = newton_euler_joint_forces(m, self.ne, q0, v0, vdot, self.tau_c[:n])
        # The shaft's joint axis is -y: the actuation u about it is -u about +y.
        u = -self.u[:n]
        self._u_diff = max(self._u_diff, float(np.max(np.abs(tau - u))))
        self._u_max = max(self._u_max, float(np.max(np.abs(u))))
        t = self.t[:n].copy()
        mag = np.hypot(F_W[..., 0], F_W[..., 2])
        for peak, when, values in ((self.peak_F, self.peak_t, mag),
                                   (self.peak_x, self.peak_xt, np.abs(F_W[..., 0])),
                                   (self.peak_z, self.peak_zt, np.abs(F_W[..., 2]))):
            i = np.argmax(values, axis=0)
            best = values[i, np.arange(values.shape[1])]
            better = best > peak
            peak[better], when[better] = best[better], t[i[better]]
        # Bearing sums per revolution: |F|^3 |dtheta| and |dtheta| over each step.
        dtheta = np.abs(relative_rates_rad_s(m, v)) * self.dt
        rev = np.floor((t - 0.5 * self.dt) / self.period + 1e-9).astype(int)
        for r in np.unique(rev):
            sel = rev == r
            while len(self.cube) <= r:
                self.cube.append(np.zeros(m.n_joints))
                self.rot.append(np.zeros(m.n_joints))
            self.cube[r] += np.sum(mag[sel] ** 3 * dtheta[sel], axis=0)
            self.rot[r] += np.sum(dtheta[sel], axis=0)
        self._times.append(t)
        self._velocities.append(v.copy())
        self._mags.append(mag.astype(np.float32))
        # The rows: the Newton-Euler forces (reported) and, where the port was
        # read, Drake's route: its tree joints, the cuts by (JL2), all at the
        # step's start state (where the discrete plant computes them).
        first = self.total - n
        mine = [(s - first, F) for s, F in self.rows if first <= s < self.total]
        if mine:
            r = np.array([s for s, _ in mine], dtype=int)
            A_all = body_accelerations_W(m, q0[r], v0[r], vdot[r])
            self._rows_W.append(F_W[r])
            self._rows_L.append(rotate_y(-pitch_rad(m, q0[r])[:, m.distal], F_W[r]))
            self._rows_A.append(A_all)
            self._rows_x0.append(np.hstack([q0[r], v0[r]]))
            at = [i for i, (_, F) in enumerate(mine) if F is not None]
            if at:
                F_port, _ = joint_forces(m, np.array([mine[i][1] for i in at]),
                                         A_all[at][:, list(m.recorded_bodies)],
                                         q0[r[at]], v0[r[at]])
                self._port_W.append(F_port)
                self._port_NE.append(F_W[r[at]])
                self._port_rows += [len(self._row_index) + i for i in at]
            self._row_index += [first + i for i in r]
        self.n = 0

    def row_start_states(self) -> tuple[np.ndarray, np.ndarray]:
        """(q0, v0) at the start of each row's step, the rows flushed so far."""
        x0 = np.concatenate(self._rows_x0) if self._rows_x0 else \
            np.zeros((0, self.x.shape[1]))
        return x0[:, :self.nq], x0[:, self.nq:]

    def step_velocities(self) -> np.ndarray:
        """(steps, nv) the velocities pushed, in order (after :meth:`finish`)."""
        return np.concatenate(self._velocities) if self._velocities else \
            np.zeros((0, self.x.shape[1] - self.nq))

    def finish(self) -> JointLoads:
        self.flush()
        nj = self.m.n_joints
        peak = {name: {"F_N": float(self.peak_F[j]), "time_s": float(self.peak_t[j]),
                       "Fx_N": float(self.peak_x[j]), "Fx_time_s": float(self.peak_xt[j]),
                       "Fz_N": float(self.peak_z[j]), "Fz_time_s": float(self.peak_zt[j])}
                for j, name in enumerate(self.m.joint_names)}

        def cat(parts, shape):
            return np.concatenate(parts) if parts else np.zeros(shape)

        port_W = cat(self._port_W, (0, nj, 3))
        port_NE = cat(self._port_NE, (0, nj, 3))
        times = cat(self._times, (0,))
        worst = (0.0, "", math.nan)
        if len(port_W):
            diff = np.max(np.abs(port_NE - port_W)[..., [0, 2]], axis=2)  # (rows, 25)
            rel = diff / np.where(self.peak_F > 0, self.peak_F, np.inf)
            i, j = np.unravel_index(int(np.argmax(rel)), rel.shape)
            worst = (float(rel[i, j]), self.m.joint_names[j],
                     float(times[self._row_index[self._port_rows[i]]]))
        u_rel = self._u_diff / self._u_max if self._u_max > 0 else 0.0
        agreement = RouteAgreement(
            max_difference_relative=worst[0], worst_joint=worst[1], worst_time_s=worst[2],
            rows_compared=int(len(port_W)), tolerance_relative=ROUTE_AGREEMENT_TOLERANCE,
            shaft_torque_max_difference_Nm=float(self._u_diff),
            shaft_torque_max_difference_relative=float(u_rel),
            shaft_torque_tolerance_relative=SHAFT_TORQUE_AGREEMENT_TOLERANCE,
            passed=bool(worst[0] <= ROUTE_AGREEMENT_TOLERANCE
                        and u_rel <= SHAFT_TORQUE_AGREEMENT_TOLERANCE))
        return JointLoads(
            step_time_s=times, magnitude_N=cat(self._mags, (0, nj)),
            row_F_W=cat(self._rows_W, (0, nj, 3)), row_F_link=cat(self._rows_L, (0, nj, 3)),
            row_A_W=cat(self._rows_A, (0, len(self.m.body_names), 6)),
            peak=peak, cube_rotation_sum=np.array(self.cube).reshape(-1, nj),
            rotation_sum_rad=np.array(self.rot).reshape(-1, nj),
            revolution_period_s=self.period, agreement=agreement,
            port_rows=np.array(self._port_rows, dtype=int), port_row_F_W=port_W)


# ---------------------------------------------------------------------------
# The check
@dataclasses.dataclass
class MomentumBalance:
    """Newton's second law on every body at the result's rows (JL1)."""

    tolerance_relative: float  # allowed residual / peak pin force [-]
    peak_force_N: float  # largest pin force of the run, any joint [N]
    max_residual_N: float  # largest |sum F + m g - m a_cm| of any checked body [N]
    max_residual_relative: float  # max_residual_N / peak_force_N [-]
    worst_body: str
    worst_time_s: float
    per_body_max_residual_N: dict  # body -> largest residual [N]
    bodies_defining_cut_forces: list  # balanced by construction (JL2), not checked
    rows_checked: int
    passed: bool


def momentum_balance(model: JointLoadModel, time_s: np.ndarray, F_W: np.ndarray,
                     contact_F_W: dict, A_all_W: np.ndarray, q: np.ndarray, v: np.ndarray,
                     peak_force_N: float) -> MomentumBalance:
    """Residual of (JL1) on every body not used to define a cut force, at the rows:
    ``F_W`` (rows, 25, 3) recorded pin forces, ``contact_F_W`` leg -> (rows, 3)
    on the sole from the ground, ``A_all_W`` (rows, 17, 6) every body's spatial
    acceleration, ``q``, ``v`` the states."""
    theta = pitch_rad(model, q)
    cols = range(len(model.body_names))
    a_cm = cm_acceleration_W(model, cols, A_all_W, theta, v)
    defining = set(model.cut_body.values())
    worst = (0.0, "", 0.0)
    per_body = {}
    contact_of = {b: leg for leg, b in model.contact_body.items()}
    for b in cols:
        if b in defining:
            continue
        total = np.zeros((time_s.size, 3))
        for j in range(model.n_joints):
            if model.distal[j] == b:
                total += F_W[:, j]
            elif model.proximal[j] == b:
                total -= F_W[:, j]
        if b in contact_of:
            total += contact_F_W[contact_of[b]]
        total[:, 2] -= model.mass_kg[b] * model.gravity_m_s2
        resid = np.hypot(*(total - model.mass_kg[b] * a_cm[:, b])[:, [0, 2]].T)
        i = int(np.argmax(resid)) if resid.size else 0
        per_body[model.body_names[b]] = float(resid[i]) if resid.size else 0.0
        if resid.size and resid[i] > worst[0]:
            worst = (float(resid[i]), model.body_names[b], float(time_s[i]))
    rel = worst[0] / peak_force_N if peak_force_N > 0 else math.nan
    return MomentumBalance(
        MOMENTUM_BALANCE_TOLERANCE, float(peak_force_N), worst[0], rel, worst[1], worst[2],
        per_body, sorted(model.body_names[b] for b in defining), int(time_s.size),
        bool(rel <= MOMENTUM_BALANCE_TOLERANCE))
