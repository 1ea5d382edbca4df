"""What a walk records while it runs: every time step's state and vector
read-outs (Drake's logs) and, at the rows of the result, the contact surfaces,
the loop gap and, at every ``PORT_ROWS``-th row, Drake's reaction port.

Stage 5 (simulation), read-out; the physics and the sign conventions are
:mod:`exodrake.walking.simulation`'s.  The split follows the cost of each read-out
(the per-step Python monitor took about a quarter of the wall time,
its target is at most 10 %):

* **Drake's logging (C++, no Python per step).**  The plant's state, its net
  actuation and the machine's generalized contact forces are vector ports:
  ``VectorLogSink``s with per-step publishing (:func:`add_walk_logs`) keep
  them at every step.  The simulator runs from row to row on its own; at each
  row :meth:`WalkRecorder.drain` takes the steps since the last one from the
  logs (and clears them).  Every step's pin forces then come from those
  vectors by Newton-Euler (:mod:`exodrake.walking.pin_forces`, a chunk of steps at
  a time); the shaft and contact work integrals are cumulative sums over the
  same steps (:func:`cumulative_work_J`).
* **At the rows (every ``sample_period_s``), live.**  The state, the loop gap
  (plain floats, :class:`exodrake.walking.pin_forces.LoopGaps`), the contact
  surfaces (they exist only during their step) and, every ``PORT_ROWS``-th
  row, Drake's reaction port: the independent route the Newton-Euler forces
  are compared with (:class:`exodrake.walking.pin_force_recorder.RouteAgreement`) and the
  forces the momentum check balances.
* **From the rows' states (numpy, vectorised).**  Points of the soles, their
  velocities and accelerations, energies and slip speeds
  (:class:`~exodrake.walking.row_kinematics.RowKinematics`), equal to Drake's
  queries to rounding.

:attr:`WalkRecorder.seconds` is the wall time spent in all of this (``exodrake
bench walk`` reports it as ``recorder_share``).

The result (:class:`WalkResult`'s documented fields), the probe and the
recorder are read together: what a walk keeps, and where each piece comes from.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from exodrake.machine.geometry import y_rotation
from exodrake.walking.joint_loads import (MomentumBalance, build_joint_load_model,
                                  momentum_balance)
from exodrake.walking.pin_force_recorder import JointLoadRecorder, JointLoads
from exodrake.walking.pin_forces import LoopGaps, build_newton_euler_model
from exodrake.machine.mass_properties import (SOLE_LENGTH_M, SOLE_THICKNESS_M, SOLE_WIDTH_M,
                                      link_local_points, sole_mount)
from exodrake.model.loop_kinematics import loop_cut_points
from exodrake.machine.topology import ANKLE_JOINT, has_sole_body
from exodrake.walking.row_kinematics import RowKinematics


class Probe:
    """Kinematic and force read-outs of a walker's plant context (no state)."""

    def __init__(self, walker):
        plant, machine = walker.plant, walker.machine
        self.plant = plant
        self.walker = walker
        local = link_local_points(walker.geometry)
        uv = local["shank_LKM"]["M"]
        self.p_L9M = np.array([uv[0], 0.0, uv[1]])
        # The body that carries the sole (the shank, or a sprung ankle's sole), and
        # the sole frame S in it: every sole point is read on that body.
        carrier, self.p_BSo, self.sole_pitch = sole_mount(walker.geometry)
        self.sole_carrier = carrier
        self.shank = {leg: machine.body(f"{leg}_shank_LKM") for leg in machine.legs}
        self.sole_body = {leg: machine.body(f"{leg}_{carrier}") for leg in machine.legs}
        self.thigh = {leg: machine.body(f"{leg}_thigh_FGL") for leg in machine.legs}
        self.hip = {leg: machine.joint(f"{leg}_hip") for leg in machine.legs}
        self.knee = {leg: machine.joint(f"{leg}_knee") for leg in machine.legs}
        self.crank = machine.joint("shaft_A")
        self.frame_x = plant.GetJointByName("frame_x")
        self.frame_z = plant.GetJointByName("frame_z")
        self.actuator_index = int(
            plant.GetJointActuatorByName("shaft_A", machine.model_instance).input_start())
        self.cuts = loop_cut_points(machine, walker.geometry)
        R = y_rotation(self.sole_pitch)
        hx, hy, hz = SOLE_LENGTH_M / 2, SOLE_WIDTH_M / 2, SOLE_THICKNESS_M / 2
        self.sole_corners_B = np.array([self.p_BSo + R @ np.array([sx * hx, sy * hy, -hz])
                                        for sx in (-1, 1) for sy in (-1, 1)])
        self.geometry_body = {gid: leg for leg, gid in walker.sole_geometry_ids.items()}

    def pose(self, ctx, body):
        return self.plant.EvalBodyPoseInWorld(ctx, body)

    def sole_lowest_z_m(self, ctx, leg) -> float:
        X = self.pose(ctx, self.sole_body[leg])
        return float(np.min((X.rotation().matrix() @ self.sole_corners_B.T)[2]
                            + X.translation()[2]))

    def shank_motion(self, ctx, leg) -> tuple:
        """(X_WL9, V_WL9): the pose and spatial velocity of the leg's shank L9 in W."""
        body = self.shank[leg]
        return self.pose(ctx, body), self.plant.EvalBodySpatialVelocityInWorld(ctx, body)

    def sole_motion(self, ctx, leg) -> tuple:
        """(X_WB, V_WB) of the body B carrying the leg's sole (the shank, or a sprung
        ankle's sole), whose points are at :attr:`p_BSo` and :attr:`sole_corners_B`."""
        body = self.sole_body[leg]
        return self.pose(ctx, body), self.plant.EvalBodySpatialVelocityInWorld(ctx, body)

    @staticmethod
    def point_motion_W(motion, p_L9P) -> tuple:
        """Position [m] and velocity [m/s] in W of the shank point P (p_L9P in the
        shank frame [m]), from :meth:`shank_motion`."""
        X, V = motion
        p_L9P_W = X.rotation().matrix() @ p_L9P
        return p_L9P_W + X.translation(), V.Shift(p_L9P_W).translational()

    def point_velocity_W(self, ctx, leg, p_L9P) -> np.ndarray:
        return self.point_motion_W(self.shank_motion(ctx, leg), p_L9P)[1]

    def contact(self, ctx) -> tuple[dict, np.ndarray]:
        """Per leg: force on the sole from the floor (ground, and any hazard's boxes)
        in W [N], contact area [m^2], peak pressure [Pa], centroid [m]; and the part
        of the soles' force that comes from a hazard's obstacle box, in W [N]."""
        results = self.plant.get_contact_results_output_port().Eval(ctx)
        out = {leg: (np.zeros(3), 0.0, 0.0, None) for leg in self.walker.machine.legs}
        from_obstacle = np.zeros(3)
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            F = np.array(info.F_Ac_W().translational())  # on the body of id_M
            if surface.id_M() in self.geometry_body:
                leg, other = self.geometry_body[surface.id_M()], surface.id_N()
            else:
                leg, other = self.geometry_body[surface.id_N()], surface.id_M()
                F = -F
            if other == self.walker.obstacle_geometry_id:
                from_obstacle = from_obstacle + F
            field = surface.poly_e_MN() if not surface.is_triangle() else surface.tri_e_MN()
            mesh = surface.poly_mesh_W() if not surface.is_triangle() else surface.tri_mesh_W()
            p_max = max(map(field.EvaluateAtVertex, range(mesh.num_vertices())))
            f0, a0, p0, _ = out[leg]
            out[leg] = (f0 + F, a0 + surface.total_area(), max(p0, p_max), surface.centroid())
        return out, from_obstacle


