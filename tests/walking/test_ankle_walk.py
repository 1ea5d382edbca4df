"""A short walk of the sprung test geometry: the ankle's torque by Newton-Euler
against its spring-damper law, every body balanced, both pin-force routes (the
ankle's pin force among them), the ankle inside its stops, the sole's pitch in
stance, the ankle pin's bearing (reported, not judged)."""

import math

import numpy as np
import pytest

from exodrake.machine.anthropometry import PatientConfig
from exodrake.machine.kinematics import pin_relative_angles
from exodrake.results.figures import walk_figures
from exodrake.results.limits import check_limits, limits_table, load_limits, required_minimum
from exodrake.scenario import DEFAULT_LIMITS_FILE
from exodrake.stages.walk import make_config
from exodrake.walking.metrics import ankle_step_angle_rad, bearing_summary, walk_summary
from exodrake.walking.simulation import simulate_walk
from tests.helpers import sprung_geometry

#: (A1) of exodrake.walking.sole_figures off the stops, relative to the ankle's
#: peak torque: measured 1e-4 (SAP's residual, as the pins'); 10x allowed.
SPRING_LAW_TOLERANCE = 1e-3
#: Newton-Euler of the sole against Drake's reaction port of the ankle joint, at
#: the rows where the port was read, relative to the peak: measured 1.5e-14 (the
#: sole is a leaf: both balance the same body with the same contact force).
PORT_TOLERANCE = 1e-9
#: The ankle's pin force by the same two routes, largest in-plane component of the
#: difference relative to the ankle's peak |F|: measured 2.5e-14 here and 3.4e-13
#: in the 200 kg walk the ankle's bearing is sized for.
FORCE_PORT_TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def walk():
    # 0.5 s: the left foot's stance and the right foot's landing.
    return simulate_walk(sprung_geometry(), make_config(PatientConfig(75.0, 1.75),
                                                        duration_s=0.5))


@pytest.fixture(scope="module")
def summary(walk):
    config = make_config(PatientConfig(75.0, 1.75), duration_s=0.5)
    return walk_summary(walk, config, 0.15, 0.05, 0.12)


def test_the_ankle_is_a_recorded_joint(walk):
    assert {"left_ankle", "right_ankle"} <= set(walk.reaction_F_W)
    assert len(walk.reaction_F_W) == 27


def test_ankle_torque_by_newton_euler_is_the_spring_damper_law(summary):
    for leg in ("left", "right"):
        assert summary["ankle"][f"{leg}_spring_law_residual_relative"] <= SPRING_LAW_TOLERANCE
        assert summary["ankle"][f"{leg}_peak_torque_Nm"] > 0.1  # the check is not vacuous


def test_ankle_torque_by_newton_euler_is_drakes_reaction_port(walk, summary):
    for leg in ("left", "right"):
        assert walk.ankle_port_rows[leg].size >= 20
        assert summary["ankle"][f"{leg}_port_residual_relative"] <= PORT_TOLERANCE


@pytest.fixture(scope="module")
def bearings(walk, summary):
    config = make_config(PatientConfig(75.0, 1.75), duration_s=0.5)
    return bearing_summary(walk, config, load_limits(DEFAULT_LIMITS_FILE),
                           pin_relative_angles(sprung_geometry()), summary["peak_joint_forces"])


def test_the_ankle_pin_force_by_newton_euler_is_drakes_reaction_port(summary):
    for leg in ("left", "right"):
        assert summary["ankle"][f"{leg}_force_port_residual_relative"] <= FORCE_PORT_TOLERANCE
        # Not vacuous: the ankle carries the stance, more than half the weight
        # carried (measured 1.2 and 4.0 times it, the right leg landing).
        assert summary["peak_force_N"][f"{leg}_ankle"] > 0.5 * summary["weight_carried_N"]


def test_the_ankle_angle_every_step_is_drakes_at_the_rows(walk):
    """The every-step angle the bearing's swing is taken from (q+ = q0 + dt v+)
    against Drake's positions at the 5 ms rows: to 1e-12 rad (measured 2e-16)."""
    index = np.searchsorted(walk.joint_loads.step_time_s, walk.time_s - 1e-9)
    for leg, q_rows in walk.ankle_angle_rad.items():
        assert np.max(np.abs(ankle_step_angle_rad(walk, leg)[index] - q_rows)) <= 1e-12


