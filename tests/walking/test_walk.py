"""Walking on the floor (exodrake.walking.simulation, exodrake.stages.walk),.

Tiers: physics invariants of a short walk at the default time step (loop gap,
work-energy budget, speed control, contact forces on the soles); the
quasi-static weight balance; failure detection with the simulated time in the
error; bad input exits 2 and writes nothing; the command line end to end, twice,
byte for byte.  Runs are short (well under a second of simulated time each) to
keep the file within about two minutes on two shared cores.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from exodrake.outputs import MANIFEST_NAME
from exodrake.machine.anthropometry import PatientConfig
from exodrake.cli import main
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
from exodrake.stages.walk import make_config
from exodrake.walking.config import BALL_GAP_TOLERANCE_M, DEFAULT_TIME_STEP_S, WalkDiverged
from exodrake.walking.metrics import (ENERGY_RESIDUAL_TOLERANCE, energy_budget,
                                      energy_residual_terms_J)
from exodrake.walking.simulation import simulate_walk, stand_weight_balance

SHORT_WALK_S = 0.6  # simulated time of the physics tests [s]
WEIGHT_TOLERANCE = 0.02  # quasi-static vertical force vs weight carried [-]


@pytest.fixture(scope="module")
def leg():
    return load_geometry(REFERENCE_GEOMETRY_FILE)


@pytest.fixture(scope="module")
def config():
    return make_config(PatientConfig(75.0, 1.75), duration_s=SHORT_WALK_S)


@pytest.fixture(scope="module")
def walk(leg, config):
    return simulate_walk(leg, config)


#: v1, the first reference, kept for the paper comparison: its sole turns with
#: the shank in stance (18.5 deg) and its feet need friction to progress, which
#: the start and the slip detector are tested on.
V1_FILE = REFERENCE_GEOMETRY_FILE.parent / "geometries" / "v1_2026-12.yaml"


@pytest.fixture(scope="module")
def v1_leg():
    return load_geometry(V1_FILE)


@pytest.fixture(scope="module")
def v1_walk(v1_leg, config):
    return simulate_walk(v1_leg, config)


# ---------------------------------------------------------------------------
# Physics invariants
def test_loop_gap_stays_within_tolerance(walk):
    assert walk.loop_gap_m.max() <= BALL_GAP_TOLERANCE_M


def test_the_machine_walks_forward_on_one_sole_at_a_time(walk):
    assert walk.frame_x_m[-1] > 0.05  # [m] in 0.6 s at about 0.19 m/s
    normal = np.stack([walk.contact_F_W[leg][:, 2] for leg in ("left", "right")])
    assert np.all(normal >= 0.0)  # the ground only pushes
    assert np.all(normal.max(axis=0) > 0.0)  # something always stands on the floor


def test_speed_controller_holds_the_crank(walk, config):
    # A stiff speed controller: within 5 % of the set point throughout.
    error = np.abs(walk.crank_speed_rad_s - config.crank_speed_rad_s)
    assert error.max() < 0.05 * config.crank_speed_rad_s


def test_the_stance_sole_starts_at_rest_on_the_floor(v1_leg, config):
    """The initial state is consistent with the standing contact: every point of
    the stance sole's (level) bottom face starts with no horizontal velocity,
    as static friction holds it, while the sole turns with the shank."""
    from exodrake.walking.recorder import Probe
    from exodrake.walking.walker import build_walker, set_initial_state

    walker = build_walker(v1_leg, config)
    root = walker.diagram.CreateDefaultContext()
    set_initial_state(walker, root, config.crank_speed_rad_s)
    ctx = walker.plant.GetMyContextFromRoot(root)
    probe = Probe(walker)
    stance = min(walker.machine.legs, key=lambda leg_: probe.sole_lowest_z_m(ctx, leg_))
    X_WB, V_WB = probe.sole_motion(ctx, stance)
    v_corners_W = [V_WB.Shift(X_WB.rotation().matrix() @ p).translational()
                   for p in probe.sole_corners_B]
    assert abs(V_WB.rotational()[1]) > 0.1  # [rad/s] the sole does turn
    assert max(abs(v[0]) for v in v_corners_W) < 1e-9  # [m/s] and does not slide


def test_the_start_is_no_load_event(v1_walk):
    """Started in its stride with the stance sole's contact patch at rest, v1's
    drive carries no start transient: over the first 20 ms the shaft torque
    stays under half the walk's peak (an inconsistent start, the sole sliding at
    7 mm/s, gave 29 N m there, above the 23 N m of the stance that follows).
    The reference v7 still has one (9.7 N m at 2.5 ms against 7.6 N m in its
    stride, README's known limitations)."""
    loads = v1_walk.joint_loads
    torque_Nm = np.abs(loads.step_crank_torque_Nm)
    first = loads.step_time_s <= 0.020
    assert torque_Nm[first].max() < 0.5 * torque_Nm.max()


def _start_torque_Nm(leg, time_step_s, closure="ball"):
    """The largest shaft torque over the first 3 ms of a walk [N m]."""
    r = simulate_walk(leg, make_config(PatientConfig(75.0, 1.75), duration_s=0.003,
                                       time_step_s=time_step_s, closure=closure))
    loads = r.joint_loads
    return float(np.abs(loads.step_crank_torque_Nm[loads.step_time_s <= 0.003]).max())


def test_the_references_start_transient_is_the_closures_settling(leg):
    """v7's start swings the shaft torque (9.7 N m at 2.5 ms, README's known
    limitations): the ball closures settling from their zero-gap initial state
    over a number of time steps, a numerical transient, so a smaller step
    lowers it (measured 9.66 / 7.4 N m at 0.25 / 0.125 ms) and closures that
    are force elements (bushings) have none (0.23 N m)."""
    coarse = _start_torque_Nm(leg, DEFAULT_TIME_STEP_S)
    fine = _start_torque_Nm(leg, DEFAULT_TIME_STEP_S / 2)
    assert coarse > 8.0 and fine < 0.85 * coarse
    assert _start_torque_Nm(leg, DEFAULT_TIME_STEP_S, closure="bushing") < 1.0


def test_work_energy_budget_closes(walk):
    budget = energy_budget(walk)
    assert budget.contact_work_J <= 0.0  # the soles dissipate
    assert abs(budget.residual_relative) < ENERGY_RESIDUAL_TOLERANCE


#: The budget's residual less its causes measured apart
#: (metrics.energy_residual_terms_J), relative to the energy that flowed: M(q)
#: changing within the steps.  Measured 1.3e-5 (this walk) and 1.1e-5 (the
#: sprung ankle's 0.5 s), 1.2e-4 and 6e-5 over 2 steps.
RESIDUAL_CAUSES_TOLERANCE = 5e-4


def test_the_energy_residual_is_the_time_stepping_s_by_cause(walk):
    """The residual is the implicit steps' own dissipation, less the loop
    closures' work, and gravity at each step's start, each measured apart
    (RowKinematics.step_energy_terms_J): no missing term."""
    budget = energy_budget(walk)
    flowed = budget.residual_J / budget.residual_relative
    terms = energy_residual_terms_J(walk)
    assert terms["spring"] == 0.0  # a rigid ankle
    # Not vacuous: the dissipation is larger than what the comparison allows.
    assert terms["dissipation"] > 2 * RESIDUAL_CAUSES_TOLERANCE * flowed
    assert abs(budget.residual_J - sum(terms.values())) <= RESIDUAL_CAUSES_TOLERANCE * flowed


def test_reaction_forces_are_on_the_distal_link_and_balance_the_frame(leg, config):
    """Standing still, the frame is in equilibrium: the forces on its child bodies
    (shaft, rockers, thighs, link 6) from it, as the reaction port gives them
    (force on the child at the joint), sum to minus what the frame loads them
    with, i.e. sum F_z = harness force - frame weight.  Checks the sign
    convention and that the ball-constraint forces are folded into the tree
    joints' reactions."""
    from pydrake.multibody.tree import JointIndex
    from pydrake.systems.analysis import Simulator

    from exodrake.walking.config import GRAVITY_M_S2
    from exodrake.walking.walker import build_walker, set_initial_state

    walker = build_walker(leg, config, desired_crank_speed_rad_s=0.0)
    root = walker.diagram.CreateDefaultContext()
    set_initial_state(walker, root, 0.0)
    simulator = Simulator(walker.diagram, root)
    simulator.AdvanceTo(0.4)
    plant = walker.plant
    ctx = plant.GetMyContextFromRoot(root)
    frame = walker.machine.body("frame")
    forces = plant.get_reaction_forces_output_port().Eval(ctx)
    total_z, children = 0.0, []
    for i in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(i))
        if joint.parent_body().index() == frame.index():
            R_WJc = joint.frame_on_child().CalcPoseInWorld(ctx).rotation().matrix()
            total_z += (R_WJc @ forces[i].translational())[2]
            children.append(joint.name())
    assert len(children) == 7  # shaft_A and, per leg, E, hip, F6
    # Newton on the frame (it is still settling by a few mm/s^2):
    # m a_z = -m g + F_harness - sum F_z.
    a_z = plant.get_generalized_acceleration_output_port().Eval(ctx)[
        plant.GetJointByName("frame_z").velocity_start()]
    expected = walker.harness_force_N - frame.get_mass(ctx) * (GRAVITY_M_S2 + a_z)
    assert total_z == pytest.approx(expected, rel=1e-3)


