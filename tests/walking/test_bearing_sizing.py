"""Bearing sizing (exodrake.walking.bearing_sizing): the rule on tiny catalogues
with exact expectations, s0 and L10h by hand from catalogue values, the
committed catalogue's rows, and the committed limits and fitted bearings against
the rule on the committed duties."""

from __future__ import annotations

import importlib.util
import json
import math

import pytest

from exodrake.machine.geometry import REPO_ROOT
from exodrake.machine.pin_bearings import FITTED_BEARINGS_FILE, load_fitted_bearings
from exodrake.outputs import UsageError
from exodrake.results.limits import LEG_JOINT_NAMES, MACHINE_JOINT_NAMES, load_limits
from exodrake.scenario import DEFAULT_LIMITS_FILE
from exodrake.walking import bearing_sizing as sizing
from exodrake.walking import bearings as iso281

CATALOGUE_FILE = REPO_ROOT / "analyses" / "bearing_catalogue.yaml"
DUTIES_FILE = REPO_ROOT / "analyses" / "bearing_duties.json"


def row(designation, C0, mass, C=None, kind="deep_groove_ball", bore=0.010):
    return sizing.CatalogueBearing(
        designation=designation, kind=kind, bore_m=bore, outer_diameter_m=bore + 0.01,
        width_m=0.008, dynamic_rating_C_N=C if C is not None else 2.0 * C0,
        static_rating_C0_N=C0, mass_kg=mass, source="test")


def duty(peak, P=100.0, rpm=10.0, pin="left_X"):
    return sizing.PinDuty(pin=pin, peak_load_N=peak, equivalent_load_N=P,
                          equivalent_speed_rpm=rpm)


def test_the_lightest_qualifying_pair_wins():
    """A pair of C0 1000 N at 1000 N peak has s0 2.0 (qualifies); of 900 N, 1.8
    (does not).  Of the qualifying, the lighter wins, however strong the other."""
    catalogue = sizing.BearingCatalogue([
        row("weak-light", 900.0, 0.001), row("just", 1000.0, 0.010),
        row("strong-heavy", 5000.0, 0.050)])
    fit = sizing.fit_joint("X", [duty(1000.0)], catalogue, 2.0, 1.0)
    assert fit.bearing.designation == "just"
    assert fit.s0 == pytest.approx(2.0, rel=1e-15)
    assert fit.pair_mass_kg == pytest.approx(0.020, rel=1e-15)


def test_every_duty_of_the_joint_must_be_met_and_the_worst_governs():
    catalogue = sizing.BearingCatalogue([row("a", 1000.0, 0.010), row("b", 1500.0, 0.020)])
    fit = sizing.fit_joint("X", [duty(900.0, pin="left_X"), duty(1400.0, pin="right_X")],
                           catalogue, 2.0, 1.0)
    assert fit.bearing.designation == "b"  # a: s0 2000 / 1400 = 1.43 on the right
    assert fit.governing_pin == "right_X"
    assert fit.s0 == pytest.approx(3000.0 / 1400.0, rel=1e-15)


def test_equal_mass_goes_to_the_larger_s0_then_the_designation():
    catalogue = sizing.BearingCatalogue([row("z", 1200.0, 0.01), row("y", 1100.0, 0.01),
                                         row("x", 1100.0, 0.01)])
    assert sizing.fit_joint("X", [duty(1000.0)], catalogue, 2.0, 1.0).bearing.designation \
        == "z"
    catalogue = sizing.BearingCatalogue([row("y", 1100.0, 0.01), row("x", 1100.0, 0.01)])
    assert sizing.fit_joint("X", [duty(1000.0)], catalogue, 2.0, 1.0).bearing.designation \
        == "x"


def test_the_makers_minimum_s0_of_a_drawn_cup_binds():
    """NTN: a drawn cup needs s0 >= 3.  A light cup at s0 2.5 is passed over for
    a heavier ball bearing at s0 2.0; at s0 3.0 the cup wins."""
    ball = row("ball", 1000.0, 0.010)
    cup = row("cup", 1250.0, 0.004, kind="drawn_cup_needle")
    fit = sizing.fit_joint("X", [duty(1000.0)], sizing.BearingCatalogue([ball, cup]), 2.0, 1.0)
    assert fit.bearing.designation == "ball"
    cup = row("cup", 1500.0, 0.004, kind="drawn_cup_needle")
    fit = sizing.fit_joint("X", [duty(1000.0)], sizing.BearingCatalogue([ball, cup]), 2.0, 1.0)
    assert fit.bearing.designation == "cup" and fit.s0_required == 3.0


