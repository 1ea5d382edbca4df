"""The frame-fixed predictions of a rigid-sole walk, against a walk, and the
double-support weights."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exodrake.machine.anthropometry import PatientConfig
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
from exodrake.machine.kinematics import crank_samples, solve_leg
from exodrake.synthesis import double_support as ds
from exodrake.stages.walk import make_config
from exodrake.walking.simulation import simulate_walk

SAMPLES = 720


def _advance_between(kin, phi_from_rad: float, phi_to_rad: float) -> float:
    """The lower envelope's backward speed integrated from one unwrapped crank
    angle to another [m]."""
    speed = ds.lowest_points(kin).envelope_speed_m_rad
    n = speed.size
    cumulative = np.concatenate([[0.0], np.cumsum(speed) * 2 * math.pi / n])
    grid = np.linspace(0.0, 2 * math.pi, n + 1)

    def integral(phi):
        turns = math.floor(phi / (2 * math.pi))
        return turns * cumulative[-1] + float(np.interp(phi - turns * 2 * math.pi, grid,
                                                        cumulative))
    return integral(phi_to_rad) - integral(phi_from_rad)


V1_FILE = REFERENCE_GEOMETRY_FILE.parent / "geometries" / "v1_2026-12.yaml"


@pytest.mark.parametrize("geometry_file", [V1_FILE, REFERENCE_GEOMETRY_FILE],
                         ids=["v1", "reference"])
def test_the_walk_advances_as_the_lower_envelope_predicts(geometry_file):
    """Without slip the frame moves at the backward speed of the lowest sole point
    of the two legs: over a 0.6 s walk at 75 kg the frame's travel is the
    envelope's, within 3 % (measured: v1 -0.8 %, over 5 revolutions -0.1 %, its
    slip in double support; the reference, v7, +0.005 %)."""
    g = load_geometry(geometry_file)
    walk = simulate_walk(g, make_config(PatientConfig(75.0, 1.75), duration_s=0.6))
    kin = solve_leg(g, crank_samples(SAMPLES))
    phi = np.unwrap(walk.crank_angle_rad)
    predicted = _advance_between(kin, phi[0], phi[-1])
    travelled = walk.frame_x_m[-1] - walk.frame_x_m[0]
    assert travelled == pytest.approx(predicted, rel=0.03)
    # The per-revolution figure is the same integral over one turn.
    p = ds.walking_predictors(kin)
    assert p["advance_per_revolution_m"] == pytest.approx(
        _advance_between(kin, 0.0, 2 * math.pi), rel=1e-12)


def test_fight_weights_are_one_on_the_envelope_and_zero_a_band_above():
    band = ds.DOUBLE_SUPPORT_BAND_M
    z = np.array([0.0, 0.0, 0.0, 0.0])
    z_other = np.array([0.0, band / 2, band, 2 * band])
    lp = ds.LowestPoints(z, np.ones(4), z_other, np.ones(4))
    assert ds.fight_weights(lp) == pytest.approx([1.0, math.sqrt(0.5), 0.0, 0.0])


def test_equal_speeds_where_both_carry_give_no_fight_residual():
    """The sole residual vanishes where the two lowest points' speeds agree and
    grows with their difference, weighted by the band."""
    g = load_geometry(REFERENCE_GEOMETRY_FILE)
    kin = solve_leg(g, crank_samples(SAMPLES))
    lp = ds.lowest_points(kin)
    r = ds.sole_fight_residuals(kin, 1.0, 1.0)
    expected = ds.fight_weights(lp) * (lp.speed_m_rad - lp.speed_other_m_rad) / math.sqrt(SAMPLES)
    np.testing.assert_allclose(r, expected, rtol=0, atol=1e-15)
    # The other leg is the same leg half a revolution later.
    np.testing.assert_allclose(lp.z_other_m, np.roll(lp.z_m, -SAMPLES // 2), rtol=0, atol=0)
    both = ds.fight_weights(lp) > 0
    assert both.any() and not both.all()
