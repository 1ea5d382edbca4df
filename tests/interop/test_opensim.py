"""``exodrake export opensim``: the model opens in OpenSim, the motion replays with
the loops closed and the markers where our kinematics puts them, the loads read as
OpenSim tables.

Needs the ``opensim`` package (extra ``[opensim]``, installed by tools/setup.sh for
CI).  Without it these tests fail and say how to install it, unless
EXODRAKE_NO_OPENSIM=1 is set (CI never sets it).
"""

import math
import os

import numpy as np
import pandas as pd
import pytest

from tests.helpers import exit_status, reference_geometry

from exodrake.interop import opensim as ox
from exodrake.machine.anthropometry import PatientConfig, human_segments
from exodrake.stages import export

MARKER_TOL_M = 1e-6  # markers where our kinematics puts them [m]
CONSTRAINT_TOL = 1e-9  # position constraint error of a replayed sample [m]


def opensim():
    if os.environ.get("EXODRAKE_NO_OPENSIM") == "1":
        pytest.skip("EXODRAKE_NO_OPENSIM=1: OpenSim tests skipped on request")
    try:
        import opensim as osim
    except ImportError:
        pytest.fail("the opensim package is missing: `pip install -e .[opensim]` (or run "
                    "tools/setup.sh), or set EXODRAKE_NO_OPENSIM=1 to skip these tests")
    osim.Logger.setLevelString("warn")
    return osim


@pytest.fixture(scope="module")
def geometry():
    return reference_geometry()


@pytest.fixture(scope="module")
def dynamics_dir(tmp_path_factory):
    """A short ``exodrake dynamics`` run (one revolution, 36 samples)."""
    from exodrake.stages import dynamics

    out = tmp_path_factory.mktemp("dyn") / "run"
    dynamics.run(patient_mass_kg=75.0, patient_height_m=1.75, cycles=1,
                 samples_per_cycle=36, out_dir=out)
    return out


@pytest.fixture(scope="module")
def exported(tmp_path_factory, dynamics_dir):
    out = tmp_path_factory.mktemp("export") / "osim"
    export.run(out_dir=out, patient=PatientConfig(75.0, 1.75), from_dir=dynamics_dir)
    return out


def _vec(v) -> np.ndarray:
    return np.array([v.get(i) for i in range(3)])


def test_model_loads_initializes_and_has_the_sdf_names(exported):
    osim = opensim()
    model = osim.Model(str(exported / "exoskeleton.osim"))
    model.initSystem()
    coords = [model.getCoordinateSet().get(i).getName()
              for i in range(model.getNumCoordinates())]
    assert coords == ox.coordinate_names()
    assert coords[0] == "shaft_A" and "left_hip" in coords and "right_knee" in coords
    markers = [model.getMarkerSet().get(i).getName() for i in range(model.getMarkerSet().getSize())]
    assert markers == [f"{leg}_{p}" for leg in ("left", "right") for p in "ABCDEFGHIJKLM"]
    assert model.getNumConstraints() == 8
    assert _vec(model.getGravity()) == pytest.approx([0.0, -9.81, 0.0])


def test_masses_and_centre_of_mass_match_drakes_plant(geometry, exported):
    """OpenSim's total mass and whole-body centre of mass against Drake's plant
    parsed from the SDF, with the same patient, at the zero configuration and at a
    crank angle of 2 rad (frames mapped by R_GW)."""
    osim = opensim()
    from exodrake.dynamics.inverse_dynamics import human_body_masses
    from exodrake.model.plant import build_plant, set_patient_masses

    machine = build_plant(geometry)
    plant = machine.plant
    ctx = plant.CreateDefaultContext()
    set_patient_masses(machine, ctx, human_body_masses(
        geometry, human_segments(PatientConfig(75.0, 1.75), geometry)))
    model = osim.Model(str(exported / "exoskeleton.osim"))
    state = model.initSystem()
    bodies = [machine.body(n) for n in ox.body_mass_properties(geometry)]
    m_drake = sum(b.CalcSpatialInertiaInBodyFrame(ctx).get_mass() for b in bodies)
    assert model.getTotalMass(state) == pytest.approx(m_drake, rel=1e-12)

    time_s, coords = ox.coordinates_over_revolution(geometry, 720, 4.0)
    for i in (0, int(round(2.0 / (2 * math.pi) * 720))):
        for name, q in coords.items():
            model.getCoordinateSet().get(name).setValue(state, float(q[i]), False)
            machine.joint(name).set_angle(ctx, float(q[i]))
        model.realizePosition(state)
        p_com_G = _vec(model.calcMassCenterPosition(state))
        p_com_W = plant.CalcCenterOfMassPositionInWorld(ctx, [machine.model_instance])
        assert np.max(np.abs(p_com_G - ox.R_GW @ p_com_W)) < 1e-12