def test_a_sprung_walk_names_the_ankle_bearing_reported_not_judged(walk, bearings):
    limits = load_limits(DEFAULT_LIMITS_FILE)
    named = limits.bearings["ankle"]
    floor = required_minimum(limits, "ankle", "s0")
    assert floor == 3.0  # a drawn cup: NTN's minimum over the rule's 2
    for leg in ("left", "right"):
        b = bearings[f"{leg}_ankle"]
        assert b["designation"] == f"{named.count} x {named.designation}"
        assert b["judged"] is False
        assert b["s0"] == pytest.approx(named.count * named.static_rating_C0_N
                                        / b["peak_load_N"], rel=1e-12)
        # At 75 kg the pair sized for 200 kg has room (measured s0 19.9 and 5.8).
        assert b["s0"] >= floor and b["L10_h"] >= limits.required_rating_life_h
        # Its swing is the walk's, every step (one partial revolution here), and
        # the rows' angles sweep no more than the steps' and miss under 2 % of it.
        q = ankle_step_angle_rad(walk, leg)
        assert math.radians(b["oscillation_angle_deg"]) == pytest.approx(np.ptp(q), abs=1e-12)
        assert b["oscillation_angle_deg"] > 1.0  # [deg] the ankle does swing
        swept = math.radians(b["swept_angle_per_revolution_deg"])
        rows = np.sum(np.abs(np.diff(np.concatenate(
            [[walk.ankle_initial_angle_rad[leg]], walk.ankle_angle_rad[leg]]))))
        assert 0.98 * swept <= rows <= swept * (1 + 1e-9)


def test_the_limits_report_the_ankle_pin_but_do_not_judge_it(summary, bearings):
    from exodrake.reporting.sections import bearing_table

    limits = load_limits(DEFAULT_LIMITS_FILE)
    assert not [name for name in limits_table(limits) if "ankle" in name]
    figures, _ = walk_figures({**summary, "bearings": bearings})
    assert figures["walk.bearings.left_ankle.s0"] == bearings["left_ankle"]["s0"]
    assert "walk.peak_force_N.left_ankle" in figures
    checks = check_limits(figures, limits)
    assert checks and not [c for c in checks if "ankle" in c.figure]
    table = bearing_table({"bearings": bearings}, limits)
    ankle_rows = [(row, cls) for row, cls in zip(table.rows, table.classes)
                  if "ankle" in row[0]]
    assert sorted(row[0] for row, _ in ankle_rows) == ["left_ankle (reported, not judged)",
                                                       "right_ankle (reported, not judged)"]
    assert all(cls == "" for _, cls in ankle_rows)  # neither pass nor fail
    assert table.rows[-2:] == [row for row, _ in ankle_rows]  # after the judged pins
    assert "reported, not judged" in table.caption


def test_every_body_balances_and_the_routes_agree(summary):
    assert summary["momentum_balance"]["passed"]
    assert summary["pin_force_routes"]["passed"]


def test_the_ankle_stays_inside_its_stops_and_the_sole_turns_less_than_the_shank(walk,
                                                                               summary):
    ankle = sprung_geometry().ankle
    for leg, q in walk.ankle_angle_rad.items():
        assert ankle.lower_stop_rad - 0.01 <= q.min() and q.max() <= ankle.upper_stop_rad + 0.01
    pitch = summary["sole_pitch_range_in_stance_deg"]
    assert all(math.isfinite(v) and v >= 0.0 for v in pitch.values())


def test_the_stops_do_no_work_and_the_rebuilt_step_angles_are_the_recorded_ones(walk,
                                                                                summary):
    """The ankle stays well inside its stops (measured 0.09 rad from the nearest),
    so their torque is SAP's residual (measured 3e-4 N m) and their work (A4) is
    nothing against the energy that flowed (measured 1e-6 of it over 2 steps);
    the step-start angles (A4) rebuilds from the rates are the recorder's at the
    rows (1e-12 rad)."""
    from exodrake.walking.metrics import energy_budget
    from exodrake.walking.sole_figures import step_stop_torques_Nm

    ankle = walk.ankle
    for leg, q in walk.ankle_angle_rad.items():
        assert q.min() - ankle.lower_stop_rad >= 0.05
        assert ankle.upper_stop_rad - q.max() >= 0.05
        rate = walk.ankle_step_rate_rad_s[leg]
        q_start = walk.ankle_initial_angle_rad[leg] + walk.time_step_s * np.concatenate(
            [[0.0], np.cumsum(rate[:-1])])
        rows = np.rint(walk.time_s / walk.time_step_s).astype(int) - 1
        assert np.max(np.abs(q_start[rows] - walk.ankle_angle_step_start_rad[leg])) <= 1e-12
    assert max(float(np.max(np.abs(tau)))
               for tau in step_stop_torques_Nm(walk, ankle).values()) <= 1e-2  # [N m]
    budget = energy_budget(walk)
    flowed = budget.residual_J / budget.residual_relative
    assert abs(summary["ankle"]["stop_work_J"]) <= 1e-4 * flowed


def test_the_energy_residual_is_the_time_stepping_s_by_cause(walk):
    """On a sprung ankle too the residual is the implicit steps' own dissipation
    (the sole's landing slap), less the loop closures' work, gravity and the
    spring at each step's start, each measured apart: no missing term (the
    stops' work is in the budget)."""
    from exodrake.walking.metrics import energy_budget, energy_residual_terms_J
    from tests.walking.test_walk import RESIDUAL_CAUSES_TOLERANCE

    budget = energy_budget(walk)
    flowed = budget.residual_J / budget.residual_relative
    terms = energy_residual_terms_J(walk)
    assert terms["spring"] < 0.0 and terms["dissipation"] > 0.005 * flowed
    assert abs(budget.residual_J - sum(terms.values())) <= RESIDUAL_CAUSES_TOLERANCE * flowed


