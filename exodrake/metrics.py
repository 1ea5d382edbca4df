"""Gait figures of the foot path with the frame fixed (the paper's section 3).

Pure functions of a :class:`~exodrake.kinematics.LegKinematics` sampled evenly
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
    spread stays within ``FLAT_TOLERANCE_M`` (issue #2 asks for >= 0.40).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from exodrake.kinematics import LegKinematics

STANCE_WINDOW_FRACTION = 0.45  # of the cycle [-]
FLAT_TOLERANCE_M = 0.005  # vertical deviation allowed in the flat stroke [m]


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


def _cyclic_spread(z: np.ndarray) -> np.ndarray:
    """spread[i, k] = max - min of z over the k+1 samples starting at i (cyclic)."""
    n = z.size
    idx = (np.arange(n)[:, None] + np.arange(n)[None, :]) % n
    w = z[idx]
    return np.maximum.accumulate(w, axis=1) - np.minimum.accumulate(w, axis=1)


def gait_metrics(kin: LegKinematics) -> GaitMetrics:
    """Gait figures of one leg's foot path; ``kin`` must cover one revolution evenly."""
    M = kin.p_AoP_W["M"]
    x, z = M[:, 0], M[:, 1]
    n = z.size
    spread = _cyclic_spread(z)
    k = int(np.ceil(STANCE_WINDOW_FRACTION * n))
    start = int(np.argmin(spread[:, k - 1]))
    flat_len = np.sum(spread <= FLAT_TOLERANCE_M, axis=1)  # spread grows with k
    window = (start + np.arange(k)) % n
    hip, knee = kin.hip_angle_deg, kin.knee_angle_deg
    mins = {name: float(np.min(mu)) for name, mu in kin.transmission_angle_deg.items()}
    worst = min(mins, key=mins.get)
    return GaitMetrics(
        step_height_m=float(z.max() - z.min()),
        step_length_m=float(x.max() - x.min()),
        stance_flatness_m=float(spread[start, k - 1]),
        stance_fraction=float(flat_len.max() / n),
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
    )
