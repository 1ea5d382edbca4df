"""Foreseeable misuse (exodrake.walking.hazards, `exodrake walk --hazard`, the report's
hazards section).  Each case runs just long enough to
meet its hazard (the obstacles sit under the right sole's second landing, about
2 s in); the hazard runs skip the standing weight check (the nominal walk has
it)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from exodrake.cli import main
from exodrake.dynamics.inverse_dynamics import JOINT_NAMES
from exodrake.walking.hazards import (BRAKE_TIME_S, HAZARD_NAMES, OVERWEIGHT_FACTOR, SLIPPERY_MU,
                              brake_start_time_s, pair_coefficient_for)
from exodrake.results.limits import load_limits
from exodrake.scenario import DEFAULT_LIMITS_FILE
from exodrake.results.figures import HazardFigures, KinematicsFigures, ReportFigures
from exodrake.reporting.sections import hazard_section
from exodrake.stages.report_stages import StageResult
from exodrake.results.limits import check_limits

#: Simulated time per case [s]: past the event it is about (landing ~0.43 s and
#: lift-off ~1.14 s of the right sole; brake at pi / 4 s; second landing ~2.0 s).
DURATION_S = {"obstacle-10mm": 2.1, "obstacle-20mm": 2.1, "slippery-patch": 1.2,
              "step-down-10mm": 0.8, "blocked-crank": 1.0, "overweight-125": 0.3}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("hazards")
    out = {}
    for name in HAZARD_NAMES:
        folder = root / name
        code = main(["walk", "--patient-mass", "75", "--duration", str(DURATION_S[name]),
                     "--no-animation", "--hazard", name, "--out", str(folder)])
        assert code == 0, name
        out[name] = folder
    return out


def summary(folder):
    return json.loads((folder / "summary.json").read_text())


def test_every_hazard_has_a_duration():
    assert set(DURATION_S) == set(HAZARD_NAMES)


@pytest.mark.parametrize("name", HAZARD_NAMES)
def test_each_hazard_runs_and_reports_its_finding(runs, name):
    s = summary(runs[name])
    h = s["hazard"]
    assert h["name"] == name and h["description"]
    assert isinstance(h["completed"], bool) and isinstance(h["passed"], bool)
    assert h["finding"].startswith("completed" if h["completed"] else "stopped at t = ")
    assert h["min_s0_pin"] in JOINT_NAMES and h["max_peak_force_pin"] in JOINT_NAMES
    assert h["min_s0"] == pytest.approx(min(b["s0"] for b in s["bearings"].values()))
    assert set(s["peak_force_N"]) == set(JOINT_NAMES)
    assert s["checks"]["momentum_balance_within_1_percent_of_peak_force"] is True
    table = pd.read_csv(runs[name] / "walk.csv", nrows=2)
    for joint in JOINT_NAMES:
        for suffix in ("_Fx_N", "_Fz_N", "_F_N", "_Fx_link_N", "_Fz_link_N"):
            assert joint + suffix in table.columns
    assert (runs[name] / "config.yaml").read_text().count(f"hazard: {name}") == 1


def test_blocked_crank_stops_the_shaft_and_records_the_brake_torque(runs):
    s = summary(runs["blocked-crank"])
    h = s["hazard"]
    assert h["brake_start_time_s"] == pytest.approx(brake_start_time_s(4.0))
    table = pd.read_csv(runs["blocked-crank"] / "walk.csv")
    after = table["time_s"] > h["brake_start_time_s"] + BRAKE_TIME_S + 0.05
    assert np.all(np.abs(table.loc[after, "crank_speed_rad_s"]) < 0.05 * 4.0)
    # The brake torque's peak is over every time step (walk_steps.csv.gz, 10 digits).
    steps = pd.read_csv(runs["blocked-crank"] / "walk_steps.csv.gz")
    assert h["brake_peak_torque_Nm"] == pytest.approx(
        np.abs(steps.loc[steps["time_s"] >= h["brake_start_time_s"],
                         "crank_torque_Nm"]).max(), rel=1e-9)
    assert h["brake_peak_torque_Nm"] >= np.abs(
        table.loc[table["time_s"] >= h["brake_start_time_s"], "crank_torque_Nm"]).max()


@pytest.mark.parametrize("name", ["obstacle-10mm", "obstacle-20mm"])
def test_the_obstacle_is_under_the_right_sole_path(runs, name):
    """The box is met (the hazard acts): the right sole touches it within the
    run, and the force it takes from it is recorded."""
    h = summary(runs[name])["hazard"]
    assert h["obstacle_first_contact_time_s"] is not None
    assert h["obstacle_first_contact_time_s"] <= DURATION_S[name]
    assert h["obstacle_peak_force_N"] > 0.0
    assert 0.0 < h["advance_fraction_of_twice_ground_stroke"] < 2.0


def test_overweight_is_125_percent_of_the_rated_mass(runs):
    h = summary(runs["overweight-125"])["hazard"]
    assert h["patient_mass_kg"] == pytest.approx(OVERWEIGHT_FACTOR * h["rated_patient_mass_kg"])


def test_slippery_patch_pair_friction():
    # Drake combines 2 m1 m2 / (m1 + m2); the sole's coefficient gives the pair 0.2.
    m = pair_coefficient_for(SLIPPERY_MU, 0.8)
    assert 2 * m * 0.8 / (m + 0.8) == pytest.approx(SLIPPERY_MU, rel=1e-12)
    with pytest.raises(ValueError, match="cannot be reached"):
        pair_coefficient_for(2.0, 0.8)


def test_slippery_patch_obeys_coulomb_on_the_right_soles_first_stance(runs):
    """Over the right sole's first stance the patch's friction 0.2 bounds the
    floor's shear, and the sole holds where it needs less and slides where it
    needs that much (the reference v7 needs 0.085 of its normal force there: it
    holds)."""
    from exodrake.walking.hazards import SLIPPERY_MU

    s = summary(runs["slippery-patch"])
    t0, t1 = (s["hazard"]["predicted_right_landing_time_s"],
              s["hazard"]["predicted_right_lift_off_time_s"])
    table = pd.read_csv(runs["slippery-patch"] / "walk.csv")
    during = (table["time_s"] > t0) & (table["time_s"] < t1) \
        & (table["right_contact_normal_N"] > 50.0)
    assert during.sum() > 20  # the stance is in the run
    need = (table.loc[during, "right_contact_tangential_N"].abs()
            / table.loc[during, "right_contact_normal_N"])
    slip = table.loc[during, "right_slip_speed_m_s"].abs()
    assert need.max() <= SLIPPERY_MU * 1.02  # Coulomb's bound, SAP's regularisation aside
    if need.max() < 0.9 * SLIPPERY_MU:
        assert slip.max() < 1e-3  # [m/s] it holds
    else:
        assert slip.max() > 0.05  # [m/s] it slides


def test_report_hazard_section_and_figures(runs):
    hazards = {name: StageResult("done", summary(folder), folder,
                                 HazardFigures.from_summary(summary(folder)))
               for name, folder in runs.items()}
    figures = ReportFigures(KinematicsFigures(), hazards={
        name: stage.figures for name, stage in hazards.items()}).flatten()
    limits = load_limits(DEFAULT_LIMITS_FILE)
    checks = check_limits(figures, limits)
    for name in HAZARD_NAMES:
        assert f"hazard.{name}.peak_force_N.left_C" in figures
        assert f"hazard.{name}.bearings.left_C.s0" in figures
        assert any(c.figure == f"hazard.{name}.bearings.left_C.s0" for c in checks)
    section = hazard_section(hazards, checks)
    (table,) = section.tables
    assert [row[0] for row in table.rows] == list(HAZARD_NAMES)
    assert all(row[-1] in ("pass", "FAIL") for row in table.rows)


def test_bad_hazard_name_exits_2_listing_the_allowed(tmp_path, capsys):
    out = tmp_path / "walk"
    with pytest.raises(SystemExit) as e:
        main(["walk", "--patient-mass", "75", "--hazard", "banana-peel", "--out", str(out)])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "--hazard" in err and "banana-peel" in err
    for name in HAZARD_NAMES:
        assert name in err
    assert not out.exists()
