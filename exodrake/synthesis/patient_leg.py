"""A leg geometry fitted to one patient, for a sole on an ankle (``sprung``, the
foot path that matters is M's) or fixed to the shank (``rigid``).

Method (deterministic: a seeded start, fixed sample counts and evaluation
limits, one process):

1. The start: v1 (:data:`START_GEOMETRY_FILE`, the paper comparison's leg,
   the first reference) scaled by the patient's height over the design
   patient's (a geometrically similar leg), its thigh and shank set to
   the patient's (:mod:`exodrake.synthesis.stride`), its joint points moved by
   a seeded random offset of :data:`START_JITTER_M` (times the scale).
2. A continuation of polishes (:mod:`exodrake.synthesis.polish`) on the
   figures the targets judge, the level line asked over longer and longer
   crank angles (:data:`LINE_STEPS`); each step is a row of the front.
3. What binds: from the best step (every target met, else the most met and the
   longest stance), polishes with one constraint relaxed (:data:`PROBES`).
4. The loads: from the best step, polishes with the stance load case's largest
   pin force and crank torque weighted in (:data:`LOAD_WEIGHTS`).  Every
   polish is a row of the front; the design adopted is the one of least
   largest pin force among the best step and those meeting every target it
   met with a stance at most 2 deg shorter.
5. The walk (:func:`adopt_by_walking`, ``exodrake design``'s default): that
   design and the reference scaled to the patient (:func:`similar_reference`;
   on a sprung ankle also with a softer spring) walk, and the one that walks
   (:func:`walk_verdict`) is adopted.  The fit's straight stance knee gives a
   short stance whose soles fight and slap: at 1.55, 1.75 and 1.90 m it does
   not walk (it diverges within 0.07 s of the start), so the scaled reference
   is adopted, with the targets it misses (its crouch).

What binds: the stance.  From v1 the polish keeps the knee straight
through the stance, so M swings on an arc of the leg's length about the hip and
leaves the 1.5 mm band after about 2 sqrt(2 R 1.5 mm) of travel (122 deg at the
1.75 m patient's speed); a level stroke of 185 deg under a knee of at most
20 deg needs the knee to flex into mid-stance and extend again
(:func:`exodrake.synthesis.stride.least_stance_knee_deg`), and the probes (the
transmission floor and the box about the hip relaxed, that knee asked) do not
give it at one speed.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

from exodrake.machine.gait import (frame_fixed_figures, gait_metrics, judge_targets,
                                   stance_indices, targets_for_advance)
from exodrake.machine.geometry import (REFERENCE_GEOMETRY_FILE, REPO_ROOT, Ankle,
                                       LegGeometry, load_geometry, validate_geometry)
from exodrake.machine.kinematics import AssemblyError, crank_samples, solve_leg
from exodrake.synthesis import polish as po
from exodrake.synthesis.stride import (DESIGN_PATIENT_HEIGHT_M, Stride, knee_maxima,
                                      patient_stride)

ANKLE_KINDS = ("sprung", "rigid")
#: Where every fit starts: v1, whose knee is near straight in stance (the
#: basin a leg with a normal stance knee needs), not the crouched reference.
START_GEOMETRY_FILE = REPO_ROOT / "analyses" / "geometries" / "v1_2026-12.yaml"
CRANK_SPEED_RAD_S = 4.0  # the paper's [rad/s]
FIGURE_SAMPLES = 720
START_JITTER_M = 0.002  # seeded offset of the start's joint points [m]
#: The continuation: (what is asked, least-squares evaluations, weight of the
#: loads).  First the ideal path's whole shape over a 180 deg line (from the
#: reference, far from the targets), then only the line, its clearance and the
#: figures, the line lengthened step by step, the loads weighted in so that a
#: longer line is not bought with a linkage near toggle (tens of kN).
LINE_STEPS = ((po.Ask(180.0, track_swing=True), 200, 0.0),) * 4 + (
    (po.Ask(150.0), 150, 0.3), (po.Ask(160.0), 150, 0.3), (po.Ask(170.0), 150, 0.3))
#: Probes of what binds, from the best step: its line with one constraint
#: relaxed (the transmission floor to 26 deg; the box about the hip to 600 mm
#: behind, 300 ahead and 300 above), or with the knee asked to flex into the
#: line's middle as a long level line needs (exodrake.synthesis.stride.
#: least_stance_knee_deg).  Rows of the front, adopted only if they still meet
#: every target the best step met.
PROBES = (("transmission floor 26 deg", dict(mu_floor_deg=26.0)),
          ("box about the hip relaxed", dict(envelope_m=(0.600, 0.300, 0.300))),
          ("the ideal path's knee asked on the line", dict(knee_tol_deg=1.0)))
PROBE_NFEV = 150
#: Weights of the load residuals (largest pin force / 1 kN, crank torque / 10 N m)
#: of the load-weighted polishes from the best step.
LOAD_WEIGHTS = (1.0,)
LOAD_NFEV = 60
STEP_LOAD_WEIGHT = 0.3  # the probes' [-]
#: The margin from opening asked of every dyad when a polish's dyad opened
#: between its samples [m]: wider than a sample's travel (3 deg of a 20 mm crank).
DYAD_MARGIN_M = 0.002
#: The finalist beside the fit: the reference geometry, geometrically scaled to
#: the patient (:func:`similar_reference`).  It walks the paper's stride at
#: 1.75 m, and a similar linkage's frame-fixed foot path scales with it, so its
#: walk's advance does too.
SIMILAR_GEOMETRY_FILE = REFERENCE_GEOMETRY_FILE
#: The finalists' walks: the patient's height at 75 kg, the walk's defaults.
WALK_PATIENT_MASS_KG = 75.0
#: What "walks" means for a fitted device: the default geometry's acceptance
#: figures, the distance against the patient's scaled stride (2 x the advance
#: asked per revolution) [-, m, m].
WALK_DISTANCE_TOLERANCE = 0.03
WALK_SLIP_LIMIT_M = 0.005
WALK_FRAME_HEIGHT_RANGE_LIMIT_M = 0.003
#: A sprung finalist's softer ankle spring [N m/rad]: the scaled reference on
#: a sprung ankle slips less the softer its spring (v7 at 75 kg, 5 steps:
#: 10.7 / 6.0 / 2.9 mm at 80 / 20 / 5 N m/rad, the swing sole's least height
#: at M's top 25.7 / 25.3 / 28.5 mm), so it walks beside the default spring.
SOFT_ANKLE_STIFFNESS_NM_RAD = 5.0
#: The ankle's stops the figures judge when the geometry has no sprung ankle
#: (a rigid geometry measured as if sprung) [rad]: the sprung ankle's defaults.
DEFAULT_ANKLE_STOPS_RAD = (Ankle().lower_stop_rad, Ankle().upper_stop_rad)


def scaled_reference(stride: Stride) -> LegGeometry:
    """v1 (:data:`START_GEOMETRY_FILE`) with every length and point times the
    stride's scale."""
    return scaled(load_geometry(START_GEOMETRY_FILE), stride.scale)


