"""The geometry's ankle block: kinds, units, ranges, and errors that name the field."""

import math

import pytest

from exodrake.machine.geometry import (
    ANKLE_RANGES, NORMAL_GAIT_ANKLE_RANGE_DEG, Ankle, GeometryError, geometry_to_yaml,
    load_geometry, validate_ankle)
from tests.helpers import reference_geometry

STOP_ROUNDING_DEG = 1.0  # the default stops are the normal-gait range rounded outward by < 1 deg


def _write_with_ankle(tmp_path, block: str):
    text = geometry_to_yaml(reference_geometry())
    head, _, _ = text.partition("ankle:\n")
    path = tmp_path / "ankle.yaml"
    path.write_text(head + "ankle:\n" + block)
    return path


def test_reference_geometry_keeps_the_rigid_ankle():
    assert load_geometry().ankle == Ankle()
    assert load_geometry().ankle.kind == "rigid"


def test_sprung_ankle_round_trips_through_yaml(tmp_path):
    path = _write_with_ankle(tmp_path, "  kind: sprung\n  stiffness_Nm_rad: 35.5\n"
                             "  damping_Nm_s_rad: 1.25\n  neutral_angle_rad: 0.05\n"
                             "  lower_stop_rad: -0.3\n  upper_stop_rad: 0.2\n")
    g = load_geometry(path)
    assert g.ankle == Ankle("sprung", 35.5, 1.25, 0.05, -0.3, 0.2)
    again = tmp_path / "again.yaml"
    again.write_text(geometry_to_yaml(g))
    assert load_geometry(again) == g


def test_a_partial_ankle_block_takes_the_defaults(tmp_path):
    g = load_geometry(_write_with_ankle(tmp_path, "  kind: sprung\n"))
    assert g.ankle == Ankle(kind="sprung")


def test_default_stops_hold_the_normal_gait_ankle_range():
    low_deg, high_deg = (math.degrees(Ankle().lower_stop_rad),
                         math.degrees(Ankle().upper_stop_rad))
    assert low_deg <= NORMAL_GAIT_ANKLE_RANGE_DEG[0] < low_deg + STOP_ROUNDING_DEG
    assert high_deg - STOP_ROUNDING_DEG < NORMAL_GAIT_ANKLE_RANGE_DEG[1] <= high_deg


def test_unknown_ankle_kind_names_the_allowed_kinds(tmp_path):
    with pytest.raises(GeometryError, match=r"'ankle\.kind' = 'springy': allowed values are "
                                            r"rigid, sprung"):
        load_geometry(_write_with_ankle(tmp_path, "  kind: springy\n"))


def test_unknown_ankle_key_is_named(tmp_path):
    with pytest.raises(GeometryError, match=r"'ankle\.stiffness_Nm_deg' is unknown: allowed "
                                            r"keys here are damping_Nm_s_rad, kind"):
        load_geometry(_write_with_ankle(tmp_path, "  stiffness_Nm_deg: 1.0\n"))


def test_non_number_stiffness_is_named(tmp_path):
    with pytest.raises(GeometryError, match=r"'ankle\.stiffness_Nm_rad' = 'stiff': must be a "
                                            r"number"):
        load_geometry(_write_with_ankle(tmp_path, "  stiffness_Nm_rad: stiff\n"))


@pytest.mark.parametrize("field", sorted(ANKLE_RANGES))
@pytest.mark.parametrize("side", ("below", "above"))
def test_each_ankle_number_outside_its_range_names_field_value_and_range(field, side):
    low, high, unit = ANKLE_RANGES[field]
    value = low - 0.01 if side == "below" else high + 0.01
    ankle = Ankle(kind="sprung", **{field: value})
    with pytest.raises(GeometryError) as err:
        validate_ankle(ankle)
    message = str(err.value)
    assert f"'ankle.{field}' = {value!r}" in message
    # The range check comes first; a value inside it may still break the stop order.
    assert f"[{low:.6g}, {high:.6g}] {unit}" in message or "between the stops" in message


def test_nan_stiffness_is_rejected():
    with pytest.raises(GeometryError, match=r"'ankle\.stiffness_Nm_rad' = nan: allowed is "
                                            r"\[1, 10000\] N m/rad"):
        validate_ankle(Ankle(kind="sprung", stiffness_Nm_rad=math.nan))


def test_neutral_angle_outside_the_stops_is_rejected():
    with pytest.raises(GeometryError, match=r"'ankle\.neutral_angle_rad' = 0\.3: must lie "
                                            r"strictly between the stops"):
        validate_ankle(Ankle(kind="sprung", neutral_angle_rad=0.3))


def test_every_range_end_is_allowed_where_the_stops_permit():
    for field in ("stiffness_Nm_rad", "damping_Nm_s_rad"):
        low, high, _ = ANKLE_RANGES[field]
        validate_ankle(Ankle(kind="sprung", **{field: low}))
        validate_ankle(Ankle(kind="sprung", **{field: high}))
