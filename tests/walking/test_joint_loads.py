"""Every pin's force while walking (exodrake.walking.joint_loads and
exodrake.walking.pin_forces): the per-step Newton-Euler forces against the dense solve and
Drake's reaction port; Drake's port balances every body's momentum change; the
pitch map, the loop gaps, the rows' kinematics and the robust figures."""

from __future__ import annotations


import numpy as np
import pytest

from exodrake.machine.anthropometry import PatientConfig
from exodrake.dynamics.inverse_dynamics import JOINT_NAMES
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
from exodrake.walking.joint_loads import (MOMENTUM_BALANCE_TOLERANCE, body_accelerations_W,
                                  build_joint_load_model, momentum_balance,
                                  moving_average, pitch_rad, robust_figures, rotate_y,
                                  times_G_T)
from exodrake.walking.pin_force_recorder import ROUTE_AGREEMENT_TOLERANCE, JointLoadRecorder
from exodrake.walking.pin_forces import LoopGaps, build_newton_euler_model, newton_euler_joint_forces
from exodrake.model.loop_kinematics import loop_cut_points, loop_gap_queries, loop_gaps_W
from exodrake.stages.walk import make_config
from exodrake.walking.simulation import simulate_walk
from exodrake.walking.walker import build_walker, set_initial_state


@pytest.fixture(scope="module")
def leg():
    return load_geometry(REFERENCE_GEOMETRY_FILE)


@pytest.fixture(scope="module")
def walk(leg):
    # 0.5 s: the left foot's stance and the right foot's landing (double support,
    # where the largest pin forces occur).
    return simulate_walk(leg, make_config(PatientConfig(75.0, 1.75), duration_s=0.5))


def test_every_joint_is_recorded(walk):
    assert set(walk.reaction_F_W) == set(JOINT_NAMES) and len(JOINT_NAMES) == 25
    assert set(walk.peak_reaction_N) == set(JOINT_NAMES)
    for name in JOINT_NAMES:
        assert walk.reaction_F_W[name].shape == (walk.time_s.size, 3)
        # The raw peak is over every step, so at least the largest row value.
        rows = np.hypot(walk.reaction_F_W[name][:, 0], walk.reaction_F_W[name][:, 2])
        assert walk.peak_reaction_N[name] >= rows.max() - 1e-9


def test_drakes_port_balances_every_body(walk):
    """Drake's reaction port (tree joints) with the cut forces of (JL2), at the
    step's start state where the discrete plant computes them, balances the
    momentum of every other body to rounding, with the hydroelastic contact
    forces on the shanks (measured 6e-16 of the peak; 1.1e-3 when the port was
    rotated with the state after the step, as the recorder once did)."""
    mb = walk.momentum_balance
    assert mb.passed and mb.max_residual_relative <= MOMENTUM_BALANCE_TOLERANCE
    assert mb.max_residual_relative <= 1e-9
    assert mb.tolerance_relative == 0.01
    rows = walk.momentum_balance_inputs["rows"]
    assert mb.rows_checked == rows.size >= walk.time_s.size // 4
    # The eight bodies that define the cut forces are not counted as checks.
    assert len(mb.bodies_defining_cut_forces) == 8
    assert len(mb.per_body_max_residual_N) == 9


def test_the_balance_check_can_fail(leg, walk):
    """The same check on forces with one cut force 10 % off (K of the left leg,
    as if the constraint force were misread) fails on the shank."""
    walker = build_walker(leg, make_config(PatientConfig(75.0, 1.75), duration_s=0.1))
    root = walker.diagram.CreateDefaultContext()
    set_initial_state(walker, root, 4.0)
    model = build_joint_load_model(walker.plant, walker.machine,
                                   walker.plant.GetMyContextFromRoot(root))
    inputs = walk.momentum_balance_inputs
    F = inputs["F_W"].copy()
    F[:, JOINT_NAMES.index("left_K")] *= 1.1
    assert walk.momentum_balance.per_body_max_residual_N["left_shank_LKM"] < 0.01 * \
        walk.momentum_balance.peak_force_N
    rows = inputs["rows"]
    bad = momentum_balance(model, walk.time_s[rows], F,
                           {leg: f[rows] for leg, f in walk.contact_F_W.items()},
                           inputs["A"], inputs["q"], inputs["v"],
                           walk.momentum_balance.peak_force_N)
    assert not bad.passed and bad.worst_body in ("left_shank_LKM", "left_link8_JK")