def scaled(g: LegGeometry, k: float) -> LegGeometry:
    """``g`` with every pivot, length and joint point times ``k`` (a geometrically
    similar linkage: its frame-fixed foot path is ``g``'s times ``k``, at the same
    crank angles); the profile, masses' scales, leg spacing and ankle unchanged."""
    g = copy.deepcopy(g)
    for p in (g.pivots.E, g.pivots.F):
        p.x_m, p.z_m = p.x_m * k, p.z_m * k
    for f in dataclasses.fields(g.lengths):
        setattr(g.lengths, f.name, getattr(g.lengths, f.name) * k)
    for f in dataclasses.fields(g.points):
        lp = getattr(g.points, f.name)
        lp.u_m, lp.v_m = lp.u_m * k, lp.v_m * k
    return g


def start_vector(stride: Stride, seed: int) -> np.ndarray:
    """Step 1 of the module docstring: the design vector to polish from."""
    g = scaled_reference(stride)
    kin = solve_leg(g, crank_samples(FIGURE_SAMPLES))
    idx = stance_indices(kin.p_AoP_W["M"][:, 1])
    x0 = po.vector_from_geometry(g, float(crank_samples(FIGURE_SAMPLES)[idx[0]]))
    rng = np.random.default_rng(seed)
    # An offset that opens a dyad somewhere in the revolution is drawn again.
    for _ in range(100):
        x = x0.copy()
        x[1:19] += START_JITTER_M * stride.scale * rng.standard_normal(18)
        try:
            solve_leg(po.geometry_from_vector(x, stride), crank_samples(FIGURE_SAMPLES))
            return x
        except AssemblyError:
            continue
    return x0


