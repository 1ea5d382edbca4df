"""The sole's contact material: a compliant hydroelastic rubber pad on the sole
plate, against a rigid floor; every value with its source.

Stage 3 (model), materials.  :mod:`exodrake.model.plant` writes these values into the
SDF's sole collision; a walk (:class:`exodrake.walking.simulation.WalkConfig`) may
override them per run.  The numbered sources [1]-[7] are listed in
:mod:`exodrake.walking.simulation`'s docstring; tests/model/test_sole_contact.py checks Gent's
relation, the hydroelastic mapping and the simulated static sink.
"""

from __future__ import annotations

import dataclasses
import math

from exodrake.machine.mass_properties import SOLE_LENGTH_M, SOLE_THICKNESS_M, SOLE_WIDTH_M


@dataclasses.dataclass(frozen=True)
class SoleContactValue:
    value: float
    unit: str
    source: str


def gent_youngs_modulus_Pa(shore_a: float) -> float:
    """Young's modulus of rubber from its Shore A hardness by Gent's relation [1]::

        E [MPa] = 0.0981 (56 + 7.62336 S) / (0.137505 (254 - 2.54 S))       (S1)

    valid for about 20 < S < 80 [Pa]."""
    S = float(shore_a)
    if not 0.0 < S < 100.0:
        raise ValueError(f"Shore A hardness {S!r}: allowed is (0, 100)")
    return 1e6 * 0.0981 * (56.0 + 7.62336 * S) / (0.137505 * (254.0 - 2.54 * S))


def hydroelastic_modulus_Pa(youngs_modulus_Pa: float, pad_thickness_m: float,
                            box_thickness_m: float) -> float:
    """The hydroelastic modulus E_h that gives Drake's compliant box the normal
    stiffness of a pad of Young's modulus E and thickness t.

    Drake's pressure field of a compliant box is p = E_h e, with the extent e
    running from 0 on the surface to 1 on the box's medial axis [5]; a sole box of
    thickness h is wide and long compared with h, so under its bottom face the
    medial axis is the mid-plane and e = d / (h / 2) at a penetration d.  A pad
    compressed by d carries p = E d / t (uniaxial).  Equal pressures for equal
    sinks::

        E_h = E (h / 2) / t                                                 (S2)

    so that the sole's static sink under a load W on a contact area A is
    d = W t / (E A) = W (h / 2) / (E_h A) [Pa]."""
    return float(youngs_modulus_Pa) * 0.5 * float(box_thickness_m) / float(pad_thickness_m)


def hunt_crossley_dissipation_s_m(restitution: float, impact_speed_m_s: float) -> float:
    """Hunt-Crossley dissipation d from a coefficient of restitution e at an
    impact speed v [2]: e = 1 - (2/3) d v, so d = 3 (1 - e) / (2 v)  (S3) [s/m]."""
    return 3.0 * (1.0 - float(restitution)) / (2.0 * float(impact_speed_m_s))


def relaxation_time_s(restitution: float, stiffness_N_m: float, mass_kg: float) -> float:
    """SAP's linear (Kelvin-Voigt) dissipation c = tau k that gives a mass m on
    a spring k the coefficient of restitution e: a linear damped oscillator
    leaves the spring after half a damped period with
    e = exp(-zeta pi / sqrt(1 - zeta^2)), so
    zeta = -ln e / sqrt(pi^2 + ln^2 e) and tau = c / k = 2 zeta / omega_n,
    omega_n = sqrt(k / m)  (S4) [s]."""
    e = float(restitution)
    if not 0.0 < e < 1.0:
        raise ValueError(f"restitution {e!r}: allowed is (0, 1)")
    zeta = -math.log(e) / math.sqrt(math.pi ** 2 + math.log(e) ** 2)
    return 2.0 * zeta / math.sqrt(float(stiffness_N_m) / float(mass_kg))


#: The sole's material and its shape: the inputs the contact constants derive from.
SOLE_MATERIAL = {
    "shore_a_hardness": SoleContactValue(
        50.0, "Shore A",
        "soft outsole rubber (rubber outsoles of walking shoes are about 50-70 Shore A; "
        "the soft end is chosen for a rehabilitation sole); an assumed material: use "
        "the sole supplier's hardness"),
    "pad_thickness_m": SoleContactValue(
        0.015, "m", "design: a 15 mm rubber pad under the aluminium sole plate"),
    "restitution": SoleContactValue(
        0.5, "-",
        "coefficient of restitution of a soft rubber sole on a hard floor, assumed; "
        "e = 0.3-0.8 gives d = 1.0-3.5 s/m, and halving or doubling d moved the peak "
        "hip and knee forces by at most 4 % (shared/reference/walk-measurements.md, "
        "section 2)"),
    "impact_speed_m_s": SoleContactValue(
        0.3, "m/s", "the foot's landing speed in this machine, 0.1-0.3 m/s (measured "
        "in walks): the upper end"),
    "stance_mass_kg": SoleContactValue(
        85.0, "kg", "the mass the stance sole's normal mode carries: the 75 kg design "
        "patient and the machine (84.3 kg in the reference geometry's walk; the harness "
        "is a constant force, so it carries none of the mode's mass)"),
}

