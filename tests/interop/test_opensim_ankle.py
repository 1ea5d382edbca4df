"""The OpenSim export of a sprung ankle: an ``ankle`` coordinate per leg, the sole
on its own body, the spring on the coordinate; masses and centre of mass as
Drake's plant of the same SDF."""

import math

import numpy as np
import pytest

from exodrake.interop import opensim as ox
from exodrake.machine.anthropometry import PatientConfig, human_segments
from tests.helpers import sprung_geometry

COM_TOL_M = 1e-12  # whole-body centre of mass, OpenSim vs Drake, same model [m]


def opensim():
    return pytest.importorskip("opensim")


@pytest.fixture(scope="module")
def model_and_geometry(tmp_path_factory):
    from exodrake.dynamics.inverse_dynamics import human_body_masses

    geometry = sprung_geometry()
    extra = human_body_masses(geometry, human_segments(PatientConfig(75.0, 1.75), geometry))
    path = tmp_path_factory.mktemp("osim") / "exoskeleton.osim"
    path.write_text(ox.osim_text(geometry, extra_masses=extra))
    return path, geometry, extra


def test_the_ankle_is_a_clamped_coordinate_with_its_spring(model_and_geometry):
    osim = opensim()
    path, geometry, _ = model_and_geometry
    model = osim.Model(str(path))
    model.initSystem()
    names = [model.getCoordinateSet().get(i).getName() for i in range(model.getNumCoordinates())]
    assert names == ox.coordinate_names(ankle_kind="sprung")
    for leg in ("left", "right"):
        c = model.getCoordinateSet().get(f"{leg}_ankle")
        assert (c.getRangeMin(), c.getRangeMax()) == (geometry.ankle.lower_stop_rad,
                                                       geometry.ankle.upper_stop_rad)
        assert c.get_clamped()
        spring = osim.SpringGeneralizedForce.safeDownCast(
            model.getForceSet().get(f"{leg}_ankle_spring"))
        assert spring.getStiffness() == geometry.ankle.stiffness_Nm_rad
        assert spring.getViscosity() == geometry.ankle.damping_Nm_s_rad
    assert model.getNumConstraints() == 8  # the ankle is in no loop


def test_masses_and_centre_of_mass_match_drakes_plant(model_and_geometry):
    osim = opensim()
    from exodrake.model.plant import build_plant, set_patient_masses

    path, geometry, extra = model_and_geometry
    machine = build_plant(geometry)
    plant = machine.plant
    ctx = plant.CreateDefaultContext()
    set_patient_masses(machine, ctx, extra)
    model = osim.Model(str(path))
    state = model.initSystem()
    bodies = [machine.body(n) for n in ox.body_mass_properties(geometry)]
    m_drake = sum(b.CalcSpatialInertiaInBodyFrame(ctx).get_mass() for b in bodies)
    assert model.getTotalMass(state) == pytest.approx(m_drake, rel=1e-12)
    _, coords = ox.coordinates_over_revolution(geometry, 720, 4.0)
    coords["left_ankle"] = coords["left_ankle"] + 0.1  # a turned sole too
    for i in (0, int(round(2.0 / (2 * math.pi) * 720))):
        for name, q in coords.items():
            model.getCoordinateSet().get(name).setValue(state, float(q[i]), False)
            machine.joint(name).set_angle(ctx, float(q[i]))
        model.realizePosition(state)
        p_G = np.array([model.calcMassCenterPosition(state).get(k) for k in range(3)])
        p_W = plant.CalcCenterOfMassPositionInWorld(ctx, [machine.model_instance])
        assert np.max(np.abs(p_G - ox.R_GW @ p_W)) < COM_TOL_M
