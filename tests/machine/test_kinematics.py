"""Closed-form kinematics (exodrake.machine.kinematics) and geometry input checks.

Tiers: rigid-body invariants and derivatives on every test geometry; the assembly
branch convention; each of the paper's equations as printed against its corrected
form (the evidence for docs/errata.md); the reference geometry against the design's
targets; bad geometry input.

Two geometries: the reference (analyses/reference_geometry.yaml, synthesized) and
a hand-made one, :func:`handmade_geometry`, built from a chosen configuration at
phi1 = 0 so that the tests of the machinery do not depend on the synthesis.

Paper notation, mapped to ours: the paper's equations use (x, y) with y vertical;
ours are (x, z), z up, origin at A; a1, a2 = E - B; b1, b2 = D - F; c1, c2 = H - F;
d1, d2 = L - J.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from exodrake.machine.geometry import (
    GeometryError, LegGeometry, Point2, geometry_to_yaml, load_geometry, validate_geometry)
from exodrake.machine.kinematics import (
    AssemblyError, crank_samples, link_lengths_between, solve_dyad, solve_half_angle, solve_leg)
from exodrake.machine.gait import gait_metrics
from tests.helpers import handmade_geometry, reference_geometry

RIGID_TOL_M = 1e-12  # pin distances and ternary shapes [m]
PAPER_EQ_TOL = 1e-12  # residual of an equation that holds, eqs. (1)-(21) [m^2 or m]


# ---------------------------------------------------------------------------
# Test geometries
def _cross(a, b):
    """z-component of a x b for (..., 2) arrays in the x-z plane."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@pytest.fixture(params=["reference", "handmade"])
def geometry(request) -> LegGeometry:
    return reference_geometry() if request.param == "reference" else handmade_geometry()


#: Rigid links: (base point, toward point, third point, field of geometry.points or
#: None for a binary link).  The base line is what the local coordinates refer to.
TERNARY_LINKS = (
    ("B", "C", "D", "D_on_BC"),  # link 2
    ("D", "G", "H", "H_on_DG"),  # link 4
    ("F", "G", "L", "L_on_FG"),  # link 5
    ("F", "I", "J", "J_on_FI"),  # link 6
    ("L", "K", "M", "M_on_LK"),  # link 9
)
PIN_LENGTHS = {("A", "B"): "AB_m", ("B", "C"): "BC_m", ("E", "C"): "CE_m",
               ("D", "G"): "DG_m", ("F", "G"): "FG_m", ("F", "I"): "FI_m",
               ("H", "I"): "HI_m", ("J", "K"): "JK_m", ("L", "K"): "LK_m"}


# ---------------------------------------------------------------------------
# Rigid-body invariants
def test_every_link_keeps_its_length_and_shape(geometry):
    kin = solve_leg(geometry, crank_samples(720))
    for (a, b), field in PIN_LENGTHS.items():
        error = link_lengths_between(kin, a, b) - getattr(geometry.lengths, field)
        assert np.max(np.abs(error)) < RIGID_TOL_M, f"|{a}{b}| drifts by {np.max(np.abs(error))}"
    for base, toward, third, field in TERNARY_LINKS:
        local = getattr(geometry.points, field)
        O, T, P = (kin.p_AoP_W[k] for k in (base, toward, third))
        e = (T - O) / np.linalg.norm(T - O, axis=1)[:, None]
        d = P - O
        # The (u, v) of the third point, v to the left, is the shape, handedness included.
        u, v = np.sum(d * e, axis=1), e[:, 0] * d[:, 1] - e[:, 1] * d[:, 0]
        assert np.max(np.abs(u - local.u_m)) < RIGID_TOL_M, f"{third} on {base}{toward}: u"
        assert np.max(np.abs(v - local.v_m)) < RIGID_TOL_M, f"{third} on {base}{toward}: v"
    for pivot in ("A", "E", "F"):
        p = getattr(geometry.pivots, pivot).array()
        assert np.max(np.abs(kin.p_AoP_W[pivot] - p)) == 0.0


