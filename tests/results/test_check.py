"""Safety limits (exodrake.results.limits) and ``exodrake check``.

The limits file: the example loads, unknown keys, missing joints and NaN or
non-positive values are errors naming the field.  ``check_limits``: margins and
verdicts.  ``exodrake check``: status 0 / 1 / 2 with messages naming the joint,
the value, the limit and the margin.  The command is exercised on report folders
whose summary.json holds hand-written figures (check reads nothing else), and, in
tests/stages/test_report.py, on a real report.
"""

import json
import math
import re
from pathlib import Path

import pytest

from exodrake.cli import main
from exodrake.results.limits import (
    LEG_JOINT_NAMES, MACHINE_JOINT_NAMES, Limits, check_limits, limits_table, load_limits,
    required_minimum)
from exodrake.outputs import UsageError
from exodrake.scenario import DEFAULT_LIMITS_FILE


def exit_status(argv) -> int:
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


def within_figures(limits: Limits, fraction: float = 0.5) -> dict:
    """Every limited figure at ``fraction`` of its limit (a required minimum, such
    as a bearing's s0, at the limit divided by ``fraction``)."""
    return {name: (limit / fraction if rest and rest[0] == ">=" else fraction * limit)
            for name, (limit, _, _, *rest) in limits_table(limits).items()}


def write_report(folder: Path, figures: dict) -> Path:
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({"figures": figures}))
    return folder


@pytest.fixture
def limits() -> Limits:
    return load_limits(DEFAULT_LIMITS_FILE)


def limits_text(**changes) -> str:
    """The example limits file with top-level lines replaced or removed (None)."""
    lines = DEFAULT_LIMITS_FILE.read_text().splitlines()
    out = []
    for line in lines:
        key = line.split(":")[0]
        if key in changes:
            if changes[key] is not None:
                out.append(f"{key}: {changes[key]}")
            continue
        out.append(line)
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------
# The limits file
def test_example_limits_load_with_a_basis_and_every_joint(limits):
    assert limits.basis.strip()
    assert set(limits.joint_peak_force_N) == set(LEG_JOINT_NAMES) | set(MACHINE_JOINT_NAMES)
    for value in (*limits.joint_peak_force_N.values(), limits.shaft_peak_torque_Nm,
                  limits.motor_peak_power_W, limits.contact_peak_pressure_Pa):
        assert math.isfinite(value) and value > 0


@pytest.mark.parametrize("changes, message", [
    ({"colour": "red"}, r"colour"),
    ({"shaft_peak_torque_Nm": None}, r"shaft_peak_torque_Nm = nan"),
    ({"motor_peak_power_W": "-5"}, r"motor_peak_power_W = -5.0"),
    ({"contact_peak_pressure_Pa": "abc"}, r"contact_peak_pressure_Pa = .abc."),
])
def test_bad_limits_file_names_the_field(tmp_path, changes, message):
    text = limits_text(**changes)
    if "colour" in changes:
        text += "colour: red\n"
    path = tmp_path / "limits.yaml"
    path.write_text(text)
    with pytest.raises(UsageError, match=message):
        load_limits(path)


def test_unknown_and_missing_joints_are_errors(tmp_path):
    text = DEFAULT_LIMITS_FILE.read_text()
    knee = re.search(r"^  knee: [0-9.]+\n", text, re.M).group()
    path = tmp_path / "limits.yaml"
    path.write_text(text.replace(knee, knee + "  ankle: 900.0\n"))
    with pytest.raises(UsageError, match=r"unknown joint 'ankle'"):
        load_limits(path)
    path.write_text(text.replace(knee, ""))
    with pytest.raises(UsageError, match=r"lacks joint 'knee'"):
        load_limits(path)


