"""sim_cell_node and grip_controller_node as separate processes over real DDS (isolated domain, see conftest)."""

import numpy as np
import pytest
import rclpy
from sensor_msgs.msg import JointState
from ros_harness import collect, spin_until
from trajectory_msgs.msg import JointTrajectory

from msg_bridge.joint_state import joint_state_from_arrays
from msg_bridge.trajectory import joint_trajectory_message
from slip_monitor.joints import stamp_to_ns
from slip_monitor.sim.player import OBJECT_FIELDS

ARM = [f'joint_{i}' for i in range(1, 7)]
GAP_JOINT = 'gripper_finger_gap'
LEVEL = np.radians([0.0, 0.0, 0.0, 0.0, 0.0, -26.0])
STARTUP_S = 60.0


@pytest.mark.ros
def test_cell_node_follows_a_plan_and_publishes_truth_at_250_hz(ros, processes):
    processes('sim_cell_node', '-r', '__ns:=/cell_test')
    states = collect(ros, JointState, '/cell_test/joint_states')
    truth = collect(ros, JointState, '/cell_test/sim_cell/object')
    plan = ros.create_publisher(JointTrajectory, '/cell_test/joint_trajectory', 10)
    spin_until(ros, lambda: len(states) > 50 and plan.get_subscription_count() > 0, STARTUP_S, 'the cell')
    # Joint 1 turns by 0.1 rad over 1 s (cubic: zero velocity at both ends), from the state at arrival.
    plan.publish(joint_trajectory_message(0, ARM, [1.0], [LEVEL + [0.1, 0, 0, 0, 0, 0]], velocities=[np.zeros(6)]))
    sent_at = len(states)
    spin_until(ros, lambda: len(states) > sent_at + 750, 30.0, "3 s of joint states")
    stamps = np.array([stamp_to_ns(m.header.stamp) for m in states]) * 1e-9
    np.testing.assert_allclose(np.diff(stamps), 0.004, atol=1e-6)
    last = dict(zip(states[-1].name, states[-1].position))
    assert last['joint_1'] == pytest.approx(0.1, abs=1e-9)
    assert last[GAP_JOINT] == pytest.approx(0.04765)
    assert list(truth[-1].name) == list(OBJECT_FIELDS)
    values = dict(zip(truth[-1].name, truth[-1].position))
    # A slow turn of the arm does not move the ball against the fingers.
    assert values['slip_distance'] < 1e-6 and values['first_slide'] == -1.0
    assert values['tracking_error'] < 1e-4


@pytest.mark.ros
def test_grip_controller_closes_on_advice_and_the_cell_follows(ros, processes):
    processes('sim_cell_node', '-r', '__ns:=/grip_test')
    processes('grip_controller_node', '-r', '__ns:=/grip_test', '-p', 'grip_controller.hold_time:=0.5',
              '-p', 'use_sim_time:=true')
    states = collect(ros, JointState, '/grip_test/joint_states')
    commands = collect(ros, JointTrajectory, '/grip_test/gripper/joint_trajectory')
    advice = ros.create_publisher(JointState, '/grip_test/grip_advice', 10)
    # Up: the controller reads the advice, has sent its first command, and the cell listens to it.
    spin_until(ros, lambda: len(states) > 50 and advice.get_subscription_count() > 0 and commands
               and ros.count_subscribers('/grip_test/gripper/joint_trajectory') >= 2, STARTUP_S, 'the nodes')

    def gap():
        return dict(zip(states[-1].name, states[-1].position))[GAP_JOINT]

    def advise(value, seconds, done=lambda: False):
        """Send the advice with every joint state for this many seconds of sim time, or until done().

        Returns the stamp [s] of the last advice sent.
        """
        end = len(states) + int(seconds / 0.004)
        stamp_ns = None
        while len(states) < end and not done():
            stamp_ns = stamp_to_ns(states[-1].header.stamp)
            advice.publish(joint_state_from_arrays(stamp_ns, [GAP_JOINT], [value]))
            rclpy.spin_once(ros, timeout_sec=0.02)
        return stamp_ns * 1e-9

    def command_speeds():
        stamps = np.array([stamp_to_ns(c.header.stamp) for c in commands]) * 1e-9
        gaps = np.array([c.points[0].positions[0] for c in commands])
        return np.abs(np.diff(gaps)) / np.maximum(np.diff(stamps), 1e-9)

    # Advice 45.5 mm less the 0.5 mm margin: 45.0 mm, closed to at 50 mm/s at most. Closing takes 53 ms;
    # the 10 s allow for a loaded machine, where this reader lags and the controller may hold on stale advice.
    last_need = advise(0.0455, 10.0, done=lambda: abs(gap() - 0.045) < 1e-9)
    # The commands come on their own topic, which this reader serves after the 250 Hz joint states: the last
    # may still be queued when the cell's gap shows it.
    spin_until(ros, lambda: abs(commands[-1].points[0].positions[0] - 0.045) < 1e-6, 5.0,
               f'the command of 45.0 mm (last: {commands[-1].points[0].positions[0]!r} m)')
    assert gap() == pytest.approx(0.045, abs=1e-9)
    assert command_speeds().max() <= 0.05 * (1 + 1e-6)
    # The need is gone: the grip is held for hold_time (0.5 s of sim time) after it was last seen, then opened.
    switched = last_need
    advise(0.060, 3.0, done=lambda: abs(gap() - 0.04765) < 1e-9)
    assert gap() == pytest.approx(0.04765, abs=1e-9)                  # back to the nominal gap

    def opening():
        return [stamp_to_ns(c.header.stamp) * 1e-9 for c in commands
                if stamp_to_ns(c.header.stamp) * 1e-9 > switched and c.points[0].positions[0] > 0.045 + 1e-6]
    spin_until(ros, opening, 5.0, 'the opening commands')
    # Never before the hold time after the last advice that needed the grip (its stamp: the controller saw it
    # then or later); on a loaded machine the opening may come well after, that it comes is checked above.
    assert opening()[0] >= switched + 0.5 - 0.05, (switched, opening()[0])