def test_link_angles_are_the_directions_of_their_base_lines(geometry):
    kin = solve_leg(geometry, crank_samples(720))
    for i, (a, b) in enumerate((("A", "B"), ("B", "C"), ("E", "C"), ("D", "G"), ("F", "G"),
                                ("F", "I"), ("H", "I"), ("J", "K"), ("L", "K")), start=1):
        d = kin.p_AoP_W[b] - kin.p_AoP_W[a]
        gap = np.angle(np.exp(1j * (np.arctan2(d[:, 1], d[:, 0]) - kin.phi[i])))
        assert np.max(np.abs(gap)) < 1e-12, f"phi{i} is not the angle of {a}->{b}"


def _assert_relative(finite_difference, exact, tol, what):
    """|fd - exact| <= tol * (largest |exact| over the cycle, at least 1 unit): a
    relative test that stays meaningful where exact crosses zero, and for pivots."""
    scale = max(float(np.max(np.abs(exact))), 1.0)
    error = float(np.max(np.abs(finite_difference - exact)))
    assert error <= tol * scale, f"{what}: error {error:.3g}, scale {scale:.3g}"


@pytest.mark.parametrize("crank_accel_rad_s2", [0.0, 3.0])
def test_velocities_and_accelerations_equal_finite_differences(geometry, crank_accel_rad_s2):
    """Crank phi1(t) = phi0 + w t + a t^2 / 2; central differences in t with
    h = 1e-4 s (truncation ~ h^2, rounding ~ 1e-16 / h^2 = 1e-8 m/s^2)."""
    w, a, h = 4.0, crank_accel_rad_s2, 1e-4  # [rad/s], [rad/s^2], [s]
    phi0 = crank_samples(90)
    kin = solve_leg(geometry, phi0, w, a)
    plus = solve_leg(geometry, phi0 + w * h + 0.5 * a * h * h, w, a)
    minus = solve_leg(geometry, phi0 - w * h + 0.5 * a * h * h, w, a)
    for name in kin.p_AoP_W:
        p_plus, p_0, p_minus = plus.p_AoP_W[name], kin.p_AoP_W[name], minus.p_AoP_W[name]
        _assert_relative((p_plus - p_minus) / (2 * h), kin.v_WP[name], 1e-6, f"v_W{name}")
        _assert_relative((p_plus - 2 * p_0 + p_minus) / h ** 2, kin.a_WP[name], 1e-6,
                         f"a_W{name}")
    for i in range(1, 10):
        # Angle increments, wrapped so that a jump across +-pi is not a rate.
        dphi_plus = np.angle(np.exp(1j * (plus.phi[i] - kin.phi[i])))
        dphi_minus = np.angle(np.exp(1j * (minus.phi[i] - kin.phi[i])))
        _assert_relative((dphi_plus - dphi_minus) / (2 * h), kin.phi_dot[i], 1e-6, f"phi{i}'")
        _assert_relative((dphi_plus + dphi_minus) / h ** 2, kin.phi_ddot[i], 1e-6, f"phi{i}''")


# ---------------------------------------------------------------------------
# Assembly branch
def test_branch_plus_one_puts_the_middle_joint_left_of_p1_to_p2():
    """On random closable dyads, solving with the branch of a known Q gives back
    exactly that Q, and branch +1 means cross(P2 - P1, Q - P1) > 0."""
    rng = np.random.default_rng(20240601)
    zero = np.zeros((1, 2))
    for _ in range(300):
        P1, P2, Q = rng.uniform(-0.5, 0.5, (3, 1, 2))
        l1, l2 = float(np.linalg.norm(Q - P1)), float(np.linalg.norm(Q - P2))
        left = float(_cross(P2 - P1, Q - P1)[0])
        if abs(left) < 1e-3:  # nearly folded: no clear side
            continue
        for branch in (+1, -1):
            out = solve_dyad(P1, zero, zero, l1, P2, zero, zero, l2, branch, "test", [0.0])
            Q_solved = out[6]
            assert _cross(P2 - P1, Q_solved - P1)[0] * branch > 0
            if (left > 0) == (branch > 0):
                assert np.max(np.abs(Q_solved - Q)) < 1e-12