def _walker_at_start(leg):
    """A 75 kg walker at its initial state: (walker, root context, plant, plant
    context, joint-load model)."""
    walker = build_walker(leg, make_config(PatientConfig(75.0, 1.75), duration_s=0.1))
    root = walker.diagram.CreateDefaultContext()
    set_initial_state(walker, root, 4.0)
    plant = walker.plant
    ctx = plant.GetMyMutableContextFromRoot(root)
    return walker, root, plant, ctx, build_joint_load_model(plant, walker.machine, ctx)


def test_pitch_map_matches_drake(leg):
    walker, root, plant, ctx, model = _walker_at_start(leg)
    q = plant.GetPositions(ctx) + np.random.default_rng(0).normal(0.0, 0.3, plant.num_positions())
    plant.SetPositions(ctx, q)
    theta = pitch_rad(model, q[None, :])[0]
    for k, name in enumerate(model.body_names):
        R = plant.EvalBodyPoseInWorld(ctx, walker.machine.body(name)).rotation().matrix()
        assert np.allclose(R, [[np.cos(theta[k]), 0, np.sin(theta[k])], [0, 1, 0],
                               [-np.sin(theta[k]), 0, np.cos(theta[k])]], atol=1e-12), name


def test_body_accelerations_match_drakes_port(leg):
    """(JL3) from the states before and after each step gives what the discrete
    plant's body-accelerations port reports, for every body, to 1e-12 of the
    largest acceleration (the recorder uses it instead of evaluating the port at
    every step); vdot = (v+ - v0) / dt is the plant's own to the bit."""
    from pydrake.systems.analysis import Simulator

    config = make_config(PatientConfig(75.0, 1.75), duration_s=0.1)
    walker = build_walker(leg, config)
    root = walker.diagram.CreateDefaultContext()
    set_initial_state(walker, root, 4.0)
    plant = walker.plant
    ctx = plant.GetMyMutableContextFromRoot(root)
    model = build_joint_load_model(plant, walker.machine, ctx)
    simulator = Simulator(walker.diagram, root)
    simulator.Initialize()
    dt, nq = config.time_step_s, plant.num_positions()
    states, port, vdot_port = [plant.GetPositionsAndVelocities(ctx)], [], []
    for k in range(1, 201):
        simulator.AdvanceTo(k * dt)
        states.append(plant.GetPositionsAndVelocities(ctx))
        A = plant.get_body_spatial_accelerations_output_port().Eval(ctx)
        port.append([A[i].get_coeffs() for i in model.body_port_index])
        vdot_port.append(plant.get_generalized_acceleration_output_port().Eval(ctx))
    x = np.array(states)
    q0, v0 = x[:-1, :nq], x[:-1, nq:]
    vdot = (x[1:, nq:] - v0) / dt
    assert np.array_equal(vdot, np.array(vdot_port))
    port = np.array(port)
    ours = body_accelerations_W(model, q0, v0, vdot)
    assert np.max(np.abs(ours - port)) <= 1e-12 * np.max(np.abs(port))


def test_pitch_map_product_is_blas_bit_for_bit(leg):
    """times_G_T (signed column sums, no BLAS) gives x @ G.T to the last bit."""
    walker = build_walker(leg, make_config(PatientConfig(75.0, 1.75), duration_s=0.1))
    root = walker.diagram.CreateDefaultContext()
    set_initial_state(walker, root, 4.0)
    model = build_joint_load_model(walker.plant, walker.machine,
                                   walker.plant.GetMyContextFromRoot(root))
    x = np.random.default_rng(1).normal(0.0, 3.0, (500, model.G.shape[1]))
    assert set(np.unique(model.G)) <= {0.0, -1.0}
    assert np.array_equal(times_G_T(model, x), x @ model.G.T)
    cols = model.recorded_bodies
    assert np.array_equal(times_G_T(model, x, cols), x @ model.G[list(cols)].T)


