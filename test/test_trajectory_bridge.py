"""JointTrajectory <-> JointPlan and the guard's stamped records (message classes only, no node)."""

import math

import numpy as np
import pytest
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from msg_bridge.joint_state import read_record
from msg_bridge.trajectory import (FORECAST_FIELDS, forecast_record, gripper_command_message,
                                   joint_trajectory_message, plan_from_trajectory, read_gripper_command,
                                   trajectory_from_plan)
from slip_monitor.planning.forecast import Forecast
from slip_monitor.planning.plan import make_plan, PlanError


def test_trajectory_round_trip_keeps_points_fields_and_stamp():
    plan = make_plan(['a', 'b'], [0.0, 0.5, 1.25], [[0, 1], [2, 3], [4, 5]], [[0, 0], [1, 1], []],
                     [[0, 0], [], []], stamp_ns=7_000_000_123, frame_id='base')
    msg = trajectory_from_plan(plan)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 123)
    assert list(msg.points[2].velocities) == [] and msg.points[1].time_from_start.nanosec == 500_000_000
    back = plan_from_trajectory(msg)
    np.testing.assert_array_equal(back.positions, plan.positions)
    np.testing.assert_allclose(back.time_from_start, plan.time_from_start)
    assert back.has_velocities.tolist() == [True, True, False] and back.has_accelerations.tolist() == [True, False,
                                                                                                        False]
    assert back.stamp_ns == plan.stamp_ns and back.frame_id == 'base'


def test_bad_trajectory_names_point_and_field():
    msg = JointTrajectory(joint_names=['a'])
    for sec, value in ((0, 0.0), (2, 1.0), (1, 2.0)):
        point = JointTrajectoryPoint(positions=[value])
        point.time_from_start.sec = sec
        msg.points.append(point)
    with pytest.raises(PlanError, match="point 2: time_from_start=1.0 s is not after point 1's 2.0 s"):
        plan_from_trajectory(msg)


def test_forecast_record_labels_every_number():
    forecast = Forecast(0.25, True, 1e-4, 0.8, math.inf, False, 0.046, 3.1, True, 'plan')
    stamp_ns, values = read_record(forecast_record(5_000_000_000, forecast, 0.3))
    assert stamp_ns == 5_000_000_000 and list(values) == list(FORECAST_FIELDS)
    assert values['max_quality'] == 0.8 and values['time_to_slip'] == math.inf and values['on_plan'] == 1.0
    assert values['horizon'] == 0.3 and values['advice_gap'] == 0.046


def test_gripper_command_reads_back_its_gap_and_force():
    assert read_gripper_command(gripper_command_message(0, 'gap', 0.0431, 25.0), 'gap') == (0.0431, 25.0)
    msg = joint_trajectory_message(0, ['gap', 'other'], [0.5, 1.0], [[0.05, 1.0], [0.04, 2.0]])
    assert read_gripper_command(msg, 'gap') == (0.04, None)      # the last point; no effort: no force limit
    with pytest.raises(PlanError, match="expected the gripper joint 'finger'"):
        read_gripper_command(msg, 'finger')
    msg.points[1].effort = [math.nan, 1.0]
    with pytest.raises(PlanError, match=r'point 1: effort=\[nan, 1.0\]; expected 2 finite values'):
        read_gripper_command(msg, 'gap')
