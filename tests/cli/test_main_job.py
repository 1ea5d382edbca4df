"""The README's main job, as a user runs it: `exodrake report --patient-mass 75`
with every default (full inverse dynamics with its simulation check, a 5-step
walk).  The other report tests shorten the stages; this one makes sure the
default path keeps working and keeps its physics in bounds.  About 40 s."""

import json

import pytest

from exodrake.cli import main
from exodrake.results.figures import ReportFigures


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("main_job") / "75kg"
    assert main(["report", "--patient-mass", "75", "--out", str(out)]) == 0
    return out, json.loads((out / "summary.json").read_text())


def test_writes_a_self_contained_page_with_the_walk_beside_it(report):
    out, _ = report
    page = (out / "index.html").read_text()
    assert (out / "animation.html").is_file()
    for name in ("summary.json", "kinematics.csv", "dynamics.csv", "walk.csv"):
        assert (out / name).is_file(), name
    # Self-contained: nothing is fetched from a network.
    assert "http://" not in page.replace("http://www.w3.org", "")
    assert "https://" not in page.replace("https://drake.mit.edu", "")
    assert "<script" not in page.lower()


def test_the_verdict_judges_everything_and_opens_the_page(report):
    out, summary = report
    verdict = summary["verdict"]
    # Walked: every figure the limits file covers was computed and judged.
    assert verdict["status"] in ("PASS", "PASS-THIN", "FAIL") and not verdict["not_judged"]
    assert verdict["judged"] == len(summary["limits"]["checks"]) == 105
    assert summary["limits"]["passed"] is (verdict["status"] != "FAIL")
    page = (out / "index.html").read_text()
    first = page[page.index("<body>"):page.index('id="sign-off"')]
    assert f'<span class="status-word">{verdict["status"]}</span>' in first
    assert verdict["governing"]["quantity"] in first
    assert (out / "walk" / "walk_steps.csv.gz").is_file()


def test_every_check_passes_with_its_stated_tolerance(report):
    _, summary = report
    checks = summary["checks"]
    assert len(checks) >= 20
    failed = [c["name"] for c in checks if c["passed"] is not True]
    assert not failed, failed
    assert all(c["tolerance"] is not None for c in checks)


def test_physics_stays_where_the_paper_and_the_design_put_it(report):
    _, summary = report
    f = summary["figures"]
    walk = ReportFigures.from_flat(f).scenarios["walk"]
    # Frame fixed: the paper's 50 mm lift and 150 mm of frame advance per half
    # revolution on M (its ovoid is longer: the stance is half a revolution).
    assert abs(f["kinematics.step_height_m"] - 0.050) <= 0.002
    advance_on_M = f["kinematics.stance_length_m"] * 180.0 / f["kinematics.stance_angle_deg"]
    assert abs(advance_on_M - 0.150) <= 0.150 * 0.03
    # Walking: the paper's 1500 mm in 5 revolutions within 3 %.
    assert abs(f["walk.distance_m"] - 1.500) <= 1.500 * 0.03
    # Walking: hip and knee forces largest along the vertical, as the paper reports.
    for leg in ("left", "right"):
        for joint in ("hip", "knee"):
            name = f"{leg}_{joint}"
            assert walk.peak_Fz_N[name] > walk.peak_Fx_N[name], name
    # Step height within 10 % of the paper's 50 mm.
    assert abs(f["walk.step_height_m"] - 0.050) <= 0.005
