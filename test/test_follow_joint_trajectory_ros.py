"""client -> slip_guard_node -> sim_cell_node over FollowJointTrajectory, as separate processes over real DDS.

One cell and one guard in front of it take the goals in turn (each starts
where the previous one left the arm); a second guard has no controller.
The plans are test_planning's swings: over 1 s the grasp holds (peak Q_i
0.24 < the target 0.5), over 0.45 s it slips.
"""

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from control_msgs.action import FollowJointTrajectory
from rclpy.action import ActionClient
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from ros_harness import collect, log_text, PARAMS_FILE, spin_until
from test_planning import swing_plan

from msg_bridge.trajectory import trajectory_from_plan
from slip_monitor.commands.closed_loop import SLIP_BOUND
from slip_monitor.joints import stamp_to_ns
from slip_monitor.planning.plan import evaluate_plan, make_plan
from slip_monitor.sim.player import OBJECT_FIELDS

NS = 1_000_000_000
STARTUP_S = 90.0
GOAL_S = 60.0
ARM = [f'joint_{i}' for i in range(1, 7)]
SAFE_S, UNSAFE_S = 1.0, 0.45
# [s] of cell time a stamped goal starts after it is sent: longer than the guard's check and retiming take.
LEAD_S = 3.0
Result = FollowJointTrajectory.Result


def reversed_plan(plan):
    """The plan run backwards: from its last point to its first."""
    t = plan.time_from_start
    return make_plan(plan.joint_names, t[-1] - t[::-1], plan.positions[::-1], -plan.velocities[::-1],
                     plan.accelerations[::-1])


def goal_of(plan, stamp_ns=0):
    return FollowJointTrajectory.Goal(trajectory=trajectory_from_plan(plan, stamp_ns))


def send(ros, client, goal, feedback=None):
    """The goal's handle, once the guard answered it."""
    sent = client.send_goal_async(goal, feedback_callback=feedback)
    spin_until(ros, sent.done, GOAL_S, 'the goal response')
    assert sent.result().accepted
    return sent.result()


def outcome(ros, handle):
    """(status, result) of a goal."""
    result = handle.get_result_async()
    spin_until(ros, result.done, GOAL_S, 'the result')
    return result.result().status, result.result().result


def positions(state):
    values = dict(zip(state.name, state.position))
    return np.array([values[name] for name in ARM])


