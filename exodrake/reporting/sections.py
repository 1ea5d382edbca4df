"""The report page's sections and tables, from the typed stage results.

Pure apart from reading what the stages wrote into their folders: their SVG
plots, and the walk's every-step loads (walk_steps.csv.gz) for the pin plots.
"""

from __future__ import annotations

import math
from pathlib import Path

from exodrake.results.limits import Limits, required_minimum
from exodrake.results.figures import NORMAL_GAIT_FIGURES, SCENARIO_KINDS, \
    KinematicsFigures, ReportFigures, flatten_fields
from exodrake.reporting.html import Plot, Section, Table, VerdictBlock, fmt
from exodrake.results.verdict import KIND_WORDS, THIN_MARGIN_FRACTION, Verdict, describe, \
    limit_kind, scenario_label

#: The plots of each stage folder, by section: file name -> caption.  A stage's
#: SVG named nowhere is shown in that stage's section under its file name.
KINEMATICS_PLOTS = {"foot_path.svg": "Foot path, frame fixed (the paper's Fig. 2)",
                    "joint_angles.svg": "Hip and knee angles (the paper's Fig. 6)",
                    "normal_gait.svg": "Hip and knee flexion over the gait cycle beside "
                                       "normal gait (mean +/- 1 SD, Schwartz et al. 2008)"}
DYNAMICS_PLOTS = {"torque_power.svg": "Shaft torque and power against crank angle"}
DYNAMICS_LOAD_PLOTS = {
    "hip_forces.svg": "Hip force components against time, frame fixed, both legs",
    "knee_forces.svg": "Knee force components against time, frame fixed, both legs"}
WALK_PLOTS = {"frame_travel.svg": "Frame travel",
              "sole_com_position.svg": "Sole centre of mass, position (the paper's Fig. 7)",
              "sole_com_velocity.svg": "Sole centre of mass, velocity (the paper's Fig. 8)"}
WALK_LOAD_PLOTS = {
    "hip_forces.svg": "Hip force components against time, walking (the paper's Fig. 9)",
    "knee_forces.svg": "Knee force components against time, walking (the paper's Fig. 10)"}


#: The stages' plots against time, drawn across the page's full width.
TIME_TRACES = ("frame_travel.svg", "sole_com_position.svg", "sole_com_velocity.svg",
               "hip_forces.svg", "knee_forces.svg")


def _named_svgs(folder: Path | None, captions: dict) -> list:
    """The SVG files of ``folder`` named in ``captions`` that exist, in that order."""
    if folder is None:
        return []
    return [Plot(caption, (folder / name).read_text(), wide=name in TIME_TRACES)
            for name, caption in captions.items() if (folder / name).is_file()]


def _svg_plots(folder: Path | None, captions: dict, *, elsewhere: dict | None = None
               ) -> list:
    """:func:`_named_svgs`, then every other SVG of ``folder`` not named in
    ``elsewhere`` either (shown in another section), captioned by file name."""
    if folder is None or not folder.is_dir():
        return []
    skip = set(captions) | set(elsewhere or {})
    return _named_svgs(folder, captions) + [
        Plot(f"{folder.name}/{p.name}", p.read_text()) for p in sorted(folder.glob("*.svg"))
        if p.name not in skip]


# ---------------------------------------------------------------------------
# The verdict and the limits
def _limit_text(c) -> str:
    return f"{'<=' if c.sense == '<=' else '>='} {c.limit:.4g}"


def _margin_percent(c):
    return None if c.margin_fraction is None else 100.0 * c.margin_fraction


def _verdict_rows(checks) -> list:
    return [[i + 1, c.name.split(": ", 1)[-1], scenario_label(c.figure),
             limit_kind(c.figure), c.value, _limit_text(c), c.unit, c.margin,
             _margin_percent(c)] for i, c in enumerate(checks)]


_VERDICT_COLUMNS = ["#", "figure", "where", "kind", "value", "limit", "unit", "margin",
                    "margin [% of limit]"]


