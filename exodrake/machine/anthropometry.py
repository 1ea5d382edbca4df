"""The patient's leg as rigid bodies strapped to the exoskeleton: thigh, shank and
foot masses, centres of mass and inertias from a named anthropometric table.

Stage 3 input (geometry -> kinematics -> **model** -> dynamics).  Pure functions of
a :class:`PatientConfig` and a :class:`~exodrake.machine.geometry.LegGeometry`; no Drake.

Segment model
-------------
Each human segment is placed on the exoskeleton body it is strapped to, with the
exoskeleton's joint distances as its length (the patient's own lengths are used
only to warn that the leg does not fit, :func:`fit_warnings`):

thigh
    along the hip-knee line F->L, length l = |FL|, in the thigh link frame
    ``thigh_FGL`` (origin F; :mod:`exodrake.machine.mass_properties`).
shank
    along the knee-foot line L->M, length l = |LM|, in the shank link frame
    ``shank_LKM`` (origin L).  The tables' shank ends at the ankle centre, about
    0.039 H above the sole; here it ends at the foot point M, which
    :func:`~exodrake.machine.mass_properties.sole_pose` puts on the sole plate's top
    face.  The exoskeleton has no ankle joint, so the segment is stretched over
    the ankle height (the model needs the exoskeleton's joint distances).  The
    geometry synthesis instead aims at |LM| = 0.435 m = 0.249 H for H = 1.75 m,
    close to Winter's knee-ankle 0.246 H, i.e. it reads M as the ankle; the
    fit check (:func:`fit_warnings`) follows that reading.  The two readings
    differ by 0.039 H, 16 % of the shank.
foot
    in the sole frame S of :func:`exodrake.machine.mass_properties.sole_pose` (origin at
    the sole plate's centroid, +x along the plate, pointing forward; the plate is
    level at mid-stance), foot length l_foot from the table (Winter: 0.152 H; de
    Leva: the reference subject's foot length scaled by H / H_ref).  The foot lies
    on the plate, centred on it lengthwise (heel at -l_foot/2, toe at +l_foot/2),
    its centre of mass at the table's fraction from the heel end (Winter's
    proximal end, the malleolus, is likewise taken at the rear), and at half the
    ankle height, 0.039 H / 2 (Winter Fig. 4.1), above the plate's top face.
    Winter's foot segment runs malleolus - 2nd metatarsal head, shorter than the
    foot length 0.152 H to which its fractions are applied here, so its radius of
    gyration (and inertia) is somewhat overstated.

Centre of mass at the table's fraction of l from the proximal end (eq. A1);
inertia about the centre of mass from the radii of gyration rho (fractions of l),
in axes (e_long along the segment, e_y the hinge axis, e_n in the sagittal plane
perpendicular to the segment)::

    p_cm = p_prox + c l e_long                                          (A1)
    I_cm = m l^2 (rho_lon^2 e_long e_long^T + rho_ml^2 e_y e_y^T
                  + rho_ap^2 e_n e_n^T)                                 (A2)

The hinge axis y is the body's medio-lateral axis, so ``I_cm[1, 1]``, the only
inertia the planar dynamics sees, uses the radius of gyration for flexion-
extension.  In de Leva's table that is the column about the *transverse*
(medio-lateral) axis; the column about the *sagittal* (antero-posterior) axis
goes to e_n [2].  (The two differ by at most 7 % of rho; the project's
reference sheet prints them as "Rg sagittal" / "Rg transverse".)  Winter's table
gives one radius of gyration, measured for rotation in the sagittal plane [1]:
it is used for both e_y and e_n.  Winter gives no longitudinal radius; we
borrow de Leva's male value for the same segment (thigh 0.149, shank 0.102,
foot 0.124) and say so in the table.  It does not enter the planar dynamics.

Every mass is ``fraction * patient_mass_kg`` and every inertia is proportional to
it, while the centres of mass depend only on geometry and height: the model is
linear in patient mass, so a mass sweep costs two solves
(:func:`human_segments_per_kg`).

References
----------
[1] D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed.,
    Wiley 2009, Table 4.1 (segment parameters, after Dempster) and Fig. 4.1
    (segment lengths as fractions of height H).
[2] P. de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment inertia
    parameters", J. Biomechanics 29(9):1223-1230, 1996, Tables 4 and 1.
Both as transcribed in ``shared/reference/anthropometrics.md``.
"""

