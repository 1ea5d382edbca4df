"""Walking on the floor: the paper's second hypothesis (its section 4).

Stage 5 of the pipeline (geometry -> kinematics -> model -> dynamics ->
**simulation** -> report).  Pure-ish physics: a configuration and a geometry in,
a :class:`WalkResult` out.  No printing, no plotting, no files; progress is
reported through ``logging`` (and an optional callback).

The modules of the stage: the configuration and its validation
(:mod:`exodrake.walking.config`), the diagram, masses and initial state
(:mod:`exodrake.walking.walker`), what is recorded while it runs
(:mod:`exodrake.walking.recorder`), the figures computed from the recording
(:mod:`exodrake.walking.metrics`), the animation (:mod:`exodrake.walking.animation`); this
module is the run (:func:`simulate_walk`, with the checks that stop it,
:class:`StopChecks`) and the quasi-static check, and documents the physics.  Every
public name of those modules is importable from here as before.
(:func:`simulate_walk` is about 100 lines, 15 of them its docstring: the run's
one recipe, read top to bottom.)

What is simulated
-----------------
The two-leg machine of :mod:`exodrake.model.plant` with its frame free to translate in
x (forward) and z (up) but not to rotate (``add_machine(frame_free=True)``: the
prismatic joints ``frame_x``, ``frame_z`` through a light ``carriage``), as in the
paper ("this frame is allowed to translate vertically and horizontally").

* **Patient.** The patient's thigh, shank and foot of each leg
  (:func:`exodrake.machine.anthropometry.human_segments`) are added to ``thigh_FGL`` and
  ``shank_LKM`` as parameters of the plant context
  (:func:`exodrake.model.plant.set_patient_masses`).
* **Upper body and body-weight support.** The rest of the patient (head, arms,
  trunk: ``m_upper = m (1 - 2 (f_thigh + f_shank + f_foot))``, 67.8 % of body
  mass with Winter's table) is strapped to the frame at the pelvis and moves with
  it, so its whole mass is added to ``frame``.  A support harness hung from an
  overhead rail (not from the exoskeleton) lifts ``s m_upper g`` of it, s being
  the body-weight support fraction, modelled as a constant upward force on the
  frame (a constant-force unloading system, the kind used in treadmill and
  overground gait trainers).  So the load the frame carries down to the legs is
  ``(1 - s) m_upper g``; at s = 100 % the frame and the soles carry only the
  exoskeleton and the patient's legs, while the trunk's inertia still rides on
  the frame.  Default s = 40 %: rehabilitation practice starts body-weight
  supported training at 30-40 % support and lowers it as the patient improves
  [4], and 40 % is the upper end, a cautious start.  (Support here is a fraction
  of the upper-body weight, not of total body weight as in the clinic: the legs
  are carried by the exoskeleton anyway.)
* **Contact.** Each sole (a 0.26 x 0.10 x 0.012 m box fixed under the foot point
  M, :mod:`exodrake.machine.mass_properties`) is compliant-hydroelastic; the ground is a
  rigid hydroelastic half-space z <= 0.  Coulomb friction with static and
  dynamic coefficients (Drake combines two geometries' coefficients as
  2 mu1 mu2 / (mu1 + mu2); both get the same values, so the pair has exactly
  the configured ones).  Values: :data:`SOLE_CONTACT`.
* **Drive.** The shaft's actuator has implicit PD gains tracking
  phi1_des = omega t, phi1_des' = omega (a stiff speed controller, integrated
  implicitly by SAP); the torque it actually delivers is the plant's net
  actuation output.
* **Solver.** Discrete ``MultibodyPlant`` with the SAP solver, loops closed by
  ``drake:ball_constraint`` (default) or ``drake:linear_bushing_rpy``.  The
  contact approximation is SAP's ``lagged`` (Drake's default for
  ``MultibodyPlantConfig``): the SAP solver with Hunt-Crossley dissipation, the
  physical model Drake recommends when, as here, impacts need not be resolved
  in detail; plain ``sap`` (linear dissipation, ``relaxation_time``) is
  selectable and gave peak joint forces about 80 % higher in a trial with a
  stiffer sole.  The time step :data:`DEFAULT_TIME_STEP_S` comes from the
  convergence study ``analyses/walk_timestep_study.py`` (result in
  ``analyses/walk_timestep_study.json``, 2 steps of the reference geometry):
  the largest step from which every halving changes no joint's raw peak, peak
  of the 20 ms mean or 95th percentile by 2 % or more and keeps the
  ball-constraint loop gap (about a dt^2) within 1e-5 m.  On the reference
  geometry (v7), halving 0.5 ms moves the left knee's raw peak by 4.5 % (gap
  7.4e-6 m), halving 0.25 ms no figure by more than 1.0 % (the right knee's
  raw peak; hip 0.9 %; gap 1.8e-6 m): a pin's raw peak, not the gap, binds at
  0.5 ms.

Initial state: at t = 0 the crank is at the angle where the left foot is in the
middle of its stance (:func:`start_crank_angle_rad`; the set point is
phi1_des = phi0 + omega t) with the closed-chain rates of omega (solved in
Drake, :class:`exodrake.model.loop_kinematics.LoopKinematics`); the frame stands at the height
where the machine, crank held, has settled on its soles (a short standing run),
and moves so that the stance sole's contact patch starts at rest on the ground,
i.e. at the walking speed (:func:`exodrake.walking.walker.stance_contact_velocity_W`:
the patch, not the foot point M above it, since the shank turns).  The state is
then consistent with the loops, the drive's set point and the standing contact,
so the walk starts in its stride with no start transient.

Sign conventions
----------------
W: x forward, y left, z up, origin on the ground below the frame's start
position.  Joint reaction forces are the force ON the distal link FROM the
proximal one at the joint point: ``hip`` acts on the thigh from the frame at F,
``knee`` on the shank from the thigh at L (Drake's reaction-force port gives the
force on the joint's child body at the child frame; the thigh and shank are the
children there).  Every one of the 25 joints is recorded at every time step;
the loop cuts C, G, I, K, which the port does not give, by Newton's law on a
body they join (:mod:`exodrake.walking.joint_loads`, which documents both routes and
the momentum check).  "Link frame" components are along the child link's body axes
(x along its base line F->G or L->K, z 90 deg counter-clockwise of x, in the
x-z plane).  Contact forces are ON the sole FROM the ground.

References
----------
[1] A. N. Gent, "On the relation between indentation hardness and Young's
    modulus", Trans. Inst. Rubber Ind. 34 (1958) 46-57.
[2] K. H. Hunt, F. R. E. Crossley, "Coefficient of restitution interpreted as
    damping in vibroimpact", J. Appl. Mech. 42 (1975) 440-445.
[3] R. A. Serway, J. W. Jewett, Physics for Scientists and Engineers, Table 5.1
    (coefficients of friction, rubber on dry concrete: static 1.0, kinetic 0.8).
[4] S. Hesse et al., "Treadmill training with partial body weight support
    compared with physiotherapy in nonambulatory hemiparetic patients", Stroke
    26 (1995) 976-981 (training started at up to 30-40 % support, then reduced).
[5] Drake, Hydroelastic Contact User Guide: the pressure field of a compliant
    box is p = E e, e the extent, 0 on the surface and 1 on the medial axis.
    For the 12 mm sole box the medial axis is its mid-plane, 6 mm deep
    (exodrake.model.sole_contact.hydroelastic_modulus_Pa; tests/model/test_sole_contact.py checks the
    simulated static sink against E A / h within 5 %).
[6] S. Khaday, K.-W. Li, L. Peng, C.-C. Chen, "Relationship between friction
    coefficient and surface roughness of stone and ceramic floors", Coatings 11
    (2021) 1254: dry floors all slip resistant by the ANSI A1264.2 criterion
    (COF >= 0.5).
"""