def verdict_block(verdict: Verdict, config, files: dict, walk, hazards: dict
                  ) -> VerdictBlock:
    """The report's first screen (:class:`VerdictBlock`): status, patient, device,
    the governing figure and margin, the failures and thin passes, what was not
    judged, the hazards' status."""
    p = config.patient
    patient = (f"{config.patient_id}: " if config.patient_id else "") + (
        f"{p.patient_mass_kg:g} kg, {p.patient_height_m:g} m (anthropometry "
        f"{p.anthropometry})")
    walking = (f"walking {config.walk_steps} steps" if walk.summary is not None
               else f"walking {walk.status}")
    facts = [("Patient", patient),
             ("Device", f"geometry {Path(files['geometry_file']).name}, limits "
                        f"{Path(files['limits_file']).name}; frame fixed and {walking}")]
    g = verdict.governing
    if g is not None:
        relation = "limit" if g.sense == "<=" else "required at least"
        facts.append(("Governing", (
            f"{describe(g)}: {fmt_text(g.value)} {g.unit} against {relation} "
            f"{g.limit:.4g} {g.unit}; margin {fmt_text(g.margin)} {g.unit} = "
            f"{fmt_text(_margin_percent(g), 3)} % of the limit")))
    counts = verdict.failure_counts()
    facts.append(("Failures", ", ".join(f"{n} {KIND_WORDS[k][0 if n == 1 else 1]}"
                                        for k, n in counts.items() if n)
                  + " (worst first below)" if verdict.failures else "none"))
    facts.append(("Thin passes", f"{len(verdict.thin)} with a margin under "
                                 f"{THIN_MARGIN_FRACTION * 100:.0f} % of the limit (amber below)"
                  if verdict.thin else f"none under {THIN_MARGIN_FRACTION * 100:.0f} %"))
    facts.append(("Not judged", verdict.not_judged_text() if verdict.not_judged else
                  "nothing: every figure the limits file covers was computed"))
    if hazards:
        facts.append(("Hazards", hazard_fact(hazards, verdict)))
    else:
        facts.append(("Hazards", "not run (exodrake report --hazards)"))
    # The tables list the nominal use's figures; each hazard run's are summed up
    # under Hazards above and listed in the hazards section.
    nominal_failures = [c for c in verdict.failures if not c.group]
    nominal_thin = [c for c in verdict.thin if not c.group]
    failures = Table(f"What fails, worst first ({len(nominal_failures)}"
                     + (", hazard runs apart" if hazards else "") + ")", _VERDICT_COLUMNS,
                     _verdict_rows(nominal_failures), _print_capped("fail", nominal_failures)
                     ) if nominal_failures else None
    thin = Table(f"Thin passes: margin under {THIN_MARGIN_FRACTION * 100:.0f} % of the limit "
                 f"({len(nominal_thin)})", _VERDICT_COLUMNS, _verdict_rows(nominal_thin),
                 _print_capped("thin", nominal_thin)) if nominal_thin else None
    return VerdictBlock(verdict.status, verdict.line(), facts, failures, thin)


#: The most rows of the verdict's tables printed on the first page; the page
#: and summary.json list every one.
PRINTED_VERDICT_ROWS = 40


def _print_capped(css: str, rows) -> list:
    return [css if i < PRINTED_VERDICT_ROWS else f"{css} no-print" for i in range(len(rows))]


def hazard_fact(hazards: dict, verdict: Verdict) -> str:
    """The hazards in one line: how many cases pass, and per failing case the
    number of its figures outside their limits and its worst margin (each case
    in full in the hazards section)."""
    failing = []
    for name, stage in hazards.items():
        mine = [c for c in verdict.failures if c.group == name]
        if mine:
            failing.append(f"{name} ({len(mine)}, worst {fmt_text(_margin_percent(mine[0]), 3)}"
                           " %)")
        elif not stage.summary["hazard"]["passed"]:
            failing.append(f"{name} (did not complete)")
    return (f"{len(hazards) - len(failing)} of {len(hazards)} cases pass"
            + (f"; failing (figures outside their limits, worst margin): {', '.join(failing)}"
               if failing else ""))


