"""What every synthesis of the leg measures a candidate with: the target adult's
leg (thigh and shank), its inverse kinematics, the least sole pitch a flat stroke
allows (a property of the leg, not of the linkage) and the frame-fixed stance
load case (the weight carried pushed up at the feet in stance).  The reference
synthesis (:mod:`exodrake.synthesis.reference`) and the geometry comparison
(``analyses/compare_geometries.py``) read them here.
"""

from __future__ import annotations

import numpy as np

from exodrake.machine.anthropometry import PatientConfig
from exodrake.machine.geometry import LegGeometry
from exodrake.machine.kinematics import crank_samples

THIGH_M, SHANK_M = 0.425, 0.435  # leg of the target adult (1.75 m) [m]
PATIENT = PatientConfig(75.0, 1.75)  # the load case's patient [kg, m]
BODY_WEIGHT_SUPPORT = 0.40  # walk default: harness share of the upper body [-]


def leg_inverse_kinematics(x, z):
    """Hip and knee flexion [rad] (knee flexed forward) putting the foot at (x, z)
    relative to F [m]; NaN where out of reach."""
    d2 = x * x + z * z
    c = (d2 - THIGH_M ** 2 - SHANK_M ** 2) / (2 * THIGH_M * SHANK_M)
    knee = np.arccos(np.where(np.abs(c) <= 1, c, np.nan))
    hip = np.arctan2(x, -z) + np.arctan2(SHANK_M * np.sin(knee), THIGH_M + SHANK_M * np.cos(knee))
    return hip, knee


def pitch_front(stroke_m: float):
    """For each largest stance knee flexion, the least sole-pitch range a flat
    stroke of ``stroke_m`` [m] allows, and where the stroke then sits: rows of
    (knee max [deg], pitch range [deg], stroke centre x from F [m], depth h [m]).
    A property of the leg (fixed hip F, thigh 0.425 m, shank 0.435 m, sole fixed
    to the shank), not of the linkage that drives it."""
    xs = np.linspace(-stroke_m / 2, stroke_m / 2, 61)
    centres = np.linspace(-0.35, 0.20, 221)
    rows = []
    for kmax in (15, 20, 25, 30, 35):
        best = None
        for h in np.linspace(0.70, 0.858, 159):
            x = centres[:, None] + xs[None, :]
            hip, knee = leg_inverse_kinematics(x, np.full_like(x, -h))
            with np.errstate(invalid="ignore"):
                ok = ~np.any(np.isnan(knee), axis=1) & \
                    (np.degrees(np.max(knee, axis=1)) <= kmax)
            if not ok.any():
                continue
            pr = np.where(ok, np.degrees(np.ptp(hip - knee, axis=1)), np.inf)
            i = int(np.argmin(pr))  # the first of equal minima, as a loop over xc would
            if best is None or pr[i] < best[1]:
                best = (float(kmax), float(pr[i]), float(centres[i]), float(h))
        if best is not None:
            rows.append(best)
    return rows


def weight_carried_N(mass_model) -> float:
    """Weight the soles carry in the walk's default set-up [N]: the machine's
    moving bodies and the patient's legs (the Newton-Euler mass model) plus the
    upper body less the harness share (the frame body's own mass left out)."""
    from exodrake.walking.walker import upper_body_mass_kg

    legs_and_links = sum(mp.mass_kg for mp in mass_model.values())
    upper = upper_body_mass_kg(PATIENT)
    return 9.81 * (legs_and_links + (1.0 - BODY_WEIGHT_SUPPORT) * upper)


def stance_load_case(geometry: LegGeometry, samples: int = 90,
                     horizontal_fraction: float = 0.0):
    """Frame-fixed inverse dynamics with the weight carried pushed up at the foot
    point M of each leg in stance (within 1.5 mm of its lowest), shared equally
    when both are; with ``horizontal_fraction`` h > 0 also the cases with a
    horizontal push of h times the vertical one at each foot in stance, forward
    and backward (the floor's friction, which the thigh's drive resists with the
    leg's whole length as the lever).  Returns (largest pin force over the cases
    [N], its joint, peak |crank torque| [N m], weight carried [N])."""
    from exodrake.dynamics import newton_euler as ne
    from exodrake.machine.gait import stance_indices

    mass = ne.machine_mass_properties(geometry, PATIENT)
    W = weight_carried_N(mass)
    phi = crank_samples(samples)
    kin = ne.machine_kinematics(geometry, phi, 4.0, 0.0)
    down = {}
    for p, leg in kin.legs.items():
        mask = np.zeros(samples, bool)
        mask[stance_indices(leg.p_AoP_W["M"][:, 1])] = True
        down[p] = mask
    count = sum(m.astype(float) for m in down.values())
    # The cases stacked as repeated revolutions: one solve for all of them.
    pushes = (0.0,) if horizontal_fraction <= 0.0 else (0.0, horizontal_fraction,
                                                        -horizontal_fraction)
    cases = len(pushes)
    forces = {}
    for p, leg in kin.legs.items():
        share = np.where(down[p], W / np.maximum(count, 1.0), 0.0)
        F = np.concatenate([np.stack([h * share, share], -1) for h in pushes])
        forces[p + "shank_LKM"] = (np.tile(leg.p_AoP_W["M"], (cases, 1)), F)
    res = ne.dyad_inverse_dynamics(geometry, mass, np.tile(phi, cases), 4.0, 0.0,
                                   external_forces=forces)
    peaks = {name: float(np.max(np.hypot(*F.T))) for name, F in res.joint_force_W_N.items()}
    worst = max(peaks, key=peaks.get)
    return peaks[worst], worst, float(np.max(np.abs(res.crank_torque_Nm))), W
