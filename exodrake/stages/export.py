"""``exodrake export opensim``: the machine, its motion and a run's loads in
OpenSim's formats.

    exodrake export opensim [--geometry FILE] [--patient-mass KG [--patient-height M]]
                            [--samples N] [--crank-speed RAD_S] [--from DIR] --out DIR

Writes into DIR (atomically: on any error nothing is left behind); frames, joints,
constraints and column conventions are those of :mod:`exodrake.interop.opensim`
(OpenSim ground: x forward, y up, z right, origin at the crank pivot A;
p_G = R_x(-pi/2) p_W):

- ``exoskeleton.osim``: the two-leg machine for OpenSim 4, frame welded to ground;
  with ``--patient-mass``, the patient's thigh, shank and foot (the anthropometric
  segments ``exodrake dynamics`` uses) are added to the thigh and shank bodies.
- ``kinematics.mot``: every coordinate [rad] over one revolution on the samples of
  ``exodrake kinematics --samples N`` (default 720), crank at ``--crank-speed``
  from angle 0 at t = 0.
- with ``--from DIR`` (a report folder, or an ``exodrake dynamics`` or
  ``exodrake walk`` folder): for each of its ``dynamics.csv`` (frame fixed) and
  ``walk.csv`` (walking), ``<stage>_joint_loads.sto`` (every joint force the
  table has, on the distal body, in ground axes [N]) and
  ``<stage>_crank_torque.sto`` (the shaft torque about +z of ground [N m]).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from exodrake.ranges import RANGES
from exodrake.machine.anthropometry import PatientConfig, human_segments
from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
from exodrake.outputs import UsageError, atomic_output_dir
from exodrake.stages.kinematics import SAMPLES_RANGE
from exodrake.stages.sdf import source_label

TARGETS = ("opensim",)
DEFAULT_SAMPLES = 720  # exodrake kinematics' default [-]
#: Stage tables --from looks for, and the stage name their .sto files get.
STAGE_TABLES = {"dynamics.csv": "dynamics", "walk.csv": "walk"}


def run(*, out_dir: str | Path, geometry: str | Path = REFERENCE_GEOMETRY_FILE,
        patient: PatientConfig | None = None, samples: int = DEFAULT_SAMPLES,
        crank_speed_rad_s: float = 4.0, from_dir: str | Path | None = None) -> list[str]:
    """Write the OpenSim export into ``out_dir`` (module docstring for the files).

    Parameters
    ----------
    out_dir : folder to write (atomically)
    geometry : leg geometry YAML
    patient : the patient whose segments ride on the thigh and shank, or None
    samples : crank angles over one revolution in kinematics.mot [-]
    crank_speed_rad_s : constant crank rate of the motion [rad/s]
    from_dir : a report, dynamics or walk folder for the .sto loads, or None

    Returns the names of the files written.  Raises :class:`UsageError` on bad
    input (nothing is written then)."""
    from exodrake.interop import opensim as ox
    from exodrake.dynamics.inverse_dynamics import human_body_masses
    from exodrake.machine.topology import sole_body

    geometry_file = Path(geometry)
    leg = load_geometry(geometry_file)
    if not (isinstance(samples, int) and SAMPLES_RANGE[0] <= samples <= SAMPLES_RANGE[1]):
        raise UsageError(f"--samples = {samples!r}: allowed is a whole number in "
                         f"[{SAMPLES_RANGE[0]}, {SAMPLES_RANGE[1]}]")
    RANGES["crank_speed_rad_s"].check("--crank-speed", crank_speed_rad_s)
    tables = {}
    if from_dir is not None:
        from_dir = Path(from_dir)
        if not from_dir.is_dir():
            raise UsageError(f"--from = '{from_dir}': allowed is an existing folder")
        for name, stage in STAGE_TABLES.items():
            if (from_dir / name).is_file():
                tables[stage] = pd.read_csv(from_dir / name)
        if not tables:
            raise UsageError(f"--from = '{from_dir}': it holds neither "
                             f"{' nor '.join(STAGE_TABLES)}; allowed is a report, "
                             "`exodrake dynamics` or `exodrake walk` folder")

    extra, patient_text = None, ""
    if patient is not None:
        segments = human_segments(patient, leg)
        extra = human_body_masses(leg, segments)
        patient_text = (f"Patient {patient.patient_mass_kg:g} kg, {patient.patient_height_m:g} "
                        f"m ({patient.anthropometry}): thigh on <leg>_thigh_FGL, "
                        + ("shank and foot on <leg>_shank_LKM" if sole_body(leg.ankle.kind)
                           == "shank_LKM" else "shank on <leg>_shank_LKM, foot on <leg>_sole")
                        + " (exodrake.dynamics.inverse_dynamics.human_body_masses).")
    osim = ox.osim_text(leg, extra_masses=extra, source=source_label(geometry_file),
                        patient=patient_text)
    time_s, coords = ox.coordinates_over_revolution(leg, samples, crank_speed_rad_s)
    mot = ox.storage_text("kinematics", time_s, coords, comment=(
        f"# exodrake: every coordinate of exoskeleton.osim [rad], {samples} samples over "
        f"one revolution at {crank_speed_rad_s:g} rad/s"))

    written = {"exoskeleton.osim": osim, "kinematics.mot": mot}
    children = ox.joint_children()
    for stage, table in tables.items():
        present = {j: c for j, c in children.items() if f"{j}_Fx_N" in table}
        loads = ox.loads_in_ground(table, present)
        written[f"{stage}_joint_loads.sto"] = ox.storage_text(
            f"{stage}_joint_loads", table["time_s"].to_numpy(float), loads, comment=(
                f"# exodrake {stage}: force on the distal body from the proximal one, "
                "in ground axes (x forward, y up, z right) [N]"))
        written[f"{stage}_crank_torque.sto"] = ox.storage_text(
            f"{stage}_crank_torque", table["time_s"].to_numpy(float),
            {"shaft_A_moment": table["crank_torque_Nm"].to_numpy(float)}, comment=(
                f"# exodrake {stage}: torque on the shaft about +z of ground [N m]"))

    with atomic_output_dir(out_dir) as tmp:
        for name, text in written.items():
            (tmp / name).write_text(text)
    return list(written)
