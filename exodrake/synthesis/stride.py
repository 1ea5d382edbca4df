"""What a fitted leg is asked to do, for one patient: the leg's segments from the
patient's height, the stride scaled with them, and the ideal foot path the
linkage's stages are fitted to.

The stride scales with the leg.  Segment lengths are fractions of standing height
H (Winter 2009, Fig. 4.1: thigh 0.245 H, shank 0.246 H, in
:mod:`exodrake.machine.anthropometry`), so a geometrically similar gait moves
the foot in proportion to H: the advance per half revolution asked of a
patient is the paper's 150 mm at the 1.75 m design patient times H / 1.75 m
(133 mm at 1.55 m, 163 mm at 1.90 m).  The swing height stays the paper's
50 mm: it is clearance over the floor's unevenness, which does not grow with the
patient.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from exodrake.machine.anthropometry import WINTER_LEG_PER_HEIGHT, WINTER_THIGH_PER_HEIGHT
from exodrake.machine.gait import ADVANCE_PER_HALF_REV_TARGET_M

DESIGN_PATIENT_HEIGHT_M = 1.75  # the patient the paper's figures are for [m]
SWING_HEIGHT_M = 0.050  # the paper's pitch height, for every patient [m]
#: The ideal path's level line lasts this much crank; its lift-off and touch-down
#: stay within the 1.5 mm stance band for about 10 deg more each, so the
#: measured stance is about 200 deg.
LINE_DEG = 180.0
#: Largest knee flexion asked on the line [deg]: under the 20 deg target
#: (normal gait's loading response) with a margin for the linkage's error.
LINE_KNEE_DEG = 14.0


@dataclasses.dataclass(frozen=True)
class Stride:
    """The leg and stride of one patient [m]."""

    patient_height_m: float
    thigh_m: float  # hip F to knee L
    shank_m: float  # knee L to ankle M
    advance_per_half_rev_m: float  # frame advance per half revolution asked
    swing_height_m: float

    @property
    def scale(self) -> float:
        """Height relative to the design patient [-]."""
        return self.patient_height_m / DESIGN_PATIENT_HEIGHT_M


def patient_stride(patient_height_m: float) -> Stride:
    """The leg (Winter's fractions of H) and the stride scaled with it (module
    docstring)."""
    h = float(patient_height_m)
    return Stride(h, WINTER_THIGH_PER_HEIGHT * h, WINTER_LEG_PER_HEIGHT * h,
                  ADVANCE_PER_HALF_REV_TARGET_M * h / DESIGN_PATIENT_HEIGHT_M, SWING_HEIGHT_M)


def leg_ik(stride: Stride, x, z):
    """Hip and knee flexion [rad] putting M at (x, z) from the hip F [m] (hip: F->L
    from the downward vertical, + forward; knee + flexion, as
    :class:`exodrake.machine.kinematics.LegKinematics`); NaN out of reach."""
    t, s = stride.thigh_m, stride.shank_m
    d2 = x * x + z * z
    c = (d2 - t * t - s * s) / (2 * t * s)
    knee = np.arccos(np.where(np.abs(c) <= 1, c, np.nan))
    hip = np.arctan2(x, -z) + np.arctan2(s * np.sin(knee), t + s * np.cos(knee))
    return hip, knee


def line_depth_m(stride: Stride, knee_deg: float = LINE_KNEE_DEG) -> float:
    """Depth below F of a level line under the hip whose middle (the point
    nearest F, so the most flexed) has the knee at ``knee_deg`` [m]."""
    t, s = stride.thigh_m, stride.shank_m
    return math.sqrt(t * t + s * s + 2 * t * s * math.cos(math.radians(knee_deg)))


@dataclasses.dataclass
class IdealPath:
    """The foot path asked of M relative to F, sampled at path phases theta
    (0 = the line's front end) [m, m/rad, rad]."""

    theta: np.ndarray
    x_m: np.ndarray
    z_m: np.ndarray
    dx_m_rad: np.ndarray  # dx / d(crank angle)
    hip_rad: np.ndarray
    knee_rad: np.ndarray
    on_line: np.ndarray  # bool


def ideal_path(stride: Stride, theta, line_deg: float = LINE_DEG,
               centre_x_m: float = 0.0) -> IdealPath:
    """A level line below the hip (depth :func:`line_depth_m`, centred
    ``centre_x_m`` ahead of F) traversed backward at one speed over ``line_deg``
    of crank, its speed that of the advance asked (advance x 180 deg / pi per
    radian); then a swing z = lift sin^2(pi s), dx = -v + a sin^2(pi s) (s = 0..1),
    a chosen so the foot returns to the front: height and velocity C1."""
    t = np.mod(np.asarray(theta, float), 2 * np.pi)
    ts = math.radians(line_deg)
    tw = 2 * np.pi - ts
    v = stride.advance_per_half_rev_m / math.pi  # [m/rad]
    stroke = v * ts
    amp = 2.0 * (stroke + v * tw) / tw
    s = np.clip((t - ts) / tw, 0.0, 1.0)
    x_swing = -stroke / 2 - v * tw * s + amp * tw * (s / 2 - np.sin(2 * np.pi * s) / (4 * np.pi))
    x = centre_x_m + np.where(t < ts, stroke / 2 - v * t, x_swing)
    z = -line_depth_m(stride) + np.where(t < ts, 0.0,
                                         stride.swing_height_m * np.sin(np.pi * s) ** 2)
    dx = np.where(t < ts, -v, -v + amp * np.sin(np.pi * s) ** 2)
    hip, knee = leg_ik(stride, x, z)
    return IdealPath(t, x, z, dx, hip, knee, t < ts)


def least_stance_knee_deg(stride: Stride, stroke_m: float, monotonic: bool) -> float:
    """The least largest knee flexion [deg] with which M, on this patient's leg
    about a fixed hip, can run a level stroke of ``stroke_m`` [m] anywhere below
    the hip; ``monotonic``: with the knee only extending (or only flexing) along
    the stroke, i.e. the stroke wholly ahead of or behind the point under the
    hip.  A property of the leg, not of a linkage: grid of the stroke's depth by 0.1 mm
    and centre by 1 mm."""
    reach = stride.thigh_m + stride.shank_m
    half = stroke_m / 2
    best = math.inf
    # A shallower stroke flexes the knee less wherever it is, so only the depths
    # near the reach matter.
    for h in np.arange(0.96 * reach, reach, 0.0001):
        centres = np.arange(-0.40, 0.40, 0.001)
        if monotonic:
            centres = centres[np.abs(centres) >= half]
        x = centres[:, None] + np.linspace(-half, half, 41)[None, :]
        _, knee = leg_ik(stride, x, np.full_like(x, -h))
        worst = np.max(knee, axis=1)
        ok = ~np.any(np.isnan(knee), axis=1)
        if ok.any():
            best = min(best, float(np.degrees(np.min(worst[ok]))))
    return best


def knee_maxima(knee_deg: np.ndarray, prominence_deg: float = 1.0) -> int:
    """Local maxima of a knee angle sampled evenly over a revolution (cyclic) that
    stand at least ``prominence_deg`` above the lowest point on each side before a
    higher one [-]: normal gait has two (loading response and swing)."""
    k = np.asarray(knee_deg, float)
    n = k.size
    count = 0
    for i in range(n):
        if not (k[i] >= k[i - 1] and k[i] > k[(i + 1) % n]):
            continue
        drops = []
        for step in (1, -1):
            low, j = k[i], i
            for _ in range(n - 1):
                j = (j + step) % n
                if k[j] > k[i]:
                    break
                low = min(low, k[j])
            drops.append(k[i] - low)
        if min(drops) >= prominence_deg:
            count += 1
    return count