def fmt_text(value, digits: int = 4) -> str:
    """A number as plain text to ``digits`` significant digits."""
    return "not computed" if value is None else f"{value:.{digits}g}"


def limit_table(checks) -> Table:
    """Every limited figure against its limit, smallest margin first."""
    ranked = sorted(checks, key=lambda c: -math.inf if c.margin_fraction is None
                    else c.margin_fraction)
    rows, classes = [], []
    for c in ranked:
        thin = c.passed and c.margin_fraction is not None and \
            c.margin_fraction < THIN_MARGIN_FRACTION
        cls = "fail" if not c.passed else ("thin" if thin else "pass")
        rows.append([c.name.split(": ", 1)[-1], scenario_label(c.figure),
                     limit_kind(c.figure), c.value, _limit_text(c), c.unit, c.margin,
                     _margin_percent(c), {"fail": "FAIL", "thin": "thin", "pass": "pass"}[cls]])
        classes.append(cls)
    return Table("Every limited figure against its limit, smallest margin first (margin: "
                 "limit - value for an allowable peak, value - required for a required "
                 "minimum)",
                 ["figure", "where", "kind", "value", "limit", "unit", "margin",
                  "margin [% of limit]", "result"], rows, classes)


# ---------------------------------------------------------------------------
# Sections
def kinematics_section(kin: KinematicsFigures, kin_summary: dict, folder: Path) -> Section:
    gait = flatten_fields(kin, None, skip=("normal_gait",))
    return Section(
        "Kinematics (frame fixed)", "kinematics", "done",
        "The foot path and the hip and knee angles over one crank revolution "
        "(the paper's Figs. 2 and 6).",
        [Table("Gait figures", ["figure", "value"],
               [[k, v] for k, v in gait.items()]),
         normal_gait_table(kin, kin_summary)],
        _svg_plots(folder, KINEMATICS_PLOTS))


def normal_gait_table(kin: KinematicsFigures, kin_summary: dict) -> Table:
    """Our imposed hip and knee flexion against normal gait (figures
    ``kinematics.normal_gait.<joint>.<field>``)."""
    info = kin_summary.get("normal_gait") or {}
    rows = [[field, kin.normal_gait.get("hip", {}).get(field),
             kin.normal_gait.get("knee", {}).get(field)] for field in NORMAL_GAIT_FIGURES]
    return Table(f"Normal gait beside ours: {info.get('source', 'not computed')}; cycle "
                 f"start: {info.get('cycle_start', '-')}; hip flexion is ours against the "
                 "frame, normal against the pelvis (exodrake.interop.normal_gait)",
                 ["figure (kinematics.normal_gait.<joint>.)", "hip", "knee"], rows)


def dynamics_section(dyn) -> Section:
    """``dyn``: the dynamics StageResult (:mod:`exodrake.stages.report_stages`)."""
    section = Section("Dynamics (frame fixed)", "dynamics", dyn.status,
                      "Shaft torque and power for the prescribed crank motion, and the "
                      "motor sizing.")
    if dyn.summary is None:
        return section
    peaks = dyn.summary["peaks"]
    rows = [[label, peaks[key]["abs_value"], unit, peaks[key]["time_s"],
             peaks[key]["crank_angle_deg_mod_360"]]
            for label, key, unit in (("peak |shaft torque|", "crank_torque_Nm", "N m"),
                                     ("peak |shaft power|", "crank_power_W", "W"))]
    section.tables.append(Table("Shaft peaks", ["figure", "value", "unit", "at time [s]",
                                                "at crank angle [deg, mod 360]"], rows))
    sizing = dyn.summary["motor_sizing"]
    section.tables.append(Table(
        "Motor sizing (peaks over the run; RMS, means and work per cycle over the steady "
        "revolutions; at the motor through the gear ratio and efficiency)",
        ["figure", "value"], [[k, resolved(v, sizing.values())] for k, v in sizing.items()]))
    model = dyn.summary["patient_model"]
    section.tables.append(Table(
        f"Patient model: {model['anthropometry']} ({model['citation']})",
        ["segment (each leg)", "mass [kg]", "carried by"],
        [[name, seg["mass_kg"], seg["body"]] for name, seg in
         model["segments_per_leg"].items()]))
    motion = dyn.summary["motion"]
    section.intro += (f" Motion: {motion['kind']}, {motion['samples']} samples over "
                      f"{motion['duration_s']:.3f} s.")
    section.plots = _svg_plots(dyn.folder, DYNAMICS_PLOTS, elsewhere=DYNAMICS_LOAD_PLOTS)
    return section


