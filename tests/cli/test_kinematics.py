"""``exodrake kinematics`` end to end, through exodrake.cli.main.

What it writes, that the same inputs give the same bytes, and that bad input
exits with status 2, a message naming the option or field, and no output folder.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from exodrake.outputs import MANIFEST_NAME
from exodrake.cli import main
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, geometry_to_yaml, load_geometry
from exodrake.machine.kinematics import POINT_NAMES
from exodrake.machine.gait import GaitMetrics
from tests.helpers import exit_status, handmade_geometry

OUTPUT_FILES = ("foot_path.svg", "geometry.yaml", "joint_angles.svg", "kinematics.csv",
                "normal_gait.svg", "scenario.yaml", "summary.json", MANIFEST_NAME)
CSV_COLUMNS = (
    ["time_s", "crank_angle_rad"] + [f"phi{i}_rad" for i in range(1, 10)]
    + ["foot_x_m", "foot_z_m", "foot_vx_m_s", "foot_vz_m_s", "foot_ax_m_s2", "foot_az_m_s2",
       "hip_angle_deg", "knee_angle_deg"]
    + [f"{p}_{c}_m" for p in POINT_NAMES for c in ("x", "z")])
DRAKE_FIELDS = ("max_drake_vs_closed_form_error_m",
                "max_drake_vs_closed_form_velocity_rel_error",
                "max_drake_vs_closed_form_acceleration_rel_error")


@pytest.fixture(scope="module")
def geometry_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("geometry") / "handmade.yaml"
    path.write_text(geometry_to_yaml(handmade_geometry(), "hand-made test leg"))
    return path


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory, geometry_file) -> Path:
    out = tmp_path_factory.mktemp("run") / "out"
    assert main(["kinematics", "--out", str(out), "--geometry", str(geometry_file),
                 "--samples", "36", "--crank-speed", "2.5"]) == 0
    return out


def test_writes_every_file_and_nothing_else(run_dir):
    assert sorted(p.name for p in run_dir.iterdir()) == sorted(OUTPUT_FILES)
    # No temporary folder left beside the output.
    assert [p.name for p in run_dir.parent.iterdir()] == ["out"]


def test_csv_has_a_row_per_crank_angle_and_the_named_columns(run_dir):
    table = pd.read_csv(run_dir / "kinematics.csv")
    assert list(table.columns) == CSV_COLUMNS
    assert len(table) == 36
    np.testing.assert_allclose(table["crank_angle_rad"], np.arange(36) * 2 * np.pi / 36,
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(table["time_s"], table["crank_angle_rad"] / 2.5, rtol=1e-9)
    np.testing.assert_allclose(table["phi1_rad"], table["crank_angle_rad"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(table[["foot_x_m", "foot_z_m"]].to_numpy(),
                               table[["M_x_m", "M_z_m"]].to_numpy(), rtol=0, atol=0)
    np.testing.assert_allclose(table[["A_x_m", "A_z_m"]].to_numpy(), 0.0, atol=0)


def test_summary_has_the_gait_figures_provenance_and_the_paper(run_dir, geometry_file):
    summary = json.loads((run_dir / "summary.json").read_text())
    for field in GaitMetrics.__dataclass_fields__:
        assert field in summary, field
    for field in ("step_height_m", "step_length_m", "hip_range_deg", "knee_range_deg",
                  "min_transmission_angle_deg", *DRAKE_FIELDS, "drake_check",
                  "max_drake_loop_gap_m",
                  "dyad_assembly_margin_m", "dyad_min_transmission_angle_deg",
                  "geometry_sha256", "exodrake_version", "drake_version"):
        assert field in summary, field
    assert summary["crank_speed_rad_s"] == 2.5
    assert summary["samples"] == 36
    assert summary["geometry_file"] == str(geometry_file)
    assert summary["drake_version"] == "1.51.1"
    assert summary["paper"]["step_height_m"] == 0.050
    assert summary["paper"]["step_length_m"] == 0.150
    # Drake's figures are always computed (the model stage exists).
    assert summary["drake_check"].startswith("done")
    assert all(isinstance(summary[f], float) for f in DRAKE_FIELDS)
    assert min(summary["dyad_assembly_margin_m"].values()) > 0.0
    assert summary["min_transmission_angle_deg"] == pytest.approx(
        min(summary["dyad_min_transmission_angle_deg"].values()))


def test_geometry_yaml_is_the_geometry_that_was_used(run_dir, geometry_file):
    assert load_geometry(run_dir / "geometry.yaml") == load_geometry(geometry_file)


def test_plots_are_svg(run_dir):
    for name in ("foot_path.svg", "joint_angles.svg"):
        text = (run_dir / name).read_text()
        assert text.startswith("<?xml") and "<svg" in text and "</svg>" in text.rstrip()[-10:]


def test_prints_a_one_line_summary(tmp_path, geometry_file, capsys):
    out = tmp_path / "out"
    assert main(["kinematics", "--out", str(out), "--geometry", str(geometry_file),
                 "--samples", "36"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1
    assert "step height" in lines[0] and "step length" in lines[0] and str(out) in lines[0]
    assert "design targets met " in lines[0]


def test_same_inputs_give_the_same_bytes(tmp_path, run_dir, geometry_file):
    again = tmp_path / "again"
    assert main(["kinematics", "--out", str(again), "--geometry", str(geometry_file),
                 "--samples", "36", "--crank-speed", "2.5"]) == 0
    for name in OUTPUT_FILES:
        assert (again / name).read_bytes() == (run_dir / name).read_bytes(), name


def test_reference_geometry_by_default_gives_the_papers_stride(tmp_path):
    """The default run: the reference geometry, 720 samples, 4 rad/s.  Its foot
    lifts the paper's 50 mm and its stance carries the frame the paper's 150 mm
    per half revolution (on M, the sole nearly level; the walk's lower-envelope
    route gives 148.6 mm), on an ovoid longer than the paper's 150 mm because the
    stance is half a revolution long."""
    out = tmp_path / "out"
    assert main(["kinematics", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["samples"] == 720 and summary["crank_speed_rad_s"] == 4.0
    assert summary["step_height_m"] == pytest.approx(0.050, abs=0.002)
    advance_on_M = summary["stance_length_m"] * 180.0 / summary["stance_angle_deg"]
    assert advance_on_M == pytest.approx(0.150, rel=0.03)
    assert summary["stance_angle_deg"] >= 180.0
    assert summary["step_length_m"] > 0.150
    assert summary["max_drake_vs_closed_form_error_m"] <= 1e-9


def test_v1_draws_the_papers_ovoid(tmp_path):
    """v1, kept for the paper comparison: the paper's 50 x 150 mm foot path."""
    out = tmp_path / "out"
    v1 = REFERENCE_GEOMETRY_FILE.parent / "geometries" / "v1_2026-12.yaml"
    assert main(["kinematics", "--out", str(out), "--geometry", str(v1)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["step_height_m"] == pytest.approx(0.050, abs=0.002)
    assert summary["step_length_m"] == pytest.approx(0.150, abs=0.005)


@pytest.mark.parametrize("option, value, allowed", [
    ("--samples", "0", r"whole number in \[36, 100000\]"),
    ("--samples", "35", r"whole number in \[36, 100000\]"),
    ("--samples", "100001", r"whole number in \[36, 100000\]"),
    ("--samples", "abc", r"whole number in \[36, 100000\]"),
    ("--samples", "7.5", r"whole number in \[36, 100000\]"),
    ("--crank-speed", "-1", r"a number in \(0, 20\] rad/s"),
    ("--crank-speed", "0", r"a number in \(0, 20\] rad/s"),
    ("--crank-speed", "nan", r"a number in \(0, 20\] rad/s"),
])
def test_bad_option_exits_2_naming_it_and_writes_nothing(tmp_path, capsys, geometry_file,
                                                         option, value, allowed):
    out = tmp_path / "out"
    status = exit_status(["kinematics", "--out", str(out), "--geometry", str(geometry_file),
                          option, value])
    assert status == 2
    err = capsys.readouterr().err
    assert f"{option} = {value!r}" in err
    assert re.search(allowed, err), err
    assert not out.exists()


def test_missing_out_exits_2(capsys):
    assert exit_status(["kinematics"]) == 2
    assert "--out" in capsys.readouterr().err


@pytest.mark.parametrize("edit, message", [
    (lambda text: text.replace("  CE_m: ", "  CE_m: -", 1), r"'lengths\.CE_m' = -"),
    (lambda text: text.replace("  AB_m:", "  AC_m: 0.1\n  AB_m:", 1), r"'lengths\.AC_m' is unknown"),
    (lambda text: text.replace("  JKL: 1", "  JKL: 3", 1), r"'branches\.JKL' = 3"),
])
def test_bad_geometry_file_exits_2_naming_the_field(tmp_path, capsys, geometry_file, edit,
                                                    message):
    bad = tmp_path / "bad.yaml"
    bad.write_text(edit(geometry_file.read_text()))
    assert bad.read_text() != geometry_file.read_text()
    out = tmp_path / "out"
    assert exit_status(["kinematics", "--out", str(out), "--geometry", str(bad)]) == 2
    assert re.search(message, capsys.readouterr().err)
    assert not out.exists()


def test_missing_geometry_file_exits_2(tmp_path, capsys):
    out = tmp_path / "out"
    missing = tmp_path / "nowhere.yaml"
    assert exit_status(["kinematics", "--out", str(out), "--geometry", str(missing)]) == 2
    assert f"geometry file '{missing}' does not exist" in capsys.readouterr().err
    assert not out.exists()


def test_geometry_that_cannot_assemble_exits_2_naming_the_dyad(tmp_path, capsys):
    g = handmade_geometry()
    g.lengths.LK_m = 0.01  # far too short to reach from K to L
    bad = tmp_path / "short.yaml"
    bad.write_text(geometry_to_yaml(g))
    out = tmp_path / "out"
    assert exit_status(["kinematics", "--out", str(out), "--geometry", str(bad)]) == 2
    assert "dyad JKL cannot assemble at crank angle 0.000000 rad" in capsys.readouterr().err
    assert not out.exists()


def test_failed_run_leaves_an_existing_output_folder_alone(tmp_path, capsys, geometry_file):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("from an earlier run")
    assert exit_status(["kinematics", "--out", str(out), "--geometry", str(geometry_file),
                        "--samples", "0"]) == 2
    assert exit_status(["kinematics", "--out", str(out),
                        "--geometry", str(tmp_path / "nowhere.yaml")]) == 2
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
