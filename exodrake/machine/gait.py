"""Gait figures of the foot path with the frame fixed (the paper's section 3).

Pure functions of a :class:`~exodrake.machine.kinematics.LegKinematics` sampled evenly
over one crank revolution.  One definition, used by the synthesis, the
``kinematics`` command and the reports, so all of them measure the same thing.

Definitions
-----------
step height [m]
    vertical extent of the foot point M's closed path (the paper's "pitch height").
step length [m]
    horizontal extent of that path (the paper's "pitch length").
stance window
    the contiguous part of the cycle, covering ``STANCE_WINDOW_FRACTION`` of it,
    over which the foot's vertical spread is smallest; its spread is the
    *stance flatness* [m].
stance fraction
    the largest contiguous fraction of the cycle over which the foot's vertical
    spread stays within ``FLAT_TOLERANCE_M`` (the design asks for >= 0.40).
ground stroke [m]
    net backward travel of the foot (x at the start minus x at the end) over the
    longest contiguous run within ``FLAT_TOLERANCE_M`` of the path's lowest point:
    what a planted foot can push the machine forward per stance.  Walking covers
    at most two ground strokes per crank revolution; a foot that drifts forward
    near the floor before lifting shortens it even when the step length (the
    path's x extent) is right.
path reversal [m]
    total variation of the foot's x over the cycle minus twice the step length:
    zero for a clean ovoid (x moves back once and forward once), positive by twice
    the length of every back-and-forth hook.  A hook on the lower stroke drags the
    loaded foot forward on the floor.

Stance figures (:func:`stance_figures`)
-------------------------------------------------
stance
    the longest contiguous (cyclic) run of crank samples over which the foot
    point M stays within ``STANCE_BAND_M`` (1.5 mm) of its lowest height.
stance angle [deg]
    that run's share of the revolution times 360 deg (``k`` samples of ``N``
    give ``360 k / N``; resolution 360 / N).  The duty factor is it / 360.
    Two legs half a revolution apart have a foot on the ground all the time
    only if it exceeds 180 deg.
stance length [m]
    the foot's net backward (-x) travel over the stance, x at its first sample
    minus x at its last: what the planted foot can push the frame forward.
stance speed variation [-]
    (max - min) / mean of the foot's backward speed -v_x over the stance.  0 for
    a stroke at one speed; two feet on the ground together slide against each
    other unless their speeds agree.  NaN if the mean is not positive.
stance pitch range [deg]
    max - min over the stance of the shank's absolute angle phi9 (the sole is
    fixed to the shank, so this is the sole's rotation).

Design targets (:func:`frame_fixed_figures`, :data:`FRAME_FIXED_TARGETS`)
-------------------------------------------------------------------------
Frame fixed, of one leg over one revolution at the crank speed omega; every
target is judged met or missed by :func:`judge_targets` in one table.

ground point
    the point that carries the machine on the floor.  With the paper's rigid sole
    (fixed to the shank) it is the sole plate's lowest point: the lower of its
    heel and toe bottom edges (:func:`sole_edges`; the plate 0.26 m long, its top
    face at M, level where the model sets it level), as the stance figures of
    ``ground_stance_*`` measure it.  The stance figures above (``stance_*``) are
    measured on M, as before; for a sole on an ankle the ground point is M.
ground stance angle [deg], ground stance speed variation [-]
    the stance and its speed variation as above, on the ground point; the
    velocity is that of the material point on the floor (v_M + omega9 x r).
ground stance length [m]
    the backward travel of the material point on the floor, summed interval by
    interval over the stance (a sole rocking from heel to toe adds each edge's
    travel, not the jump between them): the frame's advance while the foot,
    planted and not slipping, carries it.
stance advance per half revolution [m] (``stance_advance_per_half_rev_m``)
    ground stance length x 180 deg / the crank angle it is measured over: what one
    foot carries the frame per half revolution, so two legs half a revolution apart
    walk twice it per revolution (target: the paper's 150 mm, +- 3 %).  The
    independent route ``stance_advance_speed_route_m`` is the mean backward speed
    of the point on the floor over the stance's samples x pi / omega;
    ``stance_advance_route_residual_m`` is the first minus the second (first order
    in the sampling: about 0.1 mm at 720 samples on the reference geometry).
stance knee max [deg] (``stance_knee_max_deg``)
    the largest knee flexion in the stance window (target <= 20 deg: normal gait's
    loading-response flexion is about 15-20 deg).
envelope behind / ahead of / above the hip [m] (``envelope_*_hip_m``)
    the largest x_F - x_P, x_P - x_F and z_P - z_F over every joint point P = A..M
    (the links' ends) and every sample, with the point that sets each
    (``envelope_*_point``); targets 300, 200 and 250 mm (a body is about 250 mm
    deep at the hip).  The links' profile adds half its width (12.5 mm) to these.
ovoid length [m] (``ovoid_length_m``)
    the x extent of M's path, beside the paper's 150 mm; not judged.
    ``ovoid_length_note`` says why it is not the advance: a stance longer than
    half a revolution at one speed needs an ovoid longer than the advance
    (150 x 185 / 180 = 154 mm at 185 deg).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from exodrake.machine.geometry import LegGeometry
from exodrake.machine.kinematics import LegKinematics
from exodrake.machine.linkage_figures import (LINK_PIN_PAIRS, MIN_PIN_SPACING_M,  # noqa: F401
                                              ankle_stance, pin_spacing)

STANCE_WINDOW_FRACTION = 0.45  # of the cycle [-]
FLAT_TOLERANCE_M = 0.005  # vertical deviation allowed in the flat stroke [m]
STANCE_BAND_M = 0.0015  # height above the lowest point that still counts as stance [m]


@dataclasses.dataclass
class GaitMetrics:
    step_height_m: float  # vertical extent of the foot path [m]
    step_length_m: float  # horizontal extent of the foot path [m]
    stance_flatness_m: float  # vertical spread over the stance window [m]
    stance_fraction: float  # largest fraction of the cycle flat within 5 mm [-]
    stance_dx_m: float  # signed foot x travel over the stance window, crank order [m]
    stance_start_index: int  # first sample of the stance window [-]
    stance_window_samples: int  # samples in the stance window [-]
    min_transmission_angle_deg: float  # over all dyads and samples [deg]
    min_transmission_dyad: str  # which dyad has it
    hip_range_deg: float  # [deg]
    hip_mean_deg: float  # [deg]
    knee_range_deg: float  # [deg]
    knee_min_deg: float  # negative is hyperextension [deg]
    stance_knee_max_deg: float  # largest knee flexion inside the stance window [deg]
    knee_swing_peak_deg: float  # largest knee flexion over the cycle [deg]
    path_reversal_m: float  # total variation of x minus 2 x step length [m]
    ground_stroke_m: float  # net backward travel over the longest low run [m]
    stance_angle_deg: float  # crank angle with the foot within 1.5 mm of its lowest [deg]
    stance_length_m: float  # net backward foot travel over that stance [m]
    stance_speed_variation: float  # (max - min) / mean backward foot speed in stance [-]
    stance_pitch_range_deg: float  # shank (sole) rotation over that stance [deg]


class _SlidingSpread:
    """max - min of zz over a window [i, j] that only moves forward, by two
    monotonic deques of indices (amortized O(1) a step)."""

    def __init__(self, zz: np.ndarray):
        from collections import deque

        self.zz, self.hi, self.lo = zz, deque(), deque()

    def push(self, j: int) -> None:
        zz, v = self.zz, self.zz[j]
        while self.hi and zz[self.hi[-1]] <= v:
            self.hi.pop()
        while self.lo and zz[self.lo[-1]] >= v:
            self.lo.pop()
        self.hi.append(j)
        self.lo.append(j)

    def start_at(self, i: int) -> None:
        """The window's start moved on by one, to i."""
        if self.hi[0] < i:
            self.hi.popleft()
        if self.lo[0] < i:
            self.lo.popleft()

    def spread(self) -> float:
        return self.zz[self.hi[0]] - self.zz[self.lo[0]]


