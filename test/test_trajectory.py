"""Joint plans as joint_trajectory_controller executes them (slip_monitor.sim.trajectory)."""

import numpy as np
import pytest

from msg_bridge.trajectory import joint_trajectory_message
from slip_monitor.sim.trajectory import JointPlan, read_joint_trajectory


def quintic(t):
    """A degree-5 polynomial per joint and its two derivatives, by hand."""
    q = np.stack([1 + t - 2 * t**3 + t**5, 0.5 * t**4], axis=-1)
    qd = np.stack([1 - 6 * t**2 + 5 * t**4, 2 * t**3], axis=-1)
    qdd = np.stack([-12 * t + 20 * t**3, 6 * t**2], axis=-1)
    return q, qd, qdd


def test_points_with_accelerations_are_followed_exactly_as_a_quintic():
    times = np.array([0.0, 0.4, 1.0])
    q, qd, qdd = quintic(times)
    msg = joint_trajectory_message(0, ['b', 'a'], times, q[:, ::-1], qd[:, ::-1], qdd[:, ::-1])
    points = read_joint_trajectory(msg, ['a', 'b'])
    plan = JointPlan(points, 2.0, np.zeros(2), np.zeros(2))   # a first point at 0 replaces the state
    t = np.linspace(0.0, 1.0, 41)
    np.testing.assert_allclose(plan(2.0 + t), quintic(t)[0], atol=1e-12)
    np.testing.assert_allclose(plan.velocity(2.0 + t), quintic(t)[1], atol=1e-11)
    np.testing.assert_allclose(plan([1.0, 5.0]), [q[0], q[-1]])     # holds before and after


def test_positions_only_are_joined_linearly_from_the_state_at_the_start():
    msg = joint_trajectory_message(0, ['a'], [1.0, 2.0], [[1.0], [3.0]])
    plan = JointPlan(read_joint_trajectory(msg, ['a']), 10.0, np.array([0.0]), np.array([0.0]))
    np.testing.assert_allclose(plan([10.5, 11.0, 11.5, 12.0])[:, 0], [0.5, 1.0, 2.0, 3.0])


@pytest.mark.parametrize('names, times, positions, words', [
    (['a'], [1.0, 0.5], [[1.0], [2.0]], 'point 1: time_from_start 0.5 s is not after point 0'),
    (['a', 'b'], [1.0], [[1.0]], 'point 0: positions has 1 values for 2 joints'),
    (['c'], [1.0], [[1.0]], "lacks joint 'a'"),
    (['a'], [1.0], [[np.nan]], 'point 0: positions holds a non-finite value'),
])
def test_bad_plans_are_named(names, times, positions, words):
    msg = joint_trajectory_message(0, names, times, np.zeros((len(times), len(names))))
    for point, row in zip(msg.points, positions):
        point.positions = [float(v) for v in row]
    with pytest.raises(ValueError, match=words):
        read_joint_trajectory(msg, ['a'] if 'b' not in names else ['a', 'b'])