@pytest.mark.ros
def test_goals_through_the_guard_to_the_cell(ros, processes, tmp_path):
    processes('sim_cell_node', '-r', '__ns:=/fjt')
    processes('slip_guard_node', '-r', '__ns:=/fjt', '--params-file', str(PARAMS_FILE),
              '-p', 'guard.controller_action:=/fjt/follow_joint_trajectory', '-p', 'guard.on_unsafe:=retime')
    processes('slip_guard_node', '-r', '__ns:=/lonely', '--params-file', str(PARAMS_FILE),
              '-p', 'guard.controller_action:=/nobody/follow_joint_trajectory', '-p', 'guard.controller_wait:=0.5')
    states = collect(ros, JointState, '/fjt/joint_states')
    truth = collect(ros, JointState, '/fjt/sim_cell/object')
    guard = ActionClient(ros, FollowJointTrajectory, '/fjt/slip_guard/follow_joint_trajectory')
    lonely = ActionClient(ros, FollowJointTrajectory, '/lonely/slip_guard/follow_joint_trajectory')
    spin_until(ros, lambda: guard.server_is_ready() and lonely.server_is_ready() and states, STARTUP_S,
               'the cell and the guards')

    def refusal(client, goal):
        status, result = outcome(ros, send(ros, client, goal))
        assert status == GoalStatus.STATUS_ABORTED and '\n' not in result.error_string
        return result

    # Refused at once, one line each: unknown joints, a malformed trajectory, no controller behind the guard.
    unknown = goal_of(make_plan(['joint_1', 'elbow'], [0.0, 1.0], [[0.0, 0.0], [0.1, 0.1]]))
    result = refusal(guard, unknown)
    assert result.error_code == Result.INVALID_JOINTS and "'elbow'" in result.error_string
    malformed = goal_of(swing_plan(SAFE_S))
    malformed.trajectory.points[2].time_from_start = malformed.trajectory.points[1].time_from_start
    result = refusal(guard, malformed)
    assert result.error_code == Result.INVALID_GOAL and 'point 2: time_from_start' in result.error_string
    result = refusal(lonely, goal_of(swing_plan(SAFE_S)))
    assert result.error_string.startswith('no controller: /nobody/follow_joint_trajectory did not answer')

    # Safe: forwarded unchanged. The cell runs the goal's own points: its joints are the plan's quintics.
    safe = swing_plan(SAFE_S)
    start_ns = stamp_to_ns(states[-1].header.stamp) + int(LEAD_S * NS)
    feedback = []
    status, result = outcome(ros, send(ros, guard, goal_of(safe, start_ns), feedback.append))
    assert status == GoalStatus.STATUS_SUCCEEDED and result.error_code == Result.SUCCESSFUL, log_text(tmp_path)
    assert feedback and list(feedback[-1].feedback.joint_names) == ARM
    moving = [m for m in states if start_ns <= stamp_to_ns(m.header.stamp) <= start_ns + SAFE_S * NS]
    plan_times = np.array([(stamp_to_ns(m.header.stamp) - start_ns) / NS for m in moving])
    np.testing.assert_allclose([positions(m) for m in moving], evaluate_plan(safe, plan_times)[0], atol=1e-9)

    # Unsafe, retimed: the cell gets a longer trajectory and holds the ball.
    unsafe_back = reversed_plan(swing_plan(UNSAFE_S))
    start_ns = stamp_to_ns(states[-1].header.stamp) + int(LEAD_S * NS)
    status, result = outcome(ros, send(ros, guard, goal_of(unsafe_back, start_ns)))
    assert status == GoalStatus.STATUS_SUCCEEDED, log_text(tmp_path)
    at_planned_end = [m for m in states if stamp_to_ns(m.header.stamp) >= start_ns + UNSAFE_S * NS][0]
    assert np.max(np.abs(positions(at_planned_end) - unsafe_back.positions[-1])) > 1e-3, 'not retimed'
    np.testing.assert_allclose(positions(states[-1]), unsafe_back.positions[-1], atol=1e-9)
    ball = dict(zip(OBJECT_FIELDS, truth[-1].position))
    assert ball['slip_distance'] < SLIP_BOUND

    # Rejected: the result says where and how badly it would slip; the cell never moves.
    set_parameter = AsyncParameterClient(ros, '/fjt/slip_guard').set_parameters(
        [Parameter('guard.on_unsafe', value='reject')])
    spin_until(ros, set_parameter.done, GOAL_S, 'guard.on_unsafe set')
    assert set_parameter.result().results[0].successful
    before = len(states)
    result = refusal(guard, goal_of(swing_plan(UNSAFE_S)))
    assert result.error_code == Result.INVALID_GOAL
    assert result.error_string.startswith('slips at t = ') and 'refused (guard.on_unsafe=reject)' in result.error_string
    np.testing.assert_allclose([positions(m) for m in states[before:]], [positions(states[before])] * (
        len(states) - before), atol=0.0)

    # Canceled by the client once the arm moves: the cell holds where it was.
    slow = swing_plan(4 * SAFE_S)
    rest = positions(states[-1])
    handle = send(ros, guard, goal_of(slow))
    spin_until(ros, lambda: np.max(np.abs(positions(states[-1]) - rest)) > 1e-3, GOAL_S, 'the arm moving')
    cancel = handle.cancel_goal_async()
    spin_until(ros, cancel.done, GOAL_S, 'the cancel response')
    status, _ = outcome(ros, handle)
    assert status == GoalStatus.STATUS_CANCELED
    stopped = len(states)
    spin_until(ros, lambda: len(states) > stopped + 50, GOAL_S, 'joint states after the cancel')
    held = positions(states[stopped])
    np.testing.assert_allclose(positions(states[-1]), held, atol=0.0)
    assert np.max(np.abs(held - slow.positions[-1])) > 1e-2, 'ran to the end instead'

    # Preempted by a newer goal: the first ends as the controller ends it, the second runs. Both start where the
    # arm is (no point at 0) and stop at rest: cubics, gentle enough to pass the check.
    home = safe.positions[0]
    first = send(ros, guard, goal_of(make_plan(ARM, [4.0], [home], [np.zeros(6)])))
    spin_until(ros, lambda: np.max(np.abs(positions(states[-1]) - held)) > 1e-3, GOAL_S, 'the first goal moving')
    second = send(ros, guard, goal_of(make_plan(ARM, [1.0], [home], [np.zeros(6)])))
    status, result = outcome(ros, first)
    # Jazzy's joint_trajectory_controller ends a preempted goal so (its preempt_active_goal)
    assert status == GoalStatus.STATUS_ABORTED and result.error_code == FollowJointTrajectory.Result.INVALID_GOAL
    assert result.error_string == 'Current goal preempted by new incoming action.'
    status, _ = outcome(ros, second)
    assert status == GoalStatus.STATUS_SUCCEEDED
    np.testing.assert_allclose(positions(states[-1]), home, atol=1e-9)
