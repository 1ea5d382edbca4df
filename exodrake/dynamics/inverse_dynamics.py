"""Constraint-consistent inverse dynamics of the two-leg machine, frame fixed, by
Drake: the crank torque, the force of every loop closure and the reaction force at
every revolute joint, for a prescribed crank motion and a patient mass model.

Stage 4 of the pipeline (geometry -> kinematics -> model -> **dynamics** ->
simulation -> report).  Pure functions of a :class:`DynamicsModel` (one
continuous, tree-only Drake plant), a plant context carrying the mass model and
arrays of crank motion; result dataclasses out.  The independent check,
:mod:`exodrake.dynamics.newton_euler`, is never used here (only by :mod:`exodrake.stages.dynamics`
to compare).

The checks of these results that need Drake (power balance, reaction port,
forward simulation) are :mod:`exodrake.dynamics.drake_checks`.  The rest is one
chain of physics (model -> loop motion -> inverse dynamics); the motor sizing of
its crank torque is :mod:`exodrake.dynamics.motor_sizing`.

Method
------
The tree is the plant with ``closure="none"`` (:mod:`exodrake.model.plant`): the loops
are cut at C, G, I, K of each leg.  For each sample of the crank motion
(phi, phi', phi'') the loop equations are solved in Drake
(:class:`exodrake.model.loop_kinematics.LoopKinematics`: Newton on the cut-point gaps, then
``Jc v = 0`` and ``Jc vdot + bias = 0``) for q, v, vdot.  Then::

    M(q) vdot + C(q, v) - tau_g(q) = B u + Jc(q)^T lambda                  (ID1)

with ``M vdot + C`` from ``CalcInverseDynamics`` (no applied forces), ``tau_g``
from ``CalcGravityGeneralizedForces``, ``B`` from ``MakeActuationMatrix`` (the
crank ``shaft_A`` only) and ``Jc`` the x and z rows of the loop Jacobian
(``LoopKinematics.jacobian``: d/dt of p_WP - p_WQ, P on the cut's body A
(proximal), Q on body B (distal)).  ``[B  Jc^T]`` is 17 x 17 and square: one
solve per sample gives the crank torque u and the 16 multipliers lambda.  A
sprung ankle (:class:`exodrake.machine.geometry.Ankle`) is held at its neutral
angle, at rest (:class:`exodrake.model.loop_kinematics.LoopKinematics`): each
ankle adds a coordinate and a column e_ankle to ``B``, whose unknown is the
torque on the sole about the ankle axis that holds it there, what the spring
must give (19 x 19).  Since
``Jc^T lambda`` is the generalized force of +lambda applied at P on body A and
-lambda at Q on body B, the force of the loop joint on the distal body B from the
proximal body A is::

    F_loop = -lambda                                                       (ID2)

Tree-joint reactions by the force half of a recursive Newton-Euler pass over the
tree, from Drake's body spatial accelerations (``CalcSpatialAccelerationsFromVdot``),
poses, spatial velocities and spatial inertias (the context's, so patient masses
count).  For the tree joint j whose child body is c, S(c) the bodies of the
subtree at c (``GetBodiesKinematicallyAffectedBy``)::

    F_j = sum_{b in S(c)} m_b (a_Bcm_W + g e_z)
          - sum_{loop k: A_k in S(c)} lambda_k + sum_{loop k: B_k in S(c)} lambda_k   (ID3)
    a_Bcm_W = a_WBo + alpha_WB x p_BoBcm_W + w_WB x (w_WB x p_BoBcm_W)

(the subtree's linear momentum balance: its only tree joint to the rest is j; the
loop forces are external to it, +lambda on body A, -lambda on body B).  g = 9.81
m/s^2 is Drake's default gravity, along -z.

Sign convention (every output)
------------------------------
The force of a joint is the force ON the distal body FROM the proximal body, at
the joint point, in newtons: (Fx, Fz) in world axes (x forward, z up), and
(Fu, Fv) in the distal body's link frame (u along its base line, v 90 deg
counter-clockwise of u in the x-z plane; :mod:`exodrake.machine.mass_properties`).  The
distal/proximal pairs are those of :data:`JOINTS` (the same as
:data:`exodrake.machine.topology.JOINTS`; the Drake tree's child is the distal body).
The crank torque u [N m] acts on the shaft from the frame, positive
counter-clockwise in the x-z plane (about -y), the sense of a positive crank angle.

Mass linearity
--------------
With the motion prescribed, (ID1)-(ID3) are linear in the bodies' inertias, which
are affine in patient mass (:func:`exodrake.machine.anthropometry.human_segments_per_kg`):
every output is ``r(m) = r_exo + m (r_1kg - r_exo)`` with r_exo the exoskeleton
alone and r_1kg the exoskeleton with a 1 kg patient.  :func:`mass_sweep` solves
those two (sharing the kinematics) and combines; the pipeline checks it against a
direct solve.

Crank motion (:class:`CrankProfile`)
------------------------------------
Constant speed omega_0 from phi = 0 at t = 0, or a start-up from rest over T
seconds with the speed following the quintic smootherstep::

    x = t / T,   s(x) = 10 x^3 - 15 x^4 + 6 x^5                            (CM1)
    phi'  = omega_0 s(x),   phi'' = (omega_0 / T) 30 x^2 (1 - x)^2
    phi   = omega_0 T (2.5 x^4 - 3 x^5 + x^6)             for 0 <= t <= T
    phi   = omega_0 (t - T / 2), phi' = omega_0, phi'' = 0   for t > T

s' and s'' vanish at both ends, so the speed is twice continuously
differentiable (the torque, proportional to phi'' in part, is C1).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from exodrake.machine.geometry import LegGeometry
from exodrake.machine.mass_properties import MassProperties, sole_pose
from exodrake.model.loop_kinematics import LoopKinematics
from exodrake.machine.topology import ANKLE_JOINT, LEGS, LOOP_JOINTS, SOLE, body_names, \
    has_sole_body, machine_joints
from exodrake.model.plant import Machine, build_plant, set_patient_masses


#: Every joint of the machine: (name, proximal body, distal body, kind), kind
#: "tree" (a revolute joint of the Drake tree; the distal body is its child) or
#: "loop" (a cut closed by the multipliers lambda; the distal body is body B).
#: Same names and order as exodrake.machine.topology.JOINTS.
def joint_table(ankle_kind: str = "rigid") -> tuple:
    """:data:`JOINTS` of a machine with this ankle: a sprung ankle adds each leg's
    ``ankle`` (a tree joint, shank -> sole) after its knee, as
    :func:`exodrake.machine.topology.machine_joints` orders them."""
    return tuple((name, prox, dist, "loop" if name.startswith(prefix)
                  and name[len(prefix):] in LOOP_JOINTS else "tree")
                 for name, prox, dist, _, prefix in machine_joints(ankle_kind))


JOINTS = joint_table()
JOINT_NAMES = tuple(j[0] for j in JOINTS)


# ---------------------------------------------------------------------------
# Crank motion
@dataclasses.dataclass
class CrankMotion:
    """The crank at N instants: every field (N,)."""

    time_s: np.ndarray  # [s]
    crank_angle_rad: np.ndarray  # left crank phi; the right crank is at phi + pi [rad]
    crank_speed_rad_s: np.ndarray  # phi' [rad/s]
    crank_accel_rad_s2: np.ndarray  # phi'' [rad/s^2]


@dataclasses.dataclass
class CrankProfile:
    """Prescribed crank motion (module docstring, eq. CM1)."""

    speed_rad_s: float = 4.0  # steady crank speed omega_0 [rad/s]
    startup_s: float = 0.0  # start-up time T from rest; 0: constant speed from t = 0 [s]

    @property
    def period_s(self) -> float:
        """One crank revolution at the steady speed [s]."""
        return 2.0 * math.pi / self.speed_rad_s

    def at(self, time_s) -> CrankMotion:
        """phi, phi', phi'' at the given times (any, also t < 0: at rest, or
        extrapolated at constant speed when there is no start-up)."""
        t = np.atleast_1d(np.asarray(time_s, dtype=float))
        w0, T = float(self.speed_rad_s), float(self.startup_s)
        if T <= 0.0:
            return CrankMotion(t.copy(), w0 * t, np.full_like(t, w0), np.zeros_like(t))
        x = np.clip(t / T, 0.0, 1.0)
        ramp = t <= T
        angle = np.where(ramp, w0 * T * (2.5 * x ** 4 - 3.0 * x ** 5 + x ** 6),
                         w0 * (t - 0.5 * T))
        speed = np.where(ramp, w0 * (10 * x ** 3 - 15 * x ** 4 + 6 * x ** 5), w0)
        accel = np.where(ramp, w0 / T * 30.0 * x ** 2 * (1.0 - x) ** 2, 0.0)
        return CrankMotion(t.copy(), angle, speed, accel)

    def sample_times(self, cycles: int, samples_per_cycle: int) -> tuple[np.ndarray, int]:
        """Evenly spaced times, step period / samples_per_cycle, covering the
        start-up and then ``cycles`` whole revolutions at speed.

        Returns (times [s], index of the first sample of the steady part); the
        steady part is exactly cycles * samples_per_cycle samples (endpoint
        excluded), so means over it are whole-cycle means."""
        dt = self.period_s / samples_per_cycle
        n_start = int(math.ceil(self.startup_s / dt - 1e-9)) if self.startup_s > 0 else 0
        n = n_start + cycles * samples_per_cycle
        return np.arange(n) * dt, n_start


# ---------------------------------------------------------------------------
# The model
@dataclasses.dataclass
class DynamicsModel:
    """One continuous tree-only plant and everything derived from its topology."""

    geometry: LegGeometry
    machine: Machine  # closure="none", frame welded, continuous (time_step 0)
    loop: LoopKinematics
    B: np.ndarray  # (nv, 1 + n_ankles) actuation matrix, then each sprung ankle's e_ankle
    body_indices: tuple  # BodyIndex of every moving body, in the order of the arrays below
    body_names: tuple
    subtree_mask: np.ndarray  # (n_tree_joints, n_bodies) 1 where the body is in the subtree
    tree_joint_names: tuple
    cut_sign: np.ndarray  # (n_tree_joints, n_cuts): +1 if body B of cut in subtree, -1 if A
    distal_body: dict  # joint name -> column of its distal body in the body arrays
    joint_names: tuple = JOINT_NAMES  # every joint, JOINTS order (joint_table)
    ankle_legs: tuple = ()  # legs whose ankle torque is a column of B, in that order


def build_dynamics_model(geometry: LegGeometry) -> DynamicsModel:
    """Parse the tree-only machine once; patient masses go into contexts
    (:func:`mass_context`), never into a new parse."""
    machine = build_plant(geometry, closure="none")
    plant = machine.plant
    loop = LoopKinematics(machine, geometry)
    bodies = [machine.body(name) for name in body_names(geometry.ankle.kind)]
    index_of = {b.index(): k for k, b in enumerate(bodies)}
    joints = joint_table(geometry.ankle.kind)
    tree = [j for j in joints if j[3] == "tree"]
    mask = np.zeros((len(tree), len(bodies)))
    cut_sign = np.zeros((len(tree), len(loop.cuts)))
    cut_bodies = [(fa.body().index(), fb.body().index()) for _, fa, _, fb, _ in loop.cuts]
    for r, (name, _, dist, _) in enumerate(tree):
        joint = machine.joint(name)
        assert joint.child_body().name() == dist, (name, joint.child_body().name())
        subtree = set(plant.GetBodiesKinematicallyAffectedBy([joint.index()]))
        for bi in subtree:
            mask[r, index_of[bi]] = 1.0
        for k, (a, b) in enumerate(cut_bodies):
            cut_sign[r, k] = (1.0 if b in subtree else 0.0) - (1.0 if a in subtree else 0.0)
    names = tuple(b.name() for b in bodies)
    B = plant.MakeActuationMatrix()
    ankle_legs = tuple(machine.legs) if has_sole_body(geometry.ankle.kind) else ()
    for leg in ankle_legs:
        e = np.zeros((B.shape[0], 1))
        e[machine.joint(f"{leg}_{ANKLE_JOINT[0]}").velocity_start()] = 1.0
        B = np.hstack([B, e])
    return DynamicsModel(
        geometry=geometry, machine=machine, loop=loop, B=B,
        body_indices=tuple(b.index() for b in bodies), body_names=names,
        subtree_mask=mask, tree_joint_names=tuple(j[0] for j in tree), cut_sign=cut_sign,
        distal_body={j[0]: names.index(j[2]) for j in joints},
        joint_names=tuple(j[0] for j in joints), ankle_legs=ankle_legs)


def _in_shank_frame(mp: MassProperties, p_LSo_L: np.ndarray, pitch_rad: float
                    ) -> MassProperties:
    """Mass properties given in the sole frame S, expressed in the shank frame L
    (R_LS = R_y(pitch), S's origin at p_LSo_L; exodrake.machine.mass_properties.sole_pose)."""
    from exodrake.dynamics.newton_euler import mass_properties_in_frame

    return mass_properties_in_frame(mp, p_LSo_L, pitch_rad)


def human_body_masses(geometry: LegGeometry, segments: dict[str, MassProperties]
                      ) -> dict[str, MassProperties]:
    """The human segments of one leg (:func:`exodrake.machine.anthropometry.human_segments`
    or ``human_segments_per_kg``) as extra mass on the plant's bodies, both legs:
    thigh on ``<leg>_thigh_FGL``, shank and foot (moved from the sole frame) on
    ``<leg>_shank_LKM``, each in that body's frame; on a sprung ankle the foot on
    ``<leg>_sole``, whose frame is the sole frame."""
    out = {}
    for leg in LEGS:
        out[f"{leg}_thigh_FGL"] = segments["thigh"]
        if has_sole_body(geometry.ankle.kind):
            out[f"{leg}_shank_LKM"] = segments["shank"]
            out[f"{leg}_{SOLE}"] = segments["foot"]
            continue
        p_LSo_L, pitch = sole_pose(geometry)
        out[f"{leg}_shank_LKM"] = segments["shank"].combined(
            _in_shank_frame(segments["foot"], p_LSo_L, pitch))
    return out


def mass_context(model: DynamicsModel, segments: dict[str, MassProperties] | None):
    """A context of the model's plant with the human ``segments`` of one leg (or
    None: the exoskeleton alone) added to both legs as parameters."""
    ctx = model.machine.plant.CreateDefaultContext()
    if segments is not None:
        set_patient_masses(model.machine, ctx, human_body_masses(model.geometry, segments))
    return ctx


# ---------------------------------------------------------------------------
# Loop kinematics along the motion
@dataclasses.dataclass
class LoopMotion:
    """Tree coordinates satisfying the loops at N samples, and the loop Jacobian."""

    q: np.ndarray  # (N, 17) [rad]
    v: np.ndarray  # (N, 17) [rad/s]
    vdot: np.ndarray  # (N, 17) [rad/s^2]
    Jc: np.ndarray  # (N, 16, 17) x and z rows of d(p_WP - p_WQ)/dt per cut [m]
    max_gap_m: float  # largest loop-closure residual after Newton [m]
    newton_iterations: int  # total Newton steps taken after the first sample


#: Largest crank step between two Newton solves of the loop motion [rad].
MAX_CRANK_STEP_RAD = 0.2


def solve_loop_motion(model: DynamicsModel, context, motion: CrankMotion, *,
                      tol_m: float = 1e-13, max_iter: int = 20) -> LoopMotion:
    """q, v, vdot and Jc along ``motion`` with :class:`exodrake.model.loop_kinematics.LoopKinematics`.

    The first sample comes from ``LoopKinematics.solve`` (continued from the zero
    configuration); each next one from Newton on ``LoopKinematics.gaps`` started at
    the Taylor prediction q + q' dphi + q'' dphi^2 / 2 + q''' dphi^3 / 6 (q' = dq/dphi
    from the velocity solve, q'' from the acceleration solve where the crank turns,
    q''' from the change of q''), which converges in about one step at 1 deg.  Leaves ``context`` at the last sample."""
    lk, plant = model.loop, model.machine.plant
    phi, w, al = motion.crank_angle_rad, motion.crank_speed_rad_s, motion.crank_accel_rad_s2
    n = phi.size
    nv = plant.num_velocities()
    ic, dep = lk.crank_v, lk.dep_v  # nq == nv (revolute joints only): same indices
    Q, V, VD = np.zeros((n, nv)), np.zeros((n, nv)), np.zeros((n, nv))
    JC = np.zeros((n, 2 * len(lk.cuts), nv))
    q = lk.solve(phi[:1], 0.0, 0.0).q[0].copy()
    dq_dphi = d2q_dphi2 = d3q_dphi3 = None
    max_gap, steps = 0.0, 0

    def newton(q):
        nonlocal steps
        for _ in range(max_iter):
            plant.SetPositions(context, q)
            gap = lk.gaps(context)
            if np.max(np.abs(gap)) < tol_m:
                return q, float(np.max(np.abs(gap)))
            q[dep] -= np.linalg.solve(lk.jacobian(context)[:, dep], gap)
            steps += 1
        raise RuntimeError(f"loop solve did not converge at crank angle {q[ic]:.6f} rad "
                           f"(gap {np.max(np.abs(gap)):.3e} m)")

    def slope(q):
        J = lk.jacobian(context)
        out = np.zeros(nv)
        out[ic], out[dep] = 1.0, -np.linalg.solve(J[:, dep], J[:, ic])
        return out

    for i in range(n):
        if i > 0:
            dphi = phi[i] - phi[i - 1]
            # Jumps wider than MAX_CRANK_STEP_RAD are walked in first-order steps so
            # that Newton stays on the assembly branch.
            k = int(math.ceil(abs(dphi) / MAX_CRANK_STEP_RAD))
            if k > 1:
                for sub in range(1, k):
                    q = q + dq_dphi * dphi / k
                    q[ic] = phi[i - 1] + dphi * sub / k
                    q, _ = newton(q)
                    dq_dphi = slope(q)
                dphi, d2q_dphi2 = dphi / k, None
            q = q + dq_dphi * dphi
            if d2q_dphi2 is not None:
                q += 0.5 * d2q_dphi2 * dphi ** 2
                if d3q_dphi3 is not None:
                    q += d3q_dphi3 * dphi ** 3 / 6.0
            q[ic] = phi[i]
            q, gap = newton(q)  # leaves the context at q
        else:
            plant.SetPositions(context, q)
            gap = float(np.max(np.abs(lk.gaps(context))))
        max_gap = max(max_gap, gap)
        J = lk.jacobian(context)
        Jd_inv_jc = np.linalg.solve(J[:, dep], J[:, ic])
        dq_dphi = np.zeros(nv)
        dq_dphi[ic], dq_dphi[dep] = 1.0, -Jd_inv_jc
        v = dq_dphi * w[i]
        plant.SetVelocities(context, v)
        vd = np.zeros(nv)
        vd[ic] = al[i]
        vd[dep] = -Jd_inv_jc * al[i] - np.linalg.solve(J[:, dep], lk.bias(context))
        # vdot = q' phi'' + q'' phi'^2: q'' for the next prediction, and q''' from
        # the change of q'' since the last sample (the prediction is then O(dphi^4)).
        previous = d2q_dphi2
        d2q_dphi2 = (vd - dq_dphi * al[i]) / w[i] ** 2 if abs(w[i]) > 1e-3 else None
        d3q_dphi3 = None
        if previous is not None and d2q_dphi2 is not None and phi[i] != phi[i - 1]:
            d3q_dphi3 = (d2q_dphi2 - previous) / (phi[i] - phi[i - 1])
        Q[i], V[i], VD[i], JC[i] = q, v, vd, J
    return LoopMotion(Q, V, VD, JC, max_gap, steps)


# ---------------------------------------------------------------------------
# Drake quantities per sample
@dataclasses.dataclass
class BodyMotion:
    """Motion of every moving body (:attr:`DynamicsModel.body_names`) at N samples,
    from Drake; mass independent."""

    R_WB: np.ndarray  # (N, nb, 3, 3) orientation of each body frame in W [-]
    w_WB_W: np.ndarray  # (N, nb, 3) angular velocity [rad/s]
    alpha_WB_W: np.ndarray  # (N, nb, 3) angular acceleration [rad/s^2]
    a_WBo_W: np.ndarray  # (N, nb, 3) acceleration of the body origin Bo [m/s^2]


@dataclasses.dataclass
class GeneralizedTerms:
    """Mass-dependent Drake terms at N samples for one mass model (one context)."""

    rhs: np.ndarray  # (N, 17) M vdot + C - tau_g [N m]
    kinetic_energy_J: np.ndarray  # (N,) [J]
    potential_energy_J: np.ndarray  # (N,) gravity potential, zero at the height of A [J]
    mass_kg: np.ndarray  # (nb,) body masses [kg]
    first_moment_B_kg_m: np.ndarray  # (nb, 3) m p_BoBcm_B [kg m]


def generalized_terms(model: DynamicsModel, context, loop: LoopMotion) -> GeneralizedTerms:
    """(ID1)'s right side and the energies on ``context`` (its mass model)."""
    return _drake_terms(model, context, loop, with_bodies=False)[1]


def _drake_terms(model: DynamicsModel, context, loop: LoopMotion, *, with_bodies: bool):
    """One pass over the samples (one state change each, so Drake's kinematics
    caches serve every query): (BodyMotion or None, GeneralizedTerms)."""
    from pydrake.multibody.tree import MultibodyForces

    plant = model.machine.plant
    n, nb = loop.q.shape[0], len(model.body_indices)
    no_forces = MultibodyForces(plant)
    rhs = np.zeros_like(loop.q)
    ke, pe = np.zeros(n), np.zeros(n)
    R = np.zeros((n, nb, 3, 3))
    w, al, a = np.zeros((n, nb, 3)), np.zeros((n, nb, 3)), np.zeros((n, nb, 3))
    poses_port = plant.get_body_poses_output_port()
    vel_port = plant.get_body_spatial_velocities_output_port()
    idx = [int(b) for b in model.body_indices]
    for i in range(n):
        plant.SetPositionsAndVelocities(context, np.concatenate([loop.q[i], loop.v[i]]))
        rhs[i] = (plant.CalcInverseDynamics(context, loop.vdot[i], no_forces)
                  - plant.CalcGravityGeneralizedForces(context))
        ke[i] = plant.CalcKineticEnergy(context)
        pe[i] = plant.CalcPotentialEnergy(context)
        if with_bodies:
            A = plant.CalcSpatialAccelerationsFromVdot(context, loop.vdot[i])
            X = poses_port.Eval(context)
            Vb = vel_port.Eval(context)
            for k, bi in enumerate(idx):
                R[i, k] = X[bi].rotation().matrix()
                w[i, k] = Vb[bi].rotational()
                al[i, k] = A[bi].rotational()
                a[i, k] = A[bi].translational()
    mass = np.zeros(nb)
    first = np.zeros((nb, 3))
    for k, bi in enumerate(model.body_indices):
        M_BBo_B = plant.get_body(bi).CalcSpatialInertiaInBodyFrame(context)
        mass[k] = M_BBo_B.get_mass()
        first[k] = mass[k] * np.asarray(M_BBo_B.get_com())
    bodies = BodyMotion(R, w, al, a) if with_bodies else None
    return bodies, GeneralizedTerms(rhs, ke, pe, mass, first)


# ---------------------------------------------------------------------------
# Inverse dynamics
@dataclasses.dataclass
class InverseDynamicsResult:
    """Constraint-consistent inverse dynamics at N samples, frame fixed (sign
    convention in the module docstring: force on the distal body from the
    proximal one)."""

    motion: CrankMotion
    """The prescribed crank motion."""
    crank_torque_Nm: np.ndarray
    """(N,) torque on the shaft from the frame [N m], counter-clockwise in x-z (about -y)."""
    lambda_W_N: np.ndarray
    """(N, 8, 2) loop multipliers (x, z) in W [N], cuts in the order of
    ``LoopKinematics.cuts`` (left C, G, I, K, right C, G, I, K); F_loop = -lambda."""
    joint_force_W_N: dict
    """joint name (:data:`JOINT_NAMES`) -> (N, 2) [Fx, Fz] in W [N]."""
    joint_force_L_N: dict
    """joint name -> (N, 2) [Fu, Fv] in the distal body's link frame [N]."""
    kinetic_energy_J: np.ndarray
    """(N,) Drake's CalcKineticEnergy [J]."""
    potential_energy_J: np.ndarray
    """(N,) Drake's CalcPotentialEnergy (gravity, zero at the height of A) [J]."""
    solve_residual_rel: float
    """max |[B Jc^T][u; lambda] - rhs| / max |rhs| over samples [-]."""
    max_loop_gap_m: float
    """largest loop-closure residual of the kinematics [m]."""
    ankle_torque_Nm: dict = dataclasses.field(default_factory=dict)
    """leg -> (N,) a sprung ankle's torque on the sole from the shank about the
    ankle axis (-y, + dorsiflexion) that holds it at its neutral angle: what the
    spring must give [N m]; {} on a rigid ankle."""

    @property
    def crank_power_W(self) -> np.ndarray:
        """(N,) u phi' [W]."""
        return self.crank_torque_Nm * self.motion.crank_speed_rad_s


def _solve_forces(model: DynamicsModel, loop: LoopMotion, bodies: BodyMotion,
                  terms: GeneralizedTerms, motion: CrankMotion) -> InverseDynamicsResult:
    """(ID1)-(ID3) for one mass model, batched over the samples (numpy only).

    This is where every joint force is computed, the hip and knee forces
    (``left_hip``, ``left_knee``, ``right_hip``, ``right_knee``) included: a tree
    joint's force is the subtree's m a_cm + m g minus the loop forces acting on it;
    a loop joint's is -lambda."""
    n = loop.q.shape[0]
    A = np.concatenate([np.broadcast_to(model.B, (n,) + model.B.shape),
                        np.transpose(loop.Jc, (0, 2, 1))], axis=2)  # (N, 17, 17)
    x = np.linalg.solve(A, terms.rhs[:, :, None])[:, :, 0]
    resid = np.einsum("nij,nj->ni", A, x) - terms.rhs
    nb_cols = model.B.shape[1]
    u, lam = x[:, 0], x[:, nb_cols:].reshape(n, -1, 2)
    ankle = {leg: x[:, 1 + i].copy() for i, leg in enumerate(model.ankle_legs)}
    # (ID3): m a_cm + m g e_z per body, from the first moments mc = m p_BoBcm.
    mc_W = np.einsum("nbij,bj->nbi", bodies.R_WB, terms.first_moment_B_kg_m)
    w, al = bodies.w_WB_W, bodies.alpha_WB_W
    ma = (terms.mass_kg[None, :, None] * bodies.a_WBo_W + np.cross(al, mc_W)
          + np.cross(w, np.cross(w, mc_W)))
    ma[..., 2] += terms.mass_kg[None, :] * _gravity_m_s2(model)
    lam3 = np.zeros((n, lam.shape[1], 3))
    lam3[..., 0], lam3[..., 2] = lam[..., 0], lam[..., 1]
    F_tree = (np.einsum("jb,nbi->nji", model.subtree_mask, ma)
              + np.einsum("jk,nki->nji", model.cut_sign, lam3))
    forces_W = {}
    for r, name in enumerate(model.tree_joint_names):
        forces_W[name] = F_tree[:, r, :]
    for k, (cut_name, *_rest) in enumerate(model.loop.cuts):
        forces_W[cut_name] = -lam3[:, k, :]
    joint_W, joint_L = {}, {}
    for name in model.joint_names:
        F_W = forces_W[name]
        R_WL = bodies.R_WB[:, model.distal_body[name]]
        F_L = np.einsum("nji,nj->ni", R_WL, F_W)  # R_LW F_W
        joint_W[name] = F_W[:, [0, 2]]
        joint_L[name] = F_L[:, [0, 2]]
    return InverseDynamicsResult(
        motion=motion, crank_torque_Nm=u, lambda_W_N=lam, joint_force_W_N=joint_W,
        joint_force_L_N=joint_L, kinetic_energy_J=terms.kinetic_energy_J.copy(),
        potential_energy_J=terms.potential_energy_J.copy(),
        solve_residual_rel=float(np.max(np.abs(resid)) / max(np.max(np.abs(terms.rhs)), 1e-300)),
        max_loop_gap_m=loop.max_gap_m, ankle_torque_Nm=ankle)


def _gravity_m_s2(model: DynamicsModel) -> float:
    g_W = np.asarray(model.machine.plant.gravity_field().gravity_vector())
    assert g_W[0] == 0.0 and g_W[1] == 0.0
    return float(-g_W[2])


def inverse_dynamics(model: DynamicsModel, context, motion: CrankMotion,
                     loop: LoopMotion | None = None) -> InverseDynamicsResult:
    """Crank torque, loop multipliers and every joint force for the mass model in
    ``context`` (:func:`mass_context`) along ``motion``: a direct solve.  Pass
    ``loop`` to reuse kinematics already solved for the same motion."""
    if loop is None:
        loop = solve_loop_motion(model, context, motion)
    bodies, terms = _drake_terms(model, context, loop, with_bodies=True)
    return _solve_forces(model, loop, bodies, terms, motion)


def combine_affine(exo: InverseDynamicsResult, exo_plus_1kg: InverseDynamicsResult,
                   patient_mass_kg: float) -> InverseDynamicsResult:
    """r(m) = r_exo + m (r_1kg - r_exo) for every output (module docstring)."""
    m = float(patient_mass_kg)

    def mix(a, b):
        return a + m * (b - a)

    return InverseDynamicsResult(
        motion=exo.motion,
        crank_torque_Nm=mix(exo.crank_torque_Nm, exo_plus_1kg.crank_torque_Nm),
        lambda_W_N=mix(exo.lambda_W_N, exo_plus_1kg.lambda_W_N),
        joint_force_W_N={k: mix(v, exo_plus_1kg.joint_force_W_N[k])
                         for k, v in exo.joint_force_W_N.items()},
        joint_force_L_N={k: mix(v, exo_plus_1kg.joint_force_L_N[k])
                         for k, v in exo.joint_force_L_N.items()},
        kinetic_energy_J=mix(exo.kinetic_energy_J, exo_plus_1kg.kinetic_energy_J),
        potential_energy_J=mix(exo.potential_energy_J, exo_plus_1kg.potential_energy_J),
        solve_residual_rel=max(exo.solve_residual_rel, exo_plus_1kg.solve_residual_rel),
        max_loop_gap_m=max(exo.max_loop_gap_m, exo_plus_1kg.max_loop_gap_m),
        ankle_torque_Nm={k: mix(v, exo_plus_1kg.ankle_torque_Nm[k])
                         for k, v in exo.ankle_torque_Nm.items()})


def mass_sweep(model: DynamicsModel, per_kg_segments: dict[str, MassProperties],
               motion: CrankMotion, patient_masses_kg) -> list[InverseDynamicsResult]:
    """Inverse dynamics for many patient masses at the cost of about two solves:
    the exoskeleton alone and with a 1 kg patient (``per_kg_segments``,
    :func:`exodrake.machine.anthropometry.human_segments_per_kg`), sharing the loop
    kinematics and the body motion, then :func:`combine_affine` per mass."""
    ctx_exo = mass_context(model, None)
    ctx_1kg = mass_context(model, per_kg_segments)
    loop = solve_loop_motion(model, ctx_exo, motion)
    bodies, terms_exo = _drake_terms(model, ctx_exo, loop, with_bodies=True)
    exo = _solve_forces(model, loop, bodies, terms_exo, motion)
    one = _solve_forces(model, loop, bodies, generalized_terms(model, ctx_1kg, loop), motion)
    return [combine_affine(exo, one, m) for m in np.atleast_1d(patient_masses_kg)]


def max_relative_difference(a: InverseDynamicsResult, b: InverseDynamicsResult) -> dict:
    """Largest |a - b| of the torque and of each joint force, each relative to the
    peak magnitude of that quantity in ``b`` [-]: {"crank_torque": ..., "joints": max
    over joints, "worst_joint": name}."""
    def rel(x, y):
        peak = float(np.max(np.abs(y)))
        return float(np.max(np.abs(x - y))) / peak if peak > 0 else float(np.max(np.abs(x)))

    torque = rel(a.crank_torque_Nm, b.crank_torque_Nm)
    per_joint = {k: rel(a.joint_force_W_N[k], b.joint_force_W_N[k]) for k in b.joint_force_W_N}
    worst = max(per_joint, key=per_joint.get)
    return {"crank_torque": torque, "joints": per_joint[worst], "worst_joint": worst}
