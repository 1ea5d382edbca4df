"""Size every pin's bearings from a walk and write what is fitted.

    python analyses/size_bearings.py --walk DIR [--ankle-walk DIR2] [--write]

DIR is the output folder of the design patient's walk:

    exodrake walk --patient-mass 200 --steps 5 --no-animation --out DIR

(200 kg is the largest patient mass exodrake accepts, exodrake.ranges; the
walk's other settings are the defaults, body-weight support 40 %).  DIR2, the
same walk of the reference with a sprung ankle, gives a sprung ankle's pin M
its duty:

    exodrake walk --patient-mass 200 --steps 5 --no-animation \
        --geometry tests/fixtures/v1_sprung.yaml --out DIR2

Its pair is fitted by the same rule and named in the limits file, reported, not
judged, and not in the fitted bearings the model carries (why:
exodrake.results.limits.REPORTED_JOINT_NAMES).  Only its ankle pins are taken
from DIR2: the linkage's pins are sized on the reference as it is built.  The rule is
exodrake.walking.bearing_sizing (each pin the lightest pair of
analyses/bearing_catalogue.yaml with s0 >= 2, and the maker's minimum, at the
raw walking peak, and L10h >= 3000 h at its equivalent load and speed).  It
prints the fit; with ``--write`` it rewrites

- analyses/bearing_duties.json: the pins' walking duties the fit is made for
  (peak, equivalent load and speed of every pin, both legs) and the walk's
  command, patient and provenance;
- analyses/fitted_bearings.yaml: the fitted bearings of every joint, whose
  masses the model carries (exodrake.machine.mass_properties);
- analyses/limits.yaml: the bearings and the pins' force allowables from the
  fit, the other limits as they were.

The fitted masses move the walking loads a little, so the fit is repeated on a
walk with the fitted bearings until it no longer changes (the tests check that
the committed files agree with the rule on the committed duties).
"""

import argparse
import json
import sys
import textwrap
from pathlib import Path

from exodrake.machine.geometry import REPO_ROOT
from exodrake.machine.topology import ANKLE_JOINT
from exodrake.results.limits import LEG_JOINT_NAMES, MACHINE_JOINT_NAMES, load_limits
from exodrake.walking import bearing_sizing as sizing

CATALOGUE = REPO_ROOT / "analyses" / "bearing_catalogue.yaml"
DUTIES = REPO_ROOT / "analyses" / "bearing_duties.json"
FITTED = REPO_ROOT / "analyses" / "fitted_bearings.yaml"
LIMITS = REPO_ROOT / "analyses" / "limits.yaml"
#: The shaft's bearing seat: the 25 mm shaft tube (exodrake.machine.mass_properties) [m].
SHAFT_BORE_M = 0.025


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--walk", type=Path, help="output folder of exodrake walk "
                        "(default: the duties committed in analyses/bearing_duties.json)")
    parser.add_argument("--ankle-walk", type=Path, help="output folder of the same walk "
                        "of the sprung reference, for the ankle pin (default: the ankle "
                        "duties committed in analyses/bearing_duties.json)")
    parser.add_argument("--write", action="store_true",
                        help="rewrite the duties, the fitted bearings and the limits file")
    args = parser.parse_args(argv)

    limits = load_limits(LIMITS)
    catalogue = sizing.load_catalogue(CATALOGUE)
    committed = json.loads(DUTIES.read_text())
    record = duties_record(args.walk) if args.walk else committed
    ankle = ankle_record(args.ankle_walk, record) if args.ankle_walk \
        else committed.get("ankle")
    if ankle is not None:
        record = {**record, "ankle": ankle}
    duties = sizing.duties_from_walk(record["duties"])
    fits = sizing.fit_machine(duties, catalogue, limits.required_static_safety_factor,
                              limits.required_rating_life_h, SHAFT_BORE_M)
    ankle_fit = fit_ankle(ankle, catalogue, limits) if ankle is not None else None
    print("\n".join(line[1:] for line in sizing.fit_table(fits)))
    print(f"total bearing mass {machine_bearing_mass_kg(fits):.3f} kg (both legs, shaft)")
    if ankle_fit is not None:
        print("sprung ankle, reported, not judged, not in the model:")
        print("\n".join(line[1:] for line in sizing.fit_table({"ankle": ankle_fit})))
    if args.write:
        DUTIES.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
        FITTED.write_text(fitted_bearings_yaml(fits, record))
        LIMITS.write_text(limits_yaml(fits, limits, record, ankle_fit))
        print(f"wrote {DUTIES.name}, {FITTED.name}, {LIMITS.name}")
    return 0