def test_motion_closes_the_loops_and_puts_the_markers_where_our_kinematics_does(
        geometry, exported):
    osim = opensim()
    model = osim.Model(str(exported / "exoskeleton.osim"))
    state = model.initSystem()
    table = osim.TimeSeriesTable(str(exported / "kinematics.mot"))
    assert table.getNumRows() == export.DEFAULT_SAMPLES  # exodrake kinematics' samples
    labels = list(table.getColumnLabels())
    assert labels == ox.coordinate_names()
    time_s = np.array(list(table.getIndependentColumn()))
    assert time_s[1] == pytest.approx(2 * math.pi / 720 / 4.0, rel=1e-12)
    expected = ox.markers_over_revolution_G(geometry, export.DEFAULT_SAMPLES)
    coords = model.getCoordinateSet()
    markers = model.getMarkerSet()
    worst_marker, worst_gap = 0.0, 0.0
    for i in range(table.getNumRows()):
        row = table.getRowAtIndex(i)
        for k, name in enumerate(labels):
            coords.get(name).setValue(state, row[k], False)
        model.realizePosition(state)
        qerr = state.getQErr()
        worst_gap = max(worst_gap, max(abs(qerr.get(j)) for j in range(qerr.size())))
        for name, p_G in expected.items():
            got = _vec(markers.get(name).getLocationInGround(state))
            worst_marker = max(worst_marker, float(np.max(np.abs(got - p_G[i]))))
    assert worst_marker < MARKER_TOL_M
    assert worst_gap < CONSTRAINT_TOL

    # Not vacuous: a coordinate 0.01 rad off opens a loop and moves a marker.
    coords.get("left_hip").setValue(state, table.getRowAtIndex(0)[labels.index("left_hip")]
                                    + 0.01, False)
    model.realizePosition(state)
    qerr = state.getQErr()
    assert max(abs(qerr.get(j)) for j in range(qerr.size())) > 1e-4
    got = _vec(markers.get("left_L").getLocationInGround(state))
    assert np.max(np.abs(got - expected["left_L"][0])) > 1e-3


def test_loads_read_as_time_series_tables_in_ground_axes(exported, dynamics_dir):
    osim = opensim()
    csv = pd.read_csv(dynamics_dir / "dynamics.csv")
    loads = osim.TimeSeriesTable(str(exported / "dynamics_joint_loads.sto"))
    assert loads.getNumRows() == len(csv)
    labels = list(loads.getColumnLabels())
    assert "left_hip_on_left_thigh_FGL_in_ground_fy" in labels
    assert "right_K_on_right_shank_LKM_in_ground_fx" in labels
    fy = loads.getDependentColumn("left_hip_on_left_thigh_FGL_in_ground_fy").to_numpy()
    fz = loads.getDependentColumn("left_hip_on_left_thigh_FGL_in_ground_fz").to_numpy()
    # y of ground is z of W (up); z of ground is -y of W (no force out of the plane).
    np.testing.assert_allclose(fy, csv["left_hip_Fz_N"], rtol=1e-12, atol=1e-9)
    assert np.all(fz == 0.0)
    torque = osim.TimeSeriesTable(str(exported / "dynamics_crank_torque.sto"))
    np.testing.assert_allclose(torque.getDependentColumn("shaft_A_moment").to_numpy(),
                               csv["crank_torque_Nm"], rtol=1e-12, atol=1e-9)