import dataclasses
import logging
import math
import time
from typing import Callable

import numpy as np

from exodrake.machine.anthropometry import PatientConfig
from exodrake.machine.geometry import LegGeometry
from exodrake.walking.config import (BALL_GAP_TOLERANCE_M, BUSHING_GAP_LIMIT_M, SETTLE_TIME_S,
                                     WalkConfig, WalkDiverged)
from exodrake.walking.recorder import WalkRecorder, WalkResult
from exodrake.walking.walker import (Walker, build_walker, set_initial_state,
                                     upper_body_mass_kg, sole_properties)

logger = logging.getLogger(__name__)


# ---------------------------------------------------------------------------
# The run
class StopChecks:
    """When a walk must stop, each check with its cause's text (the failures
    :func:`simulate_walk` raises :class:`WalkDiverged` for).  Holds the counters
    of the slip check (the crank revolution under way, its slip so far)."""

    def __init__(self, config: WalkConfig, recorder: WalkRecorder, gap_limit_m: float,
                 expected_advance_per_rev_m: float | None):
        self.config, self.recorder = config, recorder
        self.gap_limit_m = gap_limit_m
        self.expected_advance_m = expected_advance_per_rev_m
        self.z_floor_m = recorder.z0_m - 0.05  # the frame below this went through the floor
        self.iz = recorder.frame_z_index
        self.revolution_period_s = 2 * math.pi / config.crank_speed_rad_s
        self.rev, self.rev_slip_m = 0, 0.0
        self.rev_first_row = 0  # the first row of the revolution under way
        self.rev_start_x_m = recorder.probe.frame_x.get_translation(recorder.ctx)
        self.ix = recorder.probe.frame_x.position_start()

    def steps(self, x: np.ndarray) -> tuple[int, str] | None:
        """After a stretch of time steps, their states [q; v] (k, nx): the first
        failing step's index in it and the cause, or None."""
        if math.isfinite(float(x.sum())) and not x[:, self.iz].min() < self.z_floor_m:
            return None  # (a non-finite entry makes the sum non-finite)
        finite = np.isfinite(x).all(axis=1)
        low = x[:, self.iz] < self.z_floor_m
        bad = np.flatnonzero(~finite | low)
        if bad.size == 0:
            return None
        i = int(bad[0])
        if not finite[i]:
            return i, "NaN or infinite state"
        return i, (f"frame through the floor: frame z fell "
                   f"{self.recorder.z0_m - x[i, self.iz]:.3f} m below its start")

    def row(self, gap_m: float) -> str | None:
        """After a row: its loop gap [m]."""
        if not gap_m <= self.gap_limit_m:
            # A ball constraint's gap is its force times a compliance that falls
            # as dt^2 (README, known limitations): name the pin, say what helps.
            return (f"loop-closure gap {gap_m:.3e} m at pin "
                    f"{self.recorder.widest_gap_cut} exceeds the "
                    f"tolerance {self.gap_limit_m:.1e} m ({self.config.closure} closures; a "
                    "ball constraint's gap is its force times a compliance that falls as "
                    "dt^2: a heavily loaded pin, or a time step too large for it)")
        return None

    def revolution(self, t: float, frame_x_m: float) -> str | None:
        """After the time step ending at ``t`` [s], the frame at ``frame_x_m``
        [m]: once a crank revolution is complete, the feet slipping without
        progress (only with an expected advance)."""
        expected = self.expected_advance_m
        if expected is None or \
                t < (self.rev + 1) * self.revolution_period_s - 0.5 * self.config.time_step_s:
            return None
        x = frame_x_m
        advance = x - self.rev_start_x_m
        # The soles' slip over the revolution's rows (speed times the row period).
        speeds = self.recorder.slip_speeds_m_s(self.rev_first_row)
        self.rev_slip_m = float(sum(np.sum(s) for s in speeds.values())
                                * self.config.sample_period_s)
        cause = None
        if self.rev >= 1 and advance < 0.25 * expected and self.rev_slip_m > 0.5 * expected:
            cause = (f"feet slipping without progress: crank revolution {self.rev + 1} "
                     f"advanced the frame {advance * 1e3:.1f} mm (expected about "
                     f"{expected * 1e3:.0f} mm) while the soles slipped "
                     f"{self.rev_slip_m * 1e3:.0f} mm")
        self.rev += 1
        self.rev_start_x_m, self.rev_slip_m = x, 0.0
        self.rev_first_row = self.recorder.rows
        return cause


