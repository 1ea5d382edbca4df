"""What ``exodrake design`` writes beside the geometry: the geometry file's header
(the figures it achieves) and the comparison page against the reference
geometry, every number computed from the two geometries."""

from __future__ import annotations

import hashlib
from pathlib import Path

from exodrake.machine.anthropometry import PatientConfig
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
from exodrake.machine.gait import targets_text
from exodrake.synthesis.patient_leg import (FRONT_FIGURES, WALK_PATIENT_MASS_KG, SynthesisResult,
                                            design_figures, judged, verdict_value_text)


def geometry_header(result: SynthesisResult) -> str:
    """The header of geometry.yaml: how it was made and what it achieves."""
    s, a = result.stride, result.adopted
    f = a.figures
    walked = result.walks.get(a.step)
    walk_line = ("Adopted by the frame-fixed figures: the finalists were not walked."
                 if walked is None else
                 f"Adopted by {result.adopted_by} ({WALK_PATIENT_MASS_KG:g} kg): "
                 + ("it did not walk" if walked["failure"] else "; ".join(
                     f"{r['figure']} {verdict_value_text(r)} ({r['target']}: "
                     f"{'met' if r['met'] else 'missed'})" for r in walked["verdict"])) + ".")
    return "\n".join([
        f"Leg geometry of exodrake fitted by `exodrake design --patient-height "
        f"{s.patient_height_m:g} --ankle {result.ankle} --seed {result.seed} --walk-steps "
        f"{result.walk_steps}`",
        f"(exodrake.synthesis.patient_leg; design step: {a.step}).",
        walk_line,
        "World frame W: origin at crank pivot A, x forward, z up; lengths in metres.",
        f"Patient {s.patient_height_m:g} m: thigh {s.thigh_m:.4f} m, shank {s.shank_m:.4f} m "
        f"(Winter 2009: 0.245 H, 0.246 H); advance asked {s.advance_per_half_rev_m * 1e3:.1f} mm "
        f"per half revolution (150 mm x H / 1.75 m), swing height {s.swing_height_m * 1e3:.0f} mm.",
        f"Figures at 720 crank samples, 4 rad/s, stance measured on "
        f"{f['ground_stance_point']}:",
        targets_text(a.targets),
        f"Stance load case (75 kg, the floor's push {f['stance_load_friction_fraction']:g} of the "
        f"vertical): largest pin force {f['stance_load_peak_pin_force_N']:.0f} N "
        f"({f['stance_load_peak_pin']}), crank torque "
        f"{f['stance_load_peak_crank_torque_Nm']:.2f} N m.",
        "Targets missed: " + (", ".join(a.missed) or "none") + "."])


def _finalist_rows(result: SynthesisResult) -> list[str]:
    head = ["finalist", *(r["figure"] for r in next(iter(result.walks.values()))["verdict"]),
            "frame-fixed targets missed"]
    lines = [_row(head), _row(["---"] * len(head))]
    for c in result.front:
        w = result.walks.get(c.step)
        if w is None:
            continue
        cells = [c.step + (" (adopted)" if c is result.adopted else "")]
        cells += [f"{verdict_value_text(r)} ({r['target']}: {'met' if r['met'] else '**missed**'})"
                  for r in w["verdict"]]
        lines.append(_row(cells + [", ".join(c.missed) or "none"]))
    lines += [""] + [f"{step}: did not walk ({w['failure']})." for step, w in
                     result.walks.items() if w["failure"] is not None]
    return lines


