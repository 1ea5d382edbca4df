"""The human-leg mass model: tables as published, input validation with exact
messages, exact linearity in patient mass, placement on the exoskeleton links,
and the leg-fit warning."""

import math
import re

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed

from exodrake.machine.anthropometry import (
    ANTHROPOMETRIC_TABLES, PatientConfig, exoskeleton_segment_lengths_m, fit_warnings,
    human_segments, human_segments_per_kg, validate_patient)
from exodrake.machine.geometry import LegGeometry, load_geometry
from exodrake.machine.mass_properties import SOLE_THICKNESS_M
from exodrake.outputs import UsageError
from tests.helpers import handmade_geometry


GEOMETRIES = ["hand", "reference"]


@pytest.fixture(scope="module", params=GEOMETRIES)
def geometry(request) -> LegGeometry:
    if request.param == "reference":
        return load_geometry()
    return handmade_geometry()


# Values transcribed independently from shared/reference/anthropometrics.md:
# (mass fraction, CoM fraction, Rg about CoM for flexion-extension).
WINTER = {"thigh": (0.100, 0.433, 0.323), "shank": (0.0465, 0.433, 0.302),
          "foot": (0.0145, 0.50, 0.475)}
# de Leva: (mass %, CoM %, Rg sagittal %, Rg transverse %, Rg longitudinal %).
DELEVA = {
    "deleva1996-female": {"thigh": (14.78, 36.12, 36.9, 36.4, 16.2),
                          "shank": (4.81, 43.52, 26.7, 26.3, 9.2),
                          "foot": (1.29, 40.14, 29.9, 27.9, 13.9)},
    "deleva1996-male": {"thigh": (14.16, 40.95, 32.9, 32.9, 14.9),
                        "shank": (4.33, 43.95, 25.1, 24.6, 10.2),
                        "foot": (1.37, 44.15, 25.7, 24.5, 12.4)},
}


def test_tables_match_the_reference_sheet():
    assert set(ANTHROPOMETRIC_TABLES) == {"winter2009", "deleva1996-male", "deleva1996-female"}
    w = ANTHROPOMETRIC_TABLES["winter2009"]
    for seg, (mass, com, rg) in WINTER.items():
        p = w.segments[seg]
        assert (p.mass_fraction, p.com_fraction, p.rg_ml, p.rg_ap) == (mass, com, rg, rg)
    assert w.foot_length_per_height == 0.152
    for name, table in DELEVA.items():
        for seg, (mass, com, sag, trans, lon) in table.items():
            p = ANTHROPOMETRIC_TABLES[name].segments[seg]
            got = (p.mass_fraction, p.com_fraction, p.rg_ap, p.rg_ml, p.rg_long)
            np.testing.assert_allclose(got, np.array([mass, com, sag, trans, lon]) / 100,
                                       rtol=0, atol=1e-12)
    assert ANTHROPOMETRIC_TABLES["deleva1996-male"].foot_length_per_height == 0.2581 / 1.741
    assert ANTHROPOMETRIC_TABLES["deleva1996-female"].foot_length_per_height == 0.2283 / 1.735


@pytest.mark.parametrize("name, leg_fraction", [
    ("winter2009", 0.100 + 0.0465 + 0.0145),
    ("deleva1996-male", 0.1416 + 0.0433 + 0.0137),
    ("deleva1996-female", 0.1478 + 0.0481 + 0.0129)])
def test_leg_mass_is_the_tables_sum(geometry, name, leg_fraction):
    seg = human_segments(PatientConfig(80.0, 1.75, name), geometry)
    assert sum(s.mass_kg for s in seg.values()) == pytest.approx(80.0 * leg_fraction, rel=1e-14)


def test_patient_loads_from_yaml_with_defaults():
    p = yaml_load_typed(schema=PatientConfig, data="patient_mass_kg: 70")
    assert (p.patient_mass_kg, p.patient_height_m, p.anthropometry) == (70.0, 1.75, "winter2009")
    assert validate_patient(p) is p


@pytest.mark.parametrize("mass, shown", [
    (math.nan, "nan (missing)"), (0.0, "0.0"), (-5.0, "-5.0"), (29.9, "29.9"),
    (200.5, "200.5"), (math.inf, "inf"), ("75", "'75'")])
def test_bad_mass_is_rejected_with_option_value_and_range(mass, shown):
    with pytest.raises(UsageError, match=re.escape(
            f"--patient-mass = {shown}: allowed is a number in [30, 200] kg")):
        validate_patient(PatientConfig(patient_mass_kg=mass))


