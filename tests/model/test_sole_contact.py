"""The sole model derived from its material (exodrake.model.plant):
Gent's relation, the hydroelastic mapping E_h = E (h/2) / t, and the simulated
static sink under the weight carried against E A / h."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exodrake.machine.anthropometry import PatientConfig
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
from exodrake.machine.mass_properties import SOLE_LENGTH_M, SOLE_THICKNESS_M, SOLE_WIDTH_M
from exodrake.model.sole_contact import (SOLE_CONTACT, SOLE_MATERIAL, SOLE_NORMAL_STIFFNESS_N_M,
                                         gent_youngs_modulus_Pa,
                                         hunt_crossley_dissipation_s_m,
                                         hydroelastic_modulus_Pa, relaxation_time_s)
from exodrake.stages.walk import make_config
from exodrake.walking.simulation import simulate_walk

SINK_TOLERANCE = 0.05  # simulated sink vs E A / h [-]


def test_gent_relation_by_hand():
    # Shore A 50: E = 0.0981 (56 + 381.168) / (0.137505 x 127) MPa = 2.4558 MPa.
    assert gent_youngs_modulus_Pa(50.0) == pytest.approx(
        0.0981 * 437.168 / (0.137505 * 127.0) * 1e6, rel=1e-12)
    assert gent_youngs_modulus_Pa(50.0) == pytest.approx(2.4558e6, rel=1e-4)
    # Harder rubber is stiffer.
    assert gent_youngs_modulus_Pa(70.0) > gent_youngs_modulus_Pa(50.0)
    with pytest.raises(ValueError, match="Shore A hardness"):
        gent_youngs_modulus_Pa(120.0)


def test_the_table_is_derived_from_the_material():
    E = gent_youngs_modulus_Pa(SOLE_MATERIAL["shore_a_hardness"].value)
    t = SOLE_MATERIAL["pad_thickness_m"].value
    assert SOLE_CONTACT["youngs_modulus_Pa"].value == E
    assert SOLE_CONTACT["hydroelastic_modulus_Pa"].value == pytest.approx(
        E * (SOLE_THICKNESS_M / 2) / t, rel=1e-15)
    assert SOLE_CONTACT["hunt_crossley_dissipation_s_m"].value == pytest.approx(
        3 * (1 - SOLE_MATERIAL["restitution"].value)
        / (2 * SOLE_MATERIAL["impact_speed_m_s"].value), rel=1e-15)
    assert hunt_crossley_dissipation_s_m(1.0, 0.3) == 0.0  # elastic: no dissipation
    lo, hi = SOLE_CONTACT["mu_range_low"].value, SOLE_CONTACT["mu_range_high"].value
    assert lo <= SOLE_CONTACT["mu_dynamic"].value <= SOLE_CONTACT["mu_static"].value <= hi
    for entry in list(SOLE_CONTACT.values()) + list(SOLE_MATERIAL.values()):
        assert entry.source and entry.unit


def test_the_relaxation_time_gives_the_soles_restitution():
    # A mass on the sole's spring and SAP's linear damper c = tau k, dropped at
    # 0.3 m/s and integrated (RK4, 1 us) until it is back at the surface: it
    # leaves with the restitution the Hunt-Crossley value is derived from.
    k, m = SOLE_NORMAL_STIFFNESS_N_M, SOLE_MATERIAL["stance_mass_kg"].value
    assert k == pytest.approx(SOLE_CONTACT["hydroelastic_modulus_Pa"].value * SOLE_LENGTH_M
                              * SOLE_WIDTH_M / (SOLE_THICKNESS_M / 2), rel=1e-15)
    tau = SOLE_CONTACT["relaxation_time_s"].value
    assert tau == relaxation_time_s(SOLE_MATERIAL["restitution"].value, k, m)
    c, h = tau * k, 1e-6

    def f(y):
        return np.array([y[1], -(k * y[0] + c * y[1]) / m])

    y = np.array([0.0, -0.3])
    while True:
        a = f(y)
        b = f(y + h / 2 * a)
        d = f(y + h / 2 * b)
        e = f(y + h * d)
        nxt = y + h / 6 * (a + 2 * b + 2 * d + e)
        if nxt[0] >= 0.0 > y[0]:
            break
        y = nxt
    assert nxt[1] / 0.3 == pytest.approx(SOLE_MATERIAL["restitution"].value, abs=2e-3)
    with pytest.raises(ValueError, match="restitution"):
        relaxation_time_s(1.0, k, m)


def test_static_sink_under_the_weight_matches_E_A_over_h():
    """Standing, crank held at the start (left foot in mid-stance, its sole level;
    the right foot in the air): the left sole's sink at its centre equals
    W t / (E A) = W (h/2) / (E_h A) for the weight W it carries."""
    leg = load_geometry(REFERENCE_GEOMETRY_FILE)
    config = make_config(PatientConfig(75.0, 1.75), duration_s=0.4)
    result = simulate_walk(leg, config, desired_crank_speed_rad_s=0.0)
    last = slice(-10, None)  # the last 50 ms, settled
    assert np.all(result.contact_F_W["right"][last, 2] == 0.0)  # one sole carries it
    W = float(np.mean(result.contact_F_W["left"][last, 2]))
    assert W == pytest.approx(result.weight_carried_N, rel=0.02)
    # Sole plate centre of mass is h/2 above its bottom face (the plate is level).
    z_bottom = float(np.mean(result.p_WP_W[("left", "sole")][last, 2])) - SOLE_THICKNESS_M / 2
    sink = -z_bottom
    A = SOLE_LENGTH_M * SOLE_WIDTH_M
    E = SOLE_CONTACT["youngs_modulus_Pa"].value
    t = SOLE_MATERIAL["pad_thickness_m"].value
    expected = result.weight_carried_N * t / (E * A)
    assert expected == pytest.approx(result.weight_carried_N * (SOLE_THICKNESS_M / 2)
                                     / (hydroelastic_modulus_Pa(E, t, SOLE_THICKNESS_M) * A),
                                     rel=1e-12)
    assert abs(sink - expected) <= SINK_TOLERANCE * expected, (sink, expected)
    assert not math.isclose(sink, 0.0)