def simulate_walk(geometry: LegGeometry, config: WalkConfig, *,
                  progress: Callable[[float, float], None] | None = None,
                  progress_period_s: float = 1.0,
                  desired_crank_speed_rad_s: float | None = None,
                  expected_advance_per_rev_m: float | None = None,
                  gap_limit_m: float | None = None) -> WalkResult:
    """Simulate the machine walking for ``config.duration_s``.

    Raises :class:`WalkDiverged` (naming the time and the cause) on solver
    failure, NaN state, a loop gap past tolerance, the frame sinking through the
    floor, or, when ``expected_advance_per_rev_m`` [m] is given, a crank
    revolution (after the first) that advances the frame less than a quarter of
    it while the feet slip (:class:`StopChecks`).  The loop-gap limit is
    :data:`BALL_GAP_TOLERANCE_M` for ball closures and :data:`BUSHING_GAP_LIMIT_M`
    for bushings unless ``gap_limit_m`` [m] is given (the time-step study
    measures the gap of larger steps instead of stopping on it).  Progress is
    logged (``logging``, logger ``exodrake.walking.simulation``, INFO) every
    ``progress_period_s`` of simulated time; ``progress(t_s, duration_s)``, if
    given, is called then too."""
    from pydrake.systems.analysis import Simulator

    # The diagram, and its state: standing on the soles (a short standing run
    # finds the height) or, for that standing run itself, as placed.
    walker = build_walker(geometry, config, desired_crank_speed_rad_s=desired_crank_speed_rad_s)
    dt = config.time_step_s
    root = _start(walker, geometry, config, desired_crank_speed_rad_s, gap_limit_m)

    # What is recorded (every step, every row, every animation frame) and when
    # the run stops.
    recorder = WalkRecorder(walker, root, walker.logs, 2 * math.pi / config.crank_speed_rad_s)
    checks = StopChecks(config, recorder, gap_limit_m if gap_limit_m is not None else (
        BALL_GAP_TOLERANCE_M if config.closure == "ball" else BUSHING_GAP_LIMIT_M),
        expected_advance_per_rev_m)
    steps_per_sample = max(1, int(round(config.sample_period_s / dt)))
    steps_per_frame = max(1, int(round(config.animation_period_s / dt)))
    n_steps = int(math.ceil(config.duration_s / dt - 1e-9))
    upper = upper_body_mass_kg(PatientConfig(config.patient_mass_kg, config.patient_height_m,
                                             config.anthropometry))

    # The run: Drake steps on its own between the stops (the rows, the hazards'
    # timed changes, the end), its logs keeping every step (no Python per step);
    # at each stop the recorder reads the steps since the last one and the
    # checks look at them, then the row is read from the live context.
    changes = {int(round(t_event / dt)): change for t_event, change in
               _timed_changes(walker, root, desired_crank_speed_rad_s)}
    stops = sorted({*range(steps_per_sample, n_steps + 1, steps_per_sample), n_steps,
                    *(k for k in changes if 0 < k < n_steps)})
    simulator = Simulator(walker.diagram, root)
    wall0 = time.perf_counter()
    failure = _run_stops(simulator, recorder, checks, stops, changes, n_steps,
                         steps_per_sample, steps_per_frame, config.duration_s,
                         progress, progress_period_s)
    wall = time.perf_counter() - wall0
    if failure is not None:
        raise WalkDiverged(*failure, _partial(recorder, wall, upper)) from None
    out = recorder.result(wall, recorder.steps, upper)
    out.run_wall_time_s = time.perf_counter() - wall0
    return out