#: A figure smaller than this share of the largest figure of its table is
#: rounding, shown as 0 (a mean power of -1.4e-15 W over whole revolutions) [-].
RESOLUTION_RELATIVE = 1e-9


def resolved(value, table_values):
    """``value``, or 0.0 where it is below what the table resolves."""
    numbers = [abs(v) for v in table_values if isinstance(v, (int, float))
               and not isinstance(v, bool) and math.isfinite(v)]
    if isinstance(value, float) and numbers and \
            abs(value) < RESOLUTION_RELATIVE * max(numbers):
        return 0.0
    return value


def joint_load_rows(scenario, on_floor: bool) -> list:
    """The peak-force table's rows of one scenario kind: joint, peak |F|, |Fx|,
    |Fz| [N] and where (time [s]; walking: the 20 ms mean and 95th percentile
    with theirs; frame fixed: the crank angle's phase [deg, 0-360))."""
    rows = []
    for j, peak in scenario.peak_force_N.items():
        at = scenario.where.get(("peak_force_N", j), {})
        row = [j, peak, scenario.peak_Fx_N.get(j), scenario.peak_Fz_N.get(j), at.get("time_s")]
        if on_floor:
            for field in ("peak_force_20ms_mean_N", "force_p95_N"):
                row += [getattr(scenario, field).get(j),
                        scenario.where.get((field, j), {}).get("time_s")]
        else:
            # The phase: the same peak recurs every revolution, and which
            # revolution's copy is the largest is rounding (another CPU picks another).
            row.append(None if "crank_angle_rad" not in at else
                       math.degrees(at["crank_angle_rad"]) % 360.0)
        rows.append(row)
    return rows


def _row_verdict(check) -> str:
    """A table row's class from its limit check: "fail", "thin", "pass", "" (none)."""
    if check is None:
        return ""
    if not check.passed:
        return "fail"
    thin = check.margin_fraction is not None and check.margin_fraction < THIN_MARGIN_FRACTION
    return "thin" if thin else "pass"


def joint_load_section(figures: ReportFigures, dyn, walk, limits: Limits,
                       checks=()) -> Section:
    """Every joint's peaks per scenario kind, each beside its limit and margin
    (``checks``: the verdict's limit checks), the bearings, the pins' plots."""
    section = Section("Joint loads", "joint-loads", "",
                      "Peak pin force of every joint: resultant and world components "
                      "(x forward, z up), force on the distal link from the proximal one.")
    by_figure = {c.figure: c for c in checks}
    for kind in SCENARIO_KINDS.values():
        scenario = figures.scenarios.get(kind.name)
        if scenario is None or not scenario.peak_force_N:
            continue
        columns = ["joint", "peak |F| [N]", "limit [N]", "margin [% of limit]",
                   "peak |Fx| [N]", "peak |Fz| [N]", "at time [s]"]
        columns += (["peak of 20 ms mean |F| [N]", "at [s]", "95th percentile |F| [N]",
                     "at [s]"] if kind.on_floor else ["at crank angle [deg, mod 360]"])
        rows, classes = [], []
        for row in joint_load_rows(scenario, kind.on_floor):
            c = by_figure.get(f"{kind.name}.peak_force_N.{row[0]}")
            rows.append(row[:2] + [None if c is None else c.limit,
                                   None if c is None else _margin_percent(c)] + row[2:])
            classes.append(_row_verdict(c))
        section.tables.append(Table(
            f"Peak joint forces, {kind.label}" + (
                " (raw peaks at every time step; beside them the figures a reviewer can "
                "compare across contact models)" if kind.on_floor else ""),
            columns, rows, classes))
    bearings = bearing_table(walk.summary, limits)
    if bearings is not None:
        section.tables.append(bearings)
    if not section.tables:
        section.status = "no joint forces were computed"
    section.plots = (pin_small_multiples_plot(walk, limits)
                     + _named_svgs(dyn.folder, DYNAMICS_LOAD_PLOTS)
                     + _named_svgs(walk.folder, WALK_LOAD_PLOTS))
    return section


