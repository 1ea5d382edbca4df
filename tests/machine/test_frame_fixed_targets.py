"""The frame-fixed design targets (exodrake.machine.gait): the ground point's stance
and the frame's advance by two routes, the rigid sole's edges against the sole
frame the model uses, the machine's envelope against Drake's loop solve, and the
one targets table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exodrake.machine import gait
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
from exodrake.machine.kinematics import POINT_NAMES, crank_samples, solve_leg
from exodrake.machine.mass_properties import SOLE_LENGTH_M, SOLE_THICKNESS_M, sole_pose

OMEGA = 4.0  # crank rate [rad/s]


@pytest.fixture(scope="module")
def reference():
    return load_geometry(REFERENCE_GEOMETRY_FILE)


def _figures(geometry, n):
    """Gait metrics and the targets' figures at n crank samples, as the
    kinematics stage makes them."""
    import dataclasses

    kin = solve_leg(geometry, crank_samples(n), OMEGA, 0.0)
    _, pitch = sole_pose(geometry)
    return {**dataclasses.asdict(gait.gait_metrics(kin)),
            **gait.frame_fixed_figures(kin, OMEGA, SOLE_LENGTH_M, SOLE_THICKNESS_M, pitch)}


def _stadium(n, stance_deg, speed_m_s, lift_m=0.05):
    """A foot on the floor (z = 0) moving back at one speed for ``stance_deg`` of
    crank, then forward on a half ellipse of the same length, ``lift_m`` up."""
    th = crank_samples(n)
    ts = math.radians(stance_deg)
    length = speed_m_s * ts / OMEGA
    x, z, vx = np.empty(n), np.full(n, lift_m), np.empty(n)
    floor = th < ts - 1e-12
    x[floor] = length / 2 - speed_m_s * th[floor] / OMEGA
    z[floor], vx[floor] = 0.0, -speed_m_s
    s = (th[~floor] - ts) / (2 * math.pi - ts) * math.pi  # 0..pi over the swing
    x[~floor] = -length / 2 * np.cos(s)
    vx[~floor] = length / 2 * np.sin(s) * math.pi / (2 * math.pi - ts) * OMEGA
    return x, z, vx


def test_a_stance_at_one_speed_advances_the_frame_by_both_routes():
    """200 deg on the floor at 0.2 m/s: advance per half revolution
    0.2 x pi / 4 = 157.08 mm by speed and by positions; speed variation 0."""
    x, z, vx = _stadium(3600, 200.0, 0.2)
    st = gait.ground_stance(x, z, vx, OMEGA, "test")
    assert st.stance_angle_deg == pytest.approx(200.0, abs=1e-9)
    assert st.stance_speed_variation == pytest.approx(0.0, abs=1e-12)
    assert st.advance_per_half_rev_speed_route_m == pytest.approx(0.2 * math.pi / OMEGA,
                                                                  rel=1e-12)
    assert st.advance_per_half_rev_m == pytest.approx(0.2 * math.pi / OMEGA, rel=1e-9)
    assert abs(st.advance_route_residual_m) < 1e-9


def test_a_sole_rocking_counts_each_edge_not_the_jump():
    """Two candidate points (heel and toe) 0.26 m apart, the heel lowest for the
    first half of the stance and the toe for the second, each moving back at 0.1
    m/s: the stance length is the travel, not the 0.26 m jump between them."""
    n = 720
    th = crank_samples(n)
    x_heel = -0.1 * th / OMEGA
    x_toe = x_heel + 0.26
    z_heel = np.where(th < math.pi / 2, 0.0, 0.1)
    z_toe = np.where((th >= math.pi / 2) & (th < math.pi), 0.0, 0.1)
    vx = np.full(n, -0.1)
    st = gait.ground_stance(np.array([x_heel, x_toe]), np.array([z_heel, z_toe]),
                            np.array([vx, vx]), OMEGA, "test")
    assert st.stance_angle_deg == pytest.approx(180.0)
    # 179.5 deg of intervals, one of them across the switch (counted on the heel).
    assert st.stance_length_m == pytest.approx(0.1 * math.radians(179.5) / OMEGA, rel=1e-12)
    assert st.stance_speed_variation == 0.0


def test_the_reference_advance_by_two_routes_converges(reference):
    """On the reference geometry the position and speed routes of the advance
    agree within 0.5 % at 720 samples, and the residual falls with the sampling
    (first order: four times the samples, under half the residual)."""
    out = {n: _figures(reference, n) for n in (720, 2880)}
    for n, f in out.items():
        assert abs(f["stance_advance_route_residual_m"]) < 5e-3 * abs(
            f["stance_advance_per_half_rev_m"]), n
    assert abs(out[2880]["stance_advance_route_residual_m"]) < 0.5 * abs(
        out[720]["stance_advance_route_residual_m"])


def test_the_sole_edges_are_the_model_sole_plates_corners(reference):
    """The heel and toe bottom edges from M (sole_edges) against the corners of
    the sole box placed as the SDF places it (sole_pose: its centre in the shank
    frame L9 and its pitch), to rounding."""
    n = 360
    kin = solve_leg(reference, crank_samples(n), OMEGA, 0.0)
    p_L9So, pitch = sole_pose(reference)
    x, z, _ = gait.sole_edges(kin, pitch, SOLE_LENGTH_M, SOLE_THICKNESS_M)
    L = kin.p_AoP_W["L"]
    for i in range(0, n, 7):
        phi9 = kin.phi[9][i]
        for k, u in enumerate((-SOLE_LENGTH_M / 2, SOLE_LENGTH_M / 2)):
            # The corner (u, -t/2) of S, S level in W at phi9 = pitch: in L9 it is
            # R(-pitch) (u, -t/2) from So; L9 is W turned by phi9 (x forward, z up).
            c, s = math.cos(-pitch), math.sin(-pitch)
            c_L9 = p_L9So[[0, 2]] + np.array([c * u + s * SOLE_THICKNESS_M / 2,
                                              s * u - c * SOLE_THICKNESS_M / 2])
            R = np.array([[math.cos(phi9), -math.sin(phi9)], [math.sin(phi9), math.cos(phi9)]])
            p = L[i] + R @ c_L9
            assert p == pytest.approx(np.array([x[k, i], z[k, i]]), abs=1e-12)


def test_the_envelope_is_the_largest_reach_of_drakes_points(reference):
    """Drake's Newton loop solve of the machine at 72 crank angles, every joint
    point taken from the body that carries it; the brute-force largest reach
    behind, ahead of and above the hip F equals the envelope of the closed form
    at the same angles (1e-9 m), and the point that sets it."""
    from exodrake.machine.mass_properties import link_local_points
    from exodrake.model.loop_kinematics import LoopKinematics
    from exodrake.model.plant import build_plant

    phi = crank_samples(72)
    machine = build_plant(reference)
    sol = LoopKinematics(machine, reference).solve(phi, OMEGA, 0.0)
    plant = machine.plant
    ctx = plant.CreateDefaultContext()
    W = plant.world_frame()
    carriers = {}
    for link, pts in link_local_points(reference).items():
        for name, uv in pts.items():
            carriers.setdefault(name, (link, uv))
    p = {name: np.zeros((phi.size, 2)) for name in POINT_NAMES}
    for i in range(phi.size):
        plant.SetPositions(ctx, sol.q[i])
        for name, (link, uv) in carriers.items():
            if link == "crank_AB":
                frame, p_B = machine.body("shaft").body_frame(), [uv[0], 0.0, 0.0]
            else:
                frame, p_B = machine.body(f"left_{link}").body_frame(), [uv[0], 0.0, uv[1]]
            p[name][i] = plant.CalcPointsPositions(ctx, frame, np.array(p_B), W).ravel()[[0, 2]]
    F = p["F"]
    brute = {"behind_hip": max((float(np.max(F[:, 0] - q[:, 0])), n) for n, q in p.items()),
             "ahead_of_hip": max((float(np.max(q[:, 0] - F[:, 0])), n) for n, q in p.items()),
             "above_hip": max((float(np.max(q[:, 1] - F[:, 1])), n) for n, q in p.items())}
    env = gait.machine_envelope(solve_leg(reference, phi, OMEGA, 0.0))
    for name, (value, point) in brute.items():
        assert getattr(env, f"{name}_m") == pytest.approx(value, abs=1e-9)
        assert getattr(env, f"{name}_point") == point


def test_targets_are_judged_at_their_bounds():
    at = {t.figure: (t.lo if t.lo is not None else t.hi) for t in gait.FRAME_FIXED_TARGETS
          if t.lo is not None or t.hi is not None}
    judged = {r["figure"]: r for r in gait.judge_targets(at)}
    assert all(r["met"] for f, r in judged.items() if f in at)  # a bound is allowed
    assert judged["ovoid_length_m"]["met"] is None  # reported beside the paper's
    for t in gait.FRAME_FIXED_TARGETS:
        if t.lo is None and t.hi is None:
            continue
        step = 1e-9 * max(1.0, abs(at[t.figure]))
        outside = dict(at, **{t.figure: (t.lo - step) if t.lo is not None else t.hi + step})
        assert not {r["figure"]: r for r in gait.judge_targets(outside)}[t.figure]["met"]
    missing = {r["figure"]: r for r in gait.judge_targets({"step_height_m": math.nan})}
    assert missing["step_height_m"]["met"] is False and missing["step_height_m"]["value"] is None
    assert missing["envelope_behind_hip_m"]["met"] is False


def test_v1_against_the_targets():
    """What v1, the first reference, gives: its sole rocks on the heel edge
    (stance 42.5 deg, advance 118 mm), its lever D reaches 590 mm behind the hip."""
    f = _figures(load_geometry(REFERENCE_GEOMETRY_FILE.parent / "geometries"
                               / "v1_2026-12.yaml"), 720)
    assert f["ground_stance_point"] == "sole lowest point"
    assert f["ground_stance_angle_deg"] == pytest.approx(42.5, abs=0.5)
    assert f["stance_advance_per_half_rev_m"] == pytest.approx(0.1183, abs=1e-3)
    assert (f["envelope_behind_hip_point"], f["envelope_behind_hip_m"]) == (
        "D", pytest.approx(0.5895, abs=1e-3))
    judged = {r["figure"]: r["met"] for r in gait.judge_targets(f)}
    assert judged["step_height_m"] and judged["min_transmission_angle_deg"]
    assert not judged["stance_advance_per_half_rev_m"] and not judged["envelope_behind_hip_m"]


def test_the_reference_geometry_against_the_targets(reference):
    """What the reference geometry (v7) gives: M level over half a revolution
    with the knee flexed, so the knee target binds (37.4 deg in stance against
    20), the transmission sits at 30.3 deg and D 459 mm behind the hip."""
    f = _figures(reference, 720)
    judged = {r["figure"]: r["met"] for r in gait.judge_targets(f)}
    assert judged["step_height_m"] and judged["hip_range_deg"] and judged["knee_range_deg"]
    assert not judged["stance_knee_max_deg"]
    assert f["stance_knee_max_deg"] == pytest.approx(37.4, abs=0.5)
    assert f["min_transmission_angle_deg"] == pytest.approx(30.3, abs=0.2)
    assert (f["envelope_behind_hip_point"], f["envelope_behind_hip_m"]) == (
        "D", pytest.approx(0.459, abs=1e-3))


def test_the_kinematics_summary_holds_the_figures_and_the_one_targets_table(tmp_path, reference):
    """``exodrake kinematics`` writes the design figures and every target of the
    one table, judged on them; its print says the same."""
    import json

    from exodrake.cli import main

    assert main(["kinematics", "--out", str(tmp_path / "k")]) == 0
    summary = json.loads((tmp_path / "k" / "summary.json").read_text())
    f = _figures(reference, 720)
    for key in ("stance_advance_per_half_rev_m", "stance_advance_speed_route_m",
                "ground_stance_angle_deg", "envelope_behind_hip_m", "ovoid_length_m"):
        assert summary[key] == pytest.approx(f[key], rel=1e-12), key
    assert [t["figure"] for t in summary["targets"]] == [
        t.figure for t in gait.FRAME_FIXED_TARGETS]
    for written, judged in zip(summary["targets"], gait.judge_targets(f)):
        assert written["met"] == judged["met"] and written["point"] == judged["point"]
        assert written["value"] == (None if judged["value"] is None
                                    else pytest.approx(judged["value"], rel=1e-10))
    assert "ovoid" in summary["ovoid_length_note"]
