"""The report's figures as typed objects, one per stage, and the one place that
makes (and splits) their stored names.

The stages hand their results to the report in memory; the adapters here
(:meth:`KinematicsFigures.from_summary`, :meth:`DynamicsFigures.from_run`,
:meth:`WalkFigures.from_summary`) turn each into its figures.  For storage
(summary.json ``"figures"``, the nightly baselines, ``exodrake check``) a
:class:`ReportFigures` is flattened by :meth:`ReportFigures.flatten` into a flat
``name -> value`` map whose names are dotted paths::

    <scenario kind>.<field>[.<key>...]     fixed.peak_force_N.left_hip
    kinematics.<field>[.<joint>.<field>]   kinematics.normal_gait.hip.range_deg
    hazard.<hazard name>.<walk field>...   hazard.obstacle-10mm.peak_force_N.left_hip

Flattening rule: a field that is ``None`` was not computed and is not stored; a
dict's entries are stored as they are (a ``None`` entry is stored as null: the
stage could not compute it); nested dicts add one name part per level.

A scenario kind (``fixed``: frame fixed, from ``exodrake dynamics``; ``walk``:
on the floor, from ``exodrake walk``) is one entry of :data:`SCENARIO_KINDS`.
"""

from __future__ import annotations

import dataclasses
import math

#: Separator of the parts of a stored figure name.
SEP = "."


def figure_name(*parts) -> str:
    """The stored name of a figure from its parts (``None`` parts are left out)."""
    return SEP.join(str(p) for p in parts if p is not None)


def split_name(name: str, parts: int = -1) -> list[str]:
    """A stored figure name's parts; ``parts``: at most that many (the last one
    keeps the rest of the name)."""
    return name.split(SEP, parts - 1) if parts > 0 else name.split(SEP)


# ---------------------------------------------------------------------------
# Flattening
def _flatten_dict(out: dict, prefix: str, d: dict) -> None:
    for key, value in d.items():
        if isinstance(value, dict):
            _flatten_dict(out, figure_name(prefix, key), value)
        else:
            out[figure_name(prefix, key)] = value


def flatten_fields(figures, prefix: str | None = None, *, skip=()) -> dict:
    """The stored ``name -> value`` map of one stage's figures (module docstring);
    ``skip``: field names left out."""
    out = {}
    for field in dataclasses.fields(figures):
        if field.name in skip or not field.metadata.get("figure", True):
            continue
        value = getattr(figures, field.name)
        if isinstance(value, dict):
            _flatten_dict(out, figure_name(prefix, field.name), value)
        elif value is not None:
            out[figure_name(prefix, field.name)] = value
    return out


def _where(figures, prefix: str | None) -> dict:
    return {figure_name(prefix, *path): at for path, at in figures.where.items()}


def _not_a_figure():
    """A field that is not stored as a figure (where each peak occurred)."""
    return dataclasses.field(default_factory=dict, metadata={"figure": False})