def test_same_sign_of_the_printed_plus_minus_gives_two_different_assemblies():
    """The paper's eq. 13 +/- for phi2 (coefficients eq. 14) and for phi3 (eq. 15) of
    the same dyad ECB: one assembly needs opposite signs (docs/errata.md, E6)."""
    rng = np.random.default_rng(7)
    for _ in range(100):
        B, E, C = rng.uniform(-0.5, 0.5, (3, 2))
        l_BC, l_CE = np.linalg.norm(C - B), np.linalg.norm(C - E)
        a1, a2 = E - B
        A2, B2, C2 = eq14(a1, a2, l_BC, l_CE)
        A3, B3, C3 = eq15(a1, a2, l_BC, l_CE)
        for s in (+1, -1):
            C_from_phi2 = B + l_BC * unit(corrected_eq13(A2, B2, C2, s))
            same = E + l_CE * unit(corrected_eq13(A3, B3, C3, s))
            opposite = E + l_CE * unit(corrected_eq13(A3, B3, C3, -s))
            assert np.max(np.abs(C_from_phi2 - opposite)) < 1e-9
            assert np.max(np.abs(C_from_phi2 - same)) > 1e-6


# ---------------------------------------------------------------------------
# The paper's equations, as printed and corrected.
def unit(angle):
    return np.array([np.cos(angle), np.sin(angle)])


def printed_eq13(A, B, C, s):
    """phi = 2 arctg[(A +/- sqrt(A^2 + B^2 - C^2)) / (B^2 - C^2)], as printed."""
    return 2.0 * np.arctan((A + s * np.sqrt(A * A + B * B - C * C)) / (B * B - C * C))


def corrected_eq13(A, B, C, s):
    """Root of A sin x + B cos x + C = 0: 2 atan[(A +/- sqrt(A^2+B^2-C^2)) / (B - C)]."""
    return 2.0 * np.arctan((A + s * np.sqrt(A * A + B * B - C * C)) / (B - C))


def corrected_eq13_second_form(A, B, C, s):
    """The same root as the product of the roots in tan(x/2): -(B + C)/(A -/+ sqrt(...))."""
    return 2.0 * np.arctan(-(B + C) / (A - s * np.sqrt(A * A + B * B - C * C)))


# Coefficients (A_i, B_i, C_i) of eqs. 14-21, as printed, for A sin(phi_i) + B cos(phi_i) + C.
def eq14(a1, a2, l_BC, l_CE):
    return 2 * a2 * l_BC, 2 * a1 * l_BC, l_CE ** 2 - a1 ** 2 - a2 ** 2 - l_BC ** 2


def eq15(a1, a2, l_BC, l_CE):
    return -2 * a2 * l_CE, -2 * a1 * l_CE, l_BC ** 2 - a1 ** 2 - a2 ** 2 - l_CE ** 2


def eq16(b1, b2, l_FG, l_DG):
    return -2 * b2 * l_DG, -2 * b1 * l_DG, l_FG ** 2 - b1 ** 2 - b2 ** 2 - l_DG ** 2


def eq17_printed(b1, b2, l_FG, l_DG):
    return -2 * b2 * l_FG, -2 * b1 * l_FG, l_DG ** 2 - b1 ** 2 - b2 ** 2 - l_FG ** 2


def eq17_corrected(b1, b2, l_FG, l_DG):
    return +2 * b2 * l_FG, +2 * b1 * l_FG, l_DG ** 2 - b1 ** 2 - b2 ** 2 - l_FG ** 2


def eq18(c1, c2, l_FI, l_HI):
    return 2 * c2 * l_FI, 2 * c1 * l_FI, l_HI ** 2 - c1 ** 2 - c2 ** 2 - l_FI ** 2


def eq19(c1, c2, l_FI, l_HI):
    return -2 * c2 * l_HI, -2 * c1 * l_HI, l_FI ** 2 - c1 ** 2 - c2 ** 2 - l_HI ** 2


def eq20(d1, d2, l_JK, l_LK):
    return 2 * d2 * l_JK, 2 * d1 * l_JK, l_LK ** 2 - d1 ** 2 - d2 ** 2 - l_JK ** 2


def eq21(d1, d2, l_JK, l_LK):
    return -2 * d2 * l_LK, -2 * d1 * l_LK, l_JK ** 2 - d1 ** 2 - d2 ** 2 - l_LK ** 2


@dataclasses.dataclass
class PaperVariables:
    """A closed configuration in the paper's symbols: l_XY [m], phi_i [rad],
    a1..d2 [m] (paper's y = our z)."""

    l: dict
    phi: np.ndarray
    a1: np.ndarray
    a2: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    d1: np.ndarray
    d2: np.ndarray