def _run_stops(simulator, recorder: WalkRecorder, checks: StopChecks, stops: list,
               changes: dict, n_steps: int, steps_per_sample: int, steps_per_frame: int,
               duration_s: float, progress, progress_period_s: float):
    """Advance the simulator from stop to stop (time-step indices), recording
    and checking at each; the timed changes are applied at theirs.  Returns the
    failure (time [s], cause), or None if the run reached its end."""
    root = simulator.get_context()
    dt = recorder.dt
    failure = None  # (time [s], cause)
    last_progress = 0.0
    try:
        simulator.Initialize()
        recorder.frame(0.0)
        if 0 in changes:
            changes[0]()
        for stop in stops:
            simulator.AdvanceTo(stop * dt)
            t_now = root.get_time()
            is_row = stop % steps_per_sample == 0 or stop == n_steps
            failure = _record_steps(recorder, checks, is_row, steps_per_frame)
            if failure is None and is_row:
                cause = checks.row(recorder.row(t_now))
                cause = cause or checks.revolution(
                    t_now, recorder.probe.frame_x.get_translation(recorder.ctx))
                failure = (t_now, cause) if cause is not None else None
            if failure is not None:
                break
            if stop in changes:
                changes[stop]()
            if t_now - last_progress >= progress_period_s:
                last_progress = t_now
                # Debug only: the caller's ``progress`` is what a user sees (the
                # command line's goes through logging at INFO, with its prefix).
                logger.debug("simulated %.1f of %.1f s", t_now, duration_s)
                if progress is not None:
                    progress(t_now, duration_s)
    except RuntimeError as e:
        failure = _record_steps(recorder, checks, False, steps_per_frame) or \
            (root.get_time(), f"solver failure: {e}")
    return failure


def _start(walker: Walker, geometry: LegGeometry, config: WalkConfig,
           desired_crank_speed_rad_s: float | None, gap_limit_m: float | None):
    """The walker's root context at its initial state: standing on the soles (a
    short standing run, crank held, finds the height) or, for that standing run
    itself, as placed."""
    root = walker.diagram.CreateDefaultContext()
    if desired_crank_speed_rad_s is None:
        stand = simulate_walk(geometry, dataclasses.replace(
            config, duration_s=SETTLE_TIME_S), desired_crank_speed_rad_s=0.0,
            gap_limit_m=gap_limit_m)
        set_initial_state(walker, root, config.crank_speed_rad_s,
                          frame_z_m=float(stand.frame_z_m[-1]))
    else:
        set_initial_state(walker, root, desired_crank_speed_rad_s)
    return root


