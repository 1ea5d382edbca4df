"""The leg's two sub-chains in positions only, vectorized over crank samples, for
function generation: the hip sub-chain (crank A-B, dyad E-C-B, coupler point D,
dyad D-G-F: the thigh's angle) and the knee sub-chain (H on D-G, dyad F-I-H,
J on F-I, dyad J-K-L: the shank's angle).  Same topology and branch convention
as :mod:`exodrake.machine.kinematics` (a dyad's branch +1 puts its middle point
left of the directed line P1->P2); a dyad that does not close reports how far
it is from closing instead of raising, so a search can climb out.
"""

from __future__ import annotations

import math

import numpy as np


def angle_down(d):
    """Angle of vectors d (..., 2) from the downward vertical, + forward [rad]."""
    return np.arctan2(d[..., 0], -d[..., 1])


def down(a):
    """Unit vectors at angles ``a`` [rad] from the downward vertical, + forward."""
    return np.stack([np.sin(a), -np.cos(a)], -1)


def dyad(P1, l1, P2, l2, branch):
    """Q with |Q - P1| = l1 and |Q - P2| = l2, on side ``branch`` of P1->P2.

    Returns (Q (N, 2) [m], transmission angle (N,) [deg] as
    :func:`exodrake.machine.kinematics.solve_dyad` measures it, assembly gap [m]:
    the distance by which |P2 - P1| leaves [|l1 - l2|, l1 + l2], summed over the
    samples, 0 for a dyad that closes everywhere)."""
    w = P2 - P1
    d = np.linalg.norm(w, axis=-1)
    lo, hi = abs(l1 - l2), l1 + l2
    gap = float(np.sum(np.maximum(0.0, d - hi) + np.maximum(0.0, lo - d)))
    dc = np.clip(d, lo + 1e-12, hi - 1e-12)
    a = (l1 * l1 - l2 * l2 + dc * dc) / (2 * dc)
    h = np.sqrt(np.maximum(l1 * l1 - a * a, 0.0))
    e = w / np.maximum(d, 1e-12)[..., None]
    n = np.stack([-e[..., 1], e[..., 0]], -1)
    Q = P1 + a[..., None] * e + branch * h[..., None] * n
    u1, u2 = (Q - P1) / l1, (Q - P2) / l2
    mu = np.degrees(np.arcsin(np.clip(np.abs(u1[..., 0] * u2[..., 1] - u1[..., 1] * u2[..., 0]),
                                      0.0, 1.0)))
    return Q, mu, gap


def on_link(base, toward, u, v):
    """The point at link coordinates (u, v) [m] of the link with base line
    base->toward (v to the left, +90 deg), for every sample."""
    e = toward - base
    e = e / np.maximum(np.linalg.norm(e, axis=-1), 1e-12)[..., None]
    n = np.stack([-e[..., 1], e[..., 0]], -1)
    return base + u * e + v * n


#: The hip sub-chain's variables: (name, lower, upper) [m, rad], as multiples of
#: the patient's scale (lengths) or absolute (the phase).  A is the origin of W;
#: F is the hip pivot; D is on the coupler B->C in its coordinates (u, v).
HIP_VARIABLES = (("AB", 0.015, 0.060), ("E_x", -0.25, 0.25), ("E_z", -0.25, 0.25),
                 ("BC", 0.02, 0.30), ("CE", 0.02, 0.30), ("D_u", -0.40, 0.40),
                 ("D_v", -0.40, 0.40), ("F_x", -0.20, 0.30), ("F_z", -0.25, 0.25),
                 ("FG", 0.04, 0.30), ("DG", 0.05, 0.50), ("phase", 0.0, 2 * math.pi))
#: The knee sub-chain's variables: H on D->G (from D), link F-I and H-I, J on
#: F->I (from F), link J-K, and K on the shank (from L, u along L->M) [m].
KNEE_VARIABLES = (("H_u", -0.30, 0.50), ("H_v", -0.30, 0.30), ("FI", 0.03, 0.25),
                  ("HI", 0.03, 0.50), ("J_u", -0.25, 0.25), ("J_v", -0.25, 0.25),
                  ("JK", 0.05, 0.60), ("K_u", 0.02, 0.40), ("K_v", -0.15, 0.15))
LENGTH_VARIABLES = {name for name, _, _ in HIP_VARIABLES + KNEE_VARIABLES} - {"phase"}


def bounds(variables, scale: float) -> list[tuple[float, float]]:
    """The variables' bounds, lengths times the patient's ``scale`` [-]."""
    return [(lo * scale, hi * scale) if name in LENGTH_VARIABLES else (lo, hi)
            for name, lo, hi in variables]


def hip_chain(y, phi, branches):
    """The hip sub-chain's points at crank angles ``phi`` (N,) for the variables
    ``y`` (:data:`HIP_VARIABLES`) and branches (ECB, DGF): (points A..G
    (N, 2) [m], transmission angles of ECB and DGF (N,) [deg], assembly gap [m])."""
    ab, ex, ez, bc, ce, du, dv, fx, fz, fg, dg = y[:11]
    n = phi.size
    B = ab * np.stack([np.cos(phi), np.sin(phi)], -1)
    E, F = np.tile([ex, ez], (n, 1)), np.tile([fx, fz], (n, 1))
    C, mu1, g1 = dyad(B, bc, E, ce, branches[0])
    D = on_link(B, C, du, dv)
    G, mu2, g2 = dyad(F, fg, D, dg, branches[1])
    A = np.zeros((n, 2))
    return dict(A=A, B=B, C=C, D=D, E=E, F=F, G=G), (mu1, mu2), g1 + g2


def knee_chain(w, pts, shank_m, branches):
    """The knee sub-chain on the hip sub-chain's points (with the knee L): adds
    H, I, J, K and the ankle M ``shank_m`` [m] from L; returns (points, shank angle
    from the downward vertical (N,) [rad], transmission angles of FIH and JKL
    [deg], assembly gap [m])."""
    hu, hv, fi, hi, ju, jv, jk, ku, kv = w
    P = dict(pts)
    P["H"] = on_link(P["D"], P["G"], hu, hv)
    P["I"], mu1, g1 = dyad(P["F"], fi, P["H"], hi, branches[0])
    P["J"] = on_link(P["F"], P["I"], ju, jv)
    P["K"], mu2, g2 = dyad(P["J"], jk, P["L"], math.hypot(ku, kv), branches[1])
    # K sits at (ku, kv) in the shank's coordinates (u along L->M, v to its left).
    shank = angle_down(P["K"] - P["L"]) - math.atan2(kv, ku)
    P["M"] = P["L"] + shank_m * down(shank)
    return P, shank, (mu1, mu2), g1 + g2


def envelope_excess(P: dict, names, behind_m: float, ahead_m: float, above_m: float):
    """How far each named point (N, 2) passes the box about the hip F at each
    sample [m] (0 inside): behind, ahead, above; concatenated."""
    F = P["F"]
    out = []
    for name in names:
        d = P[name] - F
        out += [np.maximum(0.0, -d[:, 0] - behind_m), np.maximum(0.0, d[:, 0] - ahead_m),
                np.maximum(0.0, d[:, 1] - above_m)]
    return np.concatenate(out)