def bearing_margin(bearing: dict, limits_figures: dict | None = None) -> float:
    """The smaller of s0 / s0_required - 1 and L10h / L10h_required - 1 [-]."""
    s0_req = (limits_figures or {}).get("s0")
    life_req = (limits_figures or {}).get("L10_h")
    out = []
    if s0_req and bearing.get("s0") is not None:
        out.append(bearing["s0"] / s0_req - 1.0)
    if life_req and bearing.get("L10_h") is not None:
        out.append(bearing["L10_h"] / life_req - 1.0)
    return min(out) if out else math.nan


def bearing_table(walk_summary: dict | None, limits: Limits,
                  title: str = "Bearings while walking") -> Table | None:
    """Every pin's bearing figures, sorted by margin (smallest first); a pin the
    limits do not judge (a sprung ankle's, exodrake.results.limits.REPORTED_JOINT_NAMES)
    last, its margin against the same rule shown and marked "reported, not judged"."""
    if not walk_summary or not walk_summary.get("bearings"):
        return None
    required = {"s0": limits.required_static_safety_factor,
                "L10_h": limits.required_rating_life_h}
    rows = []
    for joint, b in walk_summary["bearings"].items():
        base = joint if joint in limits.bearings else joint.split("_", 1)[1]
        judged = b.get("judged", True)
        s0_required = required_minimum(limits, base, "s0") if base in limits.bearings \
            else None
        margin = bearing_margin(b, dict(required, s0=s0_required))
        rows.append(((not judged, math.inf if not math.isfinite(margin) else margin, joint),
                     judged, margin,
                     [joint if judged else f"{joint} (reported, not judged)",
                      b["designation"] or "none named", b["peak_load_N"], b.get("s0"),
                      s0_required, b.get("s0_20ms_mean"), b["equivalent_load_N"],
                      b["oscillation_angle_deg"], b["swept_angle_per_revolution_deg"],
                      b["equivalent_speed_rpm"], b.get("L10_h"),
                      None if not math.isfinite(margin) else 100.0 * margin]))
    rows.sort(key=lambda r: r[0])
    classes = ["" if not judged else "fail" if math.isfinite(m) and m < 0 else "pass"
               for _, judged, m, _ in rows]
    return Table(
        f"{title}, sorted by margin (s0 = C0 / peak load; equivalent load: cube mean over "
        "the steady revolutions, weighted by rotation; L10h: ISO 281 basic rating life in "
        f"hours of walking; required s0 >= {fmt(required['s0'])} or the maker's minimum "
        f"for the kind if larger (drawn cups: 3), L10h >= {fmt(required['L10_h'])} h; "
        "margin: the smaller of s0/required - 1 and L10h/required - 1; the bearings are "
        "those the limits file names" + ("" if all(judged for _, judged, _, _ in rows) else
        "; a sprung ankle's pin is reported, not judged: the model does not carry its "
        "bearing's mass; its swing is the walk's") + ")",
        ["pin", "bearings", "peak load [N]", "s0", "s0 required", "s0 on the 20 ms mean",
         "equivalent load [N]",
         "swing [deg]", "swept per revolution [deg]", "equivalent speed [r/min]", "L10h [h]",
         "margin [%]"], [r for *_, r in rows], classes)


