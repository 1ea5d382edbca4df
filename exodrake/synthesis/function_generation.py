"""Function generation of the leg's two sub-chains against an ideal foot path,
stage by stage with a global search (differential evolution, seeded, one worker,
then bounded least squares).

Stage (a), the hip sub-chain (:func:`hip_residuals`): the thigh's angle (its
offset solved in closed form) against the hip angle the ideal path needs, tight
on the level line and loose in the swing, and its rate on the line (the foot's
speed); and the knee the leg then needs as a smooth function (a degree-4
polynomial) of psi = phi4 - phi5, the angle of D-G relative to the thigh: the
knee sub-chain sees the crank only through psi, so a knee that is not a
function of psi cannot be generated at all.  Stage (b), the knee sub-chain
(:func:`knee_residuals`): the ankle M on the ideal path.  Both keep every
transmission angle above the floor and every point inside the box about the
hip that the wearable targets allow.
"""

from __future__ import annotations

import math

import numpy as np

from exodrake.machine.geometry import LegGeometry, geometry_from_configuration
from exodrake.machine.kinematics import crank_samples
from exodrake.synthesis.chains import (angle_down, down, dyad, envelope_excess, hip_chain,
                                       knee_chain)
from exodrake.synthesis.stride import IdealPath, Stride, ideal_path

MU_FLOOR_DEG = 36.0  # transmission angle asked of every dyad, 1 deg over the target [deg]
#: The box about the hip F the stages keep every point in, 10 mm inside the
#: wearable targets (behind, ahead of, above) [m].
ENVELOPE_M = (0.290, 0.190, 0.240)
ENVELOPE_TOL_M = 0.002
HIP_LINE_TOL_DEG, HIP_SWING_TOL_DEG = 0.5, 3.0
RATE_TOL = 0.05  # hip rate on the line, relative [-]
KNEE_FIT_DEGREE = 4
KNEE_LINE_TOL_DEG, KNEE_SWING_TOL_DEG = 0.2, 1.5
PSI_MIN_DEG = 20.0  # least swing of D-G relative to the thigh [deg]
Z_LINE_TOL_M, X_LINE_TOL_M, PATH_SWING_TOL_M = 0.0003, 0.002, 0.003
HIP_POINTS = ("A", "B", "C", "D", "E", "G")
KNEE_POINTS = ("H", "I", "J", "K")


def wrap(a):
    """Angles wrapped to (-pi, pi] [rad]."""
    return np.angle(np.exp(1j * np.asarray(a)))


def _hinge_floor(mu, floor=MU_FLOOR_DEG):
    return 10.0 * max(0.0, floor - float(np.min(mu)))


def _thigh_offset(hip_target, thigh_G):
    """The constant angle from F->G to the thigh F->L that best fits the target [rad]."""
    return float(np.angle(np.mean(np.exp(1j * (hip_target - thigh_G)))))


def compensating_shank(L_rel, path: IdealPath, shank_m: float):
    """Shank angle [rad] that, with the knee at L_rel from F (N, 2), puts M on the
    ideal path: on the line at the line's height (x left free: a hip error costs
    speed, not height), in the swing pointing at the path's point; NaN where out
    of reach."""
    c = (L_rel[:, 1] - path.z_m) / shank_m
    s_line = np.arccos(np.where(np.abs(c) <= 1.0, c, np.nan))
    ideal_shank = path.hip_rad - path.knee_rad
    s_line = np.where(ideal_shank < 0, -s_line, s_line)
    s_swing = angle_down(np.stack([path.x_m, path.z_m], -1) - L_rel)
    return np.where(path.on_line, s_line, s_swing)


def _poly_fit(t, y, w, degree):
    tn = (t - t.mean()) / max(float(np.ptp(t)), 1e-9)
    V = np.vander(tn, degree + 1)
    coef, *_ = np.linalg.lstsq(V * w[:, None], y * w, rcond=None)
    return V @ coef


def hip_stage(y, stride: Stride, samples: int, branches):
    """The hip sub-chain of ``y`` at ``samples`` crank angles with its thigh on the
    target: (points with the knee L, hip angle [rad], ideal path, transmission
    angles, assembly gap [m])."""
    phi = crank_samples(samples)
    pts, mus, gap = hip_chain(y, phi, branches)
    path = ideal_path(stride, phi - y[11])
    thigh_G = angle_down(pts["G"] - pts["F"])
    hip = thigh_G + _thigh_offset(path.hip_rad, thigh_G)
    pts["L"] = pts["F"] + stride.thigh_m * down(hip)
    return pts, hip, path, mus, gap


