"""What a walk is asked to do: :class:`WalkConfig` (every field with its unit and
default), its validation, the solver and tolerance constants, and the error a
walk that goes wrong raises.

Stage 5 (simulation), configuration; the physics is documented in
:mod:`exodrake.walking.simulation`, which re-exports everything here.
"""

# No "from __future__ import annotations": yaml_dump_typed needs real field types.

import dataclasses
import math
from exodrake.machine.anthropometry import PatientConfig, validate_patient
from exodrake.model.sole_contact import SOLE_CONTACT

GRAVITY_M_S2 = 9.81  # Drake's default gravity magnitude, along -z [m/s^2]

#: The convergence study's choice (analyses/walk_timestep_study.json): the largest
#: time step from which every halving changes no joint's raw peak, 20 ms mean peak
#: or 95th percentile by 2 % or more and the loop gap stays within
#: BALL_GAP_TOLERANCE_M (on the reference, 0.5 ms keeps the gap but its halving
#: moves the left knee's raw peak by 4.5 %).
DEFAULT_TIME_STEP_S = 2.5e-4
#: Loop-closure gap allowed throughout a run with ball constraints [m].
BALL_GAP_TOLERANCE_M = 1e-5
#: Bushing closures are compliant by design (exodrake.model.plant: k = 1e5 N/m, the
#: stiffest that the 30 g rocker keeps explicitly stable at 0.25 ms), so under
#: walking loads of ~2 kN they open by centimetres: their gap is reported, and
#: only a gap past this (a loop coming apart) stops the run [m].
BUSHING_GAP_LIMIT_M = 0.05
#: Standing time, crank held, that settles the soles before a walk starts [s].
SETTLE_TIME_S = 0.3

APPROXIMATIONS = ("sap", "lagged", "similar")
CLOSURES = ("ball", "bushing")


class WalkDiverged(RuntimeError):
    """The simulation went wrong: names the simulated time and the cause."""

    def __init__(self, time_s: float, cause: str, result=None):
        self.time_s = float(time_s)
        self.cause = cause
        #: What was recorded up to the failure (an exodrake.walking.recorder.WalkResult,
        #: None if nothing was): a hazard run
        #: reports it as its finding.
        self.result = result
        super().__init__(f"walk simulation diverged at t = {self.time_s:.4f} s: {cause}")


@dataclasses.dataclass
class WalkConfig:
    """Everything a walk simulation needs besides the geometry.  Units in names."""

    patient_mass_kg: float = math.nan  # required [kg], 30-200
    patient_height_m: float = 1.75  # [m], 1.2-2.1
    anthropometry: str = "winter2009"  # a key of anthropometry.ANTHROPOMETRIC_TABLES
    body_weight_support_percent: float = 40.0  # of the upper-body weight, 0-100 [%]
    duration_s: float = math.nan  # simulated time, required [s]
    crank_speed_rad_s: float = 4.0  # the paper's shaft speed [rad/s]
    closure: str = "ball"  # "ball" or "bushing"
    time_step_s: float = DEFAULT_TIME_STEP_S  # [s]
    discrete_contact_approximation: str = "lagged"  # SAP-solver family: sap|lagged|similar
    #: SAP's "near rigid" threshold beta (Drake's default).  The loop gap of the
    #: ball constraints did not change with beta = 0.01 (4.2e-5 m either way on
    #: a test leg at dt = 1 ms): it is the O(a dt^2) position error of the
    #: velocity-level constraint, which only a smaller time step reduces [-].
    sap_near_rigid_threshold: float = 1.0
    mu_static: float = SOLE_CONTACT["mu_static"].value  # [-]
    mu_dynamic: float = SOLE_CONTACT["mu_dynamic"].value  # [-]
    hydroelastic_modulus_Pa: float = SOLE_CONTACT["hydroelastic_modulus_Pa"].value  # [Pa]
    hunt_crossley_dissipation_s_m: float = SOLE_CONTACT[
        "hunt_crossley_dissipation_s_m"].value  # [s/m]
    relaxation_time_s: float = SOLE_CONTACT["relaxation_time_s"].value  # [s]
    #: Speed controller gains: stiff enough that the crank lags the set point by
    #: about omega * dt only (a motor with a high-ratio gearbox under velocity
    #: control looks like a speed source to the legs).
    crank_kp_Nm_rad: float = 2.0e4  # [N m / rad]
    crank_kd_Nm_s_rad: float = 2.0e3  # [N m s / rad]
    #: Start with the frame at rest instead of moving with the stance foot at rest
    #: (then the stance foot slides until friction brings the frame up to speed).
    start_frame_at_rest: bool = False
    sample_period_s: float = 0.005  # rows of the result [s]; a multiple of time_step_s
    animation_period_s: float = 1.0 / 30.0  # configurations kept for the animation [s]
    #: Foreseeable misuse (exodrake.walking.hazards): "" for the nominal walk, else a key
    #: of exodrake.walking.hazards.HAZARDS (the overweight case only changes the mass).
    hazard: str = ""


def validate_walk_config(config: WalkConfig) -> WalkConfig:
    """Check every field; raise :class:`exodrake.outputs.UsageError` naming the
    command-line option, the value and what is allowed."""
    from exodrake.outputs import UsageError
    from exodrake.ranges import RANGES

    validate_patient(PatientConfig(config.patient_mass_kg, config.patient_height_m,
                                   config.anthropometry))

    def need(ok, option, value, allowed):
        if not ok:
            raise UsageError(f"{option} = {value!r}: allowed is {allowed}")

    def finite(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    RANGES["body_weight_support_percent"].check("--body-weight-support",
                                                config.body_weight_support_percent)
    need(finite(config.duration_s) and config.duration_s > 0, "--duration",
         config.duration_s, "a number > 0 s")
    RANGES["crank_speed_rad_s"].check("--crank-speed", config.crank_speed_rad_s)
    need(config.closure in CLOSURES, "--closure", config.closure, " or ".join(CLOSURES))
    need(config.discrete_contact_approximation in APPROXIMATIONS,
         "discrete_contact_approximation", config.discrete_contact_approximation,
         ", ".join(APPROXIMATIONS))
    RANGES["time_step_s"].check("--time-step", config.time_step_s)
    need(finite(config.mu_dynamic) and config.mu_dynamic > 0, "--mu", config.mu_dynamic,
         "a number > 0")
    need(finite(config.mu_static) and config.mu_static > 0, "--mu-static",
         config.mu_static, "a number > 0")
    need(config.mu_static >= config.mu_dynamic, "--mu-static", config.mu_static,
         f"a number >= the dynamic coefficient --mu = {config.mu_dynamic!r}")
    for name in ("hydroelastic_modulus_Pa", "hunt_crossley_dissipation_s_m",
                 "relaxation_time_s", "sap_near_rigid_threshold", "crank_kp_Nm_rad", "crank_kd_Nm_s_rad"):
        v = getattr(config, name)
        need(finite(v) and v >= 0, name, v, "a number >= 0")
    need(finite(config.sample_period_s) and config.sample_period_s > 0, "sample_period_s",
         config.sample_period_s, "a number > 0 s")
    from exodrake.walking.hazards import HAZARD_NAMES
    need(config.hazard in ("",) + HAZARD_NAMES, "--hazard", config.hazard,
         ", ".join(HAZARD_NAMES))
    return config


def steps_to_duration_s(steps: int, crank_speed_rad_s: float) -> float:
    """A step, as the paper counts it, is one crank revolution [s]."""
    return steps * 2.0 * math.pi / crank_speed_rad_s
