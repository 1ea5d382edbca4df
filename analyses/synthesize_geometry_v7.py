"""Leg geometry v7: the crouched, level-stance v5 polished so that its two feet do
not fight in double support, then the front between slip and pin load.

    python analyses/synthesize_geometry_v7.py [--out DIR] [--write]

writes DIR/stage_*.yaml (default /tmp/exodrake-v7) and prints each stage's
frame-fixed figures and walking predictions
(:mod:`exodrake.synthesis.double_support`); with ``--write`` also
``analyses/geometries/v7_2026-12.yaml``, the adopted front row with its figures in
its header.  Deterministic (least squares from
fixed starts, fixed evaluation limits).

Why v5: it is the only earlier geometry whose walk is level and slip-free
(2.4 mm of slip, frame height range 2.7 mm at 75 kg), because its stance is a
long level stroke of M with the knee flexed 33-53 deg (a straight stance knee
cannot give one: :mod:`exodrake.synthesis.patient_leg`).  Its walk falls short
(1389 mm) and loads pin C to 3.5 kN.  The stages:

1. ``a``: v5 polished by :func:`exodrake.synthesis.polish.polish` with the 150 mm
   advance per half revolution asked, the stance knee capped at 45 deg, the box
   about the hip relaxed to 600 / 300 / 300 mm and the stance load case weighted
   in (weight 1): 1500 mm in 5 revolutions, pins 2.5 kN, but the feet fight.
2. ``b``: ``a`` with the stance knee capped at 40 deg and the foot points' speeds
   and heights asked equal where both are on the floor
   (:func:`~exodrake.synthesis.double_support.foot_point_fight_residuals`), the
   stance load case weighted 2.
3. ``c``: ``b`` with the lowest sole points' speeds asked equal where both
   soles carry (:func:`~exodrake.synthesis.double_support.sole_fight_residuals`):
   slip under 1 mm, but the feet, now stuck, fight harder (pins 3.2 kN).
4. The front: the geometry's numbers blended from ``b`` (t = 0) to ``c``
   (t = 1).  Walked at 75 kg, slip falls from 33 to 0.2 mm per leg over 3
   revolutions while the largest pin force rises from 1.9 to 3.2 kN: a sliding
   foot bounds the fight by friction, a stuck one by the linkage.
5. The row t = 0.6 with its transmission angles lifted over the report's 30 deg
   check (:func:`lift_transmission`; every row of the front sits at 29.7-29.9
   deg): slip 2.3 mm, largest pin force 2.04 kN, 1486 mm in 5 revolutions.

The results are in ``analyses/geometries/README.md`` (v7's row) and in the header
of ``analyses/geometries/v7_2026-12.yaml``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))

from exodrake.machine.gait import stance_indices  # noqa: E402
from exodrake.machine.geometry import (LegGeometry, geometry_to_yaml,  # noqa: E402
                                       load_geometry)
from exodrake.machine.kinematics import AssemblyError, crank_samples, solve_leg  # noqa: E402
from exodrake.synthesis import double_support as ds  # noqa: E402
from exodrake.synthesis import polish as po  # noqa: E402
from exodrake.synthesis.stride import Stride  # noqa: E402

V5_FILE = REPO_ROOT / "analyses" / "geometries" / "v5_2026-12.yaml"
#: The bearings the stance load case carried when v7 was made (the fit on v1,
#: 0.342 kg in all): pinned, so that the fit made on v7 afterwards, which the
#: model now carries, does not change what this script makes.
SYNTHESIS_BEARINGS_FILE = REPO_ROOT / "analyses" / "geometries" / "v7_synthesis_bearings.yaml"
ADVANCE_PER_HALF_REV_M = 0.150
BOX_ABOUT_HIP_M = (0.60, 0.30, 0.30)  # behind, ahead of, above [m]
FIGHT_TOLERANCE = 0.02  # speed difference asked, of the advance's mean speed [-]
FIGHT_WEIGHT = 3.0
FRONT_T = (0.0, 0.25, 0.4, 0.5, 0.6, 0.75, 1.0)
ADOPTED_T = 0.6
#: Weight of the stance load case in stages b and c (stage a: 1).
LOAD_WEIGHT_BC = 2.0
#: The adopted blend's transmission angles lifted to this floor [deg]: over the
#: report's 30 deg check with a margin (the front's rows sit at 29.7-30.8 deg).
TRANSMISSION_FLOOR_DEG = 30.5
LIFT_SCALE_M = 0.0005  # how far a variable may move for 1 deg of transmission [m, rad]


def stride_of(g: LegGeometry) -> Stride:
    """The 1.75 m patient's stride with the geometry's own thigh and shank."""
    kin = solve_leg(g, crank_samples(720))
    P = kin.p_AoP_W
    thigh = float(np.mean(np.linalg.norm(P["L"] - P["F"], axis=1)))
    shank = float(np.mean(np.linalg.norm(P["M"] - P["L"], axis=1)))
    return Stride(patient_height_m=1.75, thigh_m=thigh, shank_m=shank,
                  advance_per_half_rev_m=ADVANCE_PER_HALF_REV_M, swing_height_m=0.050)


def start_of(g: LegGeometry) -> np.ndarray:
    """The design vector of ``g``, its line starting where M's stance does."""
    phi = crank_samples(720)
    idx = stance_indices(solve_leg(g, phi).p_AoP_W["M"][:, 1])
    return po.vector_from_geometry(g, float(phi[idx[0]]))


