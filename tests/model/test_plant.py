"""Model stage: the SDF files load, step without warnings, agree with the
geometry they were generated from, and Drake's own loop solve agrees with the
closed form."""

import logging
import re

import numpy as np
import pytest

from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
from exodrake.machine.kinematics import crank_samples
from exodrake.machine.topology import LOOP_JOINTS, TREE_JOINTS
from exodrake.model.plant import CLOSURES, SDF_DIR, build_plant, sdf_files
from exodrake.model.loop_kinematics import drake_vs_closed_form
from exodrake.stages.sdf import source_label
from tests.helpers import text_mismatch


@pytest.fixture(scope="module")
def geometry():
    return load_geometry(REFERENCE_GEOMETRY_FILE)


def test_committed_sdf_files_are_generated_from_the_reference_geometry(geometry):
    """Single source of truth: sdf/ must equal a fresh generation (run `exodrake sdf`),
    its text exactly and its numbers to 1e-12 relative (another CPU's BLAS kernels
    move their last digits)."""
    expected = sdf_files(geometry, source=source_label(REFERENCE_GEOMETRY_FILE))
    committed = {p.name: p.read_text() for p in SDF_DIR.glob("*.sdf")}
    assert set(committed) == set(expected)
    for name, text in expected.items():
        mismatch = text_mismatch(text, committed[name])
        assert mismatch is None, f"sdf/{name} is stale ({mismatch}): run `exodrake sdf`"


def test_sdf_generation_is_byte_for_byte_repeatable_on_one_machine(geometry):
    """Same geometry, same process: the same bytes (the tolerance above is for other CPUs)."""
    first = sdf_files(geometry, source=source_label(REFERENCE_GEOMETRY_FILE))
    again = sdf_files(load_geometry(REFERENCE_GEOMETRY_FILE),
                      source=source_label(REFERENCE_GEOMETRY_FILE))
    assert first == again


def test_the_generated_text_comparison_catches_a_changed_number_and_text():
    """The stale check fails on a real change: a number moved at 1e-9, a word changed."""
    committed = (SDF_DIR / "leg.sdf").read_text()
    assert text_mismatch(committed, committed) is None
    moved = committed.replace("<mass>", "<mass>1", 1)
    assert text_mismatch(moved, committed) is not None
    target = next(n for n in re.findall(r"<mass>([^<]+)</mass>", committed) if float(n) > 0)
    nudged = committed.replace(f"<mass>{target}</mass>",
                               f"<mass>{float(target) * (1 + 1e-9)!r}</mass>", 1)
    assert "relative difference" in text_mismatch(nudged, committed)
    last_bit = committed.replace(f"<mass>{target}</mass>",
                                 f"<mass>{float(target) * (1 + 4e-16)!r}</mass>", 1)
    assert text_mismatch(last_bit, committed) is None
    assert "differs in its text" in text_mismatch(committed.replace("ball_constraint", "ball"), committed)


@pytest.mark.parametrize("name", ["exoskeleton.sdf", "exoskeleton_bushing.sdf", "leg.sdf"])
def test_every_sdf_loads_and_steps_one_second_in_sap_without_warning_or_nan(name, caplog):
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from exodrake.model.plant import BUSHING_MAX_TIME_STEP_S

    time_step_s = BUSHING_MAX_TIME_STEP_S if "bushing" in name else 1e-3
    with caplog.at_level(logging.WARNING, logger="drake"):
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
            time_step=time_step_s, discrete_contact_approximation="sap"), builder)
        (instance,) = Parser(plant).AddModels(str(SDF_DIR / name))
        plant.WeldFrames(plant.world_frame(), plant.GetBodyByName("frame").body_frame())
        plant.Finalize()
        diagram = builder.Build()
        sim = Simulator(diagram)
        ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
        # A steady 2 N m on the shaft (under the frame-fixed walk's 6.3 N m peak):
        # the linkage must turn, whatever its gravitational equilibrium.
        plant.get_actuation_input_port().FixValue(ctx, np.full(plant.num_actuators(), 2.0))
        sim.AdvanceTo(1.0)
        x = plant.GetPositionsAndVelocities(ctx)
    assert np.all(np.isfinite(x))
    assert plant.num_actuators() == 1
    assert plant.get_joint_actuator(plant.GetJointActuatorIndices()[0]).joint().name() == "shaft_A"
    drake_records = [r for r in caplog.records if r.name.startswith("drake")]
    assert not drake_records, [r.getMessage() for r in drake_records]
    # It really moved (the shaft's torque and gravity turn the 1-DoF linkage): a
    # frozen model would pass the NaN check trivially.
    assert np.max(np.abs(x[: plant.num_positions()])) > 1e-3


@pytest.mark.parametrize("closure", CLOSURES)
def test_model_structure(geometry, closure):
    m = build_plant(geometry, closure=closure)
    plant = m.plant
    assert plant.num_positions() == 1 + 2 * len(TREE_JOINTS)  # one DoF after 8 closures
    n_ball = 2 * len(LOOP_JOINTS) if closure == "ball" else 0
    assert plant.num_constraints() == n_ball
    assert plant.num_force_elements() == 1 + (2 * len(LOOP_JOINTS) if closure == "bushing" else 0)
    assert plant.num_actuators() == 1


def test_drake_loop_solve_agrees_with_closed_form(geometry):
    """>= 360 crank angles; positions 1e-9 m; foot v, a 1e-8 relative.
    Run with a crank acceleration too, so the bias-acceleration terms are exercised."""
    r = drake_vs_closed_form(geometry, crank_samples(360), 4.0, 0.0)
    assert r["max_position_error_m"] <= 1e-9
    assert r["max_velocity_rel_error"] <= 1e-8
    assert r["max_acceleration_rel_error"] <= 1e-8
    r = drake_vs_closed_form(geometry, crank_samples(360)[::8], 3.0, 2.5)
    assert r["max_acceleration_rel_error"] <= 1e-8


def test_patient_masses_are_context_parameters(geometry):
    from exodrake.machine.mass_properties import MassProperties
    from exodrake.model.plant import set_patient_masses

    m = build_plant(geometry)
    ctx = m.plant.CreateDefaultContext()
    body = m.body("left_thigh_FGL")
    m0 = body.get_mass(ctx)
    set_patient_masses(m, ctx, {"left_thigh_FGL": MassProperties(
        7.5, np.array([0.0, 0.0, -0.2]), 0.1 * np.eye(3))})
    assert body.get_mass(ctx) == pytest.approx(m0 + 7.5, rel=1e-12)
    # The default context is untouched (one plant serves every patient).
    assert body.get_mass(m.plant.CreateDefaultContext()) == pytest.approx(m0, rel=1e-12)
