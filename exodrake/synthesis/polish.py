"""The whole leg polished on the figures the targets judge, sample by sample,
with the closed-form kinematics (:func:`exodrake.machine.kinematics.solve_leg`).

The design vector is the mechanism at crank angle 0 (:data:`VARIABLE_NAMES`):
the crank radius, the pivots E and F, the joint points C, D, G, H, I, J, K in W,
the thigh's and shank's angles from the downward vertical (their lengths are
the patient's, so L and M follow), and the crank angle at which the ankle's
level stroke begins.  Every residual is 1 at its tolerance (0 inside a
one-sided one): M level and at one backward speed over the stroke, lifting
like the ideal path's swing, the swing height, the stance knee, the hip and knee
ranges, every transmission angle, the envelope about the hip, the pins of a
link far enough apart for their bearings and the crank long enough; and, with
a weight, the stance load case's largest pin force and crank torque
(:func:`load_residuals`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from exodrake.machine.gait import (HIP_RANGE_TARGET_DEG, KNEE_MIN_TARGET_DEG,
                                   KNEE_RANGE_TARGET_DEG, LINK_PIN_PAIRS, MIN_PIN_SPACING_M)
from exodrake.machine.geometry import LegGeometry, geometry_from_configuration
from exodrake.machine.kinematics import AssemblyError, POINT_NAMES, crank_samples, solve_leg
from exodrake.synthesis.stride import LINE_DEG, Stride, ideal_path

MU_FLOOR_DEG = 36.0  # transmission angle asked of every dyad, 1 deg over the target [deg]
#: The box about the hip F the polish keeps every point in, 10 mm inside the
#: wearable targets (behind, ahead of, above) [m].
ENVELOPE_M = (0.290, 0.190, 0.240)


def down(a):
    """The unit vector at angle ``a`` [rad] from the downward vertical, + forward."""
    return np.array([math.sin(a), -math.cos(a)])


VARIABLE_NAMES = ("AB", "E_x", "E_z", "F_x", "F_z", "C_x", "C_z", "D_x", "D_z", "G_x", "G_z",
                  "H_x", "H_z", "I_x", "I_z", "J_x", "J_z", "K_x", "K_z", "thigh_angle",
                  "shank_angle", "phase")
SAMPLES = 120
#: The ranges asked: the targets' (exodrake.machine.gait, where their reasons
#: are) with a 1 deg margin inside [deg].
HIP_RANGE_DEG = (HIP_RANGE_TARGET_DEG[0] + 1.0, HIP_RANGE_TARGET_DEG[1] - 1.0)
KNEE_RANGE_DEG = (KNEE_RANGE_TARGET_DEG[0] + 1.0, KNEE_RANGE_TARGET_DEG[1] - 1.0)
KNEE_MIN_DEG = KNEE_MIN_TARGET_DEG + 3.0  # hyperextension allowed [deg]
STANCE_KNEE_MAX_DEG = 17.0  # asked, 3 deg under the 20 deg target [deg]
Z_TOL_M, SWING_TOL_M, SPEED_TOL = 0.0002, 0.002, 0.02
HEIGHT_TOL_M = 0.0005
CLEARANCE_M = 0.010  # rise asked of M after the line, as the ideal path's [m]
#: Least crank radius asked [m]: the shaft's arm and its pin B (the reference's
#: is 20 mm); a shorter crank needs more torque for the same work.
MIN_CRANK_M = 0.015
ENVELOPE_TOL_M = 0.002
#: The stance load case's horizontal push at a foot, of its vertical one [-]: the
#: floor's shear in walking, about 0.2-0.3 of the weight at its peaks; the
#: vertical load alone misses what the thigh's drive must resist (the v1
#: reference: 557 N frame fixed vertical only, 1490 N with it, 2.3 kN walking).
FRICTION_FRACTION = 0.3
#: Width of a length box and of an angle box about the start of a polish [m, rad].
BOX_M, BOX_RAD = 0.10, 1.0


def geometry_from_vector(x, stride: Stride) -> LegGeometry:
    """The geometry of the design vector ``x`` (:data:`VARIABLE_NAMES`)."""
    P = {k: np.array([x[i], x[i + 1]]) for k, i in
         (("E", 1), ("F", 3), ("C", 5), ("D", 7), ("G", 9), ("H", 11), ("I", 13), ("J", 15),
          ("K", 17))}
    P["L"] = P["F"] + stride.thigh_m * down(x[19])
    P["M"] = P["L"] + stride.shank_m * down(x[20])
    return geometry_from_configuration(float(x[0]), **P)


def vector_from_geometry(g: LegGeometry, phase: float) -> np.ndarray:
    """The design vector of ``g`` (its configuration at crank angle 0)."""
    kin = solve_leg(g, np.array([0.0]))
    P = {k: v[0] for k, v in kin.p_AoP_W.items()}
    out = [g.lengths.AB_m]
    for k in ("E", "F", "C", "D", "G", "H", "I", "J", "K"):
        out += list(P[k])
    thigh, shank = P["L"] - P["F"], P["M"] - P["L"]
    out += [math.atan2(thigh[0], -thigh[1]), math.atan2(shank[0], -shank[1]), phase]
    return np.array(out, float)


def box_about(x0, stride: Stride):
    """Bounds of a polish about ``x0``: lengths +- BOX_M (times the scale), angles
    +- BOX_RAD, the crank radius within 8-60 mm (times the scale) [m, rad]."""
    lo, hi = x0 - BOX_M * stride.scale, x0 + BOX_M * stride.scale
    lo[19:], hi[19:] = x0[19:] - BOX_RAD, x0[19:] + BOX_RAD
    lo[0], hi[0] = 0.008 * stride.scale, 0.060 * stride.scale
    return lo, hi


def _hinge(v):
    return max(0.0, float(v))


@dataclasses.dataclass(frozen=True)
class Ask:
    """What one polish asks beyond the fixed tolerances: the level line's crank
    angle [deg], the box about the hip (behind, ahead, above) [m] and the
    transmission floor [deg].  Relaxing one of them maps the front."""

    line_deg: float = LINE_DEG
    envelope_m: tuple = ENVELOPE_M
    mu_floor_deg: float = MU_FLOOR_DEG
    #: Ask M to follow the ideal path's swing too (its height and fore-aft
    #: position), not only to clear the floor: a start far from the targets
    #: then moves like a gait while it finds the line.
    track_swing: bool = False
    stance_knee_max_deg: float = STANCE_KNEE_MAX_DEG
    #: Ask the knee on the line to follow the ideal path's, within this [deg]
    #: (0: not asked): the flexion into mid-stance a long level line needs.
    knee_tol_deg: float = 0.0
    #: Least distance of each dyad from opening, asked at every sample [m] (0:
    #: not asked): a margin wider than a sample's travel keeps the dyad closed
    #: between the samples too.
    dyad_margin_m: float = 0.0


def kinematic_residuals(x, stride: Stride, ask: Ask = Ask(), samples: int = SAMPLES) -> np.ndarray:
    """The residuals of the module docstring, without the loads."""
    n = samples
    size = 4 * n + 9 + 4 * n + 3 * len(POINT_NAMES) * n + len(LINK_PIN_PAIRS) + 1
    try:
        kin = solve_leg(geometry_from_vector(x, stride), crank_samples(n))
    except AssemblyError as e:
        return np.full(size, 30.0 * (2.0 - e.crank_angle_rad / (2 * math.pi)))
    path = ideal_path(stride, crank_samples(n) - x[21], ask.line_deg)
    line = path.on_line
    M = kin.p_AoP_W["M"] - kin.p_AoP_W["F"]
    sq = math.sqrt(n)
    z_line = float(np.mean(M[line, 1]))
    lift = path.z_m - path.z_m[line].mean()
    # In the swing only the clearance matters: M rises at least as the ideal
    # path's first CLEARANCE_M, so that the stance ends where the line does.
    clear = np.maximum(0.0, z_line + np.minimum(lift, CLEARANCE_M) - M[:, 1])
    if ask.track_swing:
        clear = M[:, 1] - z_line - lift
    rz = np.where(line, (M[:, 1] - z_line) / Z_TOL_M, clear / SWING_TOL_M)
    # The speed asked on the line and while M is within the stance band of it.
    near = line | (lift < 0.0015)
    v_asked = stride.advance_per_half_rev_m / math.pi
    speed = -kin.v_WP["M"][:, 0] / kin.phi_dot[1]
    rv = np.where(near, (speed - v_asked) / (SPEED_TOL * v_asked), 0.0)
    rx = np.zeros(n)
    if ask.knee_tol_deg > 0.0:
        rx = np.where(line, (kin.knee_angle_deg - np.degrees(path.knee_rad)) / ask.knee_tol_deg,
                      0.0)
    if ask.track_swing:
        x_line = float(np.mean(M[line, 0] - path.x_m[line]))
        rx = np.where(line, 0.0, (M[:, 0] - path.x_m - x_line) / (5 * SWING_TOL_M))
    hip, knee = kin.hip_angle_deg, kin.knee_angle_deg
    height = float(M[:, 1].max() - M[:, 1].min())
    ranges = [(height - stride.swing_height_m) / HEIGHT_TOL_M,
              _hinge(HIP_RANGE_DEG[0] - np.ptp(hip)), _hinge(np.ptp(hip) - HIP_RANGE_DEG[1]),
              _hinge(KNEE_RANGE_DEG[0] - np.ptp(knee)), _hinge(np.ptp(knee) - KNEE_RANGE_DEG[1]),
              _hinge(KNEE_MIN_DEG - knee.min()),
              _hinge(np.max(knee[near]) - ask.stance_knee_max_deg), 0.0, 0.0]
    P0 = {k: v[0] for k, v in kin.p_AoP_W.items()}
    spacing = [_hinge(MIN_PIN_SPACING_M + 0.002 - np.linalg.norm(P0[a] - P0[b])) / 0.001
               for a, b in LINK_PIN_PAIRS]
    crank = _hinge(MIN_CRANK_M - float(x[0])) / 0.001
    if ask.dyad_margin_m > 0.0:
        g = kin.p_AoP_W
        lengths = geometry_from_vector(x, stride).lengths
        for p1, p2, a, b in (("B", "E", "BC_m", "CE_m"), ("F", "D", "FG_m", "DG_m"),
                             ("F", "H", "FI_m", "HI_m"), ("J", "L", "JK_m", "LK_m")):
            l1, l2 = getattr(lengths, a), getattr(lengths, b)
            d = np.linalg.norm(g[p2] - g[p1], axis=1)
            margin = np.minimum(l1 + l2 - d, d - abs(l1 - l2))
            crank += float(np.sum(np.maximum(0.0, ask.dyad_margin_m - margin))) / 0.0001
    mu = np.concatenate([np.maximum(0.0, ask.mu_floor_deg - m) for m in
                         kin.transmission_angle_deg.values()])
    env = []
    F = kin.p_AoP_W["F"]
    for name in POINT_NAMES:
        d = kin.p_AoP_W[name] - F
        behind, ahead, above = ask.envelope_m
        env += [np.maximum(0.0, -d[:, 0] - behind), np.maximum(0.0, d[:, 0] - ahead),
                np.maximum(0.0, d[:, 1] - above)]
    env = np.concatenate(env) / ENVELOPE_TOL_M
    return np.concatenate([rz / sq, rv / sq, rx / sq, np.zeros(n), ranges, mu / sq, env / sq,
                           spacing, [crank]])


def load_residuals(x, stride: Stride, pin_scale_N: float, torque_scale_Nm: float,
                   samples: int = 60) -> np.ndarray:
    """The stance load case (:func:`exodrake.synthesis.leg.stance_load_case`,
    with the floor's push :data:`FRICTION_FRACTION` of the vertical forward and
    backward) of the design: its largest pin force and crank torque over the
    given scales."""
    from exodrake.synthesis.leg import stance_load_case

    try:
        pin, _, torque, _ = stance_load_case(geometry_from_vector(x, stride), samples,
                                             FRICTION_FRACTION)
    except AssemblyError:
        return np.array([10.0, 10.0])
    return np.array([pin / pin_scale_N, torque / torque_scale_Nm])


def polish(x0, stride: Stride, ask: Ask = Ask(), load_weight: float = 0.0,
           max_nfev: int = 400, scales=(1000.0, 10.0), extra=None):
    """Bounded least squares from ``x0`` in :func:`box_about` on the kinematic
    residuals, ``extra(x)`` when given (more residuals of the design vector, e.g.
    :mod:`exodrake.synthesis.double_support`'s) and, weighted by ``load_weight``,
    the load residuals; (x, lo, hi)."""
    from scipy.optimize import least_squares

    lo, hi = box_about(x0, stride)
    x0 = np.clip(x0, lo, hi)

    def residuals(x):
        r = kinematic_residuals(x, stride, ask)
        if extra is not None:
            r = np.concatenate([r, extra(x)])
        if load_weight > 0.0:
            r = np.concatenate([r, load_weight * load_residuals(x, stride, *scales)])
        return r

    sol = least_squares(residuals, x0, bounds=(lo, hi), x_scale="jac", max_nfev=max_nfev)
    return sol.x, lo, hi


def at_bounds(x, lo, hi, rel_tol: float = 1e-6) -> list[str]:
    """The names of the design variables within ``rel_tol`` of the box's width
    of a bound."""
    tol = rel_tol * (hi - lo)
    return [VARIABLE_NAMES[i] for i in range(x.size)
            if x[i] - lo[i] <= tol[i] or hi[i] - x[i] <= tol[i]]