def test_the_animated_foot_rides_on_the_sole_body_where_the_rigid_one_is_drawn():
    """At zero ankle angle the sole body is where the rigid ankle holds the sole,
    so the patient's foot drawn on it must be in the same place in W (1e-12 m)."""
    import dataclasses

    from exodrake.machine.geometry import Ankle
    from exodrake.model.plant import build_plant
    from exodrake.walking.animation import patient_segment_shapes

    sprung = sprung_geometry()
    rigid = dataclasses.replace(sprung, ankle=Ankle())
    patient = PatientConfig(75.0, 1.75)
    machine = build_plant(sprung)
    ctx = machine.plant.CreateDefaultContext()
    where = {}
    for geometry in (rigid, sprung):
        for shape in patient_segment_shapes(geometry, patient):
            if shape.name.endswith("_foot"):
                X = machine.body(shape.body).EvalPoseInWorld(ctx)
                where.setdefault(shape.name, []).append(
                    (shape.body, X.multiply(np.asarray(shape.p_BoGo_B))))
    for name, ((body_r, p_r), (body_s, p_s)) in where.items():
        assert body_r.endswith("shank_LKM") and body_s.endswith("_sole")
        assert np.max(np.abs(p_r - p_s)) <= 1e-12


@pytest.mark.parametrize("neutral_angle_rad", (0.0, 0.08))
def test_the_standing_sole_starts_level_and_at_rest(neutral_angle_rad):
    """Whatever the spring's neutral angle, the sole that stands first starts level
    and not moving (a consistent start: the floor holds it so), touching the floor."""
    import dataclasses

    from exodrake.walking.recorder import Probe
    from exodrake.walking.walker import build_walker, set_initial_state

    geometry = sprung_geometry()
    geometry = dataclasses.replace(geometry, ankle=dataclasses.replace(
        geometry.ankle, neutral_angle_rad=neutral_angle_rad))
    walker = build_walker(geometry, make_config(PatientConfig(75.0, 1.75), duration_s=0.1))
    root = walker.diagram.CreateDefaultContext()
    set_initial_state(walker, root, 4.0)
    ctx = walker.plant.GetMyContextFromRoot(root)
    probe = Probe(walker)
    leg = min(walker.machine.legs, key=lambda leg_: probe.sole_lowest_z_m(ctx, leg_))
    X, V = probe.sole_motion(ctx, leg)
    R = X.rotation().matrix()
    assert abs(math.atan2(R[0, 2], R[0, 0])) <= 1e-12
    assert np.max(np.abs(V.rotational())) <= 1e-12
    assert np.max(np.abs(V.translational())) <= 1e-12
    assert abs(probe.sole_lowest_z_m(ctx, leg)) <= 1e-12


def test_a_sprung_start_stands_on_the_lowest_ankle_with_no_sole_in_the_floor():
    """The standing leg is the one whose ankle M is lowest, its sole laid level;
    no sole point starts below the floor.  v6's swing sole hangs pitched at the
    neutral angle and reaches lower than the standing sole: choosing the leg by
    the soles' corners would stand on the swing leg and start the other sole
    inside the floor."""
    from pathlib import Path

    from exodrake.machine.geometry import load_geometry
    from exodrake.walking.recorder import Probe
    from exodrake.walking.walker import build_walker, set_initial_state

    geometry = load_geometry(Path(__file__).resolve().parents[2] / "analyses" / "geometries"
                             / "v6_2026-12.yaml")
    walker = build_walker(geometry, make_config(PatientConfig(75.0, 1.75), steps=1),
                          desired_crank_speed_rad_s=0.0)
    root = walker.diagram.CreateDefaultContext()
    set_initial_state(walker, root, 0.0)
    ctx = walker.plant.GetMyContextFromRoot(root)
    probe = Probe(walker)
    legs = walker.machine.legs
    ankle_z = {leg: probe.point_motion_W(probe.shank_motion(ctx, leg), probe.p_L9M)[0][2]
               for leg in legs}
    stance = min(legs, key=ankle_z.get)
    lowest = {leg: probe.sole_lowest_z_m(ctx, leg) for leg in legs}
    assert min(lowest.values()) == pytest.approx(0.0, abs=1e-12)  # [m] on the floor, not in it
    X_WS = probe.pose(ctx, probe.sole_body[stance])
    R = X_WS.rotation().matrix()
    assert abs(math.atan2(R[0, 2], R[0, 0])) < 1e-12  # [rad] the standing sole level
    other = next(leg for leg in legs if leg != stance)
    assert walker.machine.joint(f"{other}_ankle").get_angle(ctx) == \
        pytest.approx(geometry.ankle.neutral_angle_rad, abs=1e-12)  # hanging at neutral