def paper_variables(geometry: LegGeometry, n: int = 720) -> PaperVariables:
    kin = solve_leg(geometry, crank_samples(n))
    p = kin.p_AoP_W
    L = geometry.lengths
    return PaperVariables(
        l=dict(BC=L.BC_m, CE=L.CE_m, DG=L.DG_m, FG=L.FG_m, FI=L.FI_m, HI=L.HI_m, JK=L.JK_m,
               LK=L.LK_m),
        phi=kin.phi,
        a1=(p["E"] - p["B"])[:, 0], a2=(p["E"] - p["B"])[:, 1],
        b1=(p["D"] - p["F"])[:, 0], b2=(p["D"] - p["F"])[:, 1],
        c1=(p["H"] - p["F"])[:, 0], c2=(p["H"] - p["F"])[:, 1],
        d1=(p["L"] - p["J"])[:, 0], d2=(p["L"] - p["J"])[:, 1])


def _trig(coefficients, phi):
    A, B, C = coefficients
    return A * np.sin(phi) + B * np.cos(phi) + C


#: Each equation of the paper as printed (12 and 17 are wrong), as a residual that
#: is zero on a closed configuration.  Eqs. (1)-(4) are vector equations.
PRINTED_EQUATIONS = {
    1: lambda v: np.hypot(v.l["BC"] * np.cos(v.phi[2]) - v.a1 - v.l["CE"] * np.cos(v.phi[3]),
                          v.l["BC"] * np.sin(v.phi[2]) - v.a2 - v.l["CE"] * np.sin(v.phi[3])),
    2: lambda v: np.hypot(v.l["FG"] * np.cos(v.phi[5]) - v.b1 - v.l["DG"] * np.cos(v.phi[4]),
                          v.l["FG"] * np.sin(v.phi[5]) - v.b2 - v.l["DG"] * np.sin(v.phi[4])),
    3: lambda v: np.hypot(v.l["FI"] * np.cos(v.phi[6]) - v.c1 - v.l["HI"] * np.cos(v.phi[7]),
                          v.l["FI"] * np.sin(v.phi[6]) - v.c2 - v.l["HI"] * np.sin(v.phi[7])),
    4: lambda v: np.hypot(v.l["JK"] * np.cos(v.phi[8]) - v.d1 - v.l["LK"] * np.cos(v.phi[9]),
                          v.l["JK"] * np.sin(v.phi[8]) - v.d2 - v.l["LK"] * np.sin(v.phi[9])),
    5: lambda v: (v.l["BC"] ** 2 - v.a1 ** 2 - v.a2 ** 2 - v.l["CE"] ** 2
                  - 2 * v.a1 * v.l["CE"] * np.cos(v.phi[3])
                  - 2 * v.a2 * v.l["CE"] * np.sin(v.phi[3])),
    6: lambda v: (v.l["CE"] ** 2 - v.l["BC"] ** 2 - v.a1 ** 2 - v.a2 ** 2
                  + 2 * v.a1 * v.l["BC"] * np.cos(v.phi[2])
                  + 2 * v.a2 * v.l["BC"] * np.sin(v.phi[2])),
    7: lambda v: (v.l["FG"] ** 2 - v.b1 ** 2 - v.b2 ** 2 - v.l["DG"] ** 2
                  - 2 * v.b1 * v.l["DG"] * np.cos(v.phi[4])
                  - 2 * v.b2 * v.l["DG"] * np.sin(v.phi[4])),
    8: lambda v: (v.l["DG"] ** 2 - v.b1 ** 2 - v.b2 ** 2 - v.l["FG"] ** 2
                  + 2 * v.b1 * v.l["FG"] * np.cos(v.phi[5])
                  + 2 * v.b2 * v.l["FG"] * np.sin(v.phi[5])),
    9: lambda v: (v.l["FI"] ** 2 - v.c1 ** 2 - v.c2 ** 2 - v.l["HI"] ** 2
                  - 2 * v.c1 * v.l["HI"] * np.cos(v.phi[7])
                  - 2 * v.c2 * v.l["HI"] * np.sin(v.phi[7])),
    10: lambda v: (v.l["HI"] ** 2 - v.c1 ** 2 - v.c2 ** 2 - v.l["FI"] ** 2
                   + 2 * v.c1 * v.l["FI"] * np.cos(v.phi[6])
                   + 2 * v.c2 * v.l["FI"] * np.sin(v.phi[6])),
    11: lambda v: (v.l["LK"] ** 2 - v.d1 ** 2 - v.d2 ** 2 - v.l["JK"] ** 2
                   + 2 * v.d1 * v.l["JK"] * np.cos(v.phi[8])
                   + 2 * v.d2 * v.l["JK"] * np.sin(v.phi[8])),
    12: lambda v: (v.l["JK"] ** 2 - v.d1 ** 2 - v.d2 ** 2 + v.l["LK"] ** 2  # sic: + l_LK^2
                   - 2 * v.d1 * v.l["LK"] * np.cos(v.phi[9])
                   - 2 * v.d2 * v.l["LK"] * np.sin(v.phi[9])),
    14: lambda v: _trig(eq14(v.a1, v.a2, v.l["BC"], v.l["CE"]), v.phi[2]),
    15: lambda v: _trig(eq15(v.a1, v.a2, v.l["BC"], v.l["CE"]), v.phi[3]),
    16: lambda v: _trig(eq16(v.b1, v.b2, v.l["FG"], v.l["DG"]), v.phi[4]),
    17: lambda v: _trig(eq17_printed(v.b1, v.b2, v.l["FG"], v.l["DG"]), v.phi[5]),
    18: lambda v: _trig(eq18(v.c1, v.c2, v.l["FI"], v.l["HI"]), v.phi[6]),
    19: lambda v: _trig(eq19(v.c1, v.c2, v.l["FI"], v.l["HI"]), v.phi[7]),
    20: lambda v: _trig(eq20(v.d1, v.d2, v.l["JK"], v.l["LK"]), v.phi[8]),
    21: lambda v: _trig(eq21(v.d1, v.d2, v.l["JK"], v.l["LK"]), v.phi[9]),
}
PRINTED_WRONG = {12, 17}


