"""Joint trajectories as joint_trajectory_controller executes them; free of ROS.

:func:`read_joint_trajectory` reads a ``trajectory_msgs/JointTrajectory``
(or anything with the same fields) into arrays; :class:`JointPlan`
interpolates it from the state the joints had when it started: quintic
between points that carry accelerations, cubic with velocities only, linear
with positions only, as joint_trajectory_controller does; before its start
and after its last point it holds.
"""

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BPoly

from slip_monitor.joints import JointNameMap
from slip_monitor.units import NS_PER_S


@dataclass(frozen=True)
class TrajectoryPoints:
    """A trajectory's points in the caller's joint order.

    start: header stamp [s] (0 = start on arrival); times (P,): time from
    start [s]; positions (P, n); velocities, accelerations, efforts (P, n)
    or None when the points carry none.
    """

    start: float
    times: np.ndarray
    positions: np.ndarray
    velocities: object
    accelerations: object
    efforts: object = None


def _duration_s(duration):
    """Seconds of a builtin_interfaces Duration or Time."""
    return duration.sec + duration.nanosec / NS_PER_S


def read_joint_trajectory(msg, joint_names):
    """TrajectoryPoints of a JointTrajectory for joint_names (its joints may come in any order).

    Raises ValueError naming the point and field: unknown or missing joints,
    wrong lengths, non-finite values, times not strictly increasing.
    """
    index = JointNameMap(joint_names).indices(msg.joint_names)
    if not msg.points:
        raise ValueError('trajectory has no points')
    times, fields = [], {'positions': [], 'velocities': [], 'accelerations': [], 'effort': []}
    for k, point in enumerate(msg.points):
        times.append(_duration_s(point.time_from_start))
        if k and times[-1] <= times[-2]:
            raise ValueError(f'point {k}: time_from_start {times[-1]:g} s is not after point {k - 1} '
                             f'({times[-2]:g} s)')
        for field, rows in fields.items():
            values = np.asarray(getattr(point, field), dtype=float)
            if field != 'positions' and values.size == 0:
                rows.append(None)
                continue
            if values.size != len(msg.joint_names):
                raise ValueError(f'point {k}: {field} has {values.size} values for {len(msg.joint_names)} joints')
            if not np.all(np.isfinite(values)):
                raise ValueError(f'point {k}: {field} holds a non-finite value')
            rows.append(values[index])
    arrays = {}
    for field, rows in fields.items():
        given = [row is not None for row in rows]
        if any(given) and not all(given):
            raise ValueError(f'point {given.index(not given[0])}: {field} given at some points only')
        arrays[field] = np.array(rows) if all(given) else None
    arrays['efforts'] = arrays.pop('effort')
    return TrajectoryPoints(start=_duration_s(msg.header.stamp), times=np.array(times), **arrays)


class JointPlan:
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
