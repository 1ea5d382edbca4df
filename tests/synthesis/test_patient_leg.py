"""The fitted leg's synthesis: the stride's scaling, the design vector, the
figures by two routes, what binds for the leg alone, the load case with the
floor's push, and a reduced-budget synthesis (assembles everywhere,
deterministic)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exodrake.machine import gait
from exodrake.machine.geometry import geometry_to_yaml, load_geometry
from exodrake.machine.kinematics import POINT_NAMES, crank_samples, solve_leg
from exodrake.synthesis import patient_leg as pl
from exodrake.synthesis import polish as po
from exodrake.synthesis.stride import ideal_path, line_depth_m, patient_stride

pytest.importorskip("scipy")

#: A schedule a test can afford: one short polish, no load-weighted polish.
QUICK = dict(line_steps=((po.Ask(150.0), 20, 0.0),), load_weights=(), probes=())


@pytest.mark.parametrize("height_m", [1.55, 1.75, 1.90])
def test_the_stride_scales_with_the_leg_and_the_ideal_path_advances_as_asked(height_m):
    s = patient_stride(height_m)
    assert s.thigh_m == pytest.approx(0.245 * height_m, rel=1e-12)
    assert s.shank_m == pytest.approx(0.246 * height_m, rel=1e-12)
    assert s.advance_per_half_rev_m == pytest.approx(0.150 * height_m / 1.75, rel=1e-12)
    p = ideal_path(s, crank_samples(720))
    st = gait.ground_stance(p.x_m, p.z_m, 4.0 * p.dx_m_rad, 4.0, "M")
    # The line alone carries the frame the advance asked (one speed, 180 deg);
    # the measured stance adds the lift-off and touch-down inside the band.
    assert st.advance_per_half_rev_m == pytest.approx(s.advance_per_half_rev_m, rel=0.01)
    assert abs(st.advance_route_residual_m) < 5e-4
    assert st.stance_angle_deg >= 185.0 and st.stance_speed_variation <= 0.2
    # The line's middle, nearest the hip, has the knee at the asked flexion.
    assert math.degrees(np.max(p.knee_rad[p.on_line])) == pytest.approx(14.0, abs=0.05)
    assert line_depth_m(s) < s.thigh_m + s.shank_m


def test_the_design_vector_round_trips_and_keeps_the_patients_leg():
    s = patient_stride(1.62)
    x = pl.start_vector(s, seed=5)
    g = po.geometry_from_vector(x, s)
    kin = solve_leg(g, crank_samples(360))
    thigh = np.linalg.norm(kin.p_AoP_W["L"] - kin.p_AoP_W["F"], axis=1)
    shank = np.linalg.norm(kin.p_AoP_W["M"] - kin.p_AoP_W["L"], axis=1)
    assert np.allclose(thigh, s.thigh_m, atol=1e-12) and np.allclose(shank, s.shank_m, atol=1e-12)
    assert np.allclose(po.vector_from_geometry(g, x[21]), x, atol=1e-12)


def test_a_sprung_designs_stance_is_ms_and_its_two_advance_routes_agree():
    s = patient_stride(1.75)
    g = load_geometry()
    f = pl.design_figures(g, s, "sprung")
    kin = solve_leg(g, crank_samples(720))
    M = kin.p_AoP_W["M"]
    st = gait.ground_stance(M[:, 0], M[:, 1], kin.v_WP["M"][:, 0], 4.0, "M")
    assert f["ground_stance_point"] == "M"
    assert f["ground_stance_angle_deg"] == st.stance_angle_deg
    assert abs(f["stance_advance_per_half_rev_m"] - f["stance_advance_speed_route_m"]) < 1e-3
    # The ankle turns opposite to the shank while the sole lies flat.
    idx = gait.stance_indices(M[:, 1])
    turn = math.degrees(np.ptp(np.unwrap(kin.phi[9][idx])))
    assert math.degrees(f["ankle_stance_max_rad"] - f["ankle_stance_min_rad"]) == \
        pytest.approx(turn, abs=1e-9)
    rigid = pl.design_figures(g, s, "rigid")
    assert rigid["ground_stance_point"] == "sole lowest point"
    assert "ankle_stance_min_rad" not in rigid


def test_a_reduced_synthesis_assembles_everywhere_and_is_deterministic():
    a = pl.synthesize(1.75, "sprung", 2, **QUICK)
    b = pl.synthesize(1.75, "sprung", 2, **QUICK)
    assert geometry_to_yaml(a.adopted.geometry) == geometry_to_yaml(b.adopted.geometry)
    kin = solve_leg(a.adopted.geometry, crank_samples(3600))  # raises if a dyad opens
    L = a.adopted.geometry.lengths
    for p, q, length in (("A", "B", L.AB_m), ("B", "C", L.BC_m), ("C", "E", L.CE_m),
                         ("D", "G", L.DG_m), ("F", "G", L.FG_m), ("H", "I", L.HI_m),
                         ("J", "K", L.JK_m), ("L", "K", L.LK_m)):
        d = np.linalg.norm(kin.p_AoP_W[q] - kin.p_AoP_W[p], axis=1)
        assert np.max(np.abs(d - length)) < 1e-9, (p, q)
    # A different seed starts elsewhere and so ends elsewhere.
    c = pl.synthesize(1.75, "sprung", 3, **QUICK)
    assert geometry_to_yaml(c.adopted.geometry) != geometry_to_yaml(a.adopted.geometry)


def test_a_185_deg_stance_with_the_knee_under_20_deg_needs_a_knee_that_flexes_and_extends():
    # The leg alone (hip fixed, Winter's segments): a level stroke of the
    # advance x 185 / 180 wholly ahead of or behind the point under the hip
    # needs more than the 20 deg target; placed under the hip, the knee must
    # flex into the stroke's middle and extend again (two maxima a revolution).
    from exodrake.synthesis.stride import knee_maxima, least_stance_knee_deg

    s = patient_stride(1.75)
    stroke = s.advance_per_half_rev_m * 185.0 / 180.0
    # Closed form, the far end(s) at full reach R: behind the hip the near end
    # is under it at depth sqrt(R^2 - S^2); centred, the middle at sqrt(R^2 - S^2 / 4).
    t, sh = s.thigh_m, s.shank_m
    R = t + sh

    def knee_at(d):
        return math.degrees(math.acos((d * d - t * t - sh * sh) / (2 * t * sh)))

    monotonic = knee_at(math.sqrt(R * R - stroke * stroke))
    centred = knee_at(math.sqrt(R * R - stroke * stroke / 4))
    assert monotonic > 20.0 and centred < 20.0
    # The grid's resolution (0.1 mm in depth, 1 mm in centre) [deg].
    assert least_stance_knee_deg(s, stroke, monotonic=True) == pytest.approx(monotonic, abs=0.3)
    assert least_stance_knee_deg(s, stroke, monotonic=False) == pytest.approx(centred, abs=0.3)
    p = ideal_path(s, crank_samples(360))
    assert knee_maxima(np.degrees(p.knee_rad)) == 2
    assert knee_maxima(30.0 + 20.0 * np.cos(crank_samples(360))) == 1


def test_the_floors_push_adds_to_the_stance_load_case_and_needs_the_thighs_drive():
    from exodrake.synthesis.leg import stance_load_case

    g = load_geometry()
    vertical = stance_load_case(g, 60)
    pushed = stance_load_case(g, 60, 0.3)
    again = stance_load_case(g, 60, 0.0)
    assert again == vertical  # h = 0 is the vertical case alone
    assert pushed[3] == vertical[3]  # the same weight carried
    # The vertical case is one of the stacked cases, so nothing can drop; the
    # push turns the leg about the hip, which the crank must hold.
    assert pushed[0] >= vertical[0] and pushed[2] > 2.0 * vertical[2]


def test_the_committed_v6_design_holds_its_figures_and_its_stance_is_the_straight_legs_arc():
    from exodrake.provenance import REPO_ROOT

    path = REPO_ROOT / "analyses" / "geometries" / "v6_2026-12.yaml"
    g = load_geometry(path)
    assert g.ankle.kind == "sprung"
    s = patient_stride(1.75)
    f = pl.design_figures(g, s, "sprung")
    missed = [r["figure"] for r in pl.judged(f, s) if r["met"] is False]
    assert missed == ["ground_stance_angle_deg"]
    # The header's figures, to a tolerance far above any CPU's last bits.
    header = path.read_text()
    assert "stance (ground point) 127.5 deg" in header
    assert f["ground_stance_angle_deg"] == pytest.approx(127.5, abs=0.6)
    assert f["stance_advance_per_half_rev_m"] == pytest.approx(0.1470, abs=2e-4)
    # Why the stance binds: the knee stays straight, so M runs on an arc of the
    # leg's length about the hip, which leaves the 1.5 mm band after
    # 2 sqrt(2 R 1.5 mm) of travel, at the asked speed this many degrees.
    assert f["stance_knee_max_deg"] < 5.0 and f["knee_min_deg"] > -5.0
    R = s.thigh_m + s.shank_m
    arc_deg = math.degrees(2 * math.sqrt(2 * R * 0.0015) / (s.advance_per_half_rev_m / math.pi))
    assert arc_deg == pytest.approx(121.8, abs=0.2)
    assert arc_deg <= f["ground_stance_angle_deg"] <= arc_deg + 8.0