def _finite(value) -> float | None:
    """A finite number as float, else None (bools are not numbers here)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value) if math.isfinite(value) else None


def _finite_numbers(d) -> dict:
    """The finite numbers of a dict (not bools), as floats."""
    return {k: _finite(v) for k, v in (d or {}).items() if _finite(v) is not None}


# ---------------------------------------------------------------------------
# Kinematics (frame fixed)
#: Figures of the normal-gait comparison, per joint (exodrake.interop.normal_gait).
NORMAL_GAIT_FIGURES = ("range_ratio", "rms_difference_deg", "peak_flexion_percent",
                       "normal_peak_flexion_percent", "peak_timing_difference_percent",
                       "share_within_1sd", "range_deg", "normal_range_deg")


@dataclasses.dataclass
class KinematicsFigures:
    """Gait figures of the foot path, frame fixed (:mod:`exodrake.machine.gait`), and
    the imposed hip and knee flexion against normal gait."""

    # Field meanings: exodrake.machine.gait.GaitMetrics (the foot path over one revolution).
    step_height_m: float | None = None  # vertical extent of the foot path [m]
    step_length_m: float | None = None  # horizontal extent of the foot path [m]
    stance_fraction: float | None = None  # largest fraction of the cycle flat within 5 mm [-]
    stance_flatness_m: float | None = None  # vertical spread over the stance window [m]
    hip_range_deg: float | None = None  # hip angle range [deg]
    knee_range_deg: float | None = None  # knee angle range [deg]
    min_transmission_angle_deg: float | None = None  # over all dyads and samples [deg]
    thigh_FL_m: float | None = None  # thigh length F-L [m]
    shank_LM_m: float | None = None  # shank length L-M [m]
    stance_angle_deg: float | None = None  # crank angle, foot within 1.5 mm of its lowest [deg]
    stance_length_m: float | None = None  # net backward foot travel over that stance [m]
    stance_speed_variation: float | None = None  # (max - min) / mean foot speed, stance [-]
    stance_pitch_range_deg: float | None = None  # shank (sole) rotation over that stance [deg]
    stance_knee_max_deg: float | None = None  # knee flexion in the stance window, largest [deg]
    # The design targets' figures (exodrake.machine.gait.frame_fixed_figures).
    ground_stance_angle_deg: float | None = None  # ground point within 1.5 mm of lowest [deg]
    ground_stance_length_m: float | None = None  # its backward travel on the floor [m]
    ground_stance_speed_variation: float | None = None  # (max - min) / mean speed there [-]
    stance_advance_per_half_rev_m: float | None = None  # length x 180 / stance angle [m]
    stance_advance_speed_route_m: float | None = None  # mean speed x pi / crank speed [m]
    stance_advance_route_residual_m: float | None = None  # the first minus the second [m]
    envelope_behind_hip_m: float | None = None  # farthest joint point behind F [m]
    envelope_ahead_of_hip_m: float | None = None  # farthest joint point ahead of F [m]
    envelope_above_hip_m: float | None = None  # highest joint point above F [m]
    ovoid_length_m: float | None = None  # x extent of M's path (the paper's 150 mm) [m]
    # joint ("hip", "knee") -> NORMAL_GAIT_FIGURES field -> value [unit in the name]
    normal_gait: dict = dataclasses.field(default_factory=dict)
    where: dict = _not_a_figure()

    @classmethod
    def from_summary(cls, kin_summary: dict) -> "KinematicsFigures":
        """From the kinematics stage's summary (a number each, else not computed)."""
        names = [f.name for f in dataclasses.fields(cls) if f.name not in
                 ("normal_gait", "where")]
        values = {k: float(kin_summary[k]) for k in names
                  if isinstance(kin_summary.get(k), (int, float))}
        normal = {joint: {k: float(v[k]) for k in NORMAL_GAIT_FIGURES if k in v}
                  for joint, v in (kin_summary.get("normal_gait") or {}).items()
                  if isinstance(v, dict)}
        return cls(**values, normal_gait=normal)

    def flatten(self, prefix: str | None = "kinematics") -> dict:
        return flatten_fields(self, prefix)


# ---------------------------------------------------------------------------
# Dynamics (frame fixed)
@dataclasses.dataclass
class DynamicsFigures:
    """Peaks (of the magnitude) of the inverse dynamics, frame fixed."""

    peak_crank_torque_Nm: float | None = None  # shaft torque [N m]
    peak_crank_power_W: float | None = None  # shaft power [W]
    peak_Fx_N: dict = dataclasses.field(default_factory=dict)  # joint -> world x [N]
    peak_Fz_N: dict = dataclasses.field(default_factory=dict)  # joint -> world z [N]
    peak_force_N: dict = dataclasses.field(default_factory=dict)  # joint -> resultant [N]
    motor_sizing: dict = dataclasses.field(default_factory=dict)  # exodrake.dynamics.motor_sizing [unit]
    exoskeleton_moving_mass_kg: float | None = None  # [kg]
    human_mass_both_legs_kg: float | None = None  # the patient's legs carried [kg]
    #: leg -> a sprung ankle's holding torque at its neutral angle, what the spring
    #: must give [N m]; {} on a rigid ankle.
    peak_ankle_torque_Nm: dict = dataclasses.field(default_factory=dict)
    # (field[, joint]) -> {"time_s", "crank_angle_rad"} of the peak
    where: dict = _not_a_figure()

    @classmethod
    def from_run(cls, dyn_summary: dict, table) -> "DynamicsFigures":
        """From the dynamics stage's summary (its peaks, with where they occur;
        the motor sizing; the masses) and its table (``dynamics.csv``'s columns:
        the world force components' peaks)."""
        import numpy as np

        out = cls()

        def peak(column, path):
            values = table[column].to_numpy(float)
            i = int(np.nanargmax(np.abs(values)))
            _set(out, path, float(abs(values[i])))
            out.where[path] = {k: float(table[k].iloc[i]) for k in
                               ("time_s", "crank_angle_rad") if k in table}

        for column, field in (("crank_torque_Nm", "peak_crank_torque_Nm"),
                              ("crank_power_W", "peak_crank_power_W")):
            if column in table:
                peak(column, (field,))
        for column in table.columns:
            for suffix, field in (("_F_N", "peak_force_N"), ("_Fx_N", "peak_Fx_N"),
                                  ("_Fz_N", "peak_Fz_N")):
                if column.endswith(suffix):
                    peak(column, (field, column[:-len(suffix)]))
        peaks = dyn_summary["peaks"]
        named = {("peak_crank_torque_Nm",): peaks["crank_torque_Nm"],
                 ("peak_crank_power_W",): peaks["crank_power_W"]}
        named.update({("peak_force_N", j): p for j, p in peaks["joint_force_N"].items()})
        named.update({("peak_ankle_torque_Nm", leg): p
                      for leg, p in peaks.get("ankle_torque_Nm", {}).items()})
        for path, p in named.items():
            _set(out, path, p["abs_value"])
            out.where[path] = {"time_s": p["time_s"], "crank_angle_rad": p["crank_angle_rad"]}
        out.motor_sizing = _finite_numbers(dyn_summary["motor_sizing"])
        out.exoskeleton_moving_mass_kg = dyn_summary["exoskeleton_moving_mass_kg"]
        out.human_mass_both_legs_kg = dyn_summary["patient_model"]["human_mass_both_legs_kg"]
        return out

    def flatten(self, prefix: str | None = "fixed") -> dict:
        return flatten_fields(self, prefix)