#: The walking figures the page shows: (words, WalkFigures field, unit).
WALK_SHOWN = (
    ("distance walked", "distance_m", "m"),
    ("steps (crank revolutions)", "steps", "-"),
    ("mean step length", "mean_step_length_m", "m"),
    ("step height (sole centre of mass)", "step_height_m", "m"),
    ("duty factor per leg", "duty_factor", "-"),
    ("slip while in contact per leg", "slip_distance_m", "m"),
    ("frame height range after the first step", "frame_height_range_after_first_step_m",
     "m"),
    ("peak shaft torque", "peak_crank_torque_Nm", "N m"),
    ("peak shaft power", "peak_crank_power_W", "W"),
    ("peak sole contact pressure", "peak_contact_pressure_Pa", "Pa"),
    ("largest loop-closure gap", "max_loop_gap_m", "m"),
    ("largest crank speed error", "crank_speed_error_max_rad_s", "rad/s"),
    ("weight carried by the machine", "weight_carried_N", "N"),
    ("harness force", "harness_force_N", "N"),
    ("simulated time", "simulated_time_s", "s"),
    ("time step", "time_step_s", "s"),
)


def appendix(config_hashed: dict, files: dict, figures: ReportFigures) -> list:
    """(title, text) of the page's collapsed appendix: every walking figure as
    stored in summary.json, and the resolved configuration."""
    import json

    out = []
    walk = figures.scenarios.get("walk")
    if walk is not None:
        flat = walk.flatten("walk")
        out.append((f"Every walking figure ({len(flat)}, as summary.json names them)",
                    "\n".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}"
                              for k, v in flat.items())))
    out.append(("The resolved configuration (JSON; its sha256 is the configuration hash "
                "under Provenance)",
                json.dumps({**config_hashed, "files": files}, indent=2, sort_keys=True)))
    return out


#: How many of the walking pins with the smallest margins are drawn full width.
GOVERNING_PINS = 3
PIN_FORCE_PREFIX = "walk.peak_force_N."


def _walk_steps(walk):
    """walk_steps.csv.gz of the walk stage (every time step), or None."""
    import pandas as pd

    from exodrake.walking.metrics import STEPS_FILE

    if walk.folder is None or not (walk.folder / STEPS_FILE).is_file():
        return None
    return pd.read_csv(walk.folder / STEPS_FILE)


def governing_pin_plots(verdict: Verdict, walk, steps=None) -> list:
    """The :data:`GOVERNING_PINS` walking pins with the smallest margins, their
    force at every time step against the limit (none without walking)."""
    from exodrake.outputs import figure_svg
    from exodrake.reporting.report_plots import governing_pins_figure

    steps = _walk_steps(walk) if steps is None else steps
    pins = sorted((c for c in verdict.checks if c.figure.startswith(PIN_FORCE_PREFIX)
                   and c.margin_fraction is not None), key=lambda c: c.margin_fraction)
    if steps is None or not pins:
        return []
    drawn = [(c.figure[len(PIN_FORCE_PREFIX):], scenario_label(c.figure), c.limit,
              c.margin_fraction) for c in pins[:GOVERNING_PINS]]
    return [Plot(f"The {len(drawn)} walking pins with the smallest margins: "
                 + ", ".join(p for p, *_ in drawn) + "; force magnitude at every time step "
                 "(walk/walk_steps.csv.gz), limit dashed, peak marked",
                 figure_svg(governing_pins_figure(steps, drawn)), wide=True)]