def gravity_potential_energy_J(plant, ctx) -> float:
    """M g z_cm of everything that moves, z = 0 at the ground [J].  (Drake's
    CalcPotentialEnergy would add the bushings' elastic energy, but
    LinearBushingRollPitchYaw does not implement it; with ball closures the two
    agree.)"""
    from exodrake.walking.config import GRAVITY_M_S2

    return float(plant.CalcTotalMass(ctx) * GRAVITY_M_S2
                 * plant.CalcCenterOfMassPositionInWorld(ctx)[2])


def add_walk_logs(builder, plant, model_instance) -> dict:
    """Per-step ``VectorLogSink``s of the vector ports the recorder reads:
    ``"state"`` (the plant's [q; v]), ``"actuation"`` (the plant's net actuation
    [N m]) and ``"contact"`` (the machine's generalized contact forces [N, N m])."""
    from pydrake.systems.primitives import LogVectorOutput

    return {"state": LogVectorOutput(plant.get_state_output_port(), builder),
            "actuation": LogVectorOutput(plant.get_net_actuation_output_port(), builder),
            "contact": LogVectorOutput(
                plant.get_generalized_contact_forces_output_port(model_instance), builder)}


def cumulative_work_J(force: np.ndarray, velocity: np.ndarray, dt: float) -> np.ndarray:
    """Running sum of force . velocity dt over the steps [J]: ``force`` (n,) or
    (n, k), ``velocity`` the same shape, both after each step (consistent with the
    plant's q+ = q + dt v+ update).  Summed in step order, as a running total."""
    if force.ndim == 1:
        power = force * velocity
    else:
        power = np.array([float(f @ v) for f, v in zip(force, velocity)])
    return np.cumsum(power * dt)