# No "from __future__ import annotations": Drake's yaml_load_typed needs real
# field types to load PatientConfig.
import dataclasses
import math

import numpy as np

from exodrake.machine.geometry import LegGeometry
from exodrake.machine.mass_properties import SOLE_THICKNESS_M, MassProperties
from exodrake.outputs import UsageError
from exodrake.ranges import RANGES

SEGMENT_NAMES = ("thigh", "shank", "foot")

PATIENT_MASS_RANGE_KG = (RANGES["patient_mass_kg"].lo, RANGES["patient_mass_kg"].hi)  # [kg]
PATIENT_HEIGHT_RANGE_M = (RANGES["patient_height_m"].lo, RANGES["patient_height_m"].hi)  # [m]
FIT_TOLERANCE = 0.10  # relative leg-length mismatch that triggers a fit warning [-]


@dataclasses.dataclass(frozen=True)
class SegmentParameters:
    """One segment of one table; every length as a fraction of segment length.

    mass_fraction [-] of body mass; com_fraction [-] from the proximal end;
    rg_ml, rg_ap, rg_long [-] radii of gyration about the centre of mass for
    rotation about the medio-lateral (flexion-extension, hinge y), the
    antero-posterior and the longitudinal axis."""

    mass_fraction: float
    com_fraction: float
    rg_ml: float
    rg_ap: float
    rg_long: float


@dataclasses.dataclass(frozen=True)
class AnthropometricTable:
    """A named anthropometric table: segments, foot length and its citation."""

    citation: str
    segments: dict[str, SegmentParameters]
    foot_length_per_height: float  # foot length / standing height [-]
    note: str = ""


#: Winter (2009) Fig. 4.1: segment lengths as fractions of standing height H [-].
WINTER_THIGH_PER_HEIGHT = 0.245  # greater trochanter - knee
WINTER_LEG_PER_HEIGHT = 0.246  # knee - ankle
WINTER_FOOT_LENGTH_PER_HEIGHT = 0.152
WINTER_ANKLE_HEIGHT_PER_HEIGHT = 0.039  # floor - ankle

#: The one table of published segment parameters.  de Leva's percentages are
#: divided by 100; the "sagittal" column (about the antero-posterior axis) is
#: rg_ap and the "transverse" column (about the medio-lateral axis) is rg_ml.
ANTHROPOMETRIC_TABLES: dict[str, AnthropometricTable] = {
    "winter2009": AnthropometricTable(
        citation="Winter 2009, Biomechanics and Motor Control of Human Movement, "
                 "4th ed., Table 4.1 and Fig. 4.1 (Dempster-based)",
        segments={
            # Rg about CoM used for both transverse axes; rg_long borrowed from de
            # Leva 1996 (male), Winter gives none.
            "thigh": SegmentParameters(0.100, 0.433, 0.323, 0.323, 0.149),
            "shank": SegmentParameters(0.0465, 0.433, 0.302, 0.302, 0.102),
            "foot": SegmentParameters(0.0145, 0.50, 0.475, 0.475, 0.124),
        },
        foot_length_per_height=WINTER_FOOT_LENGTH_PER_HEIGHT,
        note="longitudinal radii of gyration borrowed from de Leva 1996 (male)"),
    "deleva1996-male": AnthropometricTable(
        citation="de Leva 1996, J. Biomech. 29(9):1223-1230, Table 4 (male); "
                 "reference subject 1.741 m, 73 kg, foot 0.2581 m",
        segments={
            "thigh": SegmentParameters(0.1416, 0.4095, 0.329, 0.329, 0.149),
            "shank": SegmentParameters(0.0433, 0.4395, 0.246, 0.251, 0.102),
            "foot": SegmentParameters(0.0137, 0.4415, 0.245, 0.257, 0.124),
        },
        foot_length_per_height=0.2581 / 1.741),
    "deleva1996-female": AnthropometricTable(
        citation="de Leva 1996, J. Biomech. 29(9):1223-1230, Table 4 (female); "
                 "reference subject 1.735 m, 61.9 kg, foot 0.2283 m",
        segments={
            "thigh": SegmentParameters(0.1478, 0.3612, 0.364, 0.369, 0.162),
            "shank": SegmentParameters(0.0481, 0.4352, 0.263, 0.267, 0.092),
            "foot": SegmentParameters(0.0129, 0.4014, 0.279, 0.299, 0.139),
        },
        foot_length_per_height=0.2283 / 1.735),
}