def test_export_without_a_run_writes_no_loads_and_is_deterministic(tmp_path):
    a = export.run(out_dir=tmp_path / "a", samples=36)
    export.run(out_dir=tmp_path / "b", samples=36)
    assert a == ["exoskeleton.osim", "kinematics.mot"]
    for name in a:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    assert exit_status(["export", "opensim", "--from", str(tmp_path), "--out", str(out)]) == 2
    assert "--from" in capsys.readouterr().err
    assert exit_status(["export", "opensim", "--patient-mass", "20", "--out", str(out)]) == 2
    assert "--patient-mass = '20'" in capsys.readouterr().err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == []


def test_a_walk_folder_gives_its_hip_and_knee_loads(tmp_path):
    """A walk table has only the hips' and knees' forces: those, and the torque."""
    osim = opensim()
    t = np.linspace(0.0, 1.0, 11)
    walk = pd.DataFrame({"time_s": t, "crank_torque_Nm": 2.0 * t,
                         **{f"{leg}_{j}_{c}_N": (k + 1.0) * t
                            for k, (leg, j, c) in enumerate(
                                (leg, j, c) for leg in ("left", "right")
                                for j in ("hip", "knee") for c in ("Fx", "Fz"))}})
    (tmp_path / "run").mkdir()
    walk.to_csv(tmp_path / "run" / "walk.csv", index=False)
    written = export.run(out_dir=tmp_path / "out", samples=36, from_dir=tmp_path / "run")
    assert written[2:] == ["walk_joint_loads.sto", "walk_crank_torque.sto"]
    loads = osim.TimeSeriesTable(str(tmp_path / "out" / "walk_joint_loads.sto"))
    assert loads.getNumColumns() == 12  # 4 joints x (fx, fy, fz)
    np.testing.assert_allclose(
        loads.getDependentColumn("right_knee_on_right_shank_LKM_in_ground_fy").to_numpy(),
        walk["right_knee_Fz_N"], rtol=1e-14)


def _replay_with_assembly(osim, model_file, table, expected, rows):
    """What a user's script or viewer does with a constrained model: set every
    coordinate of a row without enforcing the constraints, then ``Model.assemble``.
    Returns the largest crank change [rad] and marker error [m] over the rows."""
    model = osim.Model(str(model_file))
    state = model.initSystem()
    labels = list(table.getColumnLabels())
    coords = [model.getCoordinateSet().get(name) for name in labels]
    crank = labels.index(ox.INDEPENDENT_COORDINATE)
    markers = model.getMarkerSet()
    worst_crank_rad, worst_marker_m = 0.0, 0.0
    for i in rows:
        row = table.getRowAtIndex(i)
        for k, coordinate in enumerate(coords):
            coordinate.setValue(state, row[k], False)
        model.assemble(state)
        worst_crank_rad = max(worst_crank_rad, abs(coords[crank].getValue(state) - row[crank]))
        for name, p_G in expected.items():
            got = _vec(markers.get(name).getLocationInGround(state))
            worst_marker_m = max(worst_marker_m, float(np.max(np.abs(got - p_G[i]))))
    return worst_crank_rad, worst_marker_m


