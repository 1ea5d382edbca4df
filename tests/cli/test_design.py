"""``exodrake design``: bad input exits 2 and writes nothing; a reduced-budget run
writes its files, their figures re-measured from the written geometry, the same
bytes for the same seed; the full synthesis for a short and a tall patient
(slow)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from exodrake.cli import main
from exodrake.machine.geometry import load_geometry
from exodrake.stages import design
from exodrake.synthesis import patient_leg as pl
from exodrake.synthesis import polish as po
from exodrake.synthesis.stride import patient_stride

pytest.importorskip("scipy")

#: A reduced schedule, frame fixed only (the finalists' walks have their own tests).
QUICK = dict(line_steps=((po.Ask(150.0), 15, 0.0),), load_weights=(), probes=(), walk_steps=0)


@pytest.mark.parametrize("argv, message", [
    (["--patient-height", "2.5"], "--patient-height = '2.5': allowed is a number in [1.2, 2.1] m"),
    (["--patient-height", "nan"], "--patient-height = 'nan'"),
    (["--patient-height", "1.7", "--ankle", "hinged"], "invalid choice: 'hinged'"),
    (["--patient-height", "1.7", "--seed", "-1"], "--seed = '-1': allowed is a whole number"),
    (["--patient-height", "1.7", "--walk-steps", "9"], "--walk-steps = '9'"),
])
def test_bad_input_exits_2_naming_the_option_and_writes_nothing(tmp_path, capsys, argv,
                                                                message):
    out = tmp_path / "design"
    with pytest.raises(SystemExit) as stop:  # argparse's own errors exit too
        raise SystemExit(main(["design", *argv, "--out", str(out)]))
    assert stop.value.code == 2
    assert message in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_the_stage_refuses_bad_typed_values_before_any_work(tmp_path):
    with pytest.raises(design.UsageError, match=r"--ankle = 'flat': allowed is one of "
                                                r"sprung, rigid"):
        design.run(patient_height_m=1.75, ankle="flat", out_dir=tmp_path / "d")
    with pytest.raises(design.UsageError, match=r"--patient-height = 0.9"):
        design.run(patient_height_m=0.9, out_dir=tmp_path / "d")
    assert not (tmp_path / "d").exists()


def test_a_reduced_run_writes_its_files_whose_figures_the_geometry_gives_again(tmp_path):
    a = design.run(patient_height_m=1.68, seed=4, out_dir=tmp_path / "a", **QUICK)
    b = design.run(patient_height_m=1.68, seed=4, out_dir=tmp_path / "b", **QUICK)
    for name in ("geometry.yaml", "targets.json", "front.json", "front/00.yaml"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    page = (tmp_path / "a" / "comparison" / "index.md").read_text()
    assert "| target | asked | reference | design |" in page
    assert (tmp_path / "a" / "comparison" / "foot_paths.svg").is_file()
    g = load_geometry(tmp_path / "a" / "geometry.yaml")
    again = pl.design_figures(g, patient_stride(1.68), "sprung")
    written = json.loads((tmp_path / "a" / "targets.json").read_text())
    for r in written["targets"]:
        if r["value"] is not None and r["figure"] in again:
            assert again[r["figure"]] == pytest.approx(r["value"], rel=1e-9, abs=1e-12), \
                r["figure"]
    assert written["advance_per_half_rev_asked_m"] == pytest.approx(0.150 * 1.68 / 1.75)
    assert written["targets"][0]["target"] == "144.0 mm +- 3 %"
    header = (tmp_path / "a" / "geometry.yaml").read_text().splitlines()
    assert header[0].startswith("# Leg geometry of exodrake fitted by `exodrake design "
                                "--patient-height 1.68 --ankle sprung --seed 4 --walk-steps 0`")
    assert written["adopted_by"] == "the frame-fixed figures (no walk)" and not written["walks"]
    assert np.isfinite(written["figures"]["stance_load_peak_pin_force_N"])


#: What a fit is for, met at every height: the patient's advance and a near
#: straight stance knee.  The stance (>= 185 deg) binds (the synthesis's
#: docstring and the front say why).  The other targets are not asserted: the
#: least-squares path is sensitive to the last bits of the linear algebra, so
#: which of them a fit ends meeting depends on the CPU (the 1.90 m fit's
#: transmission: 34.1 deg on one machine, over 35 on another).
HELD = ("stance_advance_per_half_rev_m", "stance_knee_max_deg", "knee_min_deg")


@pytest.mark.slow
@pytest.mark.parametrize("height_m", [1.55, 1.90])
def test_a_short_and_a_tall_patients_fits_miss_the_stance_and_what_walks_is_adopted(height_m):
    result = pl.synthesize(height_m, "sprung", 1)
    met = {r["figure"]: r["met"] for r in result.adopted.targets}
    assert [f for f in HELD if met[f] is not True] == []
    assert met["ground_stance_angle_deg"] is False
    assert 110.0 <= result.adopted.figures["ground_stance_angle_deg"] < 150.0
    # The fit's straight stance knee fights on the floor; the reference scaled to the
    # patient walks its scaled stride (10 x the advance asked) within 3 %, and is adopted.
    walked = pl.adopt_by_walking(result, 5)
    assert not all(r["met"] for r in walked.walks[result.adopted.step]["verdict"])
    assert walked.adopted.step.startswith("the reference scaled")
    assert all(r["met"] for r in walked.walks[walked.adopted.step]["verdict"])
    summary = walked.walks[walked.adopted.step]["summary"]
    asked_m = 10 * result.stride.advance_per_half_rev_m
    assert summary["distance_m"] == pytest.approx(asked_m, rel=0.03)
    assert max(summary["slip_distance_m"].values()) <= 0.005
    assert summary["max_loop_gap_m"] < 1e-5


def test_the_reference_scaled_to_a_patient_has_its_foot_path_scaled(tmp_path):
    from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE
    from exodrake.machine.kinematics import crank_samples, solve_leg

    phi = crank_samples(90)
    k = 1.55 / 1.75
    before = solve_leg(load_geometry(REFERENCE_GEOMETRY_FILE), phi).p_AoP_W
    after = solve_leg(pl.similar_reference(patient_stride(1.55), "rigid").geometry, phi).p_AoP_W
    for point in ("B", "C", "F", "L", "M"):
        assert np.abs(after[point] - k * before[point]).max() < 1e-9, point


def test_the_finalists_walks_decide_and_are_what_is_written(tmp_path):
    # One revolution each: the fit of a reduced schedule and the reference scaled to
    # a 1.55 m patient; every verdict is the walk's own figure against its limit.
    summary = design.run(patient_height_m=1.55, ankle="rigid", seed=1, out_dir=tmp_path / "w",
                         **{**QUICK, "walk_steps": 1})
    assert summary["adopted_by"] == "the finalists' 1-revolution walks"
    assert set(summary["walks"]) == {"1: line 150 deg", "the reference scaled by H / 1.75 m"}
    missed = {step: sum(not r["met"] for r in w["verdict"])
              for step, w in summary["walks"].items()}
    assert missed[summary["adopted_step"]] == min(missed.values())
    for w in summary["walks"].values():
        distance = next(r for r in w["verdict"] if r["figure"] == "distance_m")
        assert distance["target"] == f"{2 * 0.150 * 1.55 / 1.75 * 1e3:.0f} mm +- 3%"
        if distance["value"] is not None:
            assert distance["met"] == (abs(distance["value"] - 0.300 * 1.55 / 1.75)
                                       <= 0.03 * 0.300 * 1.55 / 1.75)
    page = (tmp_path / "w" / "comparison" / "index.md").read_text()
    assert "## The finalists' walks (1 revolutions" in page and "(adopted)" in page
    header = (tmp_path / "w" / "geometry.yaml").read_text()
    assert "# Adopted by the finalists' 1-revolution walks (75 kg)" in header


def test_a_rigid_ankles_design_is_judged_on_the_soles_lowest_point(tmp_path):
    summary = design.run(patient_height_m=1.75, ankle="rigid", seed=1, out_dir=tmp_path / "r",
                         **QUICK)
    assert summary["figures"]["ground_stance_point"] == "sole lowest point"
    assert "ankle_stance_stop_margin_rad" not in summary["figures"]
    assert load_geometry(tmp_path / "r" / "geometry.yaml").ankle.kind == "rigid"
    judged = {r["figure"]: r["met"] for r in summary["targets"]}
    assert judged["ankle_stance_stop_margin_rad"] is None  # not applicable