def test_missing_mass_is_rejected():
    with pytest.raises(UsageError, match=re.escape(
            "--patient-mass = nan (missing): allowed is a number in [30, 200] kg")):
        human_segments(PatientConfig(), None)


@pytest.mark.parametrize("height, shown", [
    (math.nan, "nan (missing)"), (0.0, "0.0"), (1.19, "1.19"), (2.2, "2.2")])
def test_bad_height_is_rejected_with_option_value_and_range(height, shown):
    with pytest.raises(UsageError, match=re.escape(
            f"--patient-height = {shown}: allowed is a number in [1.2, 2.1] m")):
        validate_patient(PatientConfig(70.0, height))


def test_unknown_table_names_the_option_the_value_and_the_choices():
    with pytest.raises(UsageError, match=re.escape(
            "--anthropometry = 'dempster': allowed is one of winter2009, "
            "deleva1996-male, deleva1996-female")):
        validate_patient(PatientConfig(70.0, 1.75, "dempster"))


def test_range_ends_are_accepted():
    for m, h in ((30.0, 1.2), (200.0, 2.1)):
        validate_patient(PatientConfig(m, h))


@pytest.mark.parametrize("name", list(ANTHROPOMETRIC_TABLES))
def test_exactly_linear_in_patient_mass(geometry, name):
    per_kg = human_segments_per_kg(1.68, name, geometry)
    for m in (30.0, 61.3, 200.0):
        seg = human_segments(PatientConfig(m, 1.68, name), geometry)
        for s in seg:
            assert seg[s].mass_kg == m * per_kg[s].mass_kg
            np.testing.assert_array_equal(seg[s].I_Bcm_B, m * per_kg[s].I_Bcm_B)
            np.testing.assert_array_equal(seg[s].p_BoBcm_B, per_kg[s].p_BoBcm_B)


def test_segments_lie_on_the_exoskeleton_lines(geometry):
    H, m = 1.80, 75.0
    seg = human_segments(PatientConfig(m, H), geometry)
    lengths = exoskeleton_segment_lengths_m(geometry)
    for name, end in (("thigh", geometry.points.L_on_FG), ("shank", geometry.points.M_on_LK)):
        frac, rg = WINTER[name][1], WINTER[name][2]
        l = lengths[name]
        uv = end.array()
        np.testing.assert_allclose(seg[name].p_BoBcm_B, [frac * uv[0], 0.0, frac * uv[1]],
                                   rtol=0, atol=1e-15)
        assert seg[name].I_planar_kg_m2 == pytest.approx(WINTER[name][0] * m * (rg * l) ** 2,
                                                         rel=1e-13)
        # Symmetric, and the longitudinal axis (along the segment) is principal.
        I = seg[name].I_Bcm_B
        np.testing.assert_allclose(I, I.T, atol=1e-15)
        e = np.array([uv[0], 0.0, uv[1]]) / l
        np.testing.assert_allclose(I @ e, (e @ I @ e) * e, atol=1e-14)
    foot = seg["foot"]
    assert foot.p_BoBcm_B == pytest.approx([0.0, 0.0, SOLE_THICKNESS_M / 2 + 0.039 * H / 2])
    assert foot.I_planar_kg_m2 == pytest.approx(0.0145 * m * (0.475 * 0.152 * H) ** 2)


def test_deleva_uses_the_transverse_radius_for_flexion(geometry):
    seg = human_segments(PatientConfig(73.0, 1.741, "deleva1996-male"), geometry)
    l = exoskeleton_segment_lengths_m(geometry)["shank"]
    assert seg["shank"].I_planar_kg_m2 == pytest.approx(0.0433 * 73.0 * (0.246 * l) ** 2)
    foot = seg["foot"]
    assert foot.p_BoBcm_B[0] == pytest.approx((0.4415 - 0.5) * 0.2581)  # H = H_ref
    assert foot.I_Bcm_B[0, 0] == pytest.approx(0.0137 * 73.0 * (0.124 * 0.2581) ** 2)


def test_fit_warning_for_a_short_patient_only(geometry):
    assert fit_warnings(PatientConfig(75.0, 1.75), geometry) == []
    warnings = fit_warnings(PatientConfig(40.0, 1.2), geometry)
    assert len(warnings) == 2
    assert "thigh" in warnings[0] and "shank" in warnings[1]
    assert all("does not fit" in w and "1.20 m" in w for w in warnings)
