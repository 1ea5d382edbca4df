"""What a rigid-sole walk will do, read off the frame-fixed kinematics of both legs
(the right leg is the left half a revolution later), and the residuals that ask
the two feet not to fight while both are on the floor.

The walk's frame moves at the backward speed of the sole point lowest of the two
legs, so the frame advance per revolution is that lower envelope's speed
integrated over the crank, and the frame's height follows the envelope's height.
The advance holds to the sampling (v1 254 mm a revolution predicted, 253.5
walked; v5 277.8 and 277.8; v7 297.2 and 297.2); the walk's frame height range
is about 0.7 of the envelope's, the sole's sink taking the rest.

Where both soles are within a few millimetres of the envelope (the sole's sink
under load is up to about 3 mm) both carry load, and the linkage has one degree
of freedom: if the two lowest points move at different backward speeds, friction
holds them against each other until one slides.  That fight, bounded by Coulomb
friction, makes the walk's largest pin forces: on v1 its pin C reaches
2.3 kN in double support against 1.2 kN in single support; on v3, 5.7 kN against
0.6 kN.  Matching the speeds frame fixed does not remove it by itself: a v3
polished to a 0.9 % RMS mismatch still lands its sole sliding at 25 mm/s, braked
at the friction limit while the other sole holds, and its four-bar carries 4.8 kN
(slip 1.6 mm instead of 19.5 mm).  A sliding foot bounds the fight by friction, a
stuck one by the linkage, so slip and pin load trade along a front
(``analyses/synthesize_geometry_v7.py``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from exodrake.machine.gait import gait_metrics, sole_edges
from exodrake.machine.kinematics import LegKinematics
from exodrake.machine.mass_properties import SOLE_LENGTH_M, SOLE_THICKNESS_M

#: Height above the lower envelope within which a sole is taken to carry load
#: (the sole's sink under the patient's weight is up to about 3 mm) [m].
DOUBLE_SUPPORT_BAND_M = 0.004


@dataclasses.dataclass(frozen=True)
class LowestPoints:
    """Per crank sample of one revolution: the lowest sole point of the left leg and
    of the other leg (the same leg half a revolution later)."""

    z_m: np.ndarray  # height of this leg's lowest sole point [m]
    speed_m_rad: np.ndarray  # its backward speed per crank radian [m/rad]
    z_other_m: np.ndarray
    speed_other_m_rad: np.ndarray

    @property
    def envelope_z_m(self) -> np.ndarray:
        return np.minimum(self.z_m, self.z_other_m)

    @property
    def envelope_speed_m_rad(self) -> np.ndarray:
        return np.where(self.z_m <= self.z_other_m, self.speed_m_rad, self.speed_other_m_rad)


def sole_level_phi9_rad(kin: LegKinematics) -> float:
    """The shank angle phi9 at which the rigid sole is level: the middle of the
    foot path's stance window, as :func:`exodrake.machine.mass_properties.sole_pose`
    mounts it [rad]."""
    n = kin.phi[1].size
    m = gait_metrics(kin)
    return float(kin.phi[9][(m.stance_start_index + m.stance_window_samples // 2) % n])


def lowest_points(kin: LegKinematics) -> LowestPoints:
    """The rigid sole's lowest heel or toe edge (:func:`exodrake.machine.gait.sole_edges`)
    of both legs over one evenly sampled revolution (an even sample count)."""
    n = kin.phi[1].size
    _, zs, vxs = sole_edges(kin, sole_level_phi9_rad(kin), SOLE_LENGTH_M, SOLE_THICKNESS_M)
    cols = np.arange(n)
    k = np.argmin(zs, axis=0)
    z = zs[k, cols]
    speed = -vxs[k, cols] / kin.phi_dot[1]
    other = np.roll(cols, -n // 2)
    return LowestPoints(z, speed, z[other], speed[other])


def walking_predictors(kin: LegKinematics, band_m: float = DOUBLE_SUPPORT_BAND_M) -> dict:
    """Frame-fixed predictions of a rigid-sole walk without slip: the frame advance
    per revolution [m], the frame's height range [m] (the envelope's; the walk's is
    smaller by the sole's sink, about 0.7 of it), the double-support fraction of
    the crank (both soles within ``band_m`` of the envelope) [-], and the two feet's
    backward-speed mismatch there, weighted by how near the envelope both are, as
    RMS and largest over the mean frame speed [-]."""
    lp = lowest_points(kin)
    n = lp.z_m.size
    advance = float(np.sum(lp.envelope_speed_m_rad) * 2 * math.pi / n)
    weights = fight_weights(lp, band_m)
    mismatch = weights * (lp.speed_m_rad - lp.speed_other_m_rad)
    both = mismatch != 0.0
    mean_speed = advance / (2 * math.pi)
    return {
        "advance_per_revolution_m": advance,
        "frame_height_range_m": float(np.ptp(lp.envelope_z_m)),
        "double_support_fraction": float(np.mean(weights > 0.0)),
        "double_support_speed_mismatch_rms": float(np.sqrt(np.mean(mismatch[both] ** 2))
                                                    / mean_speed) if both.any() else 0.0,
        "double_support_speed_mismatch_max": float(np.max(np.abs(mismatch)) / mean_speed),
    }


def fight_weights(lp: LowestPoints, band_m: float = DOUBLE_SUPPORT_BAND_M) -> np.ndarray:
    """sqrt(w w_other), w = 1 - (z - envelope) / band clipped to [0, 1]: 1 where
    both soles are on the envelope, 0 where either is ``band_m`` above it."""
    env = lp.envelope_z_m
    w = np.clip(1.0 - (lp.z_m - env) / band_m, 0.0, 1.0)
    w_other = np.clip(1.0 - (lp.z_other_m - env) / band_m, 0.0, 1.0)
    return np.sqrt(w * w_other)


def sole_fight_residuals(kin: LegKinematics, speed_m_rad: float, tolerance: float,
                         band_m: float = DOUBLE_SUPPORT_BAND_M) -> np.ndarray:
    """The two lowest sole points' backward-speed difference where both carry
    (:func:`fight_weights`), 1 at ``tolerance`` x ``speed_m_rad``, per sample
    over sqrt(samples) [-]."""
    lp = lowest_points(kin)
    r = fight_weights(lp, band_m) * (lp.speed_m_rad - lp.speed_other_m_rad) \
        / (tolerance * speed_m_rad)
    return r / math.sqrt(r.size)


def foot_point_fight_residuals(kin: LegKinematics, speed_m_rad: float, tolerance: float,
                               height_tolerance_m: float,
                               band_m: float = 0.0015) -> np.ndarray:
    """The same asked of the foot point M, where both legs' M are within ``band_m``
    of M's lowest: their backward speeds equal within ``tolerance`` x
    ``speed_m_rad`` and their heights within ``height_tolerance_m``, per sample
    over sqrt(samples) [-].  Coarser than :func:`sole_fight_residuals` (the sole's
    pitch and edges are not in it)."""
    n = kin.phi[1].size
    M = kin.p_AoP_W["M"] - kin.p_AoP_W["F"]
    z = M[:, 1]
    speed = -kin.v_WP["M"][:, 0] / kin.phi_dot[1]
    other = np.roll(np.arange(n), -n // 2)
    in_band = z < z.min() + band_m
    both = in_band & in_band[other]
    r = np.where(both, (speed - speed[other]) / (tolerance * speed_m_rad), 0.0) \
        + np.where(both, (z - z[other]) / height_tolerance_m, 0.0)
    return r / math.sqrt(n)