def _set(figures, path: tuple, value) -> None:
    if len(path) == 1:
        setattr(figures, path[0], value)
    else:
        getattr(figures, path[0])[path[1]] = value


# ---------------------------------------------------------------------------
# Walking on the floor
@dataclasses.dataclass
class WalkFigures:
    """Figures of the walk (:mod:`exodrake.stages.walk`'s summary): gait,
    peak loads of every joint, balances, bearings.  Per-leg and per-joint figures
    are dicts keyed by leg, joint or pin."""

    distance_m: float | None = None  # frame travel [m]
    steps: float | None = None  # steps taken [-]
    mean_step_length_m: float | None = None  # [m]
    step_height_m: float | None = None  # mean of the legs' [m]
    step_height_per_leg_m: dict = dataclasses.field(default_factory=dict)  # [m]
    duty_factor: dict = dataclasses.field(default_factory=dict)  # leg -> [-]
    slip_distance_m: dict = dataclasses.field(default_factory=dict)  # leg -> [m]
    #: leg -> the sole's largest rotation in W within one stance [deg]
    sole_pitch_range_in_stance_deg: dict = dataclasses.field(default_factory=dict)
    #: A sprung ankle's figures, "<leg>_<figure>" (exodrake.walking.sole_figures):
    #: angles [deg], share at a stop [-], torques [N m], the spring law's residual
    #: [N m] and [-], the springs' energy change, dampers' and stops' work [J]; {} if rigid.
    ankle: dict = dataclasses.field(default_factory=dict)
    frame_height_range_after_first_step_m: float | None = None  # [m]
    peak_force_over_weight_carried: dict = dataclasses.field(default_factory=dict)  # [-]
    peak_force_N: dict = dataclasses.field(default_factory=dict)  # joint -> |F| [N]
    peak_force_20ms_mean_N: dict = dataclasses.field(default_factory=dict)  # joint -> [N]
    force_p95_N: dict = dataclasses.field(default_factory=dict)  # joint -> [N]
    momentum_balance: dict = dataclasses.field(default_factory=dict)  # exodrake.walking.simulation
    #: The per-step Newton-Euler pin forces against Drake's port (joint_loads).
    pin_force_routes: dict = dataclasses.field(default_factory=dict)  # [-], [N m]
    peak_crank_torque_Nm: float | None = None  # [N m]
    peak_crank_power_W: float | None = None  # [W]
    peak_contact_pressure_Pa: float | None = None  # [Pa]
    peak_contact_pressure_per_leg_Pa: dict = dataclasses.field(default_factory=dict)  # [Pa]
    max_loop_gap_m: float | None = None  # [m]
    max_loop_gap_time_s: float | None = None  # [s]
    crank_speed_error_max_rad_s: float | None = None  # [rad/s]
    energy_budget: dict = dataclasses.field(default_factory=dict)  # [J], [-]
    revolution_mean_vertical_contact_force_N: float | None = None  # [N]
    weight_carried_N: float | None = None  # [N]
    harness_force_N: float | None = None  # [N]
    upper_body_mass_kg: float | None = None  # [kg]
    frame_load_from_upper_body_N: float | None = None  # [N]
    total_mass_kg: float | None = None  # [kg]
    simulated_time_s: float | None = None  # [s]
    time_step_s: float | None = None  # [s]
    time_steps_taken: float | None = None  # [-]
    quasi_static_weight_balance: dict = dataclasses.field(default_factory=dict)
    peak_Fx_N: dict = dataclasses.field(default_factory=dict)  # joint -> world x [N]
    peak_Fz_N: dict = dataclasses.field(default_factory=dict)  # joint -> world z [N]
    # pin -> exodrake.walking.bearings field -> value (None: not computed)
    bearings: dict = dataclasses.field(default_factory=dict)
    # (field, joint) -> {"time_s"} of the peak
    where: dict = _not_a_figure()

    #: Entries of the walk's summary that are not figures: inputs, text, wall clock,
    #: and what the fields above are made from.
    NOT_FIGURES = ("configuration", "provenance", "paper", "timing", "checks",
                   "peak_joint_forces", "bearings", "hazard", "frame_fixed_targets")

    @classmethod
    def from_summary(cls, walk_summary: dict) -> "WalkFigures":
        """The adapter from the walk stage's summary dict (its keys as
        ``exodrake walk`` writes them).  A number of the summary that is no field
        here is an error: name it above, so that no figure is silently dropped."""
        fields = {f.name for f in dataclasses.fields(cls)}
        values = {}
        for key, value in walk_summary.items():
            if key in cls.NOT_FIGURES:
                continue
            if isinstance(value, dict):
                numbers = _finite_numbers(value)
            elif _finite(value) is None:
                continue
            else:
                numbers = _finite(value)
            if key not in fields:
                if numbers:
                    raise ValueError(f"walk summary: {key!r} is a number no WalkFigures "
                                     "field holds: add the field (exodrake.results.figures)")
                continue
            values[key] = numbers
        out = cls(**values)
        for joint, peak in walk_summary.get("peak_joint_forces", {}).items():
            for component, field in (("F_N", "peak_force_N"), ("Fx_N", "peak_Fx_N"),
                                     ("Fz_N", "peak_Fz_N")):
                getattr(out, field)[joint] = peak[component]
                time_key = "time_s" if component == "F_N" else f"{component[:2]}_time_s"
                if time_key in peak:
                    out.where[(field, joint)] = {"time_s": peak[time_key]}
            for component, field in (("F_20ms_mean_peak", "peak_force_20ms_mean_N"),
                                     ("F_p95", "force_p95_N")):
                if f"{component}_time_s" in peak:
                    out.where[(field, joint)] = {"time_s": peak[f"{component}_time_s"]}
        out.bearings = {
            pin: {k: _finite(v) for k, v in b.items()
                  if isinstance(v, (int, float)) and not isinstance(v, bool)}
            for pin, b in (walk_summary.get("bearings") or {}).items()}
        return out

    def flatten(self, prefix: str | None = "walk", *, skip=()) -> dict:
        return flatten_fields(self, prefix, skip=skip)