def duties_record(walk_dir: Path) -> dict:
    """The duties of every pin from a walk's summary.json, with what walked."""
    summary = json.loads((walk_dir / "summary.json").read_text())
    config = summary["configuration"]
    if config.get("hazard"):
        sys.exit(f"--walk {walk_dir}: a hazard run ({config['hazard']}); size from a "
                 "nominal walk")
    return {
        "walk_command": (f"exodrake walk --patient-mass {config['patient_mass_kg']:g} "
                         f"--steps {summary['steps']} --no-animation --out DIR"),
        "patient_mass_kg": config["patient_mass_kg"],
        "body_weight_support_percent": config["body_weight_support_percent"],
        "steps": summary["steps"],
        "provenance": summary["provenance"],
        "duties": {pin: {k: b[k] for k in ("peak_load_N", "equivalent_load_N",
                                           "equivalent_speed_rpm")}
                   for pin, b in sorted(summary["bearings"].items())},
    }


def ankle_record(walk_dir: Path, record: dict) -> dict:
    """A sprung ankle's pins' duties from the sprung reference's walk, which must
    walk the same patient and support as ``record``'s."""
    walk = duties_record(walk_dir)
    for key in ("patient_mass_kg", "body_weight_support_percent", "steps"):
        if walk[key] != record[key]:
            sys.exit(f"--ankle-walk {walk_dir}: {key} = {walk[key]!r}, the sizing walk's "
                     f"is {record[key]!r}: walk the same patient and settings")
    summary = json.loads((walk_dir / "summary.json").read_text())
    geometry = summary["provenance"]["geometry_file"]
    walk["walk_command"] = walk["walk_command"].replace(
        " --out DIR", f" --geometry {geometry} --out DIR")
    walk["duties"] = {pin: d for pin, d in walk["duties"].items()
                      if pin.endswith("_" + ANKLE_JOINT[0])}
    if not walk["duties"]:
        sys.exit(f"--ankle-walk {walk_dir}: its summary has no ankle pin: walk a "
                 "geometry with a sprung ankle")
    return walk


def fit_ankle(ankle: dict, catalogue, limits) -> "sizing.PinFit":
    """The pair the rule fits to a sprung ankle's pins (a leg pin's bores)."""
    duties = sizing.duties_from_walk(ankle["duties"])[ANKLE_JOINT[0]]
    return sizing.fit_joint(ANKLE_JOINT[0], duties, catalogue,
                            limits.required_static_safety_factor,
                            limits.required_rating_life_h)


def machine_bearing_mass_kg(fits: dict) -> float:
    """Bearings of both legs and the shaft [kg]."""
    return sum(f.pair_mass_kg * (1 if j in MACHINE_JOINT_NAMES else 2)
               for j, f in fits.items())


def walk_basis(record: dict) -> str:
    return (f"the walk of a {record['patient_mass_kg']:g} kg patient "
            f"({record['steps']} steps, body-weight support "
            f"{record['body_weight_support_percent']:g} %, "
            f"`{record['walk_command']}`, geometry sha256 "
            f"{record['provenance']['geometry_sha256'][:12]})")


def fitted_bearings_yaml(fits: dict, record: dict) -> str:
    """analyses/fitted_bearings.yaml: every joint's fitted bearings."""
    lines = [
        "# The bearings fitted to every pin of the machine: GENERATED by",
        "# `python analyses/size_bearings.py --walk DIR --write` from",
        "# analyses/bearing_catalogue.yaml and the duties in analyses/bearing_duties.json;",
        "# do not edit.  One bearing's figures; `count` of them per pin, both legs alike.",
        "# The model carries their masses at the pins (exodrake.machine.mass_properties:",
        "# each pin's pair in the boss of the joint's distal link, the shaft's in the",
        "# frame), and analyses/limits.yaml names the same bearings.",
        *textwrap.wrap(f"Sized for {walk_basis(record)}:", 84, initial_indent="# ",
                       subsequent_indent="# "),
        *sizing.fit_table(fits),
        "bearings:",
        *[sizing.fitted_bearing_line(j, fits[j]) for j in MACHINE_JOINT_NAMES + LEG_JOINT_NAMES],
    ]
    return "\n".join(lines) + "\n"