def fight_term(stride: Stride, kind: str):
    """``extra`` residuals for :func:`exodrake.synthesis.polish.polish`."""
    speed = stride.advance_per_half_rev_m / math.pi

    def extra(x):
        try:
            kin = solve_leg(po.geometry_from_vector(x, stride), crank_samples(po.SAMPLES))
        except AssemblyError:
            return np.full(po.SAMPLES, 30.0)
        if kind == "foot point":
            r = ds.foot_point_fight_residuals(kin, speed, FIGHT_TOLERANCE, po.Z_TOL_M)
        else:
            r = ds.sole_fight_residuals(kin, speed, FIGHT_TOLERANCE)
        return FIGHT_WEIGHT * r
    return extra


def stage(g: LegGeometry, knee_cap_deg: float, fight: str | None, max_nfev: int,
          load_weight: float) -> LegGeometry:
    stride = stride_of(g)
    ask = po.Ask(line_deg=180.0, envelope_m=BOX_ABOUT_HIP_M, stance_knee_max_deg=knee_cap_deg,
                 mu_floor_deg=36.0)
    extra = fight_term(stride, fight) if fight else None
    x, _, _ = po.polish(start_of(g), stride, ask, load_weight=load_weight, max_nfev=max_nfev,
                        extra=extra)
    # Through the file format, as the stages were run and as the walk reads them.
    return _reloaded(po.geometry_from_vector(x, stride))


def _reloaded(g: LegGeometry) -> LegGeometry:
    import tempfile

    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
        f.write(geometry_to_yaml(g))
    try:
        return load_geometry(f.name)
    finally:
        Path(f.name).unlink()


def blend(b: LegGeometry, c: LegGeometry, t: float) -> LegGeometry:
    """Every pivot, length and point of ``b`` moved the fraction ``t`` toward
    ``c``'s (the same branches)."""
    if b.branches != c.branches:
        raise ValueError("blend needs geometries of the same branches")
    out = load_geometry(V5_FILE)  # a fresh object of the right shape
    out.branches = dataclasses.replace(b.branches)
    for section in ("pivots", "lengths", "points"):
        sb, sc, so = (getattr(g, section) for g in (b, c, out))
        for f in dataclasses.fields(sb):
            vb, vc = getattr(sb, f.name), getattr(sc, f.name)
            if isinstance(vb, float):
                setattr(so, f.name, (1 - t) * vb + t * vc)
            else:
                setattr(so, f.name, type(vb)(*[(1 - t) * getattr(vb, k.name) + t * getattr(vc, k.name)
                                               for k in dataclasses.fields(vb)]))
    out.profile = b.profile
    return out


def lift_transmission(g: LegGeometry, floor_deg: float = TRANSMISSION_FLOOR_DEG) -> LegGeometry:
    """The least change of ``g``'s design vector (each variable within
    :data:`LIFT_SCALE_M` of its value, in least squares) that puts every dyad's
    transmission angle at or above ``floor_deg`` at every one of 720 samples."""
    from scipy.optimize import least_squares

    stride = stride_of(g)
    x0 = start_of(g)
    phi = crank_samples(720)

    def residuals(x):
        try:
            kin = solve_leg(po.geometry_from_vector(x, stride), phi)
        except AssemblyError:
            return np.full(720 * 4 + x.size, 30.0)
        mu = np.concatenate([np.maximum(0.0, floor_deg - t)
                             for t in kin.transmission_angle_deg.values()])
        return np.concatenate([mu, (x - x0) / LIFT_SCALE_M])

    sol = least_squares(residuals, x0, x_scale="jac", max_nfev=100)
    return _reloaded(po.geometry_from_vector(sol.x, stride))


