"""A sprung ankle's bodies, joints and sole frame; a rigid ankle's are unchanged."""

import dataclasses

import numpy as np

from exodrake.machine.geometry import Ankle
from exodrake.machine.mass_properties import (SOLE_THICKNESS_M, ankle_point_in_sole,
                                              sole_mount, sole_pose)
from exodrake.machine.topology import (BODY_NAMES, JOINTS, body_names, leg_joints,
                                       machine_joints)
from tests.helpers import reference_geometry

POSE_TOL_M = 1e-12  # a point placed by construction, recovered through two rotations [m]


def _sprung():
    return dataclasses.replace(reference_geometry(), ankle=Ankle(kind="sprung"))


def test_rigid_ankle_keeps_the_machine_as_it_was():
    assert body_names("rigid") == BODY_NAMES and machine_joints("rigid") == JOINTS
    body, p, pitch = sole_mount(reference_geometry())
    p_ref, pitch_ref = sole_pose(reference_geometry())
    assert body == "shank_LKM" and np.array_equal(p, p_ref) and pitch == pitch_ref


def test_sprung_ankle_adds_a_sole_and_its_joint_per_leg():
    assert len(body_names("sprung")) == len(BODY_NAMES) + 2
    joints = machine_joints("sprung")
    assert len(joints) == len(JOINTS) + 2
    for prefix in ("left_", "right_"):
        ankle = [j for j in joints if j[0] == prefix + "ankle"]
        assert ankle == [(prefix + "ankle", prefix + "shank_LKM", prefix + "sole", "M", prefix)]
    assert leg_joints("sprung")[-1][0] == "ankle"
    body, p, pitch = sole_mount(_sprung())
    assert body == "sole" and np.array_equal(p, np.zeros(3)) and pitch == 0.0


def test_the_ankle_axis_is_centred_on_the_sole_plates_top_face():
    p_SoM_S = ankle_point_in_sole(_sprung())
    np.testing.assert_allclose(p_SoM_S, [0.0, 0.0, SOLE_THICKNESS_M / 2], atol=POSE_TOL_M)