def _partial(recorder: WalkRecorder, wall_s: float, upper_kg: float):
    """What was recorded up to a failure (None if nothing, or if it cannot be
    assembled: a broken state must not hide the cause)."""
    if not recorder.rows:
        return None
    try:
        return recorder.result(wall_s, recorder.steps, upper_kg)
    except Exception:  # noqa: BLE001
        return None


def _record_steps(recorder: WalkRecorder, checks: StopChecks, last_is_row: bool,
                  steps_per_frame: int) -> tuple[float, str] | None:
    """Record the time steps since the last stop, up to the first failing one (as
    a per-step check would have stopped there): (its time [s], the cause) or
    None.  The revolution check of the last step waits for its row when it is
    one (a row's slip counts first)."""
    t, x, tau_c, u = recorder.drain()
    bad = checks.steps(x) if t.size else None
    end = t.size if bad is None else bad[0]  # steps before the failing one
    for i in range(end - 1 if bad is None and last_is_row else end):
        cause = checks.revolution(t[i], x[i, checks.ix])
        if cause is not None:
            recorder.push(t[:i + 1], x[:i + 1], tau_c[:i + 1], u[:i + 1], steps_per_frame)
            return float(t[i]), cause
    if bad is not None and "NaN" not in bad[1]:
        end += 1  # a state through the floor is still recorded
    recorder.push(t[:end], x[:end], tau_c[:end], u[:end], steps_per_frame)
    return (float(t[bad[0]]), bad[1]) if bad is not None else None


def _timed_changes(walker: Walker, root_context, desired_crank_speed_rad_s):
    """(time [s], change()) of the run: the slippery patch's friction under the
    right sole for its first stance (exodrake.walking.hazards), set in the scene graph's
    context, so only this run sees it."""
    config = walker.config
    if config.hazard != "slippery-patch" or desired_crank_speed_rad_s is not None:
        return []
    from pydrake.geometry import RoleAssign

    from exodrake.walking.hazards import SLIPPERY_MU, first_landing, pair_coefficient_for

    landing = first_landing(walker.geometry, config.crank_speed_rad_s)
    sg, gid = walker.scene_graph, walker.sole_geometry_ids["right"]
    sg_context = sg.GetMyMutableContextFromRoot(root_context)
    source = walker.plant.get_source_id()
    # One coefficient for the sole, static and dynamic alike (a geometry's static
    # coefficient may not be below its dynamic one): the pair then has the
    # dynamic SLIPPERY_MU and a static one a few per cent above it.
    mu = pair_coefficient_for(SLIPPERY_MU, config.mu_dynamic)
    slippery = dataclasses.replace(config, mu_static=mu, mu_dynamic=mu)

    def set_sole(cfg):
        return lambda: sg.AssignRole(sg_context, source, gid, sole_properties(cfg),
                                     RoleAssign.kReplace)

    return [(landing.time_s, set_sole(slippery)), (landing.lift_off_time_s, set_sole(config))]


# ---------------------------------------------------------------------------
# Checks
@dataclasses.dataclass
class WeightBalance:
    """Vertical contact force against the weight carried, crank held still."""

    vertical_contact_force_N: float  # mean over the averaging window, both soles [N]
    weight_carried_N: float  # total weight minus the harness force [N]
    relative_error: float  # (force - weight) / weight [-]
    settle_time_s: float  # simulated time before averaging [s]
    average_time_s: float  # averaging window [s]


def stand_weight_balance(geometry: LegGeometry, config: WalkConfig, *,
                         settle_time_s: float = 0.5, average_time_s: float = 0.1
                         ) -> WeightBalance:
    """The quasi-static check: the machine stands with the crank held at 0 (set
    point speed 0); once it has settled, both soles together must carry the
    weight of everything minus the harness force."""
    cfg = dataclasses.replace(config, duration_s=settle_time_s + average_time_s)
    result = simulate_walk(geometry, cfg, desired_crank_speed_rad_s=0.0)
    window = result.time_s > settle_time_s + 1e-12
    force = float(np.mean(sum(result.contact_F_W[leg][window, 2] for leg in result.contact_F_W)))
    return WeightBalance(force, result.weight_carried_N,
                         (force - result.weight_carried_N) / result.weight_carried_N,
                         settle_time_s, average_time_s)
