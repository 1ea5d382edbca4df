"""The walking machine's joint-load model, its planar tree kinematics, Drake's
reaction-port route to every pin force, and the momentum check of that route.

Stage 5 (simulation), read-out.  :func:`build_joint_load_model` takes what the
read-outs need from the plant once; after that everything is numpy on recorded
arrays: the bodies' pitches, velocities and accelerations (JL3,
:func:`tree_kinematics`), the port's forces turned into all 25 joints'
(:func:`joint_forces`), and their check (:func:`momentum_balance`).  The
per-step forces a walk reports come from the other route, planar Newton-Euler
from Drake's logged vectors (:mod:`exodrake.walking.pin_forces`), which
is compared with this one at the rows.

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
  recorder did before, left 1.1e-3 and moved the cut forces G by
  2e-4).

Sign convention: the force ON the distal body FROM the proximal one, at the pin
(as :mod:`exodrake.dynamics.inverse_dynamics`); world axes x forward, z up; link frame: the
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

from exodrake.dynamics.inverse_dynamics import joint_table
from exodrake.machine.topology import body_names as machine_body_names, sole_body

#: Largest momentum-balance residual of any body, relative to the largest pin
#: force of the run [-].
MOMENTUM_BALANCE_TOLERANCE = 0.01
#: Window of the moving average beside every raw peak [s].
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
    contact_body: dict  # leg -> body column of the body carrying its sole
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

    JOINTS = joint_table(machine.ankle_kind)
    names = tuple(j[0] for j in JOINTS)
    kinds = tuple(j[3] for j in JOINTS)
    body_names = machine_body_names(machine.ankle_kind)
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
    contact = {leg: col[f"{leg}_{sole_body(machine.ankle_kind)}"] for leg in machine.legs}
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


def tree_kinematics(model: JointLoadModel, q0: np.ndarray, v0: np.ndarray,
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
    vdot = (v+ - v0) / dt; tests/walking/test_joint_loads.py compares the two).

    Planar recursion down the tree, every revolute axis along y, the frame only
    translating (the pitch map of :func:`pitch_rad`: omega_B = G_B v,
    alpha_B = G_B vdot); r = R_y(theta_P) p_PJ_P is the joint's position from
    the parent's origin, r_B = R_y(theta_B) p_BJ_B the joint's from the body's
    origin, both in W::

        a_WJ = a_WPo + alpha_P x r + omega_P x (omega_P x r)               (JL3)
        a_WBo = a_WJ - (alpha_B x r_B + omega_B x (omega_B x r_B))
    """
    k = tree_kinematics(model, q0, v0, vdot)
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