def design_figures(g: LegGeometry, stride: Stride, ankle: str,
                   variables_at_bound: list[str] | None = None) -> dict:
    """Every figure the targets judge (:func:`exodrake.machine.gait.frame_fixed_figures`
    for the ankle kind, at 720 samples and the paper's crank speed), the stance
    load case (:func:`exodrake.synthesis.leg.stance_load_case`) and, for a
    synthesis, how many design variables sit at a bound."""
    from exodrake.machine.mass_properties import SOLE_LENGTH_M, SOLE_THICKNESS_M, sole_pose
    from exodrake.synthesis.leg import stance_load_case

    kin = solve_leg(g, crank_samples(FIGURE_SAMPLES), CRANK_SPEED_RAD_S)
    m = gait_metrics(kin)
    _, level = sole_pose(g)
    stops = (g.ankle.lower_stop_rad, g.ankle.upper_stop_rad) if g.ankle.kind == "sprung" \
        else DEFAULT_ANKLE_STOPS_RAD
    f = {**dataclasses.asdict(m),
         **frame_fixed_figures(kin, CRANK_SPEED_RAD_S, SOLE_LENGTH_M, SOLE_THICKNESS_M, level,
                               ankle, stops)}
    f["knee_maxima_per_revolution"] = float(knee_maxima(kin.knee_angle_deg))
    P = kin.p_AoP_W
    f["thigh_m"] = float(np.mean(np.linalg.norm(P["L"] - P["F"], axis=1)))
    f["shank_m"] = float(np.mean(np.linalg.norm(P["M"] - P["L"], axis=1)))
    pin, joint, torque, weight = stance_load_case(g, 360)
    f.update(stance_load_vertical_peak_pin_force_N=pin, stance_load_vertical_peak_pin=joint,
             stance_load_vertical_peak_crank_torque_Nm=torque, stance_load_weight_N=weight)
    pin, joint, torque, _ = stance_load_case(g, 360, po.FRICTION_FRACTION)
    f.update(stance_load_peak_pin_force_N=pin, stance_load_peak_pin=joint,
             stance_load_peak_crank_torque_Nm=torque,
             stance_load_friction_fraction=po.FRICTION_FRACTION)
    if variables_at_bound is not None:
        f["design_variables_at_bound"] = float(len(variables_at_bound))
        f["design_variables_at_bound_names"] = ", ".join(variables_at_bound) or "none"
    return f


def judged(figures: dict, stride: Stride) -> list[dict]:
    """The targets (the patient's advance) judged on ``figures``."""
    return judge_targets(figures, targets_for_advance(stride.advance_per_half_rev_m))


def _missed(rows: list[dict]) -> list[str]:
    return [r["figure"] for r in rows if r["met"] is False]


@dataclasses.dataclass
class Candidate:
    """One design of the synthesis: a row of the front."""

    step: str  # what made it
    x: np.ndarray  # design vector (polish.VARIABLE_NAMES)
    geometry: LegGeometry
    figures: dict
    targets: list[dict]

    @property
    def missed(self) -> list[str]:
        return _missed(self.targets)

    def row(self) -> dict:
        f = self.figures
        return {"step": self.step, "missed": self.missed,
                **{k: f.get(k) for k in FRONT_FIGURES}}


#: The figures a front row shows.
FRONT_FIGURES = ("ground_stance_angle_deg", "stance_advance_per_half_rev_m",
                 "ground_stance_speed_variation", "step_height_m", "stance_knee_max_deg",
                 "hip_range_deg", "knee_range_deg", "min_transmission_angle_deg",
                 "envelope_behind_hip_m", "envelope_ahead_of_hip_m", "envelope_above_hip_m",
                 "stance_load_peak_pin_force_N", "stance_load_peak_pin",
                 "stance_load_peak_crank_torque_Nm", "knee_maxima_per_revolution",
                 "design_variables_at_bound")


def _candidate(step, x, lo, hi, stride, ankle) -> Candidate:
    g = po.geometry_from_vector(x, stride)
    g.ankle = Ankle(kind=ankle)  # a sprung ankle's spring and stops: the defaults
    g = validate_geometry(g)
    f = design_figures(g, stride, ankle, po.at_bounds(x, lo, hi))
    return Candidate(step, x.copy(), g, f, judged(f, stride))


def _rank(c: Candidate):
    """Fewest targets missed, then the longest stance, then the least pin force."""
    return (len(c.missed), -c.figures["ground_stance_angle_deg"],
            c.figures["stance_load_peak_pin_force_N"])


@dataclasses.dataclass
class SynthesisResult:
    stride: Stride
    ankle: str
    seed: int
    adopted: Candidate
    front: list[Candidate]
    #: The finalists' walks (:func:`adopt_by_walking`), by step; empty when the
    #: adoption was frame fixed only.
    walks: dict = dataclasses.field(default_factory=dict)
    #: What decided the adoption, and the finalists' walk length [revolutions].
    adopted_by: str = "the frame-fixed figures (no walk)"
    walk_steps: int = 0