def _steps_with_port(leg, steps=200):
    """A 75 kg walk from its start, one time step at a time: (walker, model,
    Newton-Euler model, states (steps + 1, nx), the port's tree-joint forces
    (steps, n_tree, 6) [torque; force] in Jc, generalized contact forces
    (steps, nv), shaft actuation (steps,), dt)."""
    from pydrake.systems.analysis import Simulator

    walker, root, plant, ctx, model = _walker_at_start(leg)
    ne = build_newton_euler_model(plant, walker.machine, ctx, model,
                                  loop_cut_points(walker.machine, leg))
    simulator = Simulator(walker.diagram, root)
    simulator.Initialize()
    dt = walker.config.time_step_s
    port = plant.get_reaction_forces_output_port()
    contact = plant.get_generalized_contact_forces_output_port(walker.machine.model_instance)
    actuator = int(plant.GetJointActuatorByName("shaft_A",
                                                walker.machine.model_instance).input_start())
    X, R, TC, U = [plant.GetPositionsAndVelocities(ctx)], [], [], []
    for k in range(1, steps + 1):
        simulator.AdvanceTo(k * dt)
        X.append(plant.GetPositionsAndVelocities(ctx))
        r = port.Eval(ctx)
        R.append([r[i].get_coeffs() for i in model.tree_port_index])
        TC.append(contact.Eval(ctx).copy())
        U.append(plant.get_net_actuation_output_port().Eval(ctx)[actuator])
    return walker, model, ne, np.array(X), np.array(R), np.array(TC), np.array(U), dt


@pytest.fixture(scope="module")
def stepped(leg):
    return _steps_with_port(leg)


def test_newton_euler_equals_the_dense_solve_and_misses_the_port_by_sap_residual(stepped):
    """The block-triangular solve of (NE1, NE2) equals the 51-equation dense solve
    (analyses/recorder_posthoc_check.py) to 1e-12 of the peaks; it misses Drake's
    port (tree joints, rotated at the step's start state) by SAP's residual,
    measured at most 2.3e-4 of the joint's peak over these 50 ms (0.14 N; the
    start carries no transient, so the peaks are the stance's: 376 N at left E,
    739 N at the shaft), and
    by 4.6x that rotated with the state after the step (the rotation the
    recorder once used)."""
    import dataclasses
    import importlib.util
    from pathlib import Path

    walker, model, ne, X, R, TC, U, dt = stepped
    nq = model.q0.size
    q0, v0, q1, v1 = X[:-1, :nq], X[:-1, nq:], X[1:, :nq], X[1:, nq:]
    F, tau = newton_euler_joint_forces(model, ne, q0, v0, (v1 - v0) / dt, TC)
    assert ne.plan is not None and len(ne.plan) == 8
    F_dense, tau_dense = newton_euler_joint_forces(model, dataclasses.replace(ne, plan=None),
                                                   q0, v0, (v1 - v0) / dt, TC)
    path = Path(__file__).resolve().parents[2] / "analyses" / "recorder_posthoc_check.py"
    spec = importlib.util.spec_from_file_location("posthoc", path)
    posthoc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(posthoc)
    extras = posthoc.extras(walker.plant, walker.machine, model,
                            loop_cut_points(walker.machine, walker.geometry),
                            _context_with_masses(walker, X[0]))
    F51, tau51 = posthoc.solve_pins(model, extras, q0, v0, (v1 - v0) / dt, TC)
    peak = np.max(np.hypot(F[..., 0], F[..., 2]), axis=0)
    for other in (F_dense, F51):
        assert np.max(np.abs(F - other)[..., [0, 2]].max(axis=(0, 2)) / peak) <= 1e-12
    assert np.max(np.abs(tau - tau_dense)) <= 1e-12 * np.max(np.abs(tau))
    assert np.max(np.abs(tau + tau51)) <= 1e-12 * np.max(np.abs(tau))  # its sign: about -y
    index = {n: k for k, n in enumerate(model.joint_names)}
    worst = {}
    for label, q in (("start", q0), ("after", q1)):
        theta = pitch_rad(model, q)
        worst[label] = max(
            np.max(np.abs(F[:, index[n]][:, [0, 2]]
                          - rotate_y(theta[:, model.distal[index[n]]], R[:, r, 3:])[:, [0, 2]]))
            / peak[index[n]] for r, n in enumerate(model.tree_names))
    assert 1e-6 <= worst["start"] <= 5e-4, worst
    assert worst["after"] >= 3 * worst["start"], worst
    # The shaft torque against the net actuation (about -y): SAP's residual too.
    assert np.max(np.abs(tau + U)) <= 1e-2 * np.max(np.abs(U))


def _context_with_masses(walker, x):
    """A plant context of ``walker`` with its patient masses, at state x."""
    root = walker.diagram.CreateDefaultContext()
    set_initial_state(walker, root, 4.0)
    ctx = walker.plant.GetMyMutableContextFromRoot(root)
    walker.plant.SetPositionsAndVelocities(ctx, x)
    return ctx