def test_the_life_requirement_binds():
    """Pair of C 1000 N (ball: C_pin = 2^0.7 x 1000 = 1624.5 N) at P = 1624.5 N:
    L10 = 1 million revolutions, 1e6 / (60 x 10 r/min) = 1666.7 h < 3000 h."""
    C_pin = 1000.0 * 2 ** 0.7
    weak = row("weak", 5000.0, 0.001, C=1000.0)
    strong = row("strong", 5000.0, 0.002, C=2000.0)
    d = duty(100.0, P=C_pin, rpm=10.0)
    assert sizing.pin_figures(weak, 2, d)[1] == pytest.approx(1e6 / 600.0, rel=1e-12)
    fit = sizing.fit_joint("X", [d], sizing.BearingCatalogue([weak, strong]), 2.0, 3000.0)
    assert fit.bearing.designation == "strong"
    assert fit.L10_h == pytest.approx(1e6 / 600.0 * 2.0 ** 3, rel=1e-12)


def test_no_qualifying_bearing_names_the_pin_and_its_load():
    catalogue = sizing.BearingCatalogue([row("a", 1000.0, 0.01)])
    with pytest.raises(UsageError, match=r"joint 'C'.*right_C's walking peak 5000 N"):
        sizing.fit_joint("C", [duty(100.0, pin="left_C"), duty(5000.0, pin="right_C")],
                         catalogue, 2.0, 1.0)


def test_a_bore_outside_the_range_is_not_fitted():
    catalogue = sizing.BearingCatalogue([row("d25", 9000.0, 0.001, bore=0.025),
                                         row("d20", 3000.0, 0.01, bore=0.020)])
    assert sizing.fit_joint("X", [duty(1000.0)], catalogue, 2.0, 1.0).bearing.designation \
        == "d20"
    fit = sizing.fit_joint("shaft_A", [duty(1000.0)], catalogue, 2.0, 1.0,
                           bore_range_m=(0.025, 0.025))
    assert fit.bearing.designation == "d25"


def test_s0_and_life_by_hand_from_the_catalogue():
    """608 (SKF: C 3.45 kN, C0 1.37 kN) and HK1010 (NTN: Cr 4.5 kN, Cor 5.1 kN)
    pairs at 1000 N peak, 500 N equivalent load, 5 r/min, by hand."""
    rows = {b.designation: b for b in sizing.load_catalogue(CATALOGUE_FILE).bearings}
    d = duty(1000.0, P=500.0, rpm=5.0)
    s0, life = sizing.pin_figures(rows["608"], 2, d)
    assert s0 == pytest.approx(2 * 1370.0 / 1000.0, rel=1e-15)
    assert life == pytest.approx(1e6 / (60 * 5.0) * (3450.0 * 2 ** 0.7 / 500.0) ** 3,
                                 rel=1e-12)
    s0, life = sizing.pin_figures(rows["HK1010"], 2, d)
    assert s0 == pytest.approx(2 * 5100.0 / 1000.0, rel=1e-15)
    assert life == pytest.approx(
        1e6 / (60 * 5.0) * (4500.0 * 2 ** (7 / 9) / 500.0) ** (10 / 3), rel=1e-12)


def test_catalogue_rows_are_sourced_and_physical():
    catalogue = sizing.load_catalogue(CATALOGUE_FILE)
    names = {b.designation for b in catalogue.bearings}
    assert {"608", "6000", "6004", "6200", "6204", "61800", "61804"} <= names
    for b in catalogue.bearings:
        assert " p. " in b.source, b.designation  # every row names its page
        assert b.outer_diameter_m > b.bore_m and b.mass_kg > 0
        # A ring of steel (7850 kg/m^3) as large as the bearing outweighs it:
        # the catalogue's masses are of the right order (not, say, in grams).
        ring = 7850.0 * math.pi / 4 * (b.outer_diameter_m ** 2 - b.bore_m ** 2) * b.width_m
        assert 0.2 * ring < b.mass_kg < ring, b.designation


def test_a_bad_catalogue_row_is_refused_naming_it(tmp_path):
    text = CATALOGUE_FILE.read_text().replace("kind: deep_groove_ball, bore_m: 0.008",
                                              "kind: plain, bore_m: 0.008", 1)
    bad = tmp_path / "catalogue.yaml"
    bad.write_text(text)
    with pytest.raises(UsageError, match=r"bearings\[0\] \(608\): kind = 'plain'"):
        sizing.load_catalogue(bad)