def similar_reference(stride: Stride, ankle: str,
                      stiffness_Nm_rad: float | None = None) -> Candidate:
    """The reference geometry (:data:`SIMILAR_GEOMETRY_FILE`) scaled by the
    patient's height over the design patient's, on the asked ankle (its default
    spring and stops, as every fitted row, or a sprung ankle's spring of
    ``stiffness_Nm_rad``), judged like a row of the fit."""
    g = scaled(load_geometry(SIMILAR_GEOMETRY_FILE), stride.scale)
    g.ankle = Ankle(kind=ankle)
    name = f"the reference scaled by H / {DESIGN_PATIENT_HEIGHT_M:g} m"
    if stiffness_Nm_rad is not None:
        g.ankle.stiffness_Nm_rad = float(stiffness_Nm_rad)
        name += f", ankle spring {stiffness_Nm_rad:g} N m/rad"
    g = validate_geometry(g)
    samples = crank_samples(FIGURE_SAMPLES)
    idx = stance_indices(solve_leg(g, samples).p_AoP_W["M"][:, 1])
    x = po.vector_from_geometry(g, float(samples[idx[0]]))
    f = design_figures(g, stride, ankle, [])  # not polished: no variable at a bound
    return Candidate(name, x, g, f, judged(f, stride))


def walk_verdict(summary: dict | None, stride: Stride, steps: int) -> list[dict]:
    """The walk judged as a fitted device's (the module's ``WALK_*`` limits):
    rows of (figure, value, target, met); a walk that diverged meets none."""
    asked_m = 2 * steps * stride.advance_per_half_rev_m
    rows = [("distance_m", f"{asked_m * 1e3:.0f} mm +- {WALK_DISTANCE_TOLERANCE:.0%}",
             lambda s: s["distance_m"],
             lambda v: abs(v - asked_m) <= WALK_DISTANCE_TOLERANCE * asked_m),
            ("slip_distance_m", f"<= {WALK_SLIP_LIMIT_M * 1e3:g} mm each leg",
             lambda s: max(s["slip_distance_m"].values()), lambda v: v <= WALK_SLIP_LIMIT_M),
            ("frame_height_range_after_first_step_m",
             f"<= {WALK_FRAME_HEIGHT_RANGE_LIMIT_M * 1e3:g} mm",
             lambda s: s["frame_height_range_after_first_step_m"],
             lambda v: v <= WALK_FRAME_HEIGHT_RANGE_LIMIT_M)]
    out = []
    for figure, target, value, ok in rows:
        v = float(value(summary)) if summary is not None else None
        out.append({"figure": figure, "value": v, "target": target,
                    "met": bool(v is not None and np.isfinite(v) and ok(v))})
    return out


def verdict_value_text(row: dict) -> str:
    """A :func:`walk_verdict` row's value in mm, or n/a (the walk diverged)."""
    return "n/a" if row["value"] is None else f"{row['value'] * 1e3:.1f} mm"


def verdict_text(row: dict) -> str:
    """A :func:`walk_verdict` row as its figure, value and met / missed."""
    return f"{row['figure']} {verdict_value_text(row)} ({'met' if row['met'] else 'missed'})"


def adopt_by_walking(result: SynthesisResult, steps: int, log=lambda s: None
                     ) -> SynthesisResult:
    """Walk the finalists (the frame-fixed choice and :func:`similar_reference`,
    on a sprung ankle also with :data:`SOFT_ANKLE_STIFFNESS_NM_RAD`)
    ``steps`` revolutions each (:data:`WALK_PATIENT_MASS_KG` at the patient's
    height, the walk's defaults) and adopt the one that misses the fewest of
    :func:`walk_verdict`'s figures, then the fewest frame-fixed targets, then
    the least stance-load pin force, then the least slip.  The walk ranks
    first because the frame-fixed figures do not predict it: a fit that meets
    them can fight or slap on the floor."""
    from exodrake.machine.anthropometry import PatientConfig
    from exodrake.synthesis.comparison import walk

    patient = PatientConfig(WALK_PATIENT_MASS_KG, result.stride.patient_height_m)
    similar = [similar_reference(result.stride, result.ankle)]
    if result.ankle == "sprung":
        similar.append(similar_reference(result.stride, result.ankle,
                                         SOFT_ANKLE_STIFFNESS_NM_RAD))
    finalists = [result.adopted, *similar]
    for c in similar:
        log(_progress("finalist " + c.step, c))
    walks = {}
    for i, c in enumerate(finalists):
        log(f"walk {i + 1} of {len(finalists)}: {c.step}, {steps} revolutions")
        w = walk(c.geometry, steps, patient)
        verdict = walk_verdict(w["summary"], result.stride, steps)
        walks[c.step] = {**w, "verdict": verdict}
        log(f"walk {i + 1} of {len(finalists)}: "
            + (f"did not walk ({w['failure']})" if w["failure"]
               else ", ".join(verdict_text(r) for r in verdict)))

    def rank(c):
        verdict = walks[c.step]["verdict"]
        missed_walk = sum(not r["met"] for r in verdict)
        slip = next(r["value"] for r in verdict if r["figure"] == "slip_distance_m")
        return (missed_walk, len(c.missed), c.figures["stance_load_peak_pin_force_N"],
                math.inf if slip is None else slip)

    adopted = min(finalists, key=rank)
    return dataclasses.replace(result, adopted=adopted, front=result.front + similar,
                               walks=walks, walk_steps=steps,
                               adopted_by=f"the finalists' {steps}-revolution walks")