@pytest.mark.parametrize("number", sorted(set(PRINTED_EQUATIONS) - PRINTED_WRONG))
def test_paper_equation_holds_as_printed_on_closed_configurations(geometry, number):
    residual = PRINTED_EQUATIONS[number](paper_variables(geometry))
    assert np.max(np.abs(residual)) < PAPER_EQ_TOL


def test_printed_eq12_fails_on_closed_configurations_corrected_holds(geometry):
    """Eq. 12 prints + l_LK^2; squaring eq. 4 for phi9 gives - l_LK^2 (erratum E3)."""
    v = paper_variables(geometry)
    printed = PRINTED_EQUATIONS[12](v)
    corrected = printed - 2 * v.l["LK"] ** 2
    assert np.max(np.abs(corrected)) < PAPER_EQ_TOL
    # Off by exactly 2 l_LK^2 everywhere, so never satisfied.
    assert np.allclose(printed, 2 * v.l["LK"] ** 2, rtol=0, atol=PAPER_EQ_TOL)
    # Eq. 21's C9 carries - l_LK^2: eq. 21 in eq. 13's form is the corrected eq. 12.
    assert np.max(np.abs(PRINTED_EQUATIONS[21](v) - corrected)) < PAPER_EQ_TOL


def test_printed_eq17_coefficients_fail_eq8_corrected_hold(geometry):
    """Eq. 17 prints A5 = -2 b2 l_FG, B5 = -2 b1 l_FG; eq. 8 has + (erratum E2)."""
    v = paper_variables(geometry)
    assert np.max(np.abs(PRINTED_EQUATIONS[8](v))) < PAPER_EQ_TOL  # eq. 8 itself is right
    printed = _trig(eq17_printed(v.b1, v.b2, v.l["FG"], v.l["DG"]), v.phi[5])
    corrected = _trig(eq17_corrected(v.b1, v.b2, v.l["FG"], v.l["DG"]), v.phi[5])
    assert np.max(np.abs(corrected)) < PAPER_EQ_TOL
    assert np.min(np.abs(printed - corrected)) > 0.0
    assert np.median(np.abs(printed)) > 1e-4  # [m^2], vs 1e-12 for the corrected
    # Solving with the printed coefficients gives phi5 + pi: G reflected through F,
    # which does not close the dyad.
    A5, B5, C5 = eq17_printed(v.b1, v.b2, v.l["FG"], v.l["DG"])
    for s in (+1, -1):
        phi5_printed = corrected_eq13(A5, B5, C5, s)
        phi5 = corrected_eq13(*eq17_corrected(v.b1, v.b2, v.l["FG"], v.l["DG"]), s)
        assert np.max(np.abs(np.angle(np.exp(1j * (phi5_printed + np.pi - phi5))))) < 1e-9
        residual_eq8 = PRINTED_EQUATIONS[8](dataclasses.replace(
            v, phi=np.vstack([v.phi[:5], phi5_printed[None], v.phi[6:]])))
        assert np.min(np.abs(residual_eq8)) > 1e-6