def _window_spreads(z: np.ndarray, k: int) -> np.ndarray:
    """spread[i] = max - min of z over the k samples starting at i (cyclic), O(N)."""
    n = z.size
    window = _SlidingSpread(np.concatenate([z, z[: k - 1]]))
    out = np.empty(n)
    for j in range(n + k - 1):
        window.push(j)
        i = j - k + 1
        if i >= 0:
            window.start_at(i)
            out[i] = window.spread()
    return out


def _longest_flat_run(z: np.ndarray, tol: float) -> int:
    """Most consecutive samples (cyclic, at most N) whose spread stays <= tol, O(N)."""
    n = z.size
    window = _SlidingSpread(np.concatenate([z, z]))
    best, i = 0, 0
    for j in range(2 * n):
        window.push(j)
        while window.spread() > tol or j - i + 1 > n:
            i += 1
            window.start_at(i)
        best = max(best, j - i + 1)
    return best


def _longest_run_below(z: np.ndarray, level: float) -> tuple[int, int]:
    """(start, length) of the longest cyclic run of samples with z <= level."""
    n = z.size
    low = np.concatenate([z, z]) <= level
    best, best_start, run = 0, 0, 0
    for j, is_low in enumerate(low):
        run = run + 1 if is_low else 0
        if min(run, n) > best:
            best, best_start = min(run, n), j - min(run, n) + 1
    return best_start % n, best


