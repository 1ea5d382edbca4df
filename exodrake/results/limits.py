"""Safety limits: allowable peak loads of the machine, and the check of a result's
peak loads against them.

A limits file (an example with its basis is ``analyses/limits.yaml``) is loaded
with Drake's typed loader into :class:`Limits`: unknown keys are an error, every
value must be given (the defaults are NaN and rejected), and every joint of the
machine must have a limit.  :func:`check_limits` is pure: the report's figures
(a flat ``name -> value`` dict, :mod:`exodrake.stages.report`) and the limits
in, one :class:`~exodrake.results.check.Check` per limited figure out (its
``name`` the quantity, ``figure`` the figure's name, ``limit`` and ``sense``).

Figure names checked (``<leg>`` is ``left`` or ``right``, ``<joint>`` a key of
:data:`LEG_JOINT_NAMES`):

=====================================  ==========================================
figure                                 limit
=====================================  ==========================================
``fixed.peak_force_N.shaft_A``         ``joint_peak_force_N["shaft_A"]``
``fixed.peak_force_N.<leg>_<joint>``   ``joint_peak_force_N[<joint>]``
``walk.peak_force_N.<leg>_<joint>``    ``joint_peak_force_N[<joint>]``
``fixed.peak_crank_torque_Nm``,        ``shaft_peak_torque_Nm``
``walk.peak_crank_torque_Nm``
``fixed.peak_crank_power_W``,          ``motor_peak_power_W``
``walk.peak_crank_power_W``
``walk.peak_force_N.shaft_A``          ``joint_peak_force_N["shaft_A"]``
``walk.peak_contact_pressure_Pa``      ``contact_peak_pressure_Pa``
``walk.bearings.<pin>.s0``             at least ``required_static_safety_factor``,
                                       or the maker's minimum for the pin's bearing
                                       kind if larger (drawn cups: 3)
``walk.bearings.<pin>.L10_h``          at least ``required_rating_life_h``
=====================================  ==========================================

(``fixed`` and ``walk`` are the scenario kinds of
:data:`exodrake.results.figures.SCENARIO_KINDS`; the contact pressure and the
bearings are limited for the kinds ``on_floor``.)

``<pin>`` is ``shaft_A`` or ``<leg>_<joint>``; the bearing figures are those of
:mod:`exodrake.walking.bearings` from the walk's loads and the bearings named here.
A sprung ankle's pin may have its bearing named here too: reported, not judged
(:data:`REPORTED_JOINT_NAMES` says why).

A figure that is absent (walking not run) is not checked; a figure that is present
but null (the stage could not compute it) fails the check, never passes silently.
"""

# No "from __future__ import annotations" here: Drake's yaml_load_typed reads the
# dataclass field types, and string annotations confuse it.
import dataclasses
import math
from pathlib import Path

from exodrake.machine.topology import LEGS
from exodrake.outputs import UsageError
from exodrake.results.check import Check
from exodrake.walking.bearings import BEARING_KINDS
from exodrake.results.figures import SCENARIO_KINDS, figure_name, hazard_names, \
    hazard_prefix

#: The revolute joints of one leg, as the dynamics names them: hip F and
#: knee L by name, the others by their letter (F6: link 6's pivot, coaxial with F).
LEG_JOINT_NAMES = ("B", "C", "D", "E", "F6", "G", "H", "I", "J", "K", "hip", "knee")
#: Joints not on a leg: the shaft bearing A.
MACHINE_JOINT_NAMES = ("shaft_A",)
#: Pins whose bearing a limits file may name, to be reported but not judged: a
#: sprung ankle's pin M (exodrake.machine.topology.ANKLE_JOINT).  Its pair is
#: sized by the same rule (analyses/size_bearings.py, from the design patient's
#: walk of the sprung reference), but the model does not carry its mass (the
#: sole body is the plate alone, exodrake.machine.mass_properties), so its
#: figures are not those of a machine that has it, as the other pins' are (the
#: fit is repeated with the fitted masses until it no longer changes); and only
#: a sprung geometry has the pin, where the verdict counts a limited figure a
#: report lacks as INCOMPLETE.  Its figures (``walk.bearings.<leg>_ankle.*``,
#: ``walk.peak_force_N.<leg>_ankle``) are in the summary and the report's bearing
#: table, marked "reported, not judged"; it has no force allowable.
REPORTED_JOINT_NAMES = ("ankle",)
#: The scenario kind of a hazard run: each is a walk (exodrake.walking.hazards).
HAZARD_KIND = "walk"


@dataclasses.dataclass
class Bearing:
    """The rolling bearings of one pin, as their maker lists them."""

    designation: str = ""  # e.g. "608" (the maker's designation of one bearing)
    kind: str = "deep_groove_ball"  # a key of exodrake.walking.bearings.BEARING_KINDS
    count: int = 0  # bearings on the pin, sharing its radial load equally [-]
    dynamic_rating_C_N: float = math.nan  # basic dynamic load rating of ONE bearing [N]
    static_rating_C0_N: float = math.nan  # basic static load rating of ONE bearing [N]
    source: str = ""  # the maker's catalogue the ratings come from