@dataclasses.dataclass
class HazardFigures:
    """One foreseeable-misuse run (:mod:`exodrake.walking.hazards`): the walk's figures,
    whether it completed and whether it passed."""

    walk: WalkFigures
    completed: bool
    passed: bool

    @classmethod
    def from_summary(cls, walk_summary: dict) -> "HazardFigures":
        h = walk_summary["hazard"]
        return cls(WalkFigures.from_summary(walk_summary), h["completed"], h["passed"])

    def flatten(self, prefix: str) -> dict:
        out = self.walk.flatten(prefix)
        out[figure_name(prefix, "completed")] = 1.0 if self.completed else 0.0
        out[figure_name(prefix, "passed")] = 1.0 if self.passed else 0.0
        return out


# ---------------------------------------------------------------------------
# Scenario kinds
@dataclasses.dataclass(frozen=True)
class ScenarioKind:
    """How the machine is held while a stage computes its loads."""

    name: str  # the figure-name prefix, e.g. "fixed"
    label: str  # shown in tables and plot legends, e.g. "frame fixed"
    table: str  # the stage's CSV in the report folder, e.g. "dynamics.csv"
    line_style: str  # matplotlib line style in plots across scenarios
    # On the floor: sole contact (contact pressure limit) and the bearings' s0 and
    # rating life (which need the walking loads).
    on_floor: bool
    figures: type  # its stage's figures: DynamicsFigures, WalkFigures
    # The sweep index's figures of this kind (exodrake sweep): (field[, joint]).
    index_figures: tuple = ()
    # The report stage that computes it (summary.json "stages" key), e.g. "walk".
    stage: str = ""


