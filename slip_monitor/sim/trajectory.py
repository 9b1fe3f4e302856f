"""Joint trajectories as joint_trajectory_controller executes them; free of ROS.

:func:`trajectory_points` puts a plan (slip_monitor.planning.plan.JointPlan,
as msg_bridge.trajectory reads it from a ``trajectory_msgs/JointTrajectory``)
into the cell's joint order; :class:`FollowedPlan` interpolates those points
from the state the joints had when the plan started: quintic between points
that carry accelerations, cubic with velocities only, linear with positions
only, as joint_trajectory_controller does; before its start and after its
last point it holds.
"""

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BPoly

from slip_monitor.joints import JointNameMap


@dataclass(frozen=True)
class TrajectoryPoints:
    """A trajectory's points in the caller's joint order.

    start: when it starts [s] (0 = on arrival); times (P,): time from
    start [s]; positions (P, n); velocities, accelerations (P, n) or None
    when the points carry none.
    """

    start: float
    times: np.ndarray
    positions: np.ndarray
    velocities: object
    accelerations: object


def trajectory_points(plan, joint_names, start):
    """TrajectoryPoints of a plan (slip_monitor.planning.plan.JointPlan) for joint_names, starting at start [s].

    The plan's joints may come in any order. Raises ValueError naming what
    the cell cannot follow: a joint it lacks, velocities or accelerations
    at some points only.
    """
    index = JointNameMap(joint_names).indices(plan.joint_names)
    arrays = {}
    for field in ('velocities', 'accelerations'):
        given = getattr(plan, f'has_{field}')
        if given.any() and not given.all():
            raise ValueError(f'point {int(np.flatnonzero(given != given[0])[0])}: {field} given at some points only')
        arrays[field] = getattr(plan, field)[:, index] if given.all() else None
    return TrajectoryPoints(start=float(start), times=plan.time_from_start, positions=plan.positions[:, index],
                            **arrays)


class FollowedPlan:
    """Joint positions over time along a trajectory, from the state at its start.

    points: TrajectoryPoints; start: time the trajectory starts [s] (the
    points' own start, or the arrival time when that is 0); q_now, qd_now
    (n,): the joints then. A first point at time 0 replaces that state.
    """

    def __init__(self, points, start, q_now, qd_now):
        times, columns = points.times, [points.positions]
        if points.velocities is not None:
            columns.append(points.velocities)
            if points.accelerations is not None:
                columns.append(points.accelerations)
        derivatives = np.stack(columns, axis=1)           # (P, order, n)
        if times[0] > 0.0:
            now = np.stack([q_now, qd_now, np.zeros_like(q_now)][:len(columns)])
            times = np.concatenate([[0.0], times])
            derivatives = np.concatenate([now[None], derivatives])
        self.start, self.end = start + times[0], start + times[-1]
        self._hold = derivatives[-1, 0]
        self._curve = None if len(times) < 2 else BPoly.from_derivatives(start + times, derivatives)
        self._rate = None if self._curve is None else self._curve.derivative()

    def __call__(self, t):
        """Joint positions (T, n) at times t (T,) [s]."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self._curve is None:
            return np.repeat(self._hold[None], t.size, axis=0)
        return self._curve(np.clip(t, self.start, self.end))

    def velocity(self, t):
        """Joint velocities (T, n) at times t (T,) [s]; zero outside the plan."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self._curve is None:
            return np.zeros((t.size, self._hold.size))
        inside = ((t >= self.start) & (t <= self.end))[:, None]
        return np.where(inside, self._rate(np.clip(t, self.start, self.end)), 0.0)