def test_printed_eq13_does_not_solve_eq5_corrected_does(geometry):
    """Eq. 13 with the printed denominator B^2 - C^2 against B - C (erratum E1),
    on phi3 of dyad ECB (coefficients eq. 15, equation eq. 5)."""
    v = paper_variables(geometry)
    A3, B3, C3 = eq15(v.a1, v.a2, v.l["BC"], v.l["CE"])
    for s in (+1, -1):
        with np.errstate(invalid="ignore"):
            ok = PRINTED_EQUATIONS[5](dataclasses.replace(
                v, phi=np.vstack([v.phi[:3], corrected_eq13(A3, B3, C3, s)[None], v.phi[4:]])))
            bad = PRINTED_EQUATIONS[5](dataclasses.replace(
                v, phi=np.vstack([v.phi[:3], printed_eq13(A3, B3, C3, s)[None], v.phi[4:]])))
        assert np.max(np.abs(ok)) < PAPER_EQ_TOL
        assert np.mean(np.abs(bad) > 1e-6) > 0.99, "the printed eq. 13 solves eq. 5"


def test_printed_eq13_is_not_scale_invariant_corrected_is():
    """An angle cannot change when every length is scaled; the printed eq. 13
    (m^2 over m^4) does: the dimensional argument of erratum E1, numerically."""
    rng = np.random.default_rng(3)
    P1, P2, Q = rng.uniform(-0.5, 0.5, (3, 200, 2))
    l1, l2 = np.linalg.norm(Q - P1, axis=1), np.linalg.norm(Q - P2, axis=1)
    for scale in (0.1, 10.0):
        for s in (+1, -1):
            A, B, C = (2 * (P2 - P1)[:, 1] * l1, 2 * (P2 - P1)[:, 0] * l1,
                       l2 ** 2 - l1 ** 2 - np.sum((P2 - P1) ** 2, axis=1))
            k2 = scale ** 2  # A, B, C are lengths squared
            assert np.allclose(corrected_eq13(A, B, C, s),
                               corrected_eq13(k2 * A, k2 * B, k2 * C, s), rtol=0, atol=1e-9)
            assert not np.allclose(printed_eq13(A, B, C, s),
                                   printed_eq13(k2 * A, k2 * B, k2 * C, s), atol=1e-3)


def test_corrected_eq13_forms_agree_and_second_survives_b_equal_c():
    rng = np.random.default_rng(11)
    A, B, C = rng.uniform(-1.0, 1.0, (3, 1000))
    closable = A * A + B * B - C * C > 1e-6
    A, B, C = A[closable], B[closable], C[closable]
    for s in (+1, -1):
        x1, x2 = corrected_eq13(A, B, C, s), corrected_eq13_second_form(A, B, C, s)
        assert np.max(np.abs(np.angle(np.exp(1j * (x1 - x2))))) < 1e-9
        assert np.max(np.abs(A * np.sin(x1) + B * np.cos(x1) + C)) < 1e-12
        # exodrake.machine.kinematics.solve_half_angle is that root, sign for sign.
        x, _ = solve_half_angle(A, B, C, s)
        assert np.max(np.abs(np.angle(np.exp(1j * (x - x1))))) < 1e-9
    # At B = C the first form divides by zero (root x = pi); the second does not.
    A, B = np.array([0.3, -0.7]), np.array([0.2, 0.5])
    for s in (+1, -1):
        x, _ = solve_half_angle(A, B, B, s)
        assert np.all(np.isfinite(x))
        assert np.max(np.abs(A * np.sin(x) + B * np.cos(x) + B)) < 1e-12


