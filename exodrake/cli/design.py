"""``exodrake design``'s command line: its options handed to
:func:`exodrake.stages.design.run`."""

from __future__ import annotations

from pathlib import Path

from exodrake.cli.arguments import positive_float, ranged_int
from exodrake.machine.anthropometry import PATIENT_HEIGHT_RANGE_M
from exodrake.stages.design import DEFAULT_WALK_STEPS, SEED_RANGE, WALK_STEPS_RANGE


def add_arguments(parser) -> None:
    parser.add_argument(
        "--patient-height", required=True, metavar="M",
        type=positive_float("--patient-height", *PATIENT_HEIGHT_RANGE_M, unit="m"),
        help=f"patient standing height [m], {PATIENT_HEIGHT_RANGE_M[0]:g}-"
             f"{PATIENT_HEIGHT_RANGE_M[1]:g}: the thigh (0.245 H) and shank (0.246 H, "
             "Winter 2009) and the stride (150 mm x H / 1.75 m per half revolution) follow")
    parser.add_argument(
        "--ankle", choices=("sprung", "rigid"), default="sprung",
        help="the sole on an ankle joint at M (sprung, default: the stance is M's) or "
             "fixed to the shank (rigid: the stance is the sole's lowest point)")
    parser.add_argument(
        "--seed", type=ranged_int("--seed", *SEED_RANGE), default=1, metavar="N",
        help="seed of the synthesis's start (default 1); the same seed gives the same bytes")
    parser.add_argument(
        "--walk-steps", type=ranged_int("--walk-steps", *WALK_STEPS_RANGE),
        default=DEFAULT_WALK_STEPS, metavar="N",
        help=f"crank revolutions the finalists (the fit and the reference scaled to the "
             f"patient, on a sprung ankle also with a softer spring) and the reference walk, "
             f"{WALK_STEPS_RANGE[0]}-{WALK_STEPS_RANGE[1]} "
             f"(default {DEFAULT_WALK_STEPS}): the walk decides which finalist is adopted "
             "(about 10 s a revolution each, idle); 0: frame fixed only, the fit adopted by its "
             "figures")
    parser.add_argument(
        "--out", required=True, type=Path, metavar="DIR",
        help="folder to write (geometry.yaml, targets.json, front.json, comparison/); "
             "replaced only once everything is written")


def run_from_args(args) -> int:
    from exodrake.stages.design import run
    from exodrake.synthesis.patient_leg import verdict_text

    summary = run(patient_height_m=args.patient_height, ankle=args.ankle, seed=args.seed,
                  walk_steps=args.walk_steps, out_dir=args.out)
    judged = [t for t in summary["targets"] if t["met"] is not None]
    missed = [t["label"] for t in judged if not t["met"]]
    print(f"exodrake design: {summary['patient_height_m']:g} m patient, {summary['ankle']} "
          f"ankle: targets met {len(judged) - len(missed)} of {len(judged)}"
          + (f" (missed: {', '.join(missed)})" if missed else "")
          + f"; adopted: {summary['adopted_step']}, by {summary['adopted_by']}"
          + "".join(f"; walked: {', '.join(verdict_text(r) for r in w['verdict'])}"
                    for step, w in summary["walks"].items() if step == summary["adopted_step"])
          + f"; wrote {Path(args.out).resolve()}")
    return 0