def hip_residuals(y, stride: Stride, samples: int, branches):
    """Stage (a)'s residuals (module docstring), each 1 at its tolerance."""
    n = samples
    size = 3 * n + 3 + 6 * n
    pts, hip, path, mus, gap = hip_stage(y, stride, samples, branches)
    if gap > 0.0:
        return np.full(size, 50.0 + 1e3 * gap / n)
    line, sq = path.on_line, math.sqrt(n)
    e_hip = np.degrees(wrap(hip - path.hip_rad))
    r_hip = e_hip / np.where(line, HIP_LINE_TOL_DEG, HIP_SWING_TOL_DEG) / sq
    rate = wrap(np.roll(hip, -1) - np.roll(hip, 1))
    rate_t = wrap(np.roll(path.hip_rad, -1) - np.roll(path.hip_rad, 1))
    scale = float(np.mean(np.abs(rate_t[line])))
    r_rate = np.where(line, (rate - rate_t) / (RATE_TOL * scale), 0.0) / sq
    shank = compensating_shank(pts["L"] - pts["F"], path, stride.shank_m)
    if np.any(np.isnan(shank)):
        return np.full(size, 20.0 + float(np.sum(np.isnan(shank))) / n)
    knee = np.degrees(np.unwrap(hip - shank))
    psi = np.unwrap(angle_down(pts["G"] - pts["D"]) - angle_down(pts["G"] - pts["F"]))
    w = np.where(line, 1.0 / KNEE_LINE_TOL_DEG, 1.0 / KNEE_SWING_TOL_DEG)
    r_knee = (_poly_fit(psi, knee, w, KNEE_FIT_DEGREE) - knee) * w / sq
    extra = [_hinge_floor(mus[0]), _hinge_floor(mus[1]),
             max(0.0, PSI_MIN_DEG - float(np.degrees(np.ptp(psi))))]
    env = envelope_excess(pts, HIP_POINTS, *ENVELOPE_M) / ENVELOPE_TOL_M / sq
    return np.concatenate([r_hip, r_rate, r_knee, extra, env])


def knee_residuals(w, pts, path: IdealPath, stride: Stride, branches):
    """Stage (b)'s residuals: M on the ideal path (height on the line, its
    position elsewhere, its x on the line looser: the speed), transmission and
    envelope, each 1 at its tolerance."""
    n = path.theta.size
    size = 2 * n + 2 + 12 * n
    P, _, mus, gap = knee_chain(w, pts, stride.shank_m, branches)
    if gap > 0.0:
        return np.full(size, 50.0 + 1e3 * gap / n)
    M = P["M"] - P["F"]
    line, sq = path.on_line, math.sqrt(n)
    rz = (M[:, 1] - path.z_m) / np.where(line, Z_LINE_TOL_M, PATH_SWING_TOL_M) / sq
    rx = (M[:, 0] - path.x_m) / np.where(line, X_LINE_TOL_M, PATH_SWING_TOL_M) / sq
    env = envelope_excess(P, KNEE_POINTS, *ENVELOPE_M) / ENVELOPE_TOL_M / sq
    return np.concatenate([rz, rx, [_hinge_floor(mus[0]), _hinge_floor(mus[1])], env])


def de_then_least_squares(residuals, bounds_list, args, seed: int, maxiter: int,
                          popsize: int = 15, max_nfev: int = 2000):
    """Differential evolution on the sum of squares (seeded, one worker, Sobol
    start), then bounded least squares from its best; (x, cost)."""
    from scipy.optimize import differential_evolution, least_squares

    lo, hi = np.array(bounds_list).T
    de = differential_evolution(lambda x: float(np.sum(residuals(x, *args) ** 2)), bounds_list,
                                seed=seed, maxiter=maxiter, popsize=popsize, tol=1e-10,
                                polish=False, workers=1, init="sobol")
    ls = least_squares(residuals, de.x, bounds=(lo, hi), args=args, max_nfev=max_nfev,
                       x_scale="jac")
    return ls.x, float(2 * ls.cost)


def staged_geometry(y, w, stride: Stride, samples: int, hip_branches,
                    knee_branches) -> LegGeometry:
    """The geometry of a stage-(a) and stage-(b) design, from its joint points at
    crank angle 0 (:func:`exodrake.machine.geometry.geometry_from_configuration`)."""
    pts, _, _, _, _ = hip_stage(y, stride, samples, hip_branches)
    P, _, _, _ = knee_chain(w, pts, stride.shank_m, knee_branches)
    at0 = {k: P[k][0] for k in ("E", "F", "C", "D", "G", "H", "I", "J", "K", "L", "M")}
    return geometry_from_configuration(float(y[0]), **at0)