def test_chunked_recorder_equals_one_solve_and_its_agreement_check_can_fail(stepped):
    """The recorder, fed the same steps in blocks of 7 and 64-step chunks (three
    chunk boundaries in 200 steps), gives every step's magnitudes, the peaks and
    their times of one solve over all steps (to 1e-12); with the port at every
    5th row its route agreement passes, and it fails for a model whose shank is
    10 % heavier than the plant's."""
    import dataclasses

    walker, model, ne, X, R, TC, U, dt = stepped
    nq = model.q0.size
    q0, v0, v1 = X[:-1, :nq], X[:-1, nq:], X[1:, nq:]
    F, _ = newton_euler_joint_forces(model, ne, q0, v0, (v1 - v0) / dt, TC)
    magnitude = np.hypot(F[..., 0], F[..., 2])
    t = dt * np.arange(1, len(X))

    def record(m):
        rec = JointLoadRecorder(m, ne, dt, 1.0, X[0, :nq], X[0, nq:], chunk_steps=64)
        for start in range(0, len(t), 7):
            end = min(start + 7, len(t))
            rec.push(t[start:end], X[1 + start:1 + end], TC[start:end], U[start:end])
            if end % 5 == 0:
                rec.row_port(R[end - 1, :, 3:])
        return rec.finish()

    loads = record(model)
    assert loads.magnitude_N.shape == (200, len(JOINT_NAMES))
    assert np.allclose(loads.magnitude_N, magnitude.astype(np.float32), rtol=1e-6, atol=0)
    for j, name in enumerate(JOINT_NAMES):
        i = int(np.argmax(magnitude[:, j]))
        assert loads.peak[name]["F_N"] == pytest.approx(magnitude[i, j], rel=1e-12), name
        assert loads.peak[name]["time_s"] == t[i], name
    a = loads.agreement
    assert a.passed and a.rows_compared == len(loads.port_rows) > 0
    assert a.max_difference_relative <= ROUTE_AGREEMENT_TOLERANCE
    heavy = model.mass_kg.copy()
    heavy[list(model.contact_body.values())] *= 1.1
    bad = record(dataclasses.replace(model, mass_kg=heavy)).agreement
    assert not bad.passed and bad.max_difference_relative > ROUTE_AGREEMENT_TOLERANCE


def test_loop_gaps_match_drakes_kinematics(leg):
    """The plain-float loop gaps equal Drake's (CalcPointsPositions) at random
    configurations, to 1e-12 m, where the gaps are up to centimetres."""
    walker, root, plant, ctx, model = _walker_at_start(leg)
    cuts = loop_cut_points(walker.machine, leg)
    gauge = LoopGaps(model, build_newton_euler_model(plant, walker.machine, ctx, model, cuts))
    queries = loop_gap_queries(cuts)
    rng = np.random.default_rng(3)
    q_start = plant.GetPositions(ctx)
    largest = 0.0
    for _ in range(5):
        q = q_start + rng.normal(0.0, 0.05, q_start.size)
        plant.SetPositions(ctx, q)
        drake = np.linalg.norm(loop_gaps_W(plant, ctx, cuts, queries), axis=1)
        ours = np.array(gauge(q))
        largest = max(largest, float(np.max(drake)))
        assert np.max(np.abs(ours - drake)) <= 1e-12
    assert largest > 1e-3


def test_robust_figures_by_hand():
    dt = 0.25e-3
    t = np.arange(400) * dt
    x = np.full(400, 100.0)
    x[200] = 1000.0  # a one-step spike
    r = robust_figures(t, x, 80)
    assert r["F_20ms_mean_peak_N"] == pytest.approx(100.0 + 900.0 / 80, rel=1e-12)
    assert r["F_p95_N"] == 100.0  # the spike is above the 95th percentile
    assert moving_average(np.arange(5.0), 2).tolist() == [0.5, 1.5, 2.5, 3.5]