@dataclasses.dataclass
class WalkResult:
    """A walk, sampled every ``sample_period_s`` (arrays of shape (N,) unless said),
    plus whole-run figures accumulated at every time step.  W: x forward, z up."""

    time_s: np.ndarray  # [s]
    frame_x_m: np.ndarray  # frame (pivot A) position in W [m]
    frame_z_m: np.ndarray  # [m]
    frame_vx_m_s: np.ndarray  # [m/s]
    #: Per leg ("left"/"right") and point ("M" the foot point, "sole" the sole
    #: plate's centre of mass): (N, 3) position [m], velocity [m/s] and
    #: acceleration [m/s^2] in W, keys like ("left", "M").
    p_WP_W: dict
    v_WP_W: dict
    a_WP_W: dict
    crank_angle_rad: np.ndarray  # [rad]
    crank_speed_rad_s: np.ndarray  # [rad/s]
    crank_torque_Nm: np.ndarray  # delivered by the speed controller [N m]
    #: Per joint name (the 25 of exodrake.dynamics.inverse_dynamics.JOINT_NAMES: "shaft_A",
    #: "left_B", ..., "left_hip", "left_knee", ...): (N, 3) force on the distal
    #: link from the proximal, in W and in the distal link's frame [N].
    reaction_F_W: dict
    reaction_F_link: dict
    #: Per leg: (N, 3) contact force on the sole from the ground in W [N]; contact
    #: area [m^2]; peak pressure [Pa]; slip speed of the sole at the contact
    #: centroid (horizontal, 0 when not in contact) [m/s].
    contact_F_W: dict
    contact_area_m2: dict
    contact_peak_pressure_Pa: dict
    slip_speed_m_s: dict
    #: (N, 3) the part of the soles' contact force that comes from a hazard's
    #: obstacle box (zeros without one), on the soles, in W [N].
    obstacle_contact_F_W: np.ndarray
    loop_gap_m: np.ndarray  # largest closure gap [m]
    kinetic_energy_J: np.ndarray  # [J]
    potential_energy_J: np.ndarray  # gravity only, z = 0 at the ground [J]
    initial_kinetic_energy_J: float  # at t = 0 [J]
    initial_potential_energy_J: float  # at t = 0 [J]
    shaft_work_J: np.ndarray  # cumulative work of the crank torque [J]
    contact_work_J: np.ndarray  # cumulative work of the contact forces (<= 0) [J]
    harness_work_J: np.ndarray  # cumulative work of the harness force [J]
    #: Every time step: largest in-plane force magnitude per joint [N] and its
    #: time [s].
    peak_reaction_N: dict
    peak_reaction_time_s: dict
    #: Every pin's force at every time step, processed (exodrake.walking.joint_loads), and
    #: the momentum balance of the recorded forces on every body.
    joint_loads: JointLoads
    momentum_balance: MomentumBalance
    #: What the momentum check used, at the rows where Drake's port was read
    #: ("rows", indices into the rows): "F_W" (K, 25, 3) the port's pin forces
    #: [N], "A" (K, 17, 6) every body's spatial acceleration [alpha; a_Bo] in W,
    #: "q" (K, nq), "v" (K, nv): the state at the start of each row's step,
    #: where the discrete plant evaluates its accelerations and reaction forces.
    momentum_balance_inputs: dict
    #: Configurations for the animation: times [s] and plant positions (M, nq).
    animation_time_s: np.ndarray
    animation_q: np.ndarray
    #: Constants of the run.
    harness_force_N: float
    weight_carried_N: float
    total_mass_kg: float
    upper_body_mass_kg: float
    time_step_s: float
    steps_taken: int
    wall_time_s: float  # wall-clock of the time stepping only (not deterministic) [s]
    #: Wall-clock spent in the recorder's callbacks and its assembly of this
    #: result, within ``wall_time_s`` (not deterministic) [s].
    recorder_wall_time_s: float = 0.0
    #: Wall-clock of the whole run: the time stepping, the last row and the
    #: assembly of this result (not deterministic) [s].
    run_wall_time_s: float = math.nan
    #: recorder_wall_time_s by kind: "step", "row", "assembly" [s].
    recorder_wall_time_by_kind_s: dict = dataclasses.field(default_factory=dict)
    #: Per leg, the sole frame S's pitch in W at the rows, counter-clockwise in x-z
    #: (about -y), zero where S is level [rad].
    sole_pitch_rad: dict = dataclasses.field(default_factory=dict)
    #: Per leg, a sprung ankle's angle [rad] and rate [rad/s] at the rows (the
    #: state after the row's step) and at the start of the row's step, and its
    #: torque on the sole about the ankle's axis in the row's step (Newton-Euler
    #: of the sole, :func:`exodrake.walking.pin_forces.newton_euler_step_loads`)
    #: [N m]; {} on a rigid ankle.
    ankle_angle_rad: dict = dataclasses.field(default_factory=dict)
    ankle_rate_rad_s: dict = dataclasses.field(default_factory=dict)
    ankle_angle_step_start_rad: dict = dataclasses.field(default_factory=dict)
    ankle_torque_Nm: dict = dataclasses.field(default_factory=dict)
    #: Per leg, a sprung ankle's angle before the first step [rad] and its rate
    #: after every step [rad/s] (the damper's work).
    ankle_initial_angle_rad: dict = dataclasses.field(default_factory=dict)
    ankle_step_rate_rad_s: dict = dataclasses.field(default_factory=dict)
    ankle: object = None  # the geometry's exodrake.machine.geometry.Ankle
    #: Per leg, the rows where Drake's reaction port was read and a sprung ankle's
    #: torque on the sole about its axis there, from the port [N m].
    ankle_port_rows: dict = dataclasses.field(default_factory=dict)
    ankle_port_torque_Nm: dict = dataclasses.field(default_factory=dict)
    #: The time stepping's shares of the energy budget's residual, cumulative
    #: over the steps, at the rows [J]: "dissipation" (1/2 dv^T M dv), "gravity",
    #: "loop_constraints"
    #: (:meth:`exodrake.walking.row_kinematics.RowKinematics.step_energy_terms_J`).
    step_energy_terms_J: dict = dataclasses.field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        return float(self.time_s[-1] / self.wall_time_s) if self.wall_time_s > 0 else math.inf

    @property
    def recorder_share(self) -> float:
        """The recorder's share of the run's wall time (callbacks and assembly over
        the whole run, :attr:`run_wall_time_s`) [-]."""
        return self.recorder_wall_time_s / self.run_wall_time_s \
            if self.run_wall_time_s > 0 else math.nan


