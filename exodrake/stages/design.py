"""``exodrake design``: a leg geometry fitted to one patient
(:func:`exodrake.synthesis.patient_leg.synthesize`), its figures against the
targets, the synthesis's front and a page comparing it with the reference.

Writes into ``out_dir`` (atomically: a temporary folder renamed when every
file is written):

- ``geometry.yaml``: the design, its header the figures it achieves;
- ``targets.json``: every frame-fixed target, its value and met / missed, the
  patient's stride and what the figures were measured on;
- ``front.json``: every design the synthesis made (its continuation steps and
  load-weighted polishes), their figures and the targets each misses, and
  ``front/NN.yaml`` the geometry of row NN;
- ``comparison/index.md`` and its SVG figures: the design against the
  reference geometry, frame fixed and (``walk_steps`` > 0) walking.

With ``walk_steps`` > 0 (the command's default, 5) the fit and the reference
scaled to the patient (on a sprung ankle also with a softer spring) are
finalists, and their walks decide which is adopted:
the fit meets more frame-fixed targets, but the stance knee target binds
(a straight knee in stance gives too short a stance, and such designs fight or
slap on the floor), so what walks is adopted and the targets it misses are
named.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

from exodrake.machine.anthropometry import PATIENT_HEIGHT_RANGE_M
from exodrake.outputs import UsageError, atomic_output_dir, json_bytes

logger = logging.getLogger(__name__)

SEED_RANGE = (0, 2 ** 31 - 1)
WALK_STEPS_RANGE = (0, 5)
#: The acceptance's walk: 5 revolutions, the paper's 5 steps.
DEFAULT_WALK_STEPS = 5


def validate(patient_height_m, ankle, seed, walk_steps) -> None:
    """Raise :class:`UsageError` naming the option, the value and what is allowed."""
    from exodrake.synthesis.patient_leg import ANKLE_KINDS

    lo, hi = PATIENT_HEIGHT_RANGE_M
    if isinstance(patient_height_m, bool) or not isinstance(patient_height_m, (int, float)) \
            or not math.isfinite(patient_height_m) or not lo <= patient_height_m <= hi:
        raise UsageError(f"--patient-height = {patient_height_m!r}: allowed is a number in "
                         f"[{lo:g}, {hi:g}] m")
    if ankle not in ANKLE_KINDS:
        raise UsageError(f"--ankle = {ankle!r}: allowed is one of {', '.join(ANKLE_KINDS)}")
    for option, value, (a, b) in (("--seed", seed, SEED_RANGE),
                                  ("--walk-steps", walk_steps, WALK_STEPS_RANGE)):
        if isinstance(value, bool) or not isinstance(value, int) or not a <= value <= b:
            raise UsageError(f"{option} = {value!r}: allowed is a whole number in [{a}, {b}]")


def run(*, patient_height_m: float, out_dir: str | Path, ankle: str = "sprung", seed: int = 1,
        walk_steps: int = DEFAULT_WALK_STEPS, line_steps=None, load_weights=None,
        probes=None) -> dict:
    """The recipe; returns the targets summary (targets.json's content).
    ``walk_steps`` > 0: the finalists walk that many revolutions and the walk
    decides the adoption (:func:`exodrake.synthesis.patient_leg.adopt_by_walking`),
    the reference walks as many for the comparison page; 0: frame fixed only,
    the fit adopted by its figures.  ``line_steps``, ``load_weights`` and
    ``probes`` override the synthesis's schedule
    (:func:`exodrake.synthesis.patient_leg.synthesize`; a shorter one for quick
    runs)."""
    from exodrake.machine.geometry import geometry_to_yaml
    from exodrake.synthesis import patient_leg as pl
    from exodrake.synthesis.design_page import comparison_files, geometry_header

    validate(patient_height_m, ankle, seed, walk_steps)
    out_dir = Path(out_dir)
    # Stage 1: the synthesis, one line of progress per step.
    logger.info(f"design: synthesis for a {patient_height_m:g} m patient, {ankle} ankle, "
                f"seed {seed}")
    kwargs = {k: v for k, v in (("line_steps", line_steps), ("load_weights", load_weights),
                                ("probes", probes)) if v is not None}
    result = pl.synthesize(patient_height_m, ankle, seed, log=logger.info, **kwargs)
    if walk_steps > 0:
        logger.info(f"design: the finalists walk {walk_steps} revolutions each")
        result = pl.adopt_by_walking(result, walk_steps, log=logger.info)
    adopted = result.adopted
    summary = {
        "patient_height_m": result.stride.patient_height_m, "ankle": ankle, "seed": seed,
        "thigh_m": result.stride.thigh_m, "shank_m": result.stride.shank_m,
        "advance_per_half_rev_asked_m": result.stride.advance_per_half_rev_m,
        "swing_height_asked_m": result.stride.swing_height_m,
        "stride_scaling": "segments 0.245 H (thigh) and 0.246 H (shank), Winter 2009; "
                          "advance 150 mm x H / 1.75 m; swing height 50 mm for every patient",
        "adopted_step": adopted.step, "adopted_by": result.adopted_by,
        "missed": adopted.missed,
        "walk_steps": walk_steps, "walk_patient_mass_kg": pl.WALK_PATIENT_MASS_KG,
        "walks": {step: {"failure": w["failure"], "verdict": w["verdict"]}
                  for step, w in result.walks.items()},
        "targets": adopted.targets,
        "figures": {k: v for k, v in adopted.figures.items() if isinstance(v, (int, float, str))},
    }
    front = {"rows": [{"file": f"front/{i:02d}.yaml", **row}
                      for i, row in enumerate(pl.front_table(result))],
             "adopted_step": adopted.step, "adopted_by": result.adopted_by}
    # Stage 2: the comparison with the reference (frame fixed, and the walk if asked).
    with atomic_output_dir(out_dir) as tmp:
        (tmp / "geometry.yaml").write_text(
            geometry_to_yaml(adopted.geometry, geometry_header(result)), encoding="utf-8")
        (tmp / "targets.json").write_bytes(json_bytes(summary))
        (tmp / "front.json").write_bytes(json_bytes(front))
        (tmp / "front").mkdir()
        for i, c in enumerate(result.front):
            (tmp / "front" / f"{i:02d}.yaml").write_text(
                geometry_to_yaml(c.geometry, f"front row {i}: {c.step}"), encoding="utf-8")
        logger.info("design: comparison with the reference geometry"
                    + (f" and {walk_steps}-step walks" if walk_steps else ""))
        comparison_files(tmp / "geometry.yaml", result, tmp / "comparison", walk_steps)
    return summary