# ---------------------------------------------------------------------------
# Hip and knee angles: definitions against a hand-placed leg.
def _leg_with_angles(hip_deg: float, knee_flexion_deg: float):
    """Positions of F, L, M for a thigh at hip_deg from the downward vertical
    (+ forward) and a shank knee_flexion_deg further back (+ = flexed, foot behind
    the thigh line, as in human gait)."""
    def down(angle_deg):
        a = math.radians(angle_deg)
        return np.array([[math.sin(a), -math.cos(a)]])

    F = np.array([[0.1, -0.2]])
    L = F + 0.42 * down(hip_deg)
    M = L + 0.43 * down(hip_deg - knee_flexion_deg)
    return {"F": F, "L": L, "M": M}


def _kinematics_of_points(points):
    from exodrake.machine.kinematics import LegKinematics

    return LegKinematics(np.zeros(1), points, {}, {}, np.zeros((10, 1)), np.zeros((10, 1)),
                         np.zeros((10, 1)), {})


def test_hip_angle_is_thigh_from_downward_vertical_positive_forward():
    kin = _kinematics_of_points(_leg_with_angles(hip_deg=20.0, knee_flexion_deg=0.0))
    assert kin.hip_angle_deg[0] == pytest.approx(20.0, abs=1e-12)


def test_knee_angle_is_positive_in_flexion_foot_behind_the_thigh_line():
    """kinematics.LegKinematics.knee_angle_deg says '+ when the foot swings back
    (flexion)'; with x forward that is the foot behind (-x of) the thigh line."""
    kin = _kinematics_of_points(_leg_with_angles(hip_deg=10.0, knee_flexion_deg=30.0))
    assert kin.knee_angle_deg[0] == pytest.approx(30.0, abs=1e-12)


def knee_flexion_deg(kin) -> np.ndarray:
    """Knee flexion from positions, independent of exodrake.machine.kinematics [deg]: angle
    from the thigh line F->L to the shank line L->M, + when the foot is behind."""
    t = kin.p_AoP_W["L"] - kin.p_AoP_W["F"]
    s = kin.p_AoP_W["M"] - kin.p_AoP_W["L"]
    return np.degrees(np.arctan2(s[:, 0] * t[:, 1] - s[:, 1] * t[:, 0], np.sum(s * t, axis=1)))


# ---------------------------------------------------------------------------
# The reference geometry against the design targets.
def test_reference_geometry_meets_the_gait_targets():
    kin = solve_leg(reference_geometry(), crank_samples(720))
    m = gait_metrics(kin)
    assert m.step_height_m == pytest.approx(0.050, abs=0.002)
    # The paper's 150 mm of frame advance per half revolution, on M's stance of
    # half a revolution (the ovoid itself is longer: its lift-off and touch-down).
    assert m.stance_length_m * 180.0 / m.stance_angle_deg == pytest.approx(0.150, rel=0.03)
    assert m.stance_angle_deg >= 180.0 and m.step_length_m > 0.150
    assert m.stance_fraction >= 0.40  # flat within 5 mm over >= 40 % of the cycle
    assert m.min_transmission_angle_deg >= 30.0
    assert 8.0 <= m.hip_range_deg <= 30.0
    thigh = link_lengths_between(kin, "F", "L")[0]
    shank = link_lengths_between(kin, "L", "M")[0]
    assert 0.40 <= thigh <= 0.45
    assert 0.40 <= shank <= 0.47
    # Foot moves backwards in stance, so a positive crank rate walks forwards (+x).
    assert m.stance_dx_m < 0.0


def test_reference_knee_flexes_in_swing_without_hyperextension():
    """Knee range 15-60 deg and no hyperextension beyond 5 deg, with flexion taken
    from positions (knee_flexion_deg), not from LegKinematics.knee_angle_deg."""
    kin = solve_leg(reference_geometry(), crank_samples(720))
    knee = knee_flexion_deg(kin)
    assert 15.0 <= knee.max() - knee.min() <= 60.0
    assert knee.min() >= -5.0, f"hyperextends to {knee.min():.1f} deg"


# ---------------------------------------------------------------------------
# Bad geometry input.
@pytest.fixture
def geometry_yaml() -> str:
    return geometry_to_yaml(handmade_geometry())