def _row(cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _value(r: dict) -> str:
    if r["value"] is None:
        return "n/a"
    return f"{r['value'] * r['unit_scale']:.1f} {r['unit']}".strip() if r["unit"] \
        else f"{r['value']:.3g}"


def _verdict(r: dict) -> str:
    return {True: "met", False: "**missed**", None: "reported"}[r["met"]]


def _front_rows(result: SynthesisResult) -> list[str]:
    head = ["step", *FRONT_FIGURES, "missed"]
    lines = [_row(head), _row(["---"] * len(head))]
    for c in result.front:
        cells = [c.step + (" (adopted)" if c is result.adopted else "")]
        for k in FRONT_FIGURES:
            v = c.figures.get(k)
            cells.append(f"{v:.4g}" if isinstance(v, float) else v)
        lines.append(_row(cells + [", ".join(c.missed) or "none"]))
    return lines


def _walk_rows(walks, names) -> list[str]:
    rows = [("distance", lambda s: f"{s['distance_m'] * 1e3:.0f} mm"),
            ("step height", lambda s: f"{s['step_height_m'] * 1e3:.1f} mm"),
            ("slip, left / right", lambda s: " / ".join(
                f"{s['slip_distance_m'][leg] * 1e3:.1f}" for leg in ("left", "right")) + " mm"),
            ("frame height range after the first step",
             lambda s: f"{s['frame_height_range_after_first_step_m'] * 1e3:.2f} mm"),
            ("peak crank torque", lambda s: f"{s['peak_crank_torque_Nm']:.1f} N m"),
            ("largest pin force", lambda s: "{:.0f} N ({})".format(
                *max(((v, k) for k, v in s["peak_force_N"].items()), key=lambda t: t[0]))),
            ("largest loop gap", lambda s: f"{s['max_loop_gap_m']:.2e} m"),
            ("sole pitch range in stance, left / right", lambda s: " / ".join(
                f"{v:.1f}" for v in (s.get("sole_pitch_range_in_stance_deg") or {}).values())
             + " deg")]
    out = [_row(["figure (walk summary)", *names]), _row(["---"] * (1 + len(names)))]
    for label, fn in rows:
        out.append(_row([label, *(fn(w["summary"]) if w["summary"] is not None
                                  else "did not walk" for w in walks)]))
    out += [""] + [f"{name}: {w['failure']}." for name, w in zip(names, walks)
                   if w["failure"] is not None]
    return out


def comparison_files(geometry_path: Path, result: SynthesisResult, folder: Path,
                     walk_steps: int) -> None:
    """Write the comparison page (index.md) and its SVG figures into ``folder``."""
    from exodrake.outputs import save_figure
    from exodrake.synthesis import comparison as cmp

    folder.mkdir(parents=True, exist_ok=True)
    patient = PatientConfig(75.0, result.stride.patient_height_m)
    ref, new = cmp.frame_fixed(REFERENCE_GEOMETRY_FILE, patient), cmp.frame_fixed(
        geometry_path, patient)
    walks = None
    if walk_steps > 0:
        design_walk = result.walks.get(result.adopted.step) or cmp.walk(
            geometry_path, walk_steps, patient)
        # The 1.75 m rigid design adopts the reference itself: its walk is the reference's.
        same = result.adopted.geometry == load_geometry(REFERENCE_GEOMETRY_FILE)
        walks = [design_walk if same else cmp.walk(REFERENCE_GEOMETRY_FILE, walk_steps, patient),
                 design_walk]
    for name, fig in cmp.figures(ref, new, walks, "design", "reference").items():
        save_figure(fig, folder / name)
    ref_f = design_figures(load_geometry(REFERENCE_GEOMETRY_FILE), result.stride, result.ankle)
    ref_t = judged(ref_f, result.stride)
    sha = hashlib.sha256(REFERENCE_GEOMETRY_FILE.read_bytes()).hexdigest()[:12]
    lines = [f"# The fitted geometry against the reference ({result.stride.patient_height_m:g} m "
             f"patient, {result.ankle} ankle)", "",
             f"Generated by `exodrake design` from the reference geometry "
             f"(`analyses/reference_geometry.yaml`, sha256 {sha}...) and the design; every "
             "number computed from the two geometries. Frame fixed: 720 crank samples at "
             f"4 rad/s; stance measured on {result.adopted.figures['ground_stance_point']} "
             "for both.", "",
             "## The targets", "", _row(["target", "asked", "reference", "design"]),
             _row(["---"] * 4)]
    for r0, r1 in zip(ref_t, result.adopted.targets):
        lines.append(_row([r1["label"], r1["target"], f"{_value(r0)} ({_verdict(r0)})",
                           f"{_value(r1)} ({_verdict(r1)})"]))
    lines += ["", _row([f"stance load case (75 kg, the floor's push "
                        f"{ref_f['stance_load_friction_fraction']:g} of the vertical)",
                        "reference", "design"]), _row(["---"] * 3),
              _row(["largest pin force", f"{ref_f['stance_load_peak_pin_force_N']:.0f} N "
                    f"({ref_f['stance_load_peak_pin']})",
                    f"{result.adopted.figures['stance_load_peak_pin_force_N']:.0f} N "
                    f"({result.adopted.figures['stance_load_peak_pin']})"]),
              _row(["peak crank torque", f"{ref_f['stance_load_peak_crank_torque_Nm']:.2f} N m",
                    f"{result.adopted.figures['stance_load_peak_crank_torque_Nm']:.2f} N m"]),
              "", "![foot paths](foot_paths.svg)", "", "![stance speed](stance_speed.svg)", "",
              "![sole pitch](sole_pitch.svg)", "", "![pin loads](pin_loads_frame_fixed.svg)", "",
              "## The front", "",
              "Every design the synthesis made, in order; the adopted one is marked.", "",
              *_front_rows(result)]
    if result.walks:
        lines += ["", f"## The finalists' walks ({result.walk_steps} revolutions, "
                  f"{WALK_PATIENT_MASS_KG:g} kg at the patient's height)", "",
                  "The fit and the reference scaled to the patient (on a sprung ankle also "
                  "with a softer spring), walked; the one that "
                  "misses the fewest of these is adopted, then the fewest frame-fixed "
                  "targets.", "", *_finalist_rows(result)]
    if walks is not None:
        lines += ["", f"## Walking ({walk_steps} steps, 75 kg, the walk's defaults, each "
                  "geometry on its own ankle)", "",
                  *_walk_rows(walks, ["reference", "design"]),
                  "", "![frame height](walk_frame_height.svg)", "",
                  "![hip and knee](walk_hip_knee.svg)"]
    (folder / "index.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