def _committed_fit():
    record = json.loads(DUTIES_FILE.read_text())
    limits = load_limits(DEFAULT_LIMITS_FILE)
    spec = importlib.util.spec_from_file_location(
        "size_bearings", REPO_ROOT / "analyses" / "size_bearings.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    fits = sizing.fit_machine(sizing.duties_from_walk(record["duties"]),
                              sizing.load_catalogue(CATALOGUE_FILE),
                              limits.required_static_safety_factor,
                              limits.required_rating_life_h, script.SHAFT_BORE_M)
    return record, limits, fits


def test_the_limits_file_is_what_the_rule_gives_for_the_committed_duties():
    """analyses/limits.yaml names, for every joint, the pair the rule fits to the
    committed walking duties, and its force allowable is that pair's count x C0
    over the s0 the rule asks of it."""
    record, limits, fits = _committed_fit()
    assert record["patient_mass_kg"] == 200.0  # the largest the ranges accept
    assert sorted(fits) == sorted(MACHINE_JOINT_NAMES + LEG_JOINT_NAMES)
    for joint, fit in fits.items():
        b = limits.bearings[joint]
        assert (b.designation, b.kind, b.count) == (fit.bearing.designation,
                                                    fit.bearing.kind, fit.count), joint
        assert b.dynamic_rating_C_N == fit.bearing.dynamic_rating_C_N
        assert b.static_rating_C0_N == fit.bearing.static_rating_C0_N
        assert limits.joint_peak_force_N[joint] == pytest.approx(
            fit.count * fit.bearing.static_rating_C0_N / fit.s0_required, rel=1e-6)
        # The fit meets the rule at every committed duty.
        assert fit.s0 >= fit.s0_required and fit.L10_h >= limits.required_rating_life_h


def test_the_model_carries_the_fitted_bearings():
    _, _, fits = _committed_fit()
    fitted = load_fitted_bearings(FITTED_BEARINGS_FILE)
    for joint, fit in fits.items():
        f = fitted[joint]
        assert (f.designation, f.count, f.mass_kg) == (
            fit.bearing.designation, fit.count, fit.bearing.mass_kg), joint


def test_the_limits_file_names_the_rules_ankle_bearing_for_the_committed_ankle_duties():
    """A sprung ankle's pin M: the pair the same rule fits to the committed duties
    of the design patient's walk of the sprung reference (both legs), named in the
    limits file with no force allowable, and not among the bearings the model
    carries (reported, not judged: exodrake.results.limits.REPORTED_JOINT_NAMES)."""
    record, limits, _ = _committed_fit()
    ankle = record["ankle"]
    for key in ("patient_mass_kg", "body_weight_support_percent", "steps"):
        assert ankle[key] == record[key], key  # the same patient and walk
    assert "--geometry tests/fixtures/v1_sprung.yaml" in ankle["walk_command"]
    duties = sizing.duties_from_walk(ankle["duties"])
    assert sorted(duties) == ["ankle"]
    assert sorted(d.pin for d in duties["ankle"]) == ["left_ankle", "right_ankle"]
    fit = sizing.fit_joint("ankle", duties["ankle"], sizing.load_catalogue(CATALOGUE_FILE),
                           limits.required_static_safety_factor,
                           limits.required_rating_life_h)
    b = limits.bearings["ankle"]
    assert (b.designation, b.kind, b.count) == (fit.bearing.designation, fit.bearing.kind,
                                                fit.count)
    assert (b.dynamic_rating_C_N, b.static_rating_C0_N) == (
        fit.bearing.dynamic_rating_C_N, fit.bearing.static_rating_C0_N)
    assert fit.s0 >= fit.s0_required == 3.0 and fit.L10_h >= limits.required_rating_life_h
    assert "ankle" not in limits.joint_peak_force_N
    assert "ankle" not in load_fitted_bearings(FITTED_BEARINGS_FILE)


def test_pin_ratings_of_the_kinds():
    """ISO 281: i bearings as a unit rate i^0.7 C (ball), i^(7/9) C (roller); C0 x i."""
    assert iso281.pin_dynamic_rating_N(1000.0, 2, iso281.BEARING_KINDS[
        "deep_groove_ball"].pair_rating_exponent) == pytest.approx(1624.50479, rel=1e-8)
    assert iso281.pin_dynamic_rating_N(1000.0, 2, iso281.BEARING_KINDS[
        "drawn_cup_needle"].pair_rating_exponent) == pytest.approx(1714.48797, rel=1e-8)