def test_row_kinematics_match_drakes_queries(leg):
    """The rows' read-outs from their states (walking.row_kinematics.RowKinematics: shank
    points' positions and velocities, the slip speed at a point, kinetic and
    gravitational potential energy) equal Drake's queries on a context at the
    same random states, to 1e-12 relative (positions to 1e-12 m)."""
    from exodrake.walking.recorder import Probe, gravity_potential_energy_J
    from exodrake.walking.row_kinematics import RowKinematics

    walker, root, plant, ctx, model = _walker_at_start(leg)
    probe = Probe(walker)
    ne = build_newton_euler_model(plant, walker.machine, ctx, model, probe.cuts)
    kin = RowKinematics(walker, ctx, model, ne, probe)
    rng = np.random.default_rng(7)
    x_start = plant.GetPositionsAndVelocities(ctx)
    X = x_start + rng.normal(0.0, 0.05, (4, x_start.size))
    nq = plant.num_positions()
    points = kin.points(X[:, :nq], X[:, nq:])
    ke, pe = kin.energies_J(X[:, :nq], X[:, nq:])
    for i, x in enumerate(X):
        plant.SetPositionsAndVelocities(ctx, x)
        assert ke[i] == pytest.approx(plant.CalcKineticEnergy(ctx), rel=1e-12)
        assert pe[i] == pytest.approx(gravity_potential_energy_J(plant, ctx), rel=1e-12)
        for (leg_, name), (p, v, _, _) in points.items():
            motion = (probe.shank_motion if name == "M" else probe.sole_motion)(ctx, leg_)
            p_W, v_W = probe.point_motion_W(motion, probe.p_L9M if name == "M"
                                            else probe.p_BSo)
            assert np.max(np.abs(p[i] - p_W)) <= 1e-12
            assert np.max(np.abs(v[i] - v_W)) <= 1e-12 * max(1.0, np.max(np.abs(v_W)))
        # The slip speed at the sole's centre: |v_x| there (the plane's v_y = 0).
        p_sole = points[("left", "sole")][0][i]
        slip = kin.slip_speeds_m_s(kin.tree(x[None, :]), "left", p_sole[None, :])[0]
        v = probe.point_motion_W(probe.sole_motion(ctx, "left"), probe.p_BSo)[1]
        assert slip == pytest.approx(np.hypot(v[0], v[1]), rel=1e-12)


@pytest.mark.parametrize("geometry", ("rigid", "sprung"))
def test_step_energy_terms_are_drakes(leg, geometry):
    """The time stepping's shares of the energy budget's residual
    (RowKinematics.step_energy_terms_J) by Drake's queries at three consecutive
    random states, to 1e-12 relative: 1/2 dv^T M(q0) dv with Drake's mass
    matrix; dt tau_g(q0) . v+ against Drake's gravitational energy; the closures'
    forces times the relative velocity of their points, from Drake's body
    velocities.  With and without a sole body."""
    from pydrake.multibody.tree import BodyIndex

    from tests.helpers import sprung_geometry
    from exodrake.walking.recorder import Probe, gravity_potential_energy_J
    from exodrake.walking.row_kinematics import RowKinematics

    walker, root, plant, ctx, model = _walker_at_start(
        leg if geometry == "rigid" else sprung_geometry())
    probe = Probe(walker)
    ne = build_newton_euler_model(plant, walker.machine, ctx, model, probe.cuts)
    kin = RowKinematics(walker, ctx, model, ne, probe)
    rng = np.random.default_rng(11)
    x_start = plant.GetPositionsAndVelocities(ctx)
    X = x_start + rng.normal(0.0, 0.05, (4, x_start.size))  # consecutive states
    F_cut = rng.normal(0.0, 100.0, (3, len(ne.cut_joints), 3))  # [N]
    dt, nq = 2.5e-4, plant.num_positions()
    terms = kin.step_energy_terms_J(X[:-1], X[1:], F_cut, dt)

    def point_velocity(col, p_B):
        body = plant.get_body(BodyIndex(model.body_port_index[col]))
        R = body.EvalPoseInWorld(ctx).rotation().matrix()
        return body.EvalSpatialVelocityInWorld(ctx).Shift(R @ p_B).translational()

    for i in range(3):
        v1 = X[i + 1, nq:]
        plant.SetPositionsAndVelocities(ctx, X[i + 1])
        pe1 = gravity_potential_energy_J(plant, ctx)
        plant.SetPositionsAndVelocities(ctx, np.concatenate([X[i, :nq], v1]))
        dv = v1 - X[i, nq:]
        assert terms["dissipation"][i] == pytest.approx(
            0.5 * dv @ plant.CalcMassMatrix(ctx) @ dv, rel=1e-12)
        gravity = (-dt * plant.CalcGravityGeneralizedForces(ctx) @ v1
                   - (pe1 - gravity_potential_energy_J(plant, ctx)))
        assert terms["gravity"][i] == pytest.approx(gravity, rel=1e-9, abs=1e-15)
        work = sum(dt * F_cut[i, c] @ (point_velocity(model.distal[j], p_BQ)
                                       - point_velocity(model.proximal[j], p_AP))
                   for c, (j, p_AP, p_BQ) in enumerate(zip(ne.cut_joints, ne.p_AP_A_m,
                                                            ne.p_BQ_B_m)))
        assert terms["loop_constraints"][i] == pytest.approx(-work, rel=1e-9)
    for values in terms.values():  # the checks are not vacuous
        assert np.all(np.abs(values) > 1e-9)