def gait_metrics(kin: LegKinematics) -> GaitMetrics:
    """Gait figures of one leg's foot path; ``kin`` must cover one revolution evenly."""
    M = kin.p_AoP_W["M"]
    x, z = M[:, 0], M[:, 1]
    n = z.size
    k = int(np.ceil(STANCE_WINDOW_FRACTION * n))
    spread = _window_spreads(z, k)
    start = int(np.argmin(spread))
    window = (start + np.arange(k)) % n
    hip, knee = kin.hip_angle_deg, kin.knee_angle_deg
    mins = {name: float(np.min(mu)) for name, mu in kin.transmission_angle_deg.items()}
    worst = min(mins, key=mins.get)
    return GaitMetrics(
        step_height_m=float(z.max() - z.min()),
        step_length_m=float(x.max() - x.min()),
        stance_flatness_m=float(spread[start]),
        stance_fraction=float(_longest_flat_run(z, FLAT_TOLERANCE_M) / n),
        stance_dx_m=float(x[window[-1]] - x[window[0]]),
        stance_start_index=start,
        stance_window_samples=k,
        min_transmission_angle_deg=mins[worst],
        min_transmission_dyad=worst,
        hip_range_deg=float(hip.max() - hip.min()),
        hip_mean_deg=float(hip.mean()),
        knee_range_deg=float(knee.max() - knee.min()),
        knee_min_deg=float(knee.min()),
        stance_knee_max_deg=float(knee[window].max()),
        knee_swing_peak_deg=float(knee.max()),
        path_reversal_m=float(np.sum(np.abs(np.diff(np.append(x, x[0])))) - 2.0 * (x.max() - x.min())),
        ground_stroke_m=_ground_stroke(x, z),
        **dataclasses.asdict(stance_figures(x, z, kin.v_WP["M"][:, 0], kin.phi[9])),
    )


@dataclasses.dataclass
class StanceFigures:
    """The stance figures of the module docstring."""

    stance_angle_deg: float  # [deg]
    stance_length_m: float  # [m]
    stance_speed_variation: float  # [-]
    stance_pitch_range_deg: float  # [deg]


def stance_indices(z: np.ndarray, band_m: float = STANCE_BAND_M) -> np.ndarray:
    """Sample indices, in order, of the stance: the longest cyclic run with
    z <= min(z) + ``band_m`` [m]."""
    start, length = _longest_run_below(z, z.min() + band_m)
    return (start + np.arange(length)) % z.size