def test_the_ankle_bearing_is_optional_and_checked_when_named(tmp_path):
    """A limits file may name a sprung ankle's bearing (reported, not judged) or
    not; one it names is validated as the others are."""
    text = DEFAULT_LIMITS_FILE.read_text()
    ankle = re.search(r"^  ankle: \{.*\n.*\n", text, re.M).group()
    path = tmp_path / "limits.yaml"
    path.write_text(text.replace(ankle, ""))
    assert "ankle" not in load_limits(path).bearings
    path.write_text(text.replace(ankle, ankle.replace("count: 2", "count: 0")))
    with pytest.raises(UsageError, match=r"bearings\.ankle\.count = 0"):
        load_limits(path)


# ---------------------------------------------------------------------------
# check_limits
def test_margins_and_verdicts(limits):
    hip_limit = limits.joint_peak_force_N["hip"]
    figures = {"walk.peak_force_N.left_hip": hip_limit - 370.0,
               "fixed.peak_crank_torque_Nm": 50.0,
               "fixed.peak_force_N.right_knee": None, "kinematics.step_height_m": 0.05}
    checks = {c.figure: c for c in check_limits(figures, limits)}
    assert set(checks) == {"walk.peak_force_N.left_hip", "fixed.peak_crank_torque_Nm",
                           "fixed.peak_force_N.right_knee"}
    hip = checks["walk.peak_force_N.left_hip"]
    assert hip.passed and hip.margin == pytest.approx(370.0)
    assert hip.margin_fraction == pytest.approx(370.0 / hip_limit)
    torque = checks["fixed.peak_crank_torque_Nm"]
    assert not torque.passed and torque.margin == pytest.approx(-5.0)
    # Present but not computed never passes.
    assert not checks["fixed.peak_force_N.right_knee"].passed


# ---------------------------------------------------------------------------
# exodrake check
def test_all_within_exits_0(tmp_path, limits, capsys):
    a = write_report(tmp_path / "a", within_figures(limits))
    b = write_report(tmp_path / "b", within_figures(limits, 0.9))
    assert exit_status(["check", "--limits", str(DEFAULT_LIMITS_FILE), str(a), str(b)]) == 0
    out = capsys.readouterr().out
    assert out.count("PASS") == 2 and "smallest margin" in out


def test_exceeding_exits_1_naming_joint_value_limit_margin(tmp_path, limits, capsys):
    figures = within_figures(limits)
    knee_limit = limits.joint_peak_force_N["knee"]
    figures["walk.peak_force_N.right_knee"] = knee_limit + 130.0
    ok = write_report(tmp_path / "ok", within_figures(limits))
    bad = write_report(tmp_path / "bad", figures)
    assert exit_status(["check", "--limits", str(DEFAULT_LIMITS_FILE), str(ok),
                        str(bad)]) == 1
    out = capsys.readouterr().out
    line = next(l for l in out.splitlines() if l.startswith("EXCEEDS"))
    assert str(bad) in line and "right_knee" in line
    assert re.search(rf"= {knee_limit + 130:.0f} N > limit {knee_limit:.0f} N, margin -130 N "
                     rf"\({-130 / knee_limit * 100:.1f} % of the limit\)", line)
    assert f"PASS {ok}" in out and f"FAIL {bad}" in out


def test_a_sweep_folder_stands_for_its_reports(tmp_path, limits, capsys):
    sweep = tmp_path / "sweep"
    write_report(sweep / "40kg", within_figures(limits))
    figures = within_figures(limits)
    figures["fixed.peak_crank_power_W"] = 150.0
    write_report(sweep / "50kg", figures)
    (sweep / "summary.json").write_text(json.dumps({"reports": ["40kg", "50kg"]}))
    assert exit_status(["check", "--limits", str(DEFAULT_LIMITS_FILE), str(sweep)]) == 1
    out = capsys.readouterr().out
    assert "EXCEEDS" in out and "50kg" in out and "shaft power" in out


@pytest.mark.parametrize("case", ["missing_dir", "no_summary", "not_json", "no_figures",
                                  "nothing_limited", "bad_limits", "missing_limits"])
