"""Joint plans as joint_trajectory_controller executes them (slip_monitor.sim.trajectory)."""

import numpy as np
import pytest

from msg_bridge.trajectory import joint_trajectory_message, plan_from_trajectory
from slip_monitor.planning.plan import make_plan
from slip_monitor.sim.trajectory import FollowedPlan, trajectory_points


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
    points = trajectory_points(plan_from_trajectory(msg), ['a', 'b'], 2.0)
    plan = FollowedPlan(points, points.start, np.zeros(2), np.zeros(2))   # a first point at 0 replaces the state
    t = np.linspace(0.0, 1.0, 41)
    np.testing.assert_allclose(plan(2.0 + t), quintic(t)[0], atol=1e-12)
    np.testing.assert_allclose(plan.velocity(2.0 + t), quintic(t)[1], atol=1e-11)
    np.testing.assert_allclose(plan([1.0, 5.0]), [q[0], q[-1]])     # holds before and after


def test_positions_only_are_joined_linearly_from_the_state_at_the_start():
    points = trajectory_points(make_plan(['a'], [1.0, 2.0], [[1.0], [3.0]]), ['a'], 10.0)
    plan = FollowedPlan(points, points.start, np.array([0.0]), np.array([0.0]))
    np.testing.assert_allclose(plan([10.5, 11.0, 11.5, 12.0])[:, 0], [0.5, 1.0, 2.0, 3.0])


@pytest.mark.parametrize('names, times, positions, velocities, words', [
    (['a'], [1.0, 0.5], [[1.0], [2.0]], None, "point 1: time_from_start=0.5 s is not after point 0's 1.0 s"),
    (['a', 'b'], [1.0], [[1.0]], None, 'point 0: positions has 1 values for 2 joints'),
    (['c'], [1.0], [[1.0]], None, "lacks joint 'a'"),
    (['a'], [1.0], [[np.nan]], None, r'point 0: positions\[0\]=nan; expected a finite number'),
    (['a'], [1.0, 2.0], [[1.0], [2.0]], [[0.0], []], 'point 1: velocities given at some points only'),
])
def test_bad_plans_are_named(names, times, positions, velocities, words):
    msg = joint_trajectory_message(0, names, times, np.zeros((len(times), len(names))))
    for k, (point, row) in enumerate(zip(msg.points, positions)):
        point.positions = [float(v) for v in row]
        point.velocities = [] if velocities is None else velocities[k]
    with pytest.raises(ValueError, match=words):
        trajectory_points(plan_from_trajectory(msg), ['a'] if 'b' not in names else ['a', 'b'], 0.0)