def _replace_line(text: str, key: str, new_value: str | None) -> str:
    """Set (or, with None, delete) the first line whose key is ``key``."""
    lines = text.splitlines()
    i = next(k for k, line in enumerate(lines) if line.strip().startswith(f"{key}:"))
    indent = lines[i][:len(lines[i]) - len(lines[i].lstrip())]
    if new_value is None:
        del lines[i]
    else:
        lines[i] = f"{indent}{key}: {new_value}"
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("key, value, match", [
    ("CE_m", "0.0", r"'lengths\.CE_m' = 0\.0: must be > 0"),
    ("AB_m", "-0.03", r"'lengths\.AB_m' = -0\.03: must be > 0"),
    ("LK_m", ".nan", r"'lengths\.LK_m' = nan is missing or NaN"),
    ("width_m", "0", r"'profile\.width_m' = 0\.0: must be > 0"),
    ("ECB", "2", r"'branches\.ECB' = 2: allowed values are \+1 or -1"),
    ("JKL", "0", r"'branches\.JKL' = 0: allowed values are \+1 or -1"),
])
def test_bad_geometry_value_names_the_field(tmp_path, geometry_yaml, key, value, match):
    path = tmp_path / "bad.yaml"
    path.write_text(_replace_line(geometry_yaml, key, value))
    with pytest.raises(GeometryError, match=match):
        load_geometry(path)


def test_missing_geometry_key_names_the_field(tmp_path, geometry_yaml):
    path = tmp_path / "missing.yaml"
    path.write_text(_replace_line(geometry_yaml, "HI_m", None))
    with pytest.raises(GeometryError, match=r"'lengths\.HI_m' = nan is missing"):
        load_geometry(path)


def test_unknown_geometry_key_is_an_error_naming_it(tmp_path, geometry_yaml):
    path = tmp_path / "unknown.yaml"
    path.write_text(geometry_yaml.replace("  AB_m:", "  AC_m: 0.1\n  AB_m:", 1))
    with pytest.raises(GeometryError, match=r"'lengths\.AC_m' is unknown: allowed keys here are AB_m"):
        load_geometry(path)


def test_non_number_geometry_value_names_the_field(tmp_path, geometry_yaml):
    path = tmp_path / "text.yaml"
    path.write_text(_replace_line(geometry_yaml, "CE_m", "abc"))
    with pytest.raises(GeometryError, match=r"CE_m"):
        load_geometry(path)


def test_crank_pivot_must_be_the_origin():
    g = handmade_geometry()
    g.pivots.A = Point2(0.01, 0.0)
    with pytest.raises(GeometryError, match=r"'pivots\.A' = \(0\.01, 0\.0\)"):
        validate_geometry(g)


def _first_failure_rad(distance_m: np.ndarray, l1: float, l2: float, phi: np.ndarray) -> float:
    """First crank angle at which |P2 - P1| leaves [|l1 - l2|, l1 + l2]."""
    fails = (distance_m > l1 + l2) | (distance_m < abs(l1 - l2))
    assert np.any(fails) and not fails[0], "test set-up: pick a link that fails later"
    return float(phi[np.argmax(fails)])


def test_short_coupler_fails_at_dyad_ECB_naming_the_first_crank_angle():
    g = handmade_geometry()
    phi = crank_samples(720)
    # |B - E| over the turn, from the crank alone.
    B = g.lengths.AB_m * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    distance = np.linalg.norm(B - g.pivots.E.array(), axis=1)
    short = dataclasses.replace(g, lengths=dataclasses.replace(
        g.lengths, BC_m=distance.max() - g.lengths.CE_m - 0.0005))
    expected = _first_failure_rad(distance, short.lengths.BC_m, short.lengths.CE_m, phi)
    with pytest.raises(AssemblyError, match=rf"dyad ECB cannot assemble at crank angle "
                                            rf"{expected:.6f} rad") as error:
        solve_leg(short, phi)
    assert error.value.dyad == "ECB" and error.value.crank_angle_rad == expected


def test_short_shank_link_fails_at_dyad_JKL_naming_the_first_crank_angle():
    g = handmade_geometry()
    phi = crank_samples(720)
    kin = solve_leg(g, phi)  # J and L do not depend on l_LK
    distance = link_lengths_between(kin, "J", "L")
    short = dataclasses.replace(g, lengths=dataclasses.replace(
        g.lengths, LK_m=distance.max() - g.lengths.JK_m - 0.002))
    expected = _first_failure_rad(distance, short.lengths.JK_m, short.lengths.LK_m, phi)
    with pytest.raises(AssemblyError, match=rf"dyad JKL cannot assemble at crank angle "
                                            rf"{expected:.6f} rad"):
        solve_leg(short, phi)