def test_every_motion_row_keeps_its_pose_under_opensims_assembler(geometry, exported, tmp_path):
    """Every kinematics.mot row, replayed in order through Model.assemble, keeps its
    crank angle and puts every marker within 1e-6 m of our kinematics: the model
    marks every coordinate but the crank free to satisfy the constraints.  Without
    the marks the assembler trades crank angle for the other coordinates."""
    osim = opensim()
    table = osim.TimeSeriesTable(str(exported / "kinematics.mot"))
    expected = ox.markers_over_revolution_G(geometry, table.getNumRows())
    rows = range(table.getNumRows())
    crank_rad, marker_m = _replay_with_assembly(
        osim, exported / "exoskeleton.osim", table, expected, rows)
    # The assembler meets the constraints to its accuracy, 1e-9 (OpenSim's
    # default, in metres here): the crank may move by that much at its pin B.
    assert crank_rad * geometry.lengths.AB_m < 1e-9
    assert marker_m < MARKER_TOL_M

    # Not vacuous: the same model with every coordinate a goal moves the crank.
    text = (exported / "exoskeleton.osim").read_text()
    assert text.count("<is_free_to_satisfy_constraints>true") == len(ox.coordinate_names()) - 1
    unmarked = tmp_path / "unmarked.osim"
    unmarked.write_text(text.replace("<is_free_to_satisfy_constraints>true",
                                     "<is_free_to_satisfy_constraints>false"))
    crank_rad, marker_m = _replay_with_assembly(osim, unmarked, table, expected, range(0, 720, 10))
    assert crank_rad > 0.1 and marker_m > 1e-2


def test_opensims_own_assembly_closes_the_loops_where_our_closed_form_does(geometry, exported):
    """OpenSim solves the loops itself: from every passive coordinate 0.03 rad off
    and the crank locked, initSystem's assembly lands on our kinematics.  (With
    redundant PointConstraints it stops with "not enough degrees of freedom".)"""
    osim = opensim()
    time_s, coords = ox.coordinates_over_revolution(geometry, 720, 4.0)
    expected = ox.markers_over_revolution_G(geometry, 720)
    model = osim.Model(str(exported / "exoskeleton.osim"))
    for i in (100, 300, 500):
        for name, q in coords.items():
            coordinate = model.updCoordinateSet().get(name)
            coordinate.setDefaultValue(float(q[i]) + (0.0 if name == "shaft_A" else 0.03))
        model.updCoordinateSet().get("shaft_A").setDefaultLocked(True)
        state = model.initSystem()
        assert model.getCoordinateSet().get("shaft_A").getValue(state) == coords["shaft_A"][i]
        worst = max(float(np.max(np.abs(_vec(model.getMarkerSet().get(n).getLocationInGround(
            state)) - p[i]))) for n, p in expected.items())
        assert worst < MARKER_TOL_M


def test_every_drawn_bar_runs_between_its_two_markers(geometry, exported):
    """The display bricks: each bar of a link (named by its two points) ends at
    those points' markers, at a crank angle of 2 rad (read back through OpenSim)."""
    osim = opensim()
    model = osim.Model(str(exported / "exoskeleton.osim"))
    state = model.initSystem()
    time_s, coords = ox.coordinates_over_revolution(geometry, 720, 4.0)
    i = int(round(2.0 / (2 * math.pi) * 720))
    for name, q in coords.items():
        model.getCoordinateSet().get(name).setValue(state, float(q[i]), False)
    model.realizePosition(state)
    checked = 0
    for body, boxes in ox.display_boxes(geometry).items():
        if not body.startswith(("left_", "right_")):
            continue
        leg = body.split("_")[0]
        for box_name, _, _, size, _ in boxes:
            if box_name == "sole":
                continue
            frame = osim.PhysicalOffsetFrame.safeDownCast(
                model.getBodySet().get(body).getComponent(box_name))
            X = frame.getTransformInGround(state)
            R = np.array([[X.R().get(r, c) for c in range(3)] for r in range(3)])
            p = _vec(X.p())
            ends = [p - R[:, 0] * size[0] / 2, p + R[:, 0] * size[0] / 2]
            for end, point in zip(ends, box_name):
                marker = _vec(model.getMarkerSet().get(f"{leg}_{point}").getLocationInGround(
                    state))
                assert np.max(np.abs(end - marker)) < 1e-12, (body, box_name, point)
            checked += 1
    assert checked == 2 * 13  # per leg 8 links, 5 of them ternary (two bars)