_E_SOLE_PA = gent_youngs_modulus_Pa(SOLE_MATERIAL["shore_a_hardness"].value)
_E_H_PA = hydroelastic_modulus_Pa(_E_SOLE_PA, SOLE_MATERIAL["pad_thickness_m"].value,
                                  SOLE_THICKNESS_M)
#: The sole's normal stiffness flat on the floor, k = E_h A / (h / 2) [N/m].
SOLE_NORMAL_STIFFNESS_N_M = _E_H_PA * SOLE_LENGTH_M * SOLE_WIDTH_M / (0.5 * SOLE_THICKNESS_M)

#: The one table of sole contact constants, each with where it comes from; the
#: modulus and the dissipation are derived from SOLE_MATERIAL (equations S1-S3).
SOLE_CONTACT = {
    "youngs_modulus_Pa": SoleContactValue(
        _E_SOLE_PA, "Pa",
        f"Gent's relation [1] (S1) at Shore A {SOLE_MATERIAL['shore_a_hardness'].value:g}"),
    "hydroelastic_modulus_Pa": SoleContactValue(
        _E_H_PA, "Pa",
        f"E (h/2) / t (S2) [5]: E = {_E_SOLE_PA / 1e6:.3f} MPa, the "
        f"{SOLE_THICKNESS_M * 1e3:g} mm contact box (h/2 = {SOLE_THICKNESS_M * 500:g} mm), "
        f"a {SOLE_MATERIAL['pad_thickness_m'].value * 1e3:g} mm pad. A stiffer 6 mm "
        "Shore A 65 pad (E_h = 5e6 Pa) was tried: its flat-foot slap is not resolved in "
        "time (the peak knee force still rose 5 % per halving of dt at 0.125 ms); the "
        "peaks move +31 % (knee) at E_h x2 (walk-measurements.md, section 2)."),
    "hunt_crossley_dissipation_s_m": SoleContactValue(
        hunt_crossley_dissipation_s_m(SOLE_MATERIAL["restitution"].value,
                                      SOLE_MATERIAL["impact_speed_m_s"].value), "s/m",
        "Hunt-Crossley d = 3 (1 - e) / (2 v) [2] (S3) from SOLE_MATERIAL's restitution "
        "and landing speed. Used by the 'lagged' and 'similar' approximations."),
    "relaxation_time_s": SoleContactValue(
        relaxation_time_s(SOLE_MATERIAL["restitution"].value, SOLE_NORMAL_STIFFNESS_N_M,
                          SOLE_MATERIAL["stance_mass_kg"].value), "s",
        "SAP's linear (Kelvin-Voigt) dissipation c = tau k (S4): the tau that gives the "
        "sole's normal mode (k = E_h A / (h/2) = "
        f"{SOLE_NORMAL_STIFFNESS_N_M:.3g} N/m under SOLE_MATERIAL's stance mass) the "
        "restitution the Hunt-Crossley value is derived from, so that the 'sap' "
        "approximation models the same sole. Used by the 'sap' approximation only "
        "(not the default)."),
    "mu_static": SoleContactValue(1.0, "-", "rubber on dry concrete, static [3]"),
    "mu_dynamic": SoleContactValue(0.8, "-", "rubber on dry concrete, kinetic [3]"),
    "mu_range_low": SoleContactValue(
        0.5, "-",
        "lower end for rubber soles on common dry floors: the slip-resistance criterion "
        "of ANSI A1264.2 (0.5), which dry stone and ceramic floors meet [6]; the hip "
        "peak moves -19 % at mu 0.5 (walk-measurements.md, section 2)"),
    "mu_range_high": SoleContactValue(
        1.0, "-", "upper end: rubber on dry concrete, static [3] (hip peak +16 % at "
        "mu 1.0)"),
}

#: What the SDF's sole collision carries (a walk may override them per run).
SOLE_HYDROELASTIC_MODULUS_PA = SOLE_CONTACT["hydroelastic_modulus_Pa"].value
SOLE_HUNT_CROSSLEY_DISSIPATION_S_M = SOLE_CONTACT["hunt_crossley_dissipation_s_m"].value
SOLE_MU_STATIC = SOLE_CONTACT["mu_static"].value
SOLE_MU_DYNAMIC = SOLE_CONTACT["mu_dynamic"].value