@dataclasses.dataclass
class Limits:
    """Allowable peak loads; every value must be given (NaN is rejected)."""

    basis: str = ""  # what the values are based on (free text, shown in the report)
    # Peak resultant pin force per joint, both legs alike [N]; keys: LEG_JOINT_NAMES
    # and MACHINE_JOINT_NAMES, every one of them.
    joint_peak_force_N: dict[str, float] = dataclasses.field(default_factory=dict)
    shaft_peak_torque_Nm: float = math.nan  # peak |crank torque| on the shaft [N m]
    motor_peak_power_W: float = math.nan  # peak |mechanical power| at the shaft [W]
    contact_peak_pressure_Pa: float = math.nan  # peak sole-ground contact pressure [Pa]
    # The bearings of every pin; keys: LEG_JOINT_NAMES and MACHINE_JOINT_NAMES, and
    # optionally REPORTED_JOINT_NAMES (reported, not judged).
    bearings: dict[str, Bearing] = dataclasses.field(default_factory=dict)
    required_static_safety_factor: float = math.nan  # s0 = C0 / peak load, at least [-]
    required_rating_life_h: float = math.nan  # ISO 281 L10h of walking, at least [h]


def _check_joint_keys(table: dict, where: str, need: str, optional=()) -> None:
    """Every key of ``table`` a joint name (or one of ``optional``), and every
    joint a key of it."""
    known = set(LEG_JOINT_NAMES) | set(MACHINE_JOINT_NAMES) | set(optional)
    for key in table:
        if key not in known:
            raise UsageError(f"{where} has unknown joint {key!r}: allowed are "
                             + ", ".join(sorted(known)))
    for key in MACHINE_JOINT_NAMES + LEG_JOINT_NAMES:
        if key not in table:
            raise UsageError(f"{where} lacks joint {key!r}: {need}")


def validate_limits(limits: Limits, source: str = "limits") -> Limits:
    """Every value finite and > 0 and every joint present; :class:`UsageError`
    naming the file, the field, the value and what is allowed."""
    _check_joint_keys(limits.joint_peak_force_N, f"{source}: joint_peak_force_N",
                      "every joint needs a limit in N")
    values = {f"joint_peak_force_N.{k}": v for k, v in limits.joint_peak_force_N.items()}
    values.update(shaft_peak_torque_Nm=limits.shaft_peak_torque_Nm,
                  motor_peak_power_W=limits.motor_peak_power_W,
                  contact_peak_pressure_Pa=limits.contact_peak_pressure_Pa)
    _check_joint_keys(limits.bearings, f"{source}: bearings",
                      "every pin needs its bearing (designation, count, C, C0, source)",
                      optional=REPORTED_JOINT_NAMES)
    for key in MACHINE_JOINT_NAMES + LEG_JOINT_NAMES + tuple(
            k for k in REPORTED_JOINT_NAMES if k in limits.bearings):
        b = limits.bearings[key]
        if not b.designation or not b.source:
            raise UsageError(f"{source}: bearings.{key}: designation and source must be "
                             "given (the maker's designation and catalogue)")
        if b.kind not in BEARING_KINDS:
            raise UsageError(f"{source}: bearings.{key}.kind = {b.kind!r}: allowed are "
                             + ", ".join(BEARING_KINDS))
        if isinstance(b.count, bool) or not isinstance(b.count, int) or b.count < 1:
            raise UsageError(f"{source}: bearings.{key}.count = {b.count!r}: allowed is a "
                             "whole number >= 1")
        values[f"bearings.{key}.dynamic_rating_C_N"] = b.dynamic_rating_C_N
        values[f"bearings.{key}.static_rating_C0_N"] = b.static_rating_C0_N
    values.update(required_static_safety_factor=limits.required_static_safety_factor,
                  required_rating_life_h=limits.required_rating_life_h)
    for name, value in values.items():
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise UsageError(
                f"{source}: {name} = {value!r}: allowed is a finite number > 0 "
                "(missing values are NaN)")
    return limits


def load_limits(path: str | Path) -> Limits:
    """Load and validate a limits YAML file (:class:`UsageError` on any problem)."""
    from pydrake.common.yaml import yaml_load_typed

    path = Path(path)
    if not path.is_file():
        raise UsageError(f"--limits '{path}' does not exist or is not a file")
    _check_numbers(path)
    try:
        limits = yaml_load_typed(schema=Limits, filename=str(path))
    except (RuntimeError, ValueError, TypeError, AssertionError) as e:
        raise UsageError(f"--limits '{path}': {e}") from None
    return validate_limits(limits, source=f"--limits '{path}'")