def stance_figures(x: np.ndarray, z: np.ndarray, vx: np.ndarray, pitch_rad: np.ndarray,
                   band_m: float = STANCE_BAND_M) -> StanceFigures:
    """Stance figures (module docstring) of a closed foot path sampled evenly over
    one revolution.

    Parameters
    ----------
    x, z : (N,) foot position, forward and up [m]
    vx : (N,) foot forward velocity [m/s]
    pitch_rad : (N,) sole (shank) absolute angle [rad]
    band_m : height above the lowest point counted as stance [m]
    """
    idx = stance_indices(z, band_m)
    speed = -vx[idx]
    mean = float(speed.mean())
    pitch = np.unwrap(pitch_rad)[idx] if idx.size == z.size else np.unwrap(pitch_rad[idx])
    return StanceFigures(
        stance_angle_deg=360.0 * idx.size / z.size,
        stance_length_m=float(x[idx[0]] - x[idx[-1]]),
        stance_speed_variation=float((speed.max() - speed.min()) / mean) if mean > 0
        else float("nan"),
        stance_pitch_range_deg=float(np.degrees(pitch.max() - pitch.min())))


def _ground_stroke(x: np.ndarray, z: np.ndarray) -> float:
    start, length = _longest_run_below(z, z.min() + FLAT_TOLERANCE_M)
    return float(x[start] - x[(start + length - 1) % x.size])