#: Every scenario kind, in the order reports show them.  Adding a kind: one
#: entry here, and the stage that makes its figures (CONTRIBUTING.md).
SCENARIO_KINDS = {k.name: k for k in (
    ScenarioKind("fixed", "frame fixed", "dynamics.csv", "-", False, DynamicsFigures, (
        ("peak_crank_torque_Nm",), ("peak_crank_power_W",),
        ("peak_force_N", "left_hip"), ("peak_force_N", "right_hip"),
        ("peak_force_N", "left_knee"), ("peak_force_N", "right_knee")), stage="dynamics"),
    ScenarioKind("walk", "walking", "walk.csv", "--", True, WalkFigures, (
        ("peak_crank_torque_Nm",),
        ("peak_force_N", "left_hip"), ("peak_force_N", "right_hip"),
        ("peak_force_N", "left_knee"), ("peak_force_N", "right_knee"),
        ("peak_contact_pressure_Pa",)), stage="walk"),
)}


def scenario_kind(name: str) -> ScenarioKind | None:
    """The scenario kind a stored figure name belongs to (None: kinematics, hazard)."""
    return SCENARIO_KINDS.get(split_name(name, 2)[0])


HAZARD_PREFIX = "hazard"


def hazard_prefix(name: str) -> str:
    return figure_name(HAZARD_PREFIX, name)


def hazard_names(figures: dict) -> list:
    """The hazard runs whose figures (``hazard.<name>.<walk figure>``) are present."""
    return sorted({split_name(k)[1] for k in figures if split_name(k, 2)[0] == HAZARD_PREFIX})


# ---------------------------------------------------------------------------
# A whole report
@dataclasses.dataclass
class ReportFigures:
    """Every figure of a report."""

    kinematics: KinematicsFigures
    # scenario kind (SCENARIO_KINDS) -> its figures (DynamicsFigures, WalkFigures)
    scenarios: dict = dataclasses.field(default_factory=dict)
    hazards: dict = dataclasses.field(default_factory=dict)  # name -> HazardFigures

    def flatten(self) -> dict:
        """The stored ``name -> value`` map (summary.json "figures")."""
        out = self.kinematics.flatten()
        for kind in SCENARIO_KINDS:
            if kind in self.scenarios:
                out.update(self.scenarios[kind].flatten(kind))
        for name, hazard in self.hazards.items():
            out.update(hazard.flatten(hazard_prefix(name)))
        return out

    @classmethod
    def from_flat(cls, figures: dict) -> "ReportFigures":
        """The typed figures of a stored ``name -> value`` map (a summary's or a
        baseline's "figures"); ``from_flat(f).flatten() == f``.  :class:`KeyError`
        naming a stored name no field holds."""
        out = cls(KinematicsFigures())
        for name, value in figures.items():
            head, *rest = split_name(name)
            if head == "kinematics":
                _unflatten(out.kinematics, rest, value, name)
            elif head in SCENARIO_KINDS:
                kind = SCENARIO_KINDS[head]
                _unflatten(out.scenarios.setdefault(head, kind.figures()), rest, value, name)
            elif head == HAZARD_PREFIX and len(rest) > 1:
                hazard = out.hazards.setdefault(rest[0], HazardFigures(WalkFigures(), False,
                                                                       False))
                if rest[1:] in (["completed"], ["passed"]):
                    setattr(hazard, rest[1], bool(value))
                else:
                    _unflatten(hazard.walk, rest[1:], value, name)
            else:
                raise KeyError(f"figure {name!r}: no stage's figures hold it")
        return out

    def flatten_where(self) -> dict:
        """Stored name -> where the peak occurred (summary.json "figure_where")."""
        out = _where(self.kinematics, "kinematics")
        for kind in SCENARIO_KINDS:
            if kind in self.scenarios:
                out.update(_where(self.scenarios[kind], kind))
        for name, hazard in self.hazards.items():
            out.update(_where(hazard.walk, hazard_prefix(name)))
        return out


def _unflatten(figures, parts: list, value, name: str) -> None:
    fields = {f.name for f in dataclasses.fields(figures) if f.metadata.get("figure", True)}
    if not parts or parts[0] not in fields:
        raise KeyError(f"figure {name!r}: {type(figures).__name__} has no such field")
    field, keys = parts[0], parts[1:]
    if not keys:
        setattr(figures, field, value)
        return
    d = getattr(figures, field)
    for key in keys[:-1]:
        d = d.setdefault(key, {})
    d[keys[-1]] = value


def walk_figures(walk_summary: dict) -> tuple[dict, dict]:
    """Stored figures ``walk.*`` of a walk summary, and where each peak occurred
    (for callers that judge a walk on its own, e.g. a hazard run's limits)."""
    walk = WalkFigures.from_summary(walk_summary)
    return walk.flatten("walk"), _where(walk, "walk")