def pin_small_multiples_plot(walk, limits: Limits, steps=None) -> list:
    """Every pin's walking force at every time step, small multiples with limits."""
    from exodrake.dynamics.inverse_dynamics import JOINT_NAMES
    from exodrake.outputs import figure_svg
    from exodrake.reporting.report_plots import pin_small_multiples_figure

    steps = _walk_steps(walk) if steps is None else steps
    if steps is None:
        return []
    limits_N = {pin: limits.joint_peak_force_N[pin if pin in limits.joint_peak_force_N
                                               else pin.split("_", 1)[1]]
                for pin in JOINT_NAMES}
    return [Plot("Every pin's force magnitude against time while walking, at every time "
                 "step, beside its limit", figure_svg(pin_small_multiples_figure(
                     steps, limits_N)), wide=True)]


def walk_section(walk, figures: ReportFigures) -> Section:
    """``walk``: the walk StageResult (:mod:`exodrake.stages.report_stages`)."""
    section = Section("Walking on the floor", "walking", walk.status,
                      "The frame free to translate, soles in hydroelastic contact with "
                      "friction, the shaft held at speed (the paper's second hypothesis).")
    if walk.summary is None:
        return section
    w = figures.scenarios["walk"]
    rows = []
    for label, field, unit in WALK_SHOWN:
        value = getattr(w, field)
        if isinstance(value, dict):
            value = ", ".join(f"{k} {v:.4g}" for k, v in value.items()) if value else None
        rows.append([label, value, unit])
    section.tables.append(Table(
        "Walking figures (every walking figure is in summary.json and the appendix)",
        ["figure", "value", "unit"], rows))
    section.plots = _svg_plots(walk.folder, WALK_PLOTS, elsewhere=WALK_LOAD_PLOTS)
    if (walk.folder / "animation.html").is_file():
        section.links = [("animation.html", "the walk, animated: a Meshcat recording in "
                                            "one self-contained file (opens offline)")]
        section.intro += " The animation is in animation.html, beside this page."
    else:
        section.intro += " No animation was written."
    timing = walk.summary.get("timing")
    if timing:
        section.tables.append(Table(
            "Time stepping (wall clock; differs run to run, not a result)",
            ["figure", "value"], [[k, v] for k, v in timing.items() if k != "note"],
            printed=False))
    return section


def hazard_section(hazards: dict, limit_checks) -> Section:
    """One row per hazard: what it is, the finding, the largest pin force, the
    smallest bearing s0, the shaft torque and the verdict against the limits."""
    section = Section("Foreseeable misuse (hazards)", "hazards", "done",
                      "Each case is the walk with one thing going wrong (exodrake.walking.hazards; "
                      "`exodrake report --hazards`, or one case with `exodrake walk "
                      "--hazard NAME`).  A case passes when the run completes and every "
                      "walking limit holds; if the machine cannot cope, the run stops and "
                      "the finding says when and why, with the loads up to then.")
    rows, classes = [], []
    for name, stage in hazards.items():
        h, s = stage.summary["hazard"], stage.summary
        failed = [c for c in limit_checks if c.group == name and not c.passed]
        extra = (f"brake torque {fmt(h['brake_peak_torque_Nm'])} N m at "
                 f"{fmt(h['brake_peak_torque_time_s'])} s" if "brake_peak_torque_Nm" in h
                 else "")
        ok = h["passed"] and not failed
        rows.append([name, h["description"], h["patient_mass_kg"], h["finding"],
                     s["distance_m"], h["max_peak_force_N"], h["max_peak_force_pin"],
                     s["peak_force_N"].get("shaft_A"), h["min_s0"], h["min_s0_pin"],
                     s["peak_crank_torque_Nm"], extra, len(failed), "pass" if ok else "FAIL"])
        classes.append("pass" if ok else "fail")
    section.tables.append(Table(
        "Hazard cases (peak pin force and s0 over every pin; failed: limited figures "
        "outside their limits, hazard.<name>.* in summary.json)",
        ["hazard", "what", "patient mass [kg]", "finding", "distance walked [m]",
         "largest pin force [N]", "pin",
         "shaft_A force [N]", "smallest s0", "pin", "peak shaft torque [N m]", "note",
         "limits failed", "result"], rows, classes, css="hazards"))
    return section