def test_bad_input_exits_2(tmp_path, limits, capsys, case):
    limits_file = DEFAULT_LIMITS_FILE
    report = tmp_path / "report"
    if case == "missing_dir":
        pass
    elif case == "no_summary":
        report.mkdir()
    elif case == "not_json":
        report.mkdir()
        (report / "summary.json").write_text("{not json")
    elif case == "no_figures":
        report.mkdir()
        (report / "summary.json").write_text("{}")
    elif case == "nothing_limited":
        write_report(report, {"kinematics.step_height_m": 0.05})
    else:
        write_report(report, within_figures(limits))
        limits_file = tmp_path / "limits.yaml"
        if case == "bad_limits":
            limits_file.write_text(limits_text(shaft_peak_torque_Nm="0"))
    assert exit_status(["check", "--limits", str(limits_file), str(report)]) == 2
    err = capsys.readouterr().err
    assert "--limits" in err if "limits" in case else "REPORT_DIR" in err


def test_bearing_minimums_and_hazard_figures_are_judged(tmp_path, limits, capsys):
    """A bearing's s0 below the required factor fails (a required minimum, not an
    allowable maximum), and a hazard run's figures are judged like the walk's."""
    figures = within_figures(limits)
    s0_C = required_minimum(limits, "C", "s0")  # 3 for a drawn cup, else 2
    B_limit = limits.joint_peak_force_N["B"]
    figures["walk.bearings.left_C.s0"] = 1.18
    figures["hazard.blocked-crank.peak_force_N.right_B"] = B_limit + 100.0
    figures["hazard.blocked-crank.bearings.right_B.s0"] = required_minimum(limits, "B", "s0")
    report = write_report(tmp_path / "r", figures)
    assert exit_status(["check", "--limits", str(DEFAULT_LIMITS_FILE), str(report)]) == 1
    out = capsys.readouterr().out
    assert f"walk.bearings.left_C.s0) = 1.18 - < required {s0_C:g} -" in out
    assert (f"hazard.blocked-crank.peak_force_N.right_B) = {B_limit + 100:.0f} N > limit "
            f"{B_limit:.0f} N") in out
    assert "hazard.blocked-crank.bearings.right_B.s0" not in out  # at the minimum passes
    checks = {c.figure: c for c in check_limits(figures, limits)}
    assert checks["walk.bearings.left_C.s0"].margin == pytest.approx(1.18 - s0_C)
    assert checks["hazard.blocked-crank.bearings.right_B.s0"].passed


def test_limits_name_a_bearing_for_every_pin_consistent_with_the_force_limit(limits):
    """Every pin has its bearings; the peak-force allowable is the pair's static
    rating over the static safety factor required of its kind (count x C0 / s0;
    the file rounds it to 1e-3 N)."""
    for joint in MACHINE_JOINT_NAMES + LEG_JOINT_NAMES:
        b = limits.bearings[joint]
        assert b.designation and " p. " in b.source  # the catalogue page
        assert limits.joint_peak_force_N[joint] == pytest.approx(
            b.count * b.static_rating_C0_N / required_minimum(limits, joint, "s0"), abs=1e-3)


def test_a_drawn_cup_must_meet_its_makers_minimum_s0(limits):
    """NTN asks s0 >= 3 of a drawn cup: a drawn-cup pin's s0 of 2.5 fails the check
    although the file's required factor is 2."""
    cup = next(j for j in LEG_JOINT_NAMES if limits.bearings[j].kind == "drawn_cup_needle")
    assert limits.required_static_safety_factor == 2.0
    check = {c.figure: c for c in check_limits({f"walk.bearings.left_{cup}.s0": 2.5},
                                                limits)}[f"walk.bearings.left_{cup}.s0"]
    assert not check.passed and check.limit == 3.0


def test_a_pin_without_bearing_is_refused(tmp_path):
    text = DEFAULT_LIMITS_FILE.read_text()
    start = text.index("  F6: {designation")
    end = text.index("  G: {designation")
    bad = tmp_path / "limits.yaml"
    bad.write_text(text[:start] + text[end:])
    with pytest.raises(UsageError, match="bearings lacks joint 'F6'"):
        load_limits(bad)