def _check_numbers(path: Path) -> None:
    """Name the field whose value is not a number (Drake's loader does not)."""
    import yaml

    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise UsageError(f"--limits '{path}': not valid YAML ({e})") from None
    if not isinstance(data, dict):
        raise UsageError(f"--limits '{path}': expected a mapping of limits")
    values = {k: v for k, v in data.items()
              if k not in ("basis", "joint_peak_force_N", "bearings")}
    forces = data.get("joint_peak_force_N", {})
    if isinstance(forces, dict):
        values.update({f"joint_peak_force_N.{k}": v for k, v in forces.items()})
    bearings = data.get("bearings", {})
    if isinstance(bearings, dict):
        for k, b in bearings.items():
            if isinstance(b, dict):
                values.update({f"bearings.{k}.{f}": b[f] for f in
                               ("count", "dynamic_rating_C_N", "static_rating_C0_N")
                               if f in b})
    for name, value in values.items():
        if isinstance(value, str):  # YAML 1.1 reads 1.0e6 (no sign) as text
            try:
                value = float(value)
            except ValueError:
                pass
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise UsageError(f"--limits '{path}': {name} = {value!r}: allowed is a number "
                             "> 0 in SI units")


def _limited(limits: Limits):
    """(scenario kind, figure path, limit, unit, quantity, sense) of every limited
    figure; sense ">=" marks a required minimum (the bearings' s0 and life)."""
    kinds = list(SCENARIO_KINDS.values())
    for kind in kinds:
        for leg in LEGS:
            for joint in LEG_JOINT_NAMES:
                yield (kind.name, ("peak_force_N", f"{leg}_{joint}"),
                       limits.joint_peak_force_N[joint], "N", f"{leg}_{joint} force", "<=")
        yield (kind.name, ("peak_crank_torque_Nm",), limits.shaft_peak_torque_Nm, "N m",
               "shaft torque", "<=")
        yield (kind.name, ("peak_crank_power_W",), limits.motor_peak_power_W, "W",
               "shaft power", "<=")
    for kind in kinds:
        for joint in MACHINE_JOINT_NAMES:
            yield (kind.name, ("peak_force_N", joint), limits.joint_peak_force_N[joint], "N",
                   f"{joint} force", "<=")
    floor = [k.name for k in kinds if k.on_floor]
    for kind in floor:
        yield (kind, ("peak_contact_pressure_Pa",), limits.contact_peak_pressure_Pa, "Pa",
               "contact pressure", "<=")
    pins = [(j, j) for j in MACHINE_JOINT_NAMES] + [
        (f"{leg}_{j}", j) for leg in LEGS for j in LEG_JOINT_NAMES]
    for field, unit, what in (("s0", "-", "s0"), ("L10_h", "h", "L10h")):
        for kind in floor:
            for pin, joint in pins:
                yield (kind, ("bearings", pin, field), required_minimum(limits, joint, field),
                       unit, f"{pin} bearing {what}", ">=")


def required_minimum(limits: Limits, joint: str, field: str) -> float:
    """The least ``s0`` or ``L10_h`` a joint's bearings must have: the file's
    required value, and for s0 at least the maker's minimum for the kind."""
    if field == "L10_h":
        return limits.required_rating_life_h
    kind = BEARING_KINDS[limits.bearings[joint].kind]
    return max(limits.required_static_safety_factor, kind.minimum_static_safety_factor)


def limits_table(limits: Limits) -> dict[str, tuple]:
    """Figure name -> (limit, unit, quantity, sense) for every figure that has a
    limit, in the order they are checked."""
    return {figure_name(kind, *path): (limit, unit, quantity, sense)
            for kind, path, limit, unit, quantity, sense in _limited(limits)}


def check_limits(figures: dict, limits: Limits) -> list[Check]:
    """Every limited figure present in ``figures`` against its limit, in the
    order of :func:`limits_table`; then, for every hazard run present, its
    walking figures ``hazard.<name>.*`` against the walking limits.  Pure."""
    table = {name: (*entry, "") for name, entry in limits_table(limits).items()}
    for hazard in hazard_names(figures):
        for kind, path, limit, unit, quantity, sense in _limited(limits):
            if kind == HAZARD_KIND:
                table[figure_name(hazard_prefix(hazard), *path)] = \
                    (limit, unit, f"{hazard}: {quantity}", sense, hazard)
    out = []
    for name, (limit, unit, quantity, sense, hazard) in table.items():
        if name not in figures:
            continue
        value = figures[name]
        if value is None or (not math.isfinite(float(value)) and not (
                sense == ">=" and float(value) == math.inf)):
            value = None
        method = (f"the report figure {name} against the limits file's "
                  + ("required minimum" if sense == ">=" else "allowable peak"))
        out.append(Check(quantity, None if value is None else float(value), limit, unit,
                         value is not None and (float(value) <= limit if sense == "<="
                                                else float(value) >= limit),
                         method, sense, name, group=hazard))
    return out
