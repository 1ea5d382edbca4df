"""The walk as a Meshcat recording: one self-contained HTML page.

The machine (its SDF visuals) with the patient's thigh, shank and foot drawn on
it (:func:`patient_segment_shapes`, for legibility only: the dynamics uses the
segments' masses and placement from :mod:`exodrake.machine.anthropometry`), replayed from
the configurations a walk kept (``WalkResult.animation_q``), the view following
the frame (:func:`animation_html`).  ``exodrake walk`` writes it as
``animation.html``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from exodrake.machine.anthropometry import PatientConfig
from exodrake.machine.topology import LEGS
from exodrake.machine.geometry import y_rotation

if TYPE_CHECKING:
    from exodrake.walking.config import WalkConfig
    from exodrake.walking.recorder import WalkResult

#: Drawing radii of the patient's thigh and shank in the animation [m]: for
#: legibility only, no computation uses them (the segments' masses, lengths and
#: placement are the dynamics', exodrake.machine.anthropometry).
PATIENT_THIGH_RADIUS_M = 0.07
PATIENT_SHANK_RADIUS_M = 0.05
#: The patient's leg is drawn this far inboard of the exoskeleton leg's plane [m]
#: (the links run beside the leg); in the dynamics it lies in that plane.
PATIENT_INBOARD_OFFSET_M = 0.08
#: Camera of the animation, relative to the point it follows (the frame's pivot A,
#: lowered to mid-leg): from the left, a little ahead and above [m].
CAMERA_OFFSET_M = np.array([0.5, 1.7, 0.25])
CAMERA_TARGET_BELOW_A_M = 0.45


@dataclasses.dataclass
class SegmentShape:
    """One drawn patient segment: a cylinder (along its z axis) or a box, posed in
    the frame of the exoskeleton body that carries it."""

    name: str  # e.g. "left_patient_thigh"
    body: str  # exoskeleton body, e.g. "left_thigh_FGL"
    p_BoGo_B: np.ndarray  # shape centre in the body frame [m] (3,)
    R_BG: np.ndarray  # shape axes in the body frame (3, 3)
    kind: str  # "cylinder" (radius, length) or "box" (x, y, z sizes)
    size_m: tuple  # [m]


def patient_segment_shapes(geometry, patient: PatientConfig) -> list[SegmentShape]:
    """The patient's thigh (hip F to knee L, on the thigh link), shank (knee L to
    the foot point M, on the shank link) and foot (on the sole plate, in the sole
    frame, on the body carrying the sole, :func:`exodrake.machine.mass_properties.sole_mount`:
    the shank, or a sprung ankle's sole; foot length from the
    anthropometric table, width 0.055 H and ankle height 0.039 H, Winter 2009
    Fig. 4.1), as :func:`exodrake.machine.anthropometry.human_segments` places them, drawn
    :data:`PATIENT_INBOARD_OFFSET_M` inboard."""
    from exodrake.machine.anthropometry import (WINTER_ANKLE_HEIGHT_PER_HEIGHT,
                                                anthropometric_table)
    from exodrake.machine.mass_properties import SOLE_THICKNESS_M, sole_mount

    H = patient.patient_height_m
    foot_length = anthropometric_table(patient.anthropometry).foot_length_per_height * H
    ankle_h, foot_w = WINTER_ANKLE_HEIGHT_PER_HEIGHT * H, 0.055 * H
    carrier, p_BSo, pitch = sole_mount(geometry)
    R_BS = y_rotation(pitch)
    out = []
    for leg in LEGS:
        y = -PATIENT_INBOARD_OFFSET_M if leg == "left" else PATIENT_INBOARD_OFFSET_M
        for name, body, end, radius in (
                ("thigh", "thigh_FGL", geometry.points.L_on_FG.array(), PATIENT_THIGH_RADIUS_M),
                ("shank", "shank_LKM", geometry.points.M_on_LK.array(), PATIENT_SHANK_RADIUS_M)):
            d = np.array([end[0], 0.0, end[1]])
            length = float(np.linalg.norm(d))
            a = math.atan2(d[0], d[2])  # z of the shape along d: a rotation about y
            R = y_rotation(a)
            out.append(SegmentShape(f"{leg}_patient_{name}", f"{leg}_{body}",
                                    d / 2 + np.array([0.0, y, 0.0]), R, "cylinder",
                                    (radius, length)))
        centre_S = np.array([0.0, y, 0.5 * SOLE_THICKNESS_M + 0.5 * ankle_h])
        out.append(SegmentShape(f"{leg}_patient_foot", f"{leg}_{carrier}",
                                p_BSo + R_BS @ centre_S, R_BS, "box",
                                (foot_length, foot_w, ankle_h)))
    return out


def animation_html(geometry, config: WalkConfig, result: WalkResult) -> str:
    """The walk replayed into Meshcat (on loopback, an ephemeral port, while it is
    exported) and exported as one
    self-contained HTML page: the machine with the patient's thigh, shank and foot
    on it (:func:`patient_segment_shapes`), and a view that follows the frame: the
    scene is shifted so that the frame's pivot A, lowered by
    :data:`CAMERA_TARGET_BELOW_A_M`, stays where the camera looks, while the floor
    moves past."""
    import gc

    html = _recorded_animation_html(geometry, config, result)
    # Drake's Meshcat must be destroyed on the thread that made it (else it
    # aborts the process): on a Dask worker that is a task thread, not the main
    # one.  Every Drake object of the recording was a local of the call above;
    # collecting their reference cycles here, not later in whichever thread the
    # garbage collector happens to run, destroys the Meshcat on this thread.
    gc.collect()
    return html


def _recorded_animation_html(geometry, config: WalkConfig, result: WalkResult) -> str:
    from pydrake.geometry import Box, Cylinder, Meshcat, MeshcatParams, MeshcatVisualizer, \
        MeshcatVisualizerParams, Role
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from exodrake.model.plant import add_machine

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    machine = add_machine(plant, geometry, closure=config.closure, frame_free=True,
                          finalize=False)
    length = max(3.0, float(result.frame_x_m[-1]) + 1.5)
    plant.RegisterVisualGeometry(plant.world_body(),
                                 RigidTransform([length / 2 - 0.5, 0.0, -0.005]),
                                 Box(length, 1.0, 0.01), "floor",
                                 np.array([0.55, 0.6, 0.55, 1.0]))
    patient = PatientConfig(config.patient_mass_kg, config.patient_height_m,
                            config.anthropometry)
    skin = np.array([0.93, 0.72, 0.58, 0.85])
    for shape in patient_segment_shapes(geometry, patient):
        geometry_shape = (Cylinder(*shape.size_m) if shape.kind == "cylinder"
                          else Box(*shape.size_m))
        plant.RegisterVisualGeometry(
            machine.body(shape.body),
            RigidTransform(RotationMatrix(shape.R_BG), shape.p_BoGo_B), geometry_shape,
            shape.name, skin)
    plant.Finalize()
    # Drake's Meshcat always serves a viewer while it exists; it is only used here
    # to record and export the scene, so it listens on the loopback interface, on
    # a port the system picks (never one a user's own Meshcat wants), for the
    # seconds of the export, and shows no statistics widget in the file.
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0, show_stats_plot=False))
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat,
                                   MeshcatVisualizerParams(role=Role.kIllustration))
    diagram = builder.Build()
    visualizer = [s for s in diagram.GetSystems() if isinstance(s, MeshcatVisualizer)][0]
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    frame_x, frame_z = plant.GetJointByName("frame_x"), plant.GetJointByName("frame_z")
    # Meshcat's orbit controls keep the camera looking at a fixed point of the
    # world, so a moving camera rig turns the view; instead the scene (machine and
    # floor, under /drake) is shifted back by the frame's travel at every recorded
    # time, which keeps the frame centred while the floor passes under it.  The
    # grid and axes, fixed in the viewer, would contradict that: hidden.
    meshcat.SetCameraPose(CAMERA_OFFSET_M, np.zeros(3))
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)
    visualizer.StartRecording(set_transforms_while_recording=False)
    for t, q in zip(result.animation_time_s, result.animation_q):
        context.SetTime(float(t))
        plant.SetPositions(plant_context, q)
        diagram.ForcedPublish(context)
        shift = [-frame_x.get_translation(plant_context), 0.0,
                 CAMERA_TARGET_BELOW_A_M - frame_z.get_translation(plant_context)]
        meshcat.SetTransform("/drake", RigidTransform(shift), time_in_recording=float(t))
    visualizer.StopRecording()
    visualizer.PublishRecording()
    return meshcat.StaticHtml()