#: Drake's reaction port is read at every PORT_ROWS-th row of the result (the
#: first, then every 20 ms at the default 5 ms rows): the independent route the
#: per-step Newton-Euler forces are compared with, and the forces the momentum
#: check balances (:class:`exodrake.walking.pin_force_recorder.RouteAgreement`).
PORT_ROWS = 4


class WalkRecorder:
    """Collects a walk's read-outs: :meth:`advance` after every stretch of time
    steps the simulator took (from Drake's logs), :meth:`row` at the result's
    rows (from the live context); :meth:`result` assembles the
    :class:`WalkResult`."""

    def __init__(self, walker, root_context, logs: dict, revolution_period_s: float):
        plant = walker.plant
        self.walker, self.plant, self.logs, self.root = walker, plant, logs, root_context
        self.ctx = ctx = plant.GetMyMutableContextFromRoot(root_context)
        self.probe = probe = Probe(walker)
        self.dt = walker.config.time_step_s
        self.nq = plant.num_positions()
        self.frame_z_index = probe.frame_z.position_start()
        self.reaction_port = plant.get_reaction_forces_output_port()
        self.loads_model = build_joint_load_model(plant, walker.machine, ctx)
        ne = build_newton_euler_model(plant, walker.machine, ctx, self.loads_model, probe.cuts)
        self.kinematics = RowKinematics(walker, ctx, self.loads_model, ne, probe)
        self.loads = JointLoadRecorder(self.loads_model, ne, self.dt, revolution_period_s,
                                       plant.GetPositions(ctx), plant.GetVelocities(ctx),
                                       crank_velocity_index=probe.crank.velocity_start(),
                                       step_energy_terms=self.kinematics.step_energy_terms_J)
        self.tree_port = list(self.loads_model.tree_port_index)
        self.ankle_port = {leg: int(walker.machine.joint(f"{leg}_{ANKLE_JOINT[0]}").index())
                           for leg in walker.machine.legs} \
            if has_sole_body(walker.machine.ankle_kind) else {}
        self._ankle_port = {leg: [] for leg in self.ankle_port}  # (row, torque [N m])
        self.loop_gaps = LoopGaps(self.loads_model, ne)
        self.widest_gap_cut = ""  # the closure of the last row's largest gap
        self.z0_m = probe.frame_z.get_translation(ctx)
        self.ke0_J = plant.CalcKineticEnergy(ctx)
        self.pe0_J = gravity_potential_energy_J(plant, ctx)
        #: Wall time in the recorder [s], by kind: the stretches of steps, the rows
        #: (and animation frames), the assembly of the result.
        self._seconds_by = {"step": 0.0, "row": 0.0, "assembly": 0.0}
        self.steps = 0  # time steps recorded (pushed) so far
        self._drained_to_s = 0.0  # the logs' samples up to this time are read
        self._log_objects = None
        self._u, self._tau_c = [], []  # every step's actuation and contact forces
        self._row_step = []  # step index (0-based, of the pushes) of every row
        self._rows = {k: [] for k in ("t", "x", "gap", "obstacle")}
        self._contact = {k: {leg: [] for leg in walker.machine.legs}
                         for k in ("F", "area", "p_max", "centroid")}
        self._anim_t, self._anim_q = [], []

    def drain(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The time steps taken since the last call, from Drake's per-step logs
        (which it then clears): times (k,) [s], states [q; v] after each (k, nx),
        generalized contact forces (k, nv) [N, N m] and the shaft's actuation
        (k,) [N m].  Nothing is recorded yet (:meth:`push`)."""
        t0 = time.perf_counter()
        if self._log_objects is None:  # the logs live in the context: found once
            self._log_objects = [self.logs[key].FindMutableLog(self.root)
                                 for key in ("state", "contact", "actuation")]
        logs = self._log_objects
        times = logs[0].sample_times()
        # Not the t = 0 sample (the first call) nor one already read.
        first = int(np.searchsorted(times, self._drained_to_s + 0.5 * self.dt))
        t = np.array(times[first:])  # copies: data() is a view of the log's buffer
        x, tau_c, u = (np.array(log.data()[:, first:].T) for log in logs)
        for log in logs:
            log.Clear()
        if t.size:
            self._drained_to_s = float(t[-1])
        self._seconds_by["step"] += time.perf_counter() - t0
        return t, x, tau_c, u[:, self.probe.actuator_index]

    def push(self, t: np.ndarray, x: np.ndarray, tau_c: np.ndarray, u: np.ndarray,
             frame_every_steps: int) -> None:
        """Record the steps (what :meth:`drain` returned, or its first part, up to
        a failure); every ``frame_every_steps``-th step's positions are kept for
        the animation."""
        t0 = time.perf_counter()
        self.loads.push(t, x, tau_c, u)
        self._u.append(u)
        self._tau_c.append(tau_c)
        k = np.arange(self.steps + 1, self.steps + 1 + t.size)
        for i in np.flatnonzero(k % frame_every_steps == 0):
            self._anim_t.append(float(t[i]))
            self._anim_q.append(x[i, :self.nq].copy())
        self.steps += t.size
        self._seconds_by["step"] += time.perf_counter() - t0

    def frame(self, t: float) -> None:
        """Keep the configuration now for the animation."""
        t0 = time.perf_counter()
        self._anim_t.append(t)
        self._anim_q.append(self.plant.GetPositions(self.ctx))
        self._spent("row", t0)

    def row(self, t: float) -> float:
        """A row of the result at the step recorded last (the live context is at
        it): its state, loop gap and contact surfaces, and every
        :data:`PORT_ROWS`-th row Drake's reaction port.  The kinematic read-outs
        (points, energies, slip) follow from the rows' states
        (:class:`RowKinematics`).  Returns the largest loop gap [m] for the
        checks."""
        t0 = time.perf_counter()
        ctx, plant, rows = self.ctx, self.plant, self._rows
        rows["t"].append(t)
        x = plant.GetPositionsAndVelocities(ctx)
        rows["x"].append(x)
        gaps = self.loop_gaps(x[:self.nq])
        widest = max(range(len(gaps)), key=gaps.__getitem__)
        gap, self.widest_gap_cut = gaps[widest], self.loop_gaps.names[widest]
        rows["gap"].append(gap)
        if len(rows["t"]) % PORT_ROWS == 1 or PORT_ROWS == 1:
            reactions = self.reaction_port.Eval(ctx)
            self.loads.row_port([reactions[i].translational() for i in self.tree_port])
            # A sprung ankle's torque on the sole about its axis -y (Jc is the sole's
            # frame, y along W's): spring, damper and stop, as the port has them.
            for leg, i in self.ankle_port.items():
                self._ankle_port[leg].append((len(rows["t"]) - 1,
                                              -float(reactions[i].rotational()[1])))
        else:
            self.loads.row_port(None)
        self._row_step.append(self.steps - 1)
        contact, from_obstacle = self.probe.contact(ctx)
        rows["obstacle"].append(from_obstacle)
        c = self._contact
        for leg, (F, area, p_max, centroid) in contact.items():
            c["F"][leg].append(F)
            c["area"][leg].append(area)
            c["p_max"][leg].append(p_max)
            c["centroid"][leg].append(centroid)
        self._spent("row", t0)
        return gap

    def slip_speeds_m_s(self, first_row: int = 0, end_row: int | None = None) -> dict:
        """Per leg: the sole's slip speed at its contact centroid (horizontal, 0
        when not in contact) [m/s] at the rows first_row..end_row."""
        t0 = time.perf_counter()
        end = self.rows if end_row is None else end_row
        X = np.array(self._rows["x"][first_row:end], dtype=float).reshape(end - first_row, -1)
        out = {}
        for leg, centroids in self._contact["centroid"].items():
            mine = centroids[first_row:end]
            speed = np.zeros(len(mine))
            at = [i for i, c in enumerate(mine) if c is not None]
            if at:
                speed[at] = self.kinematics.slip_speeds_m_s(
                    self.kinematics.tree(X[at]), leg, np.array([mine[i] for i in at],
                                                               dtype=float))
            out[leg] = speed
        self._spent("row", t0)
        return out

    def _spent(self, kind: str, t0: float) -> None:
        self._seconds_by[kind] += time.perf_counter() - t0

    @property
    def seconds_by(self) -> dict:
        """Wall time in the callbacks [s], by kind: every step, the rows (and
        animation frames), the assembly of the result."""
        return dict(self._seconds_by)

    @property
    def seconds(self) -> float:
        """Wall time in the callbacks and the assembly so far [s]."""
        return sum(self.seconds_by.values())

    @property
    def rows(self) -> int:
        return len(self._rows["t"])

    def _momentum_balance(self, recorded: JointLoads, n: int, contact: dict,
                          peak_force_N: float) -> tuple[MomentumBalance, dict]:
        """The momentum check at the rows where Drake's port was read, and its
        inputs.  It evaluates at the state at the start of each row's step, as
        Drake's discrete ports do."""
        q0, v0 = (a[:n] for a in self.loads.row_start_states())
        at = recorded.port_rows[recorded.port_rows < n]
        inputs = {"rows": at, "A": recorded.row_A_W[:n][at], "q": q0[at], "v": v0[at],
                  "F_W": recorded.port_row_F_W[:at.size]}
        t = np.array(self._rows["t"], dtype=float)
        balance = momentum_balance(self.loads_model, t[at], inputs["F_W"],
                                   {leg: f[at] for leg, f in contact.items()},
                                   inputs["A"], inputs["q"], inputs["v"], peak_force_N)
        return balance, inputs

    def _work_integrals(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Over every step, in step order (Drake's logs): the shaft's actuation
        [N m], and the cumulative shaft and contact work [J]."""
        u_steps = np.concatenate(self._u) if self._u else np.zeros(0)
        tau_steps = np.concatenate(self._tau_c) if self._tau_c else \
            np.zeros((0, self.plant.num_velocities()))
        V_steps = self.loads.step_velocities()
        w_shaft = cumulative_work_J(u_steps, V_steps[:, self.probe.crank.velocity_start()],
                                    self.dt)
        w_contact = cumulative_work_J(np.ascontiguousarray(tau_steps), V_steps, self.dt)
        return u_steps, w_shaft, w_contact

    def _sole_and_ankle(self, out: WalkResult, tree: dict, q: np.ndarray, v: np.ndarray,
                        steps: np.ndarray, recorded) -> None:
        """The sole's pitch at the rows and a sprung ankle's angle, rate and
        torque (:class:`WalkResult`'s fields), into ``out``."""
        walker, probe, n = self.walker, self.probe, q.shape[0]
        out.ankle = walker.geometry.ankle
        out.sole_pitch_rad = {
            leg: -(tree["theta"][self.kinematics.sole[leg]] + probe.sole_pitch)
            for leg in walker.machine.legs}
        if has_sole_body(walker.machine.ankle_kind):
            q_start, _ = self.loads.row_start_states()
            v_steps = self.loads.step_velocities()
            for leg in walker.machine.legs:
                joint = walker.machine.joint(f"{leg}_{ANKLE_JOINT[0]}")
                iq, iv = joint.position_start(), joint.velocity_start()
                out.ankle_angle_rad[leg] = q[:, iq].copy()
                out.ankle_rate_rad_s[leg] = v[:, iv].copy()
                out.ankle_angle_step_start_rad[leg] = q_start[:n, iq].copy()
                out.ankle_torque_Nm[leg] = recorded.step_ankle_torque_Nm[leg][steps].copy()
                out.ankle_initial_angle_rad[leg] = float(self.loads.initial_q[iq])
                out.ankle_step_rate_rad_s[leg] = v_steps[:, iv].copy()
                rows_torques = [(r, tau) for r, tau in self._ankle_port[leg] if r < n]
                out.ankle_port_rows[leg] = np.array([r for r, _ in rows_torques], dtype=int)
                out.ankle_port_torque_Nm[leg] = np.array([tau for _, tau in rows_torques])

    def result(self, wall_time_s: float, steps_taken: int, upper_body_mass_kg: float
               ) -> WalkResult:
        """The :class:`WalkResult` of what was recorded (its assembly is counted in
        :attr:`seconds`)."""
        t0 = time.perf_counter()
        walker, probe, rows = self.walker, self.probe, self._rows

        def arr(x):
            return np.array(x, dtype=float)

        n = len(rows["t"])
        nq = self.nq
        X = arr(rows["x"]).reshape(n, -1)
        q, v = X[:, :nq], X[:, nq:]
        model = self.loads_model
        recorded = self.loads.finish()
        F_W = recorded.row_F_W[:n]
        reaction_W = {name: F_W[:, j] for j, name in enumerate(model.joint_names)}
        reaction_L = {name: recorded.row_F_link[:n, j]
                      for j, name in enumerate(model.joint_names)}
        contact = {k: arr(v_)[:n].reshape(n, 3) for k, v_ in self._contact["F"].items()}
        peak_force = max((p["F_N"] for p in recorded.peak.values()), default=0.0)
        A_rows = recorded.row_A_W[:n]
        balance, inputs = self._momentum_balance(recorded, n, contact, peak_force)
        # The rows' kinematics from their states; the points' accelerations from
        # the body's (JL3): a_WP = a_WBo + alpha x p + w x (w x p), p = R_WB p_BP.
        tree = self.kinematics.tree(X)
        points = self.kinematics.points(q, v, tree)
        ke, pe = self.kinematics.energies_J(q, v, tree)
        accel = {}
        for (leg, p), (_, _, r, w) in points.items():
            A = A_rows[:, self.kinematics.point_body[p][leg]]
            accel[(leg, p)] = A[:, 3:] + np.cross(A[:, :3], r) + np.cross(w, np.cross(w, r))
        slip = self.slip_speeds_m_s(0, n)
        steps = np.array(self._row_step, dtype=int)
        u_steps, w_shaft, w_contact = self._work_integrals()
        torque = u_steps[steps]
        z = q[:, probe.frame_z.position_start()]
        out = WalkResult(
            time_s=arr(rows["t"]), frame_x_m=q[:, probe.frame_x.position_start()].copy(),
            frame_z_m=z.copy(), frame_vx_m_s=v[:, probe.frame_x.velocity_start()].copy(),
            p_WP_W={k: p[0] for k, p in points.items()},
            v_WP_W={k: p[1] for k, p in points.items()},
            a_WP_W=accel,
            crank_angle_rad=q[:, probe.crank.position_start()].copy(),
            crank_speed_rad_s=v[:, probe.crank.velocity_start()].copy(),
            crank_torque_Nm=arr(torque),
            reaction_F_W=reaction_W, reaction_F_link=reaction_L,
            contact_F_W=contact,
            obstacle_contact_F_W=arr(rows["obstacle"])[:n].reshape(n, 3),
            contact_area_m2={k: arr(a)[:n] for k, a in self._contact["area"].items()},
            contact_peak_pressure_Pa={k: arr(p)[:n] for k, p in self._contact["p_max"].items()},
            slip_speed_m_s=slip,
            loop_gap_m=arr(rows["gap"]), kinetic_energy_J=ke,
            potential_energy_J=pe, initial_kinetic_energy_J=self.ke0_J,
            initial_potential_energy_J=self.pe0_J, shaft_work_J=w_shaft[steps],
            contact_work_J=w_contact[steps],
            harness_work_J=walker.harness_force_N * (z - self.z0_m),
            peak_reaction_N={k: p["F_N"] for k, p in recorded.peak.items()},
            peak_reaction_time_s={k: p["time_s"] for k, p in recorded.peak.items()},
            joint_loads=recorded, momentum_balance=balance, momentum_balance_inputs=inputs,
            animation_time_s=arr(self._anim_t), animation_q=np.array(self._anim_q),
            harness_force_N=walker.harness_force_N, weight_carried_N=walker.weight_carried_N,
            total_mass_kg=walker.total_mass_kg, upper_body_mass_kg=upper_body_mass_kg,
            time_step_s=self.dt, steps_taken=steps_taken, wall_time_s=wall_time_s)
        out.step_energy_terms_J = {name: np.cumsum(values)[steps]
                                   for name, values in recorded.step_energy_terms_J.items()}
        self._spent("assembly", t0)
        self._sole_and_ankle(out, tree, q, v, steps, recorded)
        out.recorder_wall_time_s = self.seconds
        out.recorder_wall_time_by_kind_s = dict(self.seconds_by)
        return out