DEFAULT_ANTHROPOMETRY = "winter2009"


@dataclasses.dataclass
class PatientConfig:
    """The patient wearing the exoskeleton (both legs the same)."""

    patient_mass_kg: float = math.nan  # body mass, required [kg]
    patient_height_m: float = 1.75  # standing height [m]
    anthropometry: str = DEFAULT_ANTHROPOMETRY  # a key of ANTHROPOMETRIC_TABLES


def _check_range(option: str, value, lo: float, hi: float, unit: str) -> float:
    allowed = f"allowed is a number in [{lo:g}, {hi:g}] {unit}"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise UsageError(f"{option} = {value!r}: {allowed}")
    v = float(value)
    if math.isnan(v):
        raise UsageError(f"{option} = nan (missing): {allowed}")
    if not lo <= v <= hi:
        raise UsageError(f"{option} = {value!r}: {allowed}")
    return v


def anthropometric_table(name: str) -> AnthropometricTable:
    """The table called ``name``; :class:`UsageError` naming the allowed names."""
    if name not in ANTHROPOMETRIC_TABLES:
        raise UsageError(f"--anthropometry = {name!r}: allowed is one of "
                         + ", ".join(ANTHROPOMETRIC_TABLES))
    return ANTHROPOMETRIC_TABLES[name]


def validate_patient(patient: PatientConfig) -> PatientConfig:
    """Check every field; raise :class:`UsageError` naming the command-line option,
    the value and the allowed range.  Returns the patient unchanged."""
    _check_range("--patient-mass", patient.patient_mass_kg, *PATIENT_MASS_RANGE_KG, "kg")
    _check_range("--patient-height", patient.patient_height_m, *PATIENT_HEIGHT_RANGE_M, "m")
    anthropometric_table(patient.anthropometry)
    return patient


def exoskeleton_segment_lengths_m(geometry: LegGeometry) -> dict[str, float]:
    """The exoskeleton's thigh |FL| and shank |LM| [m] (constant: F, L on the
    thigh link, L, M on the shank link)."""
    return {"thigh": float(np.hypot(*geometry.points.L_on_FG.array())),
            "shank": float(np.hypot(*geometry.points.M_on_LK.array()))}


def _segment_on_line(params: SegmentParameters, mass_kg: float, p_prox: np.ndarray,
                     e_long: np.ndarray, length_m: float) -> MassProperties:
    """Eqs. A1-A2 for a segment from p_prox along the in-plane unit vector e_long;
    all vectors are 3-vectors (x, y, z) of the body frame."""
    e_y = np.array([0.0, 1.0, 0.0])
    e_n = np.cross(e_long, e_y)
    rho = length_m * np.array([params.rg_long, params.rg_ml, params.rg_ap])
    axes = np.stack([e_long, e_y, e_n], axis=1)  # columns: principal axes in B
    I_cm = mass_kg * axes @ np.diag(rho ** 2) @ axes.T
    return MassProperties(mass_kg, p_prox + params.com_fraction * length_m * e_long, I_cm)