def synthesize(patient_height_m: float, ankle: str = "sprung", seed: int = 1,
               line_steps=LINE_STEPS, load_weights=LOAD_WEIGHTS, probes=PROBES,
               log=lambda s: None
               ) -> SynthesisResult:
    """The method of the module docstring; ``log`` gets one line per step."""
    if ankle not in ANKLE_KINDS:
        raise ValueError(f"ankle = {ankle!r}: allowed are {', '.join(ANKLE_KINDS)}")
    stride = patient_stride(patient_height_m)
    x = start_vector(stride, seed)
    front = []
    asks = {}
    for i, (ask, nfev, load_weight) in enumerate(line_steps):
        previous = x
        x, lo, hi = po.polish(x, stride, ask, load_weight=load_weight, max_nfev=nfev)
        name = f"{i + 1}: line {ask.line_deg:g} deg" + (", swing tracked" if ask.track_swing
                                                          else "")
        try:
            c = _candidate(name, x, lo, hi, stride, ankle)
        except AssemblyError as e:
            # The polish's samples closed but a dyad opens between them: the step
            # again from where it started, every dyad kept a margin from opening.
            log(f"step {i + 1} of {len(line_steps)}: a dyad opens between the samples "
                f"({e}); again with a margin")
            ask = dataclasses.replace(ask, dyad_margin_m=DYAD_MARGIN_M * stride.scale)
            x, lo, hi = po.polish(previous, stride, ask, load_weight=load_weight,
                                  max_nfev=nfev)
            name += ", dyad margin"
            try:
                c = _candidate(name, x, lo, hi, stride, ankle)
            except AssemblyError as e:
                log(f"step {i + 1} of {len(line_steps)}: dropped ({e})")
                x = previous
                continue
        front.append(c)
        asks[name] = ask
        log(_progress(f"step {i + 1} of {len(line_steps)} (line {ask.line_deg:g} deg)", c))
    best = min(front, key=_rank)
    kept = set(best.missed)
    later = []
    polishes = [(f"probe from {best.step}: {what}", f"probe: {what}",
                 dataclasses.replace(asks[best.step], **change), STEP_LOAD_WEIGHT, PROBE_NFEV)
                for what, change in probes]
    polishes += [(f"loads x {w:g} from {best.step}", f"loads weighted {w:g}", asks[best.step],
                  w, LOAD_NFEV) for w in load_weights]
    for label, short, ask, weight, nfev in polishes:
        x, lo, hi = po.polish(best.x, stride, ask, load_weight=weight, max_nfev=nfev)
        try:
            c = _candidate(label, x, lo, hi, stride, ankle)
        except AssemblyError as e:
            log(f"{short}: dropped ({e})")
            continue
        front.append(c)
        later.append(c)
        log(_progress(short, c))
    pool = [best] + [c for c in later if set(c.missed) <= kept
                     and c.figures["ground_stance_angle_deg"]
                     >= best.figures["ground_stance_angle_deg"] - 2.0]
    adopted = min(pool, key=lambda c: c.figures["stance_load_peak_pin_force_N"])
    return SynthesisResult(stride, ankle, seed, adopted, front)


def _progress(what: str, c: Candidate) -> str:
    f = c.figures
    return (f"{what}: stance {f['ground_stance_angle_deg']:.1f} deg, advance "
            f"{f['stance_advance_per_half_rev_m'] * 1e3:.1f} mm, speed variation "
            f"{f['ground_stance_speed_variation']:.3f}, largest pin "
            f"{f['stance_load_peak_pin_force_N']:.0f} N; missed: "
            f"{', '.join(c.missed) or 'none'}")


def front_table(result: SynthesisResult) -> list[dict]:
    """The front's rows, JSON-ready."""
    return [c.row() for c in result.front]