def test_quasi_static_weight_balance(leg, config):
    balance = stand_weight_balance(leg, config)
    assert abs(balance.relative_error) <= WEIGHT_TOLERANCE, balance


def test_default_time_step_is_the_studys_choice():
    study = json.loads((Path(__file__).resolve().parents[2] / "analyses"
                        / "walk_timestep_study.json").read_text())
    assert study["chosen_time_step_s"] == DEFAULT_TIME_STEP_S


# ---------------------------------------------------------------------------
# Failure detection
def test_absurd_time_step_stops_naming_the_time(leg):
    config = make_config(PatientConfig(75.0, 1.75), duration_s=0.3, time_step_s=0.05)
    with pytest.raises(WalkDiverged, match=r"diverged at t = \d+\.\d+ s: "):
        simulate_walk(leg, config)


def test_sole_sinking_is_the_frame_through_the_floor(leg, config):
    soft = dataclasses.replace(config, duration_s=0.5, hydroelastic_modulus_Pa=1e3)
    with pytest.raises(WalkDiverged, match=r"at t = \d+\.\d+ s: (frame through the floor|"
                                           r"loop-closure gap)"):
        simulate_walk(leg, soft)


def test_loop_gap_past_tolerance_is_reported_with_its_time_and_pin(leg, config):
    """The message names the time and the pin whose closure opened (one of each
    leg's four cuts C, G, I, K), and what makes a ball constraint's gap grow."""
    with pytest.raises(WalkDiverged, match=r"at t = 0\.\d+ s: loop-closure gap \S+ m at pin "
                                           r"(left|right)_[CGIK] exceeds .*heavily loaded pin"):
        simulate_walk(leg, dataclasses.replace(config, duration_s=0.1), gap_limit_m=1e-9)