def human_segments_per_kg(patient_height_m: float, anthropometry: str,
                          geometry: LegGeometry) -> dict[str, MassProperties]:
    """The human segments of one leg for a patient of 1 kg (the per-kg part).

    Multiply ``mass_kg`` and ``I_Bcm_B`` by the patient mass [kg] to get
    :func:`human_segments`; ``p_BoBcm_B`` does not depend on mass.  Frames: thigh
    in ``thigh_FGL``, shank in ``shank_LKM``, foot in the sole frame S."""
    table = anthropometric_table(anthropometry)
    H = _check_range("--patient-height", patient_height_m, *PATIENT_HEIGHT_RANGE_M, "m")
    seg = table.segments

    def in_plane(uv):
        return np.array([uv[0], 0.0, uv[1]])

    out = {}
    for name, end in (("thigh", geometry.points.L_on_FG), ("shank", geometry.points.M_on_LK)):
        d = in_plane(end.array())
        length = float(np.linalg.norm(d))
        out[name] = _segment_on_line(seg[name], seg[name].mass_fraction, np.zeros(3),
                                     d / length, length)
    foot_length = table.foot_length_per_height * H
    heel_S = np.array([-0.5 * foot_length, 0.0,
                       0.5 * SOLE_THICKNESS_M + 0.5 * WINTER_ANKLE_HEIGHT_PER_HEIGHT * H])
    out["foot"] = _segment_on_line(seg["foot"], seg["foot"].mass_fraction, heel_S,
                                   np.array([1.0, 0.0, 0.0]), foot_length)
    return out


def human_segments(patient: PatientConfig, geometry: LegGeometry
                   ) -> dict[str, MassProperties]:
    """Thigh, shank and foot of one leg of ``patient`` (module docstring for the
    model).  Frames: "thigh" in the ``thigh_FGL`` link frame, "shank" in the
    ``shank_LKM`` link frame, "foot" in the sole frame S
    (:func:`exodrake.machine.mass_properties.sole_pose` gives S in the shank frame).
    Masses [kg], centres of mass [m], inertias about the centre of mass [kg m^2]."""
    validate_patient(patient)
    m = float(patient.patient_mass_kg)
    per_kg = human_segments_per_kg(patient.patient_height_m, patient.anthropometry, geometry)
    return {name: MassProperties(m * s.mass_kg, s.p_BoBcm_B.copy(), m * s.I_Bcm_B)
            for name, s in per_kg.items()}


def fit_warnings(patient: PatientConfig, geometry: LegGeometry) -> list[str]:
    """Warnings, one per segment, where the length expected from the patient's
    height (Winter 2009 Fig. 4.1: thigh 0.245 H, leg 0.246 H) differs from the
    exoskeleton's (|FL|, |LM|) by more than 10 % of the expected length.
    Empty when the leg fits."""
    H = float(patient.patient_height_m)
    expected = {"thigh": WINTER_THIGH_PER_HEIGHT * H, "shank": WINTER_LEG_PER_HEIGHT * H}
    exo = exoskeleton_segment_lengths_m(geometry)
    out = []
    for name in ("thigh", "shank"):
        mismatch = (exo[name] - expected[name]) / expected[name]
        if abs(mismatch) > FIT_TOLERANCE:
            out.append(
                f"the leg does not fit: the exoskeleton's {name} is {exo[name]:.3f} m, "
                f"a patient of {H:.2f} m has about {expected[name]:.3f} m "
                f"(Winter 2009 Fig. 4.1), {mismatch * 100:+.0f} % "
                f"(more than {FIT_TOLERANCE * 100:.0f} %)")
    return out