def report(name: str, g: LegGeometry) -> None:
    kin = solve_leg(g, crank_samples(720))
    p = ds.walking_predictors(kin)
    mu = min(float(t.min()) for t in kin.transmission_angle_deg.values())
    print(f"{name}: advance {p['advance_per_revolution_m'] * 1e3:.1f} mm/rev, frame height range "
          f"{p['frame_height_range_m'] * 1e3:.2f} mm, double support "
          f"{p['double_support_fraction']:.3f}, speed mismatch rms "
          f"{p['double_support_speed_mismatch_rms']:.4f}; knee "
          f"{kin.knee_angle_deg.min():.1f}-{kin.knee_angle_deg.max():.1f} deg, "
          f"transmission >= {mu:.1f} deg", flush=True)


def header(g: LegGeometry) -> str:
    """How v7 was made and the frame-fixed figures it achieves."""
    from exodrake.machine.gait import targets_text
    from exodrake.synthesis import patient_leg as pl
    from exodrake.synthesis.stride import patient_stride

    stride = patient_stride(1.75)
    f = pl.design_figures(g, stride, "rigid")
    judged = pl.judged(f, stride)
    p = ds.walking_predictors(solve_leg(g, crank_samples(720)))
    missed = [r["figure"] for r in judged if r["met"] is False]
    return "\n".join([
        "Leg geometry v7 of exodrake, synthesized by analyses/synthesize_geometry_v7.py",
        f"(v5 polished, its feet's double-support speeds matched; the front row t = {ADOPTED_T}).",
        "World frame W: origin at crank pivot A, x forward, z up; lengths in metres.",
        "Figures at 720 crank samples, 4 rad/s (the targets of exodrake.machine.gait; stance on "
        f"{f['ground_stance_point']}):",
        targets_text(judged),
        f"Walking predicted frame fixed (exodrake.synthesis.double_support): advance "
        f"{p['advance_per_revolution_m'] * 1e3:.1f} mm per revolution, frame height range "
        f"{p['frame_height_range_m'] * 1e3:.2f} mm,",
        f"  double support {p['double_support_fraction']:.3f} of the crank, feet's speed mismatch "
        f"there {p['double_support_speed_mismatch_rms']:.3f} RMS of the mean speed.",
        f"Stance load case (75 kg, the floor's push {f['stance_load_friction_fraction']:g} of the "
        f"vertical): largest pin force {f['stance_load_peak_pin_force_N']:.0f} N "
        f"({f['stance_load_peak_pin']}), crank torque "
        f"{f['stance_load_peak_crank_torque_Nm']:.2f} N m.",
        "Targets missed: " + (", ".join(missed) or "none") + "."])


def pin_synthesis_bearings() -> None:
    """The stance load case's masses with :data:`SYNTHESIS_BEARINGS_FILE`'s bearings."""
    from exodrake.machine import mass_properties
    from exodrake.machine.pin_bearings import load_fitted_bearings

    pinned = load_fitted_bearings(SYNTHESIS_BEARINGS_FILE)
    mass_properties.load_fitted_bearings = lambda *args, **kwargs: dict(pinned)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/exodrake-v7"))
    ap.add_argument("--write", action="store_true",
                    help="also write analyses/geometries/v7_2026-12.yaml")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    pin_synthesis_bearings()
    v5 = load_geometry(V5_FILE)
    report("v5", v5)
    a = stage(v5, 45.0, None, 120, 1.0)
    report("a", a)
    b = stage(a, 40.0, "foot point", 200, LOAD_WEIGHT_BC)
    report("b", b)
    c = stage(b, 40.0, "sole", 200, LOAD_WEIGHT_BC)
    report("c", c)
    for t in FRONT_T:
        g = blend(b, c, t)
        name = f"front_t{t:.2f}"
        report(name, g)
        (args.out / f"stage_{name}.yaml").write_text(geometry_to_yaml(g))
    for name, g in (("a", a), ("b", b), ("c", c)):
        (args.out / f"stage_{name}.yaml").write_text(geometry_to_yaml(g))
    adopted = lift_transmission(blend(b, c, ADOPTED_T))
    report("adopted (transmission lifted)", adopted)
    print(f"adopted: t = {ADOPTED_T} ({args.out}/stage_front_t{ADOPTED_T:.2f}.yaml)")
    if args.write:
        path = REPO_ROOT / "analyses" / "geometries" / "v7_2026-12.yaml"
        path.write_text(geometry_to_yaml(adopted, header(adopted)))
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
