"""The sole's and a sprung ankle's figures on tiny problems with exact answers."""

import math

import numpy as np
import pytest

from exodrake.machine.geometry import Ankle
from exodrake.walking.sole_figures import (ankle_torque_law_Nm, sole_pitch_range_in_stance_deg,
                                           spring_energy_J, stance_phases)


def test_stance_phases_are_the_runs_of_contact():
    contact = np.array([0, 1, 1, 0, 0, 1, 1, 1, 0, 1], bool)
    assert stance_phases(contact) == [(1, 3), (5, 8), (9, 10)]
    assert stance_phases(np.zeros(4, bool)) == []


def test_sole_pitch_range_is_the_largest_turn_within_one_stance():
    # Two stances: 0.01 rad of turn in the first, 0.03 in the second; the swing
    # between them (0.5 rad) does not count.
    pitch = np.array([0.0, 0.00, 0.01, 0.5, 0.5, 0.02, 0.05, 0.04, 0.5])
    contact = np.array([0, 1, 1, 0, 0, 1, 1, 1, 0], bool)
    assert sole_pitch_range_in_stance_deg(pitch, contact) == pytest.approx(
        math.degrees(0.03), rel=1e-12)
    assert math.isnan(sole_pitch_range_in_stance_deg(pitch, np.zeros(9, bool)))


def test_spring_damper_law_and_energy_by_hand():
    ankle = Ankle(kind="sprung", stiffness_Nm_rad=30.0, damping_Nm_s_rad=2.0,
                  neutral_angle_rad=0.05)
    # 0.1 rad past neutral at the step's start, turning at 0.5 rad/s at its end.
    assert ankle_torque_law_Nm(ankle, np.array([0.15]), np.array([0.5]))[0] == \
        pytest.approx(-30.0 * 0.1 - 2.0 * 0.5, rel=1e-12)
    assert spring_energy_J(ankle, 0.15) == pytest.approx(0.5 * 30.0 * 0.1 ** 2, rel=1e-12)


def test_stop_torque_and_work_by_hand():
    """(A4): the stops' torque is the sole's torque less the spring-damper law at
    each step's start angle (rebuilt from the rates) and end rate; its work is
    that torque times the end rate times dt."""
    from types import SimpleNamespace

    from exodrake.walking.sole_figures import step_stop_torques_Nm, stop_work_J

    ankle = Ankle(kind="sprung", stiffness_Nm_rad=30.0, damping_Nm_s_rad=2.0,
                  neutral_angle_rad=0.05)
    dt, q_initial = 1e-3, 0.2
    rate = np.array([1.0, -2.0, 0.5])  # [rad/s] after each step
    q_start = np.array([0.2, 0.201, 0.199])  # [rad] q+ = q0 + dt v+
    stop = np.array([0.0, 4.0, -1.0])  # [N m]
    law = -30.0 * (q_start - 0.05) - 2.0 * rate
    result = SimpleNamespace(
        time_step_s=dt, ankle_step_rate_rad_s={"left": rate},
        ankle_initial_angle_rad={"left": q_initial},
        joint_loads=SimpleNamespace(step_ankle_torque_Nm={"left": law + stop}))
    np.testing.assert_allclose(step_stop_torques_Nm(result, ankle)["left"], stop,
                               rtol=0, atol=1e-12)
    assert stop_work_J(result, ankle) == pytest.approx((4.0 * -2.0 - 1.0 * 0.5) * dt,
                                                       rel=1e-9)
    rigid = SimpleNamespace(time_step_s=dt, ankle_step_rate_rad_s={})
    assert stop_work_J(rigid, Ankle()) == 0.0
