"""Every pin force of a walk recorded as it runs: :class:`JointLoadRecorder`
takes the planar Newton-Euler route of :mod:`exodrake.walking.pin_forces` a
chunk of steps at a time and keeps the peaks, 20 ms means, percentiles and
bearing sums, and at the rows both routes (Newton-Euler and Drake's reaction
port); :class:`RouteAgreement` holds the one against the other.

Stage 5 (simulation), read-out.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from exodrake.walking.joint_loads import (
    CHUNK_STEPS, JointLoadModel, body_accelerations_W, joint_forces, pitch_rad,
    relative_rates_rad_s, rotate_y)
from exodrake.walking.pin_forces import NewtonEulerModel, newton_euler_step_loads


# ---------------------------------------------------------------------------
# Recording during a run
@dataclasses.dataclass
class JointLoads:
    """What a run recorded about its pin forces."""

    step_time_s: np.ndarray  # (n,) every time step [s]
    magnitude_N: np.ndarray  # (n, 25) in-plane |F| every step [N] (Newton-Euler)
    #: The shaft's actuation about its joint axis every step, as Drake logs it (the
    #: rows' ``crank_torque_Nm``) [N m], and per leg the floor's normal (+z) force
    #: on the sole every step, from the generalized contact forces [N].
    step_crank_torque_Nm: np.ndarray
    step_contact_normal_N: dict
    step_crank_speed_rad_s: np.ndarray | None  # the shaft joint's speed every step [rad/s]
    #: Per leg, a sprung ankle's torque on the sole from the shank about the
    #: ankle's axis every step (Newton-Euler of the sole) [N m]; {} on a rigid ankle.
    step_ankle_torque_Nm: dict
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
    #: Per term, (n,) what each step's update did to the energy balance besides
    #: the forces' work [J] (the ``step_energy_terms`` of
    #: :class:`JointLoadRecorder`; {} without them).
    step_energy_terms_J: dict = None


#: Largest difference at the rows between the Newton-Euler pin forces and Drake's
#: reaction port, relative to the joint's peak; and between the Newton-Euler
#: shaft torque and the net actuation, relative to the largest actuation [-].
#: Measured: 1.1e-4 and about 1e-3 (SAP's residual); 10x that allowed.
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

    The rows of the result get these forces too.  Where Drake's reaction port
    was read at a row (:meth:`row_port`), its route (the tree joints from the
    port, the cut forces from JL2) is kept beside them for the momentum check,
    and the two routes are compared there (:class:`RouteAgreement`)."""

    def __init__(self, model: JointLoadModel, ne: NewtonEulerModel, time_step_s: float,
                 revolution_period_s: float, initial_q: np.ndarray, initial_v: np.ndarray,
                 chunk_steps: int = CHUNK_STEPS, crank_velocity_index: int | None = None,
                 step_energy_terms=None):
        """``initial_q``, ``initial_v``: the state before the first step;
        ``crank_velocity_index``: the shaft joint's index in v (its speed is kept
        every step for the shaft power; None: not kept); ``step_energy_terms``:
        (states [q; v] before the steps, after them, the closures' forces
        (n, n_cut, 3) [N], dt [s]) -> {term: (n,) [J]}, evaluated a chunk at a
        time (None: not kept; the walk's is
        :meth:`exodrake.walking.row_kinematics.RowKinematics.step_energy_terms_J`)."""
        self.m, self.ne = model, ne
        self.crank_v = crank_velocity_index
        self.dt, self.period = float(time_step_s), float(revolution_period_s)
        nq, nv = model.q0.size, model.G.shape[1]
        self.nq = nq
        self.size = int(chunk_steps)
        self.n = 0  # steps buffered
        self._q_before = np.array(initial_q, dtype=float)  # before the chunk's first step
        self.initial_q = self._q_before.copy()  # before the run's first step
        self._v_before = np.array(initial_v, dtype=float)
        self.x = np.zeros((self.size, nq + nv))  # [q; v] after each step
        self.tau_c = np.zeros((self.size, nv))
        self.u = np.zeros(self.size)
        self.t = np.zeros(self.size)
        self.total = 0  # steps pushed so far
        self.rows = []  # (global step index, port tree forces (n_tree, 3) in Jc, or None)
        self._times, self._mags, self._rows_W, self._rows_L, self._rows_A = [], [], [], [], []
        # Every step's actuation, crank speed and the soles' normal forces.
        self._step_u, self._step_speed, self._step_normal = [], [], {}
        self._step_ankle = {}  # leg -> a sprung ankle's torque every step, chunk by chunk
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
        self.step_energy_terms, self._energy_terms = step_energy_terms, {}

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
        F_W, tau, soles, ankles = newton_euler_step_loads(m, self.ne, q0, v0, vdot,
                                                          self.tau_c[:n])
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
        if self.step_energy_terms is not None:
            terms = self.step_energy_terms(np.hstack([q0, v0]), self.x[:n],
                                           F_W[:, self.ne.cut_joints], self.dt)
            for name, values in terms.items():
                self._energy_terms.setdefault(name, []).append(values)
        # Kept in double precision: the figures reported from them are reproduced
        # from walk_steps.csv.gz to 1e-9.
        self._mags.append(mag)
        self._step_u.append(self.u[:n].copy())
        if self.crank_v is not None:
            self._step_speed.append(v[:, self.crank_v].copy())
        for leg, (_, _, Fz) in soles.items():
            self._step_normal.setdefault(leg, []).append(Fz)
        for leg, tau_ankle in ankles.items():
            self._step_ankle.setdefault(leg, []).append(tau_ankle)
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
            step_crank_torque_Nm=cat(self._step_u, (0,)),
            step_crank_speed_rad_s=cat(self._step_speed, (0,)) if self.crank_v is not None
            else None,
            step_contact_normal_N={leg: cat(parts, (0,))
                                   for leg, parts in self._step_normal.items()},
            step_ankle_torque_Nm={leg: cat(parts, (0,))
                                  for leg, parts in self._step_ankle.items()},
            row_F_W=cat(self._rows_W, (0, nj, 3)), row_F_link=cat(self._rows_L, (0, nj, 3)),
            row_A_W=cat(self._rows_A, (0, len(self.m.body_names), 6)),
            peak=peak, cube_rotation_sum=np.array(self.cube).reshape(-1, nj),
            rotation_sum_rad=np.array(self.rot).reshape(-1, nj),
            revolution_period_s=self.period, agreement=agreement,
            port_rows=np.array(self._port_rows, dtype=int), port_row_F_W=port_W,
            step_energy_terms_J={name: cat(parts, (0,))
                                 for name, parts in self._energy_terms.items()})
