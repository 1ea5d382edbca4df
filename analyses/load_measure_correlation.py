"""Does the frame-fixed stance load case rank leg designs as a short walk does?

    python analyses/load_measure_correlation.py GEOMETRY.yaml ... --out FILE.json

For every geometry: the stance load case (:func:`exodrake.synthesis.leg.stance_load_case`,
360 samples: the largest pin force and crank torque, frame fixed, the weight
carried pushed up at M in stance; and with the floor's push,
:data:`exodrake.synthesis.polish.FRICTION_FRACTION` of it, forward and backward) and a short walk (``exodrake walk
--patient-mass 75 --steps 1 --no-animation``, one at a time, in a child
process: the walk's model has the rigid sole).  Then Spearman's rank
correlation of the two routes' largest pin force (the walk's raw peak and its
20 ms mean) and crank torque over the candidates that walked.  Writes the rows
and the correlations as JSON.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from exodrake.machine.geometry import load_geometry  # noqa: E402
from exodrake.provenance import file_sha256  # noqa: E402
from exodrake.synthesis.leg import stance_load_case  # noqa: E402
from exodrake.synthesis.polish import FRICTION_FRACTION  # noqa: E402


def walk_peaks(path: Path, steps: int) -> dict | None:
    """The short walk's largest pin force (raw, 20 ms mean) and crank torque, or
    None with the walk's last words if it did not complete."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "walk"
        run = subprocess.run([sys.executable, "-m", "exodrake.cli", "walk", "--patient-mass",
                              "75", "--steps", str(steps), "--no-animation", "--geometry",
                              str(path), "--out", str(out)], capture_output=True, text=True)
        if run.returncode != 0:
            return {"failure": run.stderr.strip().splitlines()[-1:]}
        s = json.loads((out / "summary.json").read_text())
    raw, mean = s["peak_force_N"], s["peak_force_20ms_mean_N"]
    return {"walk_peak_pin_N": max(raw.values()), "walk_peak_pin": max(raw, key=raw.get),
            "walk_peak_pin_20ms_N": max(mean.values()),
            "walk_peak_crank_torque_Nm": s["peak_crank_torque_Nm"],
            "walk_distance_m": s["distance_m"], "walk_max_loop_gap_m": s["max_loop_gap_m"]}


def main(argv=None) -> int:
    from scipy.stats import spearmanr

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("geometries", nargs="+", type=Path)
    ap.add_argument("--steps", type=int, default=1)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    rows = []
    for p in args.geometries:
        g = load_geometry(p)
        pin, joint, torque, weight = stance_load_case(g, 360)
        row = {"geometry": str(p), "sha256": file_sha256(p),
               "stance_load_pin_N": pin, "stance_load_pin": joint,
               "stance_load_crank_torque_Nm": torque}
        pin, joint, torque, weight = stance_load_case(g, 360, FRICTION_FRACTION)
        row.update(friction_load_pin_N=pin, friction_load_pin=joint,
                   friction_load_crank_torque_Nm=torque)
        print(f"walking {p} ...", file=sys.stderr, flush=True)
        row.update(walk_peaks(p, args.steps) or {})
        rows.append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)
    walked = [r for r in rows if "walk_peak_pin_N" in r]
    corr = {}
    for name, a, b in (("pin_raw", "stance_load_pin_N", "walk_peak_pin_N"),
                       ("pin_20ms", "stance_load_pin_N", "walk_peak_pin_20ms_N"),
                       ("crank_torque", "stance_load_crank_torque_Nm",
                        "walk_peak_crank_torque_Nm"),
                       ("friction_pin_raw", "friction_load_pin_N", "walk_peak_pin_N"),
                       ("friction_pin_20ms", "friction_load_pin_N", "walk_peak_pin_20ms_N"),
                       ("friction_crank_torque", "friction_load_crank_torque_Nm",
                        "walk_peak_crank_torque_Nm")):
        if len(walked) >= 3:
            rho, pval = spearmanr([r[a] for r in walked], [r[b] for r in walked])
            corr[name] = {"spearman_rho": float(rho), "p_value": float(pval), "n": len(walked)}
    args.out.write_text(json.dumps({"steps": args.steps, "rows": rows, "spearman": corr},
                                   indent=1, sort_keys=True) + "\n")
    print(json.dumps(corr, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