def start_crank_angle_rad(geometry: LegGeometry) -> float:
    """The crank angle at which the left foot is in the middle of its stance
    window (frame fixed), where its sole is level and it moves backwards at the
    stance speed: the walk starts there, right foot in mid-swing [rad]."""
    from exodrake.machine.kinematics import crank_samples, solve_leg

    phi = crank_samples(360)
    m = gait_metrics(solve_leg(geometry, phi))
    return float(phi[(m.stance_start_index + m.stance_window_samples // 2) % phi.size])


# ---------------------------------------------------------------------------
# The frame-fixed design targets (module docstring, "Design targets")
#: The frame's advance per half revolution asked of a foot: the paper's 300 mm per
#: revolution with two legs half a revolution apart [m].
ADVANCE_PER_HALF_REV_TARGET_M = 0.150
#: The paper's ovoid ("pitch length is 150 mm") [m].
PAPER_OVOID_LENGTH_M = 0.150
#: Hip and knee ranges over a revolution [deg] (their Target rows say why).
HIP_RANGE_TARGET_DEG = (10.0, 40.0)
KNEE_RANGE_TARGET_DEG = (20.0, 70.0)
KNEE_MIN_TARGET_DEG = -5.0  # least knee flexion: hyperextension allowed [deg]
STANCE_TARGET_DEG = 185.0  # least stance of the ground point [deg]
SPEED_VARIATION_TARGET = 0.2  # largest stance speed variation [-]


@dataclasses.dataclass
class GroundStance:
    """The stance of the point that carries the machine on the floor (module
    docstring, "ground point"): sole's lowest point (rigid sole) or M."""

    point: str  # what was measured, e.g. "sole lowest point"
    stance_angle_deg: float  # crank angle within STANCE_BAND_M of the lowest [deg]
    stance_length_m: float  # backward travel of the point on the floor, by positions [m]
    stance_speed_variation: float  # (max - min) / mean backward speed over the stance [-]
    mean_backward_speed_m_s: float  # over the stance's samples, closed-form velocity [m/s]
    advance_per_half_rev_m: float  # length x 180 deg / the crank angle it spans [m]
    advance_per_half_rev_speed_route_m: float  # mean speed x pi / crank speed [m]
    advance_route_residual_m: float  # position route minus speed route [m]
    stance_start_index: int  # first sample of the stance [-]
    stance_samples: int  # samples in the stance [-]


def ground_stance(x: np.ndarray, z: np.ndarray, vx: np.ndarray, crank_speed_rad_s: float,
                  point: str, band_m: float = STANCE_BAND_M) -> GroundStance:
    """Stance of a (possibly switching) ground point over one revolution sampled
    evenly at N crank angles.

    Parameters
    ----------
    x, z, vx : (P, N) forward position [m], height [m] and forward velocity [m/s]
        of P candidate material points (the sole's heel and toe edges, or M alone);
        the one lowest at a sample is on the floor there.
    crank_speed_rad_s : constant crank rate [rad/s]

    The stance is the longest cyclic run with the lowest height within ``band_m``
    of its minimum.  Its length is the backward travel of the material point on
    the floor, summed interval by interval (the point lowest at an interval's
    start, so a sole rocking from heel to toe adds each edge's own travel and
    not the jump between them): what a planted foot that does not slip pushes the
    frame on.  The speed route averages the closed-form -vx of the point on the
    floor over the stance's samples; the two agree to the sampling's resolution.
    """
    x, z, vx = (np.atleast_2d(np.asarray(a, float)) for a in (x, z, vx))
    n = z.shape[1]
    on_floor = np.argmin(z, axis=0)
    cols = np.arange(n)
    z_low, vx_low = z[on_floor, cols], vx[on_floor, cols]
    idx = stance_indices(z_low, band_m)
    k = idx.size
    steps = idx[:-1], idx[1:]
    length = float(np.sum(x[on_floor[steps[0]], steps[0]] - x[on_floor[steps[0]], steps[1]]))
    span_deg = 360.0 * (k - 1) / n
    speed = -vx_low[idx]
    mean = float(speed.mean())
    by_position = length * 180.0 / span_deg if k > 1 else math.nan
    by_speed = mean * math.pi / crank_speed_rad_s
    return GroundStance(
        point=point, stance_angle_deg=360.0 * k / n, stance_length_m=length,
        stance_speed_variation=float((speed.max() - speed.min()) / mean) if mean > 0
        else math.nan,
        mean_backward_speed_m_s=mean, advance_per_half_rev_m=by_position,
        advance_per_half_rev_speed_route_m=by_speed,
        advance_route_residual_m=by_position - by_speed,
        stance_start_index=int(idx[0]), stance_samples=int(k))


def sole_edges(kin: LegKinematics, level_phi9_rad: float, sole_length_m: float,
               sole_thickness_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, z, vx), each (2, N), of the rigid sole plate's heel and toe bottom edges
    [m, m, m/s]: the plate's top face at M, centred under it, level where the
    shank's angle phi9 is ``level_phi9_rad`` (the pitch
    :func:`exodrake.machine.mass_properties.sole_pose` gives the model's sole) and
    turning with the shank elsewhere."""
    M, v_M = kin.p_AoP_W["M"], kin.v_WP["M"]
    theta = kin.phi[9] - level_phi9_rad
    omega = kin.phi_dot[9]
    c, s = np.cos(theta), np.sin(theta)
    xs, zs, vxs = [], [], []
    for u in (-sole_length_m / 2, sole_length_m / 2):
        # r = R(theta) (u, -t): the edge from M, x forward and z up.
        r_x, r_z = c * u + s * sole_thickness_m, s * u - c * sole_thickness_m
        xs.append(M[:, 0] + r_x)
        zs.append(M[:, 1] + r_z)
        vxs.append(v_M[:, 0] - omega * r_z)  # v = v_M + omega x r, in the plane
    return np.array(xs), np.array(zs), np.array(vxs)


def frame_fixed_figures(kin: LegKinematics, crank_speed_rad_s: float, sole_length_m: float,
                        sole_thickness_m: float, sole_level_phi9_rad: float,
                        ankle: str = "rigid", ankle_stops_rad: tuple | None = None) -> dict:
    """The figures the design targets judge beyond :class:`GaitMetrics` (module
    docstring, "Design targets"), of a rigid sole of the given length and
    thickness [m], level at shank angle ``sole_level_phi9_rad`` [rad]
    (``ankle="rigid"``), or of a sole on an ankle at M (``"sprung"``): its stance
    is M's, and the ankle's angle while the sole lies flat (:func:`ankle_stance`)
    is judged against ``ankle_stops_rad`` (lower, upper) [rad] when given."""
    if ankle == "sprung":
        M, v_M = kin.p_AoP_W["M"], kin.v_WP["M"]
        stance = ground_stance(M[:, 0], M[:, 1], v_M[:, 0], crank_speed_rad_s, "M")
        ankle_figures = ankle_stance(kin, stance, sole_level_phi9_rad, ankle_stops_rad)
    elif ankle == "rigid":
        stance = ground_stance(*sole_edges(kin, sole_level_phi9_rad, sole_length_m,
                                           sole_thickness_m), crank_speed_rad_s,
                               "sole lowest point")
        ankle_figures = {}
    else:
        raise ValueError(f"ankle = {ankle!r}: allowed are 'rigid' and 'sprung'")
    envelope = machine_envelope(kin)
    M = kin.p_AoP_W["M"]
    spacing, between = pin_spacing(kin)
    return {
        **ankle_figures,
        "min_pin_spacing_m": spacing, "min_pin_spacing_pins": between,
        "ground_stance_point": stance.point,
        "ground_stance_angle_deg": stance.stance_angle_deg,
        "ground_stance_length_m": stance.stance_length_m,
        "ground_stance_speed_variation": stance.stance_speed_variation,
        "ground_stance_mean_speed_m_s": stance.mean_backward_speed_m_s,
        "stance_advance_per_half_rev_m": stance.advance_per_half_rev_m,
        "stance_advance_speed_route_m": stance.advance_per_half_rev_speed_route_m,
        "stance_advance_route_residual_m": stance.advance_route_residual_m,
        **{f"envelope_{k}": v for k, v in dataclasses.asdict(envelope).items()},
        "ovoid_length_m": float(M[:, 0].max() - M[:, 0].min()),
        "paper_ovoid_length_m": PAPER_OVOID_LENGTH_M,
        "ovoid_length_note": ovoid_length_note(float(M[:, 0].max() - M[:, 0].min()), stance),
    }


@dataclasses.dataclass
class Envelope:
    """How far the machine reaches from the hip F over a revolution, in W [m]."""

    behind_hip_m: float  # largest x_F - x_P
    behind_hip_point: str
    ahead_of_hip_m: float  # largest x_P - x_F
    ahead_of_hip_point: str
    above_hip_m: float  # largest z_P - z_F
    above_hip_point: str


def machine_envelope(kin: LegKinematics) -> Envelope:
    """The sagittal envelope of every joint point A..M relative to the hip F over
    the samples of ``kin`` (the links run pin to pin, so their ends are these
    points; the profile adds half its width, the sole plate is under the foot)."""
    from exodrake.machine.kinematics import POINT_NAMES

    F = kin.p_AoP_W["F"]
    out = {}
    for name, reach in (("behind_hip", lambda p: F[:, 0] - p[:, 0]),
                        ("ahead_of_hip", lambda p: p[:, 0] - F[:, 0]),
                        ("above_hip", lambda p: p[:, 1] - F[:, 1])):
        best = max(POINT_NAMES, key=lambda P: float(np.max(reach(kin.p_AoP_W[P]))))
        out[f"{name}_m"] = float(np.max(reach(kin.p_AoP_W[best])))
        out[f"{name}_point"] = best
    return Envelope(**out)


@dataclasses.dataclass(frozen=True)
class Target:
    """One frame-fixed design target: a figure and the interval it must lie in."""

    figure: str  # key of the figures it judges (frame_fixed_figures)
    label: str  # what it is, for a reader
    lo: float | None  # least allowed value, SI (None: no lower bound)
    hi: float | None  # largest allowed value, SI (None: no upper bound)
    scale: float  # SI to the printed unit
    unit: str  # the printed unit
    text: str  # the target as printed
    why: str
    #: Judged only where the figure is computed (a synthesis's own figure, or one
    #: that exists for one ankle kind); elsewhere reported as not applicable.
    when_given: bool = False


#: The one table of frame-fixed targets; the kinematics summary and
#: ``exodrake walk``'s print both judge against it (:func:`judge_targets`).
#: lo = hi = None: reported beside a reference, not judged.
FRAME_FIXED_TARGETS = (
    Target("stance_advance_per_half_rev_m", "frame advance per half revolution",
           0.97 * ADVANCE_PER_HALF_REV_TARGET_M, 1.03 * ADVANCE_PER_HALF_REV_TARGET_M,
           1e3, "mm", "150 mm +- 3 %",
           "the paper's 300 mm per revolution: each of two feet carries the frame 150 mm"),
    Target("ground_stance_angle_deg", "stance (ground point)", STANCE_TARGET_DEG, None, 1.0, "deg",
           ">= 185 deg", "a foot on the floor at every crank angle, with overlap"),
    Target("ground_stance_speed_variation", "stance speed variation (ground point)",
           None, SPEED_VARIATION_TARGET, 1.0, "", "<= 0.2",
           "two feet on the floor together slide unless they move at one speed"),
    Target("step_height_m", "swing height (M)", 0.048, 0.052, 1e3, "mm", "50 +- 2 mm",
           "the paper's 50 mm pitch height"),
    Target("stance_knee_max_deg", "knee flexion in stance", None, 20.0, 1.0, "deg",
           "<= 20 deg", "normal gait's loading-response flexion is about 15-20 deg"),
    Target("hip_range_deg", "hip range", HIP_RANGE_TARGET_DEG[0], HIP_RANGE_TARGET_DEG[1], 1.0,
           "deg", f"{HIP_RANGE_TARGET_DEG[0]:g}-{HIP_RANGE_TARGET_DEG[1]:g} deg",
           "at most normal gait's (about 40 deg, Winter 2009, Perry and Burnfield 2010); at "
           "least what the stroke needs under the leg (2 atan(79 / 853 mm) = 10.6 deg)"),
    Target("knee_range_deg", "knee range", KNEE_RANGE_TARGET_DEG[0], KNEE_RANGE_TARGET_DEG[1],
           1.0, "deg", f"{KNEE_RANGE_TARGET_DEG[0]:g}-{KNEE_RANGE_TARGET_DEG[1]:g} deg",
           "at most normal gait's swing flexion (60-70 deg); at least what a 50 mm lift of the "
           "foot needs, a stepping gait and not a shuffle"),
    Target("knee_min_deg", "least knee flexion", KNEE_MIN_TARGET_DEG, None, 1.0, "deg",
           f">= {KNEE_MIN_TARGET_DEG:g} deg",
           "a healthy knee hyperextends about 5 deg at most; a patient's may not at all"),
    Target("min_transmission_angle_deg", "smallest transmission angle", 35.0, None, 1.0,
           "deg", ">= 35 deg", "below it a dyad transmits force poorly and jams"),
    Target("envelope_behind_hip_m", "machine behind the hip", None, 0.300, 1e3, "mm",
           "<= 300 mm", "a body is about 250 mm deep at the hip: no lever behind the back"),
    Target("envelope_ahead_of_hip_m", "machine ahead of the hip", None, 0.200, 1e3, "mm",
           "<= 200 mm", "wearable beside the patient"),
    Target("envelope_above_hip_m", "machine above the hip", None, 0.250, 1e3, "mm",
           "<= 250 mm", "wearable beside the patient"),
    Target("min_pin_spacing_m", "closest pins of one link (crank aside)", MIN_PIN_SPACING_M,
           None, 1e3, "mm", f">= {MIN_PIN_SPACING_M * 1e3:g} mm",
           "two pins' bearings (608 pairs, 22 mm outer diameter) side by side with a wall"),
    Target("ankle_stance_stop_margin_rad", "ankle inside its stops in stance", 0.0, None,
           180.0 / math.pi, "deg", ">= 0 deg to each stop",
           "with the sole flat the shank's turn is the ankle's; past a stop the sole tips",
           when_given=True),
    Target("design_variables_at_bound", "design variables at a bound", None, 0.0, 1.0, "",
           "none", "a variable at its bound means the bound, not the targets, made the design",
           when_given=True),
    Target("ovoid_length_m", "ovoid length (M)", None, None, 1e3, "mm",
           "paper 150 mm (reported)", "see ovoid_length_note"),
)


def targets_for_advance(advance_m: float) -> tuple[Target, ...]:
    """:data:`FRAME_FIXED_TARGETS` with the advance asked ``advance_m`` [m] +- 3 %
    (a patient's stride, scaled with the leg: exodrake.synthesis.stride)."""
    first = FRAME_FIXED_TARGETS[0]
    row = dataclasses.replace(first, lo=0.97 * advance_m, hi=1.03 * advance_m,
                              text=f"{advance_m * 1e3:.1f} mm +- 3 %",
                              why=first.why + ", scaled with the patient's leg")
    return (row,) + FRAME_FIXED_TARGETS[1:]


def judge_targets(figures: dict, targets: tuple[Target, ...] | None = None) -> list[dict]:
    """Every row of ``targets`` (default :data:`FRAME_FIXED_TARGETS`) against
    ``figures`` (name -> value): {figure, label, value, target, met}; ``met`` is
    None for a reported row (and a ``when_given`` row without its figure) and
    False for a value that is missing or not finite."""
    out = []
    for t in FRAME_FIXED_TARGETS if targets is None else targets:
        value = figures.get(t.figure)
        finite = isinstance(value, (int, float)) and math.isfinite(value)
        if (t.lo is None and t.hi is None) or (t.when_given and value is None):
            met = None
        else:
            met = bool(finite and (t.lo is None or value >= t.lo)
                       and (t.hi is None or value <= t.hi))
        out.append({"figure": t.figure, "label": t.label,
                    "value": float(value) if finite else None,
                    "unit_scale": t.scale, "unit": t.unit, "target": t.text, "met": met,
                    "point": figures.get(t.figure.removesuffix("_m") + "_point")})
    return out


def targets_text(judged: list[dict]) -> str:
    """One line per target: label, value in its unit, target, met / MISSED."""
    lines = []
    for r in judged:
        value = ("n/a" if r["value"] is None else f"{r['value'] * r['unit_scale']:.1f}"
                 if r["unit"] else f"{r['value']:.3g}")
        unit = f" {r['unit']}" if r["unit"] and r["value"] is not None else ""
        verdict = {True: "met", False: "MISSED", None: "reported"}[r["met"]]
        at = f" at {r['point']}" if r.get("point") else ""
        lines.append(f"  {r['label']} {value}{unit}{at} (target {r['target']}): {verdict}")
    return "\n".join(lines)


def ovoid_length_note(ovoid_length_m: float, stance: GroundStance) -> str:
    """Why the ovoid's length is not the advance, from the figures."""
    return (f"The frame advances per half revolution the stance length x 180 deg / "
            f"stance angle; the paper's 150 mm ovoid carries it 150 mm only if its "
            f"whole length is on the floor for exactly half a revolution at one speed. "
            f"A stance longer than half a revolution, which two legs need to share the "
            f"load, needs a longer ovoid: 150 x 185 / 180 = 154 mm at 185 deg, 158 mm at "
            f"190 deg. This ovoid is {ovoid_length_m * 1e3:.1f} mm long; its "
            f"{stance.point} is on the floor for {stance.stance_angle_deg:.1f} deg of "
            f"crank and travels {stance.stance_length_m * 1e3:.1f} mm there, an advance "
            f"of {stance.advance_per_half_rev_m * 1e3:.1f} mm per half revolution.")