#: The limits file's text around the generated parts; {fit}, {forces}, {bearings}
#: and {basis} are filled in.
LIMITS_TEMPLATE = """\
# Safety limits for `exodrake report --limits` and `exodrake check --limits`.
#
# Allowable PEAK loads of the machine, SI units.  Loaded with Drake's typed YAML
# loader into exodrake.results.limits.Limits: an unknown key is an error, every
# value must be given and > 0, and every joint must have a limit.  A joint's limit
# applies to both legs, in the fixed-frame and in the walking results alike.
#
# The pins' bearings and force allowables are GENERATED by
# `python analyses/size_bearings.py --walk DIR --write` (the sizing rule of
# exodrake.walking.bearing_sizing on analyses/bearing_catalogue.yaml); do not edit
# them by hand.  The other limits are design allowables of assumed components, not
# figures from the paper (which gives none) and not tuned to any result; each names
# the component it assumes and the rating it comes from.
#
# Bearings: every pin turns on `count` bearings sharing its load; the figures are
#   the maker's for ONE bearing (exodrake.walking.bearings turns them into the pin's
#   ratings: C_pin = count^0.7 C for ball and count^(7/9) C for roller bearings,
#   C0_pin = count C0).  Each pin has the lightest pair of the catalogue with a
#   static safety factor s0 = C0_pin / peak load of at least the required 2 (SKF's
#   guideline for high demands on smooth running and for shock loads; a patient
#   stumbling is one), and at least the maker's minimum for the kind (drawn cup
#   needle roller bearings: 3, NTN), and an ISO 281 basic rating life of at least
#   the required 3000 h of walking (the upper end of SKF's guideline specification
#   life for "technical equipment for medical use", 300-3000 operating hours; SKF
#   rolling bearings catalogue, "Selecting bearing size"), at
{basis}.
#   The peak is the raw walking peak, the figure these limits judge; it moves with
#   the sole's contact model (modulus x5: knee +97 %, shared/reference/
#   walk-measurements.md), so a bearing is sized for this contact model.
#   What is fitted (pair mass, governing peak, s0 and its minimum, shortest L10h):
{fit}
# Pin force allowables: the fitted pair's static rating over the s0 the rule
#   requires of it, count x C0 / s0 (608 pair at s0 2: 1370 N).
# Shaft torque: the gearhead is the weakest part of the drive.  The model assumes a
#   100 W brushless motor with a planetary head (1.5 kg together); a 52 mm planetary
#   gearhead of that class is rated 30 N m continuous and 45 N m intermittent output
#   torque (maxon GP 52 C data sheet).  The peak is held to the intermittent rating:
#       limit = 45 N m.  (The shaft itself, a 25 x 3 mm steel tube of S235, yields in
#   torsion at about 280 N m: tau_y = 0.577 x 235 MPa times the polar section modulus
#   pi (D^4 - d^4) / (16 D) = 2.04e-6 m^3; it is not the limit.)
# Motor power: the assumed motor's rated output, 100 W.  Peak mechanical power at
#   the shaft is held to it (a conservative choice: brushless motors tolerate short
#   overloads, which this limit does not rely on).
# Contact pressure: the sole's rubber pad (the compliant hydroelastic layer of the
#   model: Shore A 50 outsole rubber, E = 2.46 MPa by Gent, hydroelastic modulus 0.98 MPa;
#   exodrake.model.sole_contact.SOLE_CONTACT).  Solid, unreinforced pads of such soft rubber are
#   commonly worked at about 1 MPa average compressive stress; the peak of the
#   hydroelastic pressure field is held to 1.0 MPa (assumed; use the pad supplier's
#   figure).
basis: >-
  Design allowables (analyses/limits.yaml): pin bearings sized from the catalogue
  for {basis_short}, a 52 mm planetary gearhead (45 N m intermittent), a 100 W
  motor, a soft (Shore A 50) rubber sole pad (1 MPa).
joint_peak_force_N:
{forces}
shaft_peak_torque_Nm: {torque!r}
motor_peak_power_W: {power!r}
contact_peak_pressure_Pa: {pressure!r}
bearings:
{bearings}
required_static_safety_factor: {s0!r}
required_rating_life_h: {life!r}
"""


def limits_yaml(fits: dict, limits, record: dict, ankle_fit=None) -> str:
    """analyses/limits.yaml with the fit's bearings and pin allowables, and a
    sprung ankle's pair (``ankle_fit``, reported, not judged: no allowable)."""
    joints = MACHINE_JOINT_NAMES + LEG_JOINT_NAMES
    fit = sizing.fit_table(fits)
    bearings = [sizing.limits_bearing_line(j, fits[j]) for j in joints]
    if ankle_fit is not None:
        fit += ["# A sprung ankle's pin M: the same rule, reported, not judged (no force",
                "#   allowable; the model does not carry its mass: exodrake.results.limits.",
                "#   REPORTED_JOINT_NAMES), at",
                *textwrap.wrap(walk_basis(record["ankle"]) + ":", 82, initial_indent="#   ",
                               subsequent_indent="#   "),
                *sizing.fit_table({ANKLE_JOINT[0]: ankle_fit})]
        bearings.append(sizing.limits_bearing_line(ANKLE_JOINT[0], ankle_fit))
    return LIMITS_TEMPLATE.format(
        basis="\n".join(textwrap.wrap(walk_basis(record), 82, initial_indent="#   ",
                                       subsequent_indent="#   ")),
        basis_short=f"a {record['patient_mass_kg']:g} kg patient walking",
        fit="\n".join(fit),
        forces="\n".join(f"  {j}: {round(sizing.pin_allowable_peak_N(fits[j]), 3)!r}"
                         for j in joints),
        bearings="\n".join(bearings),
        torque=limits.shaft_peak_torque_Nm, power=limits.motor_peak_power_W,
        pressure=limits.contact_peak_pressure_Pa, s0=limits.required_static_safety_factor,
        life=limits.required_rating_life_h)


if __name__ == "__main__":
    sys.exit(main())
