"""Two leg geometries side by side, frame fixed and walking: the figures a
comparison page shows (foot paths, stance speed, sole pitch, pin loads, the
walk's frame height and hip and knee forces), every number computed from the
geometry files.  Used by ``exodrake design`` and ``analyses/compare_geometries.py``.

Frame fixed: :data:`SAMPLES` crank samples at 4 rad/s, the 75 kg / 1.75 m
patient (or the one given); the stance load case is
:func:`exodrake.synthesis.leg.stance_load_case`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from exodrake.dynamics import newton_euler as ne
from exodrake.machine import topology
from exodrake.machine.anthropometry import PatientConfig
from exodrake.machine.gait import gait_metrics, stance_indices
from exodrake.machine.geometry import LegGeometry, load_geometry
from exodrake.machine.kinematics import crank_samples, solve_leg
from exodrake.reporting.plots import new_figure

SAMPLES = 720
PATIENT = PatientConfig(75.0, 1.75)


def frame_fixed(path: Path, patient: PatientConfig = PATIENT) -> dict:
    from exodrake.synthesis.leg import stance_load_case  # the synthesis's load case

    g = load_geometry(path)
    phi = crank_samples(SAMPLES)
    kin = solve_leg(g, phi)
    m = gait_metrics(kin)
    mass = ne.machine_mass_properties(g, patient)
    free = ne.dyad_inverse_dynamics(g, mass, phi)
    pin, pin_name, torque, weight = stance_load_case(g, SAMPLES)
    return {"geometry": g, "kin": kin, "metrics": m, "free": free,
            "stance_pin_N": pin, "stance_pin": pin_name, "stance_torque_Nm": torque,
            "stance_weight_N": weight,
            "free_peaks_N": {j: float(np.max(np.hypot(*F.T)))
                             for j, F in free.joint_force_W_N.items()}}


def walk(path, steps: int, patient: PatientConfig = PATIENT) -> dict:
    """The walk of the geometry file ``path`` (or a :class:`LegGeometry`): its
    result and summary, or (None, None, the reason) if it diverges."""
    from exodrake.stages.walk import make_config
    from exodrake.walking.metrics import walk_summary
    from exodrake.walking.config import WalkDiverged
    from exodrake.walking.simulation import simulate_walk

    g = path if isinstance(path, LegGeometry) else load_geometry(path)
    kin = gait_metrics(solve_leg(g, crank_samples(360)))
    config = make_config(patient, steps=steps)
    try:
        result = simulate_walk(g, config, expected_advance_per_rev_m=2 * kin.step_length_m)
    except WalkDiverged as e:
        return {"result": None, "summary": None, "failure": str(e)}
    return {"result": result, "failure": None,
            "summary": walk_summary(result, config, kin.step_length_m, kin.step_height_m,
                                    kin.ground_stroke_m)}


def _stance_mask(kin):
    mask = np.zeros(SAMPLES, bool)
    mask[stance_indices(kin.p_AoP_W["M"][:, 1])] = True
    return mask


def figures(old: dict, new: dict, walks, new_name: str = "v2", old_name: str = "v1") -> dict:
    """The comparison's figures: file name -> matplotlib figure."""
    figs = {}
    labels = ((f"{old_name} (old)", old, "tab:gray"), (f"{new_name} (new)", new, "tab:blue"))
    fig = new_figure(6.5, 3.2)
    ax = fig.add_subplot()
    for label, d, colour in labels:
        M = d["kin"].p_AoP_W["M"] - d["kin"].p_AoP_W["M"].min(axis=0)
        ax.plot(M[:, 0] * 1e3, M[:, 1] * 1e3, color=colour, label=label)
        s = _stance_mask(d["kin"])
        ax.plot(M[s, 0] * 1e3, M[s, 1] * 1e3, ".", ms=2, color=colour)
    ax.set(xlabel="x from the path's rearmost point [mm]",
           ylabel="z above the lowest point [mm]", aspect="equal",
           title="Foot path M, frame fixed (dots: stance, within 1.5 mm of the lowest)")
    ax.legend()
    figs["foot_paths.svg"] = fig
    deg = np.degrees(crank_samples(SAMPLES))
    for name, title, ylabel, value in (
            ("stance_speed.svg", "Backward foot speed -v_x, 4 rad/s (thick: stance)",
             "-v_x [m/s]", lambda k: -k.v_WP["M"][:, 0]),
            ("sole_pitch.svg", "Sole (shank) pitch phi9 from its stance mean (thick: stance)",
             "pitch [deg]", None)):
        fig = new_figure(6.5, 3.0)
        ax = fig.add_subplot()
        for label, d, colour in labels:
            k, s = d["kin"], _stance_mask(d["kin"])
            if value is None:
                p = np.degrees(np.unwrap(k.phi[9]))
                y = p - p[s].mean()
            else:
                y = value(k)
            ax.plot(deg, y, color=colour, lw=0.8, label=label)
            ax.plot(deg, np.where(s, y, np.nan), color=colour, lw=2.5)
        ax.set(xlabel="crank angle phi1 [deg]", ylabel=ylabel, title=title, xlim=(0, 360))
        ax.legend()
        figs[name] = fig
    joints = [j for j in topology.JOINTS if j[4] == "left_" or j[0] == "shaft_A"]
    names = [j[0] for j in joints]
    fig = new_figure(6.5, 3.2)
    ax = fig.add_subplot()
    x = np.arange(len(names))
    for i, (label, d, colour) in enumerate(labels):
        ax.bar(x + (i - 0.5) * 0.4, [d["free_peaks_N"][n] for n in names], 0.4,
               color=colour, label=label)
    ax.set_xticks(x, [n.replace("left_", "") for n in names], rotation=45)
    ax.set(ylabel="peak |F| [N]", title="Pin forces, frame fixed, no ground load (left leg)")
    ax.legend()
    figs["pin_loads_frame_fixed.svg"] = fig
    if walks is not None:
        for name, title, ylabel, series in (
                ("walk_frame_height.svg", "Walking: frame (pivot A) height", "z [mm]",
                 lambda r: [(r.frame_z_m * 1e3, "")]),
                ("walk_hip_knee.svg", "Walking: hip and knee force (larger of the legs)",
                 "|F| [N]", lambda r: [
                     (np.maximum(np.hypot(r.reaction_F_W["left_hip"][:, 0],
                                          r.reaction_F_W["left_hip"][:, 2]),
                                 np.hypot(r.reaction_F_W["right_hip"][:, 0],
                                          r.reaction_F_W["right_hip"][:, 2])), " hip"),
                     (np.maximum(np.hypot(r.reaction_F_W["left_knee"][:, 0],
                                          r.reaction_F_W["left_knee"][:, 2]),
                                 np.hypot(r.reaction_F_W["right_knee"][:, 0],
                                          r.reaction_F_W["right_knee"][:, 2])), " knee")])):
            fig = new_figure(6.5, 3.0)
            ax = fig.add_subplot()
            for (label, _, colour), w in zip(labels, walks):
                r = w["result"]
                if r is None:
                    continue
                for (y, suffix), ls in zip(series(r), ("-", ":")):
                    ax.plot(r.time_s, y, ls, color=colour, lw=0.7, label=label + suffix)
            ax.set(xlabel="time [s]", ylabel=ylabel, title=title)
            ax.legend()
            figs[name] = fig
    return figs
