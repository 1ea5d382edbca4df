"""A report's content from its stages' results: the figures, the checks and the
limits, the resolved configuration and provenance, summary.json and the page's
:class:`~exodrake.reporting.html.ReportData`.  Pure apart from reading the SVG
plots the stages wrote."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from exodrake.results.limits import Limits
from exodrake.outputs import json_ready  # the JSON form summary.json holds
from exodrake.provenance import config_hash, report_provenance
from exodrake.reporting import sections
from exodrake.results.check import limit_json, paper_json, validation_json
from exodrake.results.figures import ReportFigures
from exodrake.reporting.html import ReportData
from exodrake.results.paper import paper_checks
from exodrake.results.stage_checks import dynamics_checks, kinematics_checks, walk_checks
from exodrake.results.verdict import judge


def resolved_configuration(config, geometry, limits: Limits,
                           stage_summaries: dict) -> tuple[dict, dict]:
    """(hashed, files): the resolved configuration that determines the results,
    and the file paths it was read from (not hashed: they differ between clones)."""
    settings = dataclasses.asdict(config)
    for key in ("geometry_file", "limits_file"):
        settings.pop(key)
    # As summary.json will hold it (numpy to lists, floats to 12 digits), so that
    # the hash can be recomputed from the file.
    hashed = json_ready({
        "report": settings,
        "geometry": dataclasses.asdict(geometry),
        "limits": dataclasses.asdict(limits),
        "stages": {name: _stage_configuration(s) for name, s in stage_summaries.items()
                   if s is not None},
    })
    files = {"geometry_file": str(Path(config.geometry_file).resolve()),
             "limits_file": str(Path(config.limits_file).resolve())}
    return hashed, files


#: Summary entries of a stage that are configuration, not results.
_CONFIG_KEYS = ("config", "configuration", "scenario", "patient", "patient_model",
                "anthropometry", "crank_speed_rad_s", "startup_s", "cycles", "steps",
                "duration_s", "time_step_s", "body_weight_support", "mu_static",
                "mu_dynamic", "samples", "summary_samples", "drake_check_samples",
                "closure", "gear_ratio", "efficiency")


def _stage_configuration(summary: dict) -> dict:
    """The configuration entries of a stage summary, without file paths (they
    differ between clones; the geometry's values are hashed instead)."""
    def without_paths(value):
        if isinstance(value, dict):
            return {k: without_paths(v) for k, v in value.items() if not k.endswith("_file")}
        return value

    return {k: without_paths(summary[k]) for k in _CONFIG_KEYS if k in summary}


def report_figures(kin, scenario_stages, hazards: dict) -> ReportFigures:
    """Every figure of the report, from the stages' results (StageResult): the
    kinematics, each stage that ran under its scenario kind, the hazard runs."""
    return ReportFigures(kin.figures, {s.kind: s.figures for s in scenario_stages
                                       if s.summary is not None},
                         {name: stage.figures for name, stage in hazards.items()})


def build_report(*, config, geometry, limits: Limits, kin, dyn, walk, warnings: list,
                 command: str, hazards: dict | None = None) -> tuple[dict, ReportData]:
    """The summary (for summary.json) and the page content, from the stages'
    results (:class:`exodrake.stages.report_stages.StageResult`)."""
    hazards = hazards or {}
    typed = report_figures(kin, (dyn, walk), hazards)
    figures = typed.flatten()
    checks = kinematics_checks(kin.summary)
    if dyn.summary is not None:
        checks += dynamics_checks(dyn.summary)
    if walk.summary is not None:
        checks += walk_checks(walk.summary)
    stage_status = {"fixed": dyn.status, "walk": walk.status}
    verdict = judge(figures, limits, stage_status)
    limit_checks = list(verdict.checks)

    hashed, files = resolved_configuration(
        config, geometry, limits, {"kinematics": kin.summary, "dynamics": dyn.summary,
                                   "walk": walk.summary})
    config_sha = config_hash(hashed)
    prov = report_provenance(config_sha, command)
    paper = paper_checks(typed, (walk.summary or {}).get("paper", {}).get("explanation", ""))

    summary = {
        "patient_id": config.patient_id,
        "patient_mass_kg": config.patient.patient_mass_kg,
        "figures": figures,
        "figure_where": typed.flatten_where(),
        "verdict": verdict.to_json(),
        # Passed: every limited figure judged and within its limit (PASS, PASS-THIN).
        "limits": {"file": files["limits_file"], "basis": limits.basis,
                   "passed": verdict.passed,
                   "checks": [limit_json(c) for c in limit_checks]},
        "checks": [validation_json(c) for c in checks],
        "paper": [paper_json(p) for p in paper],
        "stages": {"kinematics": "done", "dynamics": dyn.status, "walk": walk.status,
                   **({"hazards": "done"} if hazards else {})},
        "hazards": {name: stage.summary["hazard"] for name, stage in hazards.items()},
        "warnings": warnings,
        "config": hashed,
        "config_files": files,
        "config_sha256": config_sha,
        "provenance": prov,
    }

    page_sections = [
        sections.kinematics_section(typed.kinematics, kin.summary, kin.folder),
        sections.dynamics_section(dyn),
        sections.joint_load_section(typed, dyn, walk, limits, limit_checks),
        sections.walk_section(walk, typed),
    ]
    if hazards:
        page_sections.append(sections.hazard_section(hazards, limit_checks))
    p = config.patient
    title = (f"exodrake report: patient {config.patient_id}" if config.patient_id else
             f"exodrake report: {p.patient_mass_kg:g} kg patient")
    data = ReportData(
        title=title,
        subtitle=(f"patient mass {p.patient_mass_kg:g} kg, height {p.patient_height_m:g} m, "
                  f"anthropometry {p.anthropometry}; walking "
                  f"{'included' if config.walk else 'not run (--no-walk)'}"),
        verdict=sections.verdict_block(verdict, config, files, walk, hazards),
        governing_plots=sections.governing_pin_plots(verdict, walk),
        limit_checks=sections.limit_table(limit_checks) if limit_checks else None,
        limits_basis=f"{limits.basis} (file {files['limits_file']})",
        warnings=list(warnings),
        sections=page_sections, checks=checks, paper=paper, provenance=prov, files=[],
        appendix=sections.appendix(hashed, files, typed))
    return summary, data
