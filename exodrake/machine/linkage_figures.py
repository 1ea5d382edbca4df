"""Figures of a leg's linkage the design targets judge beside its foot path
(:mod:`exodrake.machine.gait`): how close two pins of one link sit, and the
angle a sprung ankle turns through while its sole lies flat."""

from __future__ import annotations

import numpy as np

from exodrake.machine.kinematics import LegKinematics


#: The pins of each link but the crank, in pairs: a link's pins cannot sit closer
#: than their bearings' housings allow.
LINK_PIN_PAIRS = (("B", "C"), ("B", "D"), ("C", "D"), ("E", "C"), ("D", "G"), ("D", "H"),
                  ("G", "H"), ("F", "G"), ("F", "L"), ("G", "L"), ("F", "I"), ("F", "J"),
                  ("I", "J"), ("H", "I"), ("J", "K"), ("L", "K"), ("L", "M"), ("K", "M"))
#: Least distance of two pins of one link [m]: two 608 pairs' 22 mm outer
#: diameters side by side with a wall between.
MIN_PIN_SPACING_M = 0.025


def pin_spacing(kin: LegKinematics) -> tuple[float, str]:
    """The least distance between two pins of one link (the crank aside) [m], and
    which: the links are rigid, so the first sample's distances hold at all."""
    P = kin.p_AoP_W
    d = {f"{a}-{b}": float(np.linalg.norm(P[a][0] - P[b][0])) for a, b in LINK_PIN_PAIRS}
    worst = min(d, key=d.get)
    return d[worst], worst


def ankle_stance(kin: LegKinematics, stance, sole_level_phi9_rad: float,
                 stops_rad: tuple | None = None) -> dict:
    """The ankle's angle q over M's stance (``stance``, an
    :class:`exodrake.machine.gait.GroundStance`) with the sole flat on the floor [rad]:
    q = 0 where the shank is at ``sole_level_phi9_rad`` (the rigid sole's level
    pose), + dorsiflexion (the sole turned counter-clockwise from the shank), so
    q = -(phi9 - sole_level_phi9_rad).  With ``stops_rad`` (lower, upper), its
    least margin to them (negative: the sole cannot lie flat there)."""
    idx = (stance.stance_start_index + np.arange(stance.stance_samples)) % kin.phi[9].size
    q = -np.unwrap(kin.phi[9][idx] - sole_level_phi9_rad)
    out = {"ankle_stance_min_rad": float(q.min()), "ankle_stance_max_rad": float(q.max())}
    if stops_rad is not None:
        lower, upper = stops_rad
        out["ankle_stance_stop_margin_rad"] = float(min(q.min() - lower, upper - q.max()))
    return out