def test_feet_slipping_without_progress(v1_leg):
    # Nearly frictionless floor, frame starting at rest (else it would coast on),
    # fast crank (two revolutions in 1.26 s).
    config = dataclasses.replace(make_config(
        PatientConfig(75.0, 1.75), duration_s=1.3, mu=0.02, crank_speed_rad_s=10.0),
        start_frame_at_rest=True)
    with pytest.raises(WalkDiverged, match="feet slipping without progress"):
        simulate_walk(v1_leg, config, expected_advance_per_rev_m=0.3)


# ---------------------------------------------------------------------------
# Command line
@pytest.mark.parametrize("option, value, allowed", [
    ("--patient-mass", "10", r"\[30, 200\] kg"),
    ("--body-weight-support", "120", r"\[0, 100\] %"),
    ("--body-weight-support", "-1", r"\[0, 100\] %"),
    ("--mu", "0", r"\(0, 10\]"),
    ("--mu", "-0.5", r"\(0, 10\]"),
    ("--steps", "0", r"whole number in \[1, 1000\]"),
    ("--duration", "0", r"\(0, 3600\] s"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, option, value, allowed):
    out = tmp_path / "walk"
    argv = ["walk", "--out", str(out)]
    if option != "--patient-mass":
        argv += ["--patient-mass", "75"]
    with pytest.raises(SystemExit) as e:
        main(argv + [option, value])
    assert e.value.code == 2
    err = capsys.readouterr().err
    # The message names the option, the value given and what is allowed.
    assert option in err and repr(value) in err, err
    assert re.search(allowed, err), err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_static_friction_below_dynamic_is_refused(tmp_path, capsys):
    out = tmp_path / "walk"
    code = main(["walk", "--patient-mass", "75", "--mu", "1.2", "--mu-static", "1.0",
                 "--out", str(out)])
    assert code == 2
    assert "--mu-static" in capsys.readouterr().err
    assert not out.exists()


def test_divergence_exits_1_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "walk"
    code = main(["walk", "--patient-mass", "75", "--duration", "0.3", "--time-step", "0.05",
                 "--no-animation", "--out", str(out)])
    assert code == 1
    assert "diverged at t = " in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_cli_end_to_end_twice_gives_identical_bytes(tmp_path, capsys):
    outs = [tmp_path / "a", tmp_path / "b"]
    errs = []
    for out, verbose in zip(outs, ([], ["--verbose"])):
        assert main(["walk", "--patient-mass", "75", "--duration", "0.3",
                     "--out", str(out), *verbose]) == 0
        captured = capsys.readouterr()
        errs.append(captured.err)
        # The print judges the geometry's frame-fixed targets from the one table.
        assert "frame-fixed design targets" in captured.out
        assert re.search(r"machine behind the hip 459\.0 mm at D \(target <= 300 mm\): "
                         r"MISSED", captured.out)
    # Drake's own log lines only with --verbose (its Meshcat's INFO line is written
    # every run; its note on rigid half spaces once a process, so it proves nothing
    # here); the animation's Meshcat on loopback, on a port the system picked
    # (never Meshcat's default 7000).
    assert "Rigid (non-deformable)" not in errs[0] and "Meshcat" not in errs[0]
    assert "drake" not in errs[0].lower().replace("exodrake", "")
    listening = [line for line in errs[1].splitlines() if "Meshcat listening" in line]
    assert listening and "http://localhost:" in listening[0]
    assert not listening[0].rstrip().endswith(":7000")
    expected = {"walk.csv", "walk_steps.csv.gz", "summary.json", "timing.json",
                "frame_travel.svg",
                "sole_com_position.svg", "sole_com_velocity.svg", "hip_forces.svg",
                "knee_forces.svg", "animation.html", "config.yaml", "geometry.yaml",
                "scenario.yaml",
                MANIFEST_NAME}
    assert {p.name for p in outs[0].iterdir()} == expected
    for name in sorted(expected - {"timing.json"}):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
    summary = json.loads((outs[0] / "summary.json").read_text())
    assert summary["max_loop_gap_m"] <= BALL_GAP_TOLERANCE_M
    assert summary["checks"]["quasi_static_weight_balance_within_2_percent"] is True
    assert "explanation" in summary["paper"]
    timing = json.loads((outs[0] / "timing.json").read_text())
    assert timing["real_time_factor"] > 0 and timing["peak_rss_mb"] > 0
    html = (outs[0] / "animation.html").read_text()
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:500]
    assert "<script src=" not in html  # self-contained: nothing fetched to play
    import pandas as pd
    table = pd.read_csv(outs[0] / "walk.csv")
    for column in ("time_s", "frame_x_m", "frame_z_m", "left_sole_az_m_s2",
                   "crank_torque_Nm", "left_hip_Fx_N", "right_knee_Fz_link_N",
                   "left_contact_peak_pressure_Pa", "right_slip_speed_m_s", "loop_gap_m"):
        assert column in table.columns
    assert math.isclose(table["time_s"].iloc[-1], 0.3, abs_tol=1e-9)


def test_bushing_closures_run_and_report_their_gap(leg, config):
    """Bushings are compliant (exodrake.model.plant: 1e5 N/m): the loops open by far
    more than the ball constraints' 1e-5 m, and the run reports it."""
    result = simulate_walk(leg, dataclasses.replace(config, duration_s=0.3, closure="bushing"))
    assert BALL_GAP_TOLERANCE_M < result.loop_gap_m.max() < 0.05


def test_the_animation_draws_the_patient_segments_where_the_dynamics_puts_them(leg):
    """Thigh from F to L on the thigh link, shank from L to M on the shank link, the
    foot on the sole plate's top face: the drawn axes end at those points (in the
    leg's plane shifted inboard), sized from the anthropometric table."""
    from exodrake.machine.mass_properties import SOLE_THICKNESS_M, sole_pose
    from exodrake.walking.animation import PATIENT_INBOARD_OFFSET_M, patient_segment_shapes

    patient = PatientConfig(75.0, 1.75)
    shapes = {s.name: s for s in patient_segment_shapes(leg, patient)}
    assert sorted(shapes) == sorted(f"{side}_patient_{seg}" for side in ("left", "right")
                                    for seg in ("thigh", "shank", "foot"))
    for seg, end in (("thigh", leg.points.L_on_FG), ("shank", leg.points.M_on_LK)):
        s = shapes[f"left_patient_{seg}"]
        radius, length = s.size_m
        ends = [s.p_BoGo_B + k * 0.5 * length * s.R_BG[:, 2] for k in (-1.0, 1.0)]
        inboard = np.array([0.0, -PATIENT_INBOARD_OFFSET_M, 0.0])
        expected = [inboard, np.array([end.u_m, 0.0, end.v_m]) + inboard]
        assert min(np.max(np.abs(ends[0] - e)) for e in expected) < 1e-12
        assert min(np.max(np.abs(ends[1] - e)) for e in expected) < 1e-12
    foot = shapes["right_patient_foot"]
    assert foot.size_m == pytest.approx((0.152 * 1.75, 0.055 * 1.75, 0.039 * 1.75))
    p_LSo, pitch = sole_pose(leg)
    # The foot's lowest face is the sole plate's top face (S z = t / 2).
    bottom_S = foot.R_BG.T @ (foot.p_BoGo_B - p_LSo) - np.array([0, 0, foot.size_m[2] / 2])
    assert bottom_S[2] == pytest.approx(SOLE_THICKNESS_M / 2, abs=1e-12)
    assert bottom_S[1] == pytest.approx(PATIENT_INBOARD_OFFSET_M, abs=1e-12)


def test_summary_holds_the_acceptance_figures(walk, config):
    """Frame height range, slip and peak / weight in the summary, from the result's
    own series (the 0.6 s walk is shorter than a revolution: its whole run counts)."""
    from exodrake.cli.walk import acceptance_text
    from exodrake.walking.metrics import walk_summary

    s = walk_summary(walk, config, 0.15, 0.05, 0.15)
    assert s["frame_height_range_after_first_step_m"] == pytest.approx(
        np.ptp(walk.frame_z_m), abs=1e-15)
    hip = max(walk.peak_reaction_N["left_hip"], walk.peak_reaction_N["right_hip"])
    assert s["peak_force_over_weight_carried"]["hip"] * walk.weight_carried_N == \
        pytest.approx(hip, rel=1e-12)
    for leg in ("left", "right"):
        in_contact = walk.contact_F_W[leg][:, 2] > 0.01 * walk.weight_carried_N
        slip = np.trapezoid(np.where(in_contact, walk.slip_speed_m_s[leg], 0.0), walk.time_s)
        # rectangle rule (the summary's) against the trapezoid: within one row's slip
        assert s["slip_distance_m"][leg] == pytest.approx(
            slip, abs=2 * config.sample_period_s * walk.slip_speed_m_s[leg].max())
    text = acceptance_text(s)
    assert "slip while in contact" in text and "frame height range" in text
    assert "largest loop-closure gap" in text
    # The paper's figures with the report's tolerance (its paper comparison): 10 %.
    assert "distance per 5 steps (the paper's)" in text and "1.5 within 10 %" in text
    from exodrake.walking.metrics import walk_targets

    by_what = {what: met for what, _, _, _, met in walk_targets(s)}
    assert by_what["step height (the paper's)"] == s["paper"]["step_height_within_tolerance"]
    assert "MISSED" not in text
