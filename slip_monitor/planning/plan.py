"""A planned joint trajectory and how a trajectory controller turns it into q, q_d, q_dd.

A plan is what ``trajectory_msgs/JointTrajectory`` carries: joint names
and points, each with positions, optional velocities and accelerations,
and its time from the start. :func:`sample_plan` evaluates it the way
ros2_controllers' ``joint_trajectory_controller`` interpolates between two
points (its ``interpolate_between_points``, "splines" method):

- both points carry velocities and accelerations: the quintic matching
  position, velocity and acceleration at both ends;
- both carry velocities only: the cubic matching position and velocity;
- otherwise: a straight line (constant velocity, zero acceleration).

A plan of positions only has no acceleration worth the name under the
controller's straight lines, so it is evaluated with the offline smoothing
spline of the model (3.8.1) instead; the result says which was used.
Beyond the last point the controller holds the last position.

Times are seconds from the plan's start (its header stamp); positions in
the joints' units (rad, m for the finger gap).
"""

from dataclasses import dataclass
import math

import numpy as np

from slip_monitor.model.smoothing import fit_joint_splines
from slip_monitor.units import NS_PER_S

QUINTIC, CUBIC, LINEAR = 'quintic', 'cubic', 'linear'
SMOOTHING_SPLINE = 'smoothing spline'
# Points a smoothing spline needs (a cubic with free ends and a roughness term).
SPLINE_MIN_POINTS = 3
# time_from_start as the message holds it: whole seconds and nanoseconds.
TIME_RESOLUTION = 1.0 / NS_PER_S


class PlanError(ValueError):
    """A plan that cannot be evaluated; the message names the point and field."""


@dataclass(frozen=True)
class JointPlan:
    """A JointTrajectory as arrays.

    joint_names: n names; time_from_start (N,) [s] strictly increasing;
    positions (N, n); velocities, accelerations (N, n) with zeros where a
    point carries none, as has_velocities / has_accelerations (N,) say;
    stamp_ns: header stamp [ns of ROS time], 0 = "start now";
    frame_id: header frame, kept for the round trip; smoothing_pct: the
    smoothing spline's tolerance for a positions-only plan [% of each
    joint's range] (0 interpolates its points).
    """

    joint_names: tuple
    time_from_start: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    has_velocities: np.ndarray
    has_accelerations: np.ndarray
    stamp_ns: int = 0
    frame_id: str = ''
    smoothing_pct: float = 0.0

    @property
    def duration(self):
        """time_from_start of the last point [s]."""
        return float(self.time_from_start[-1])

    @property
    def n_points(self):
        return int(self.time_from_start.size)


def _check_values(name, values, n_points, n_joints):
    for k in range(n_points):
        row = values[k]
        if row is None or len(row) == 0:
            continue
        if len(row) != n_joints:
            raise PlanError(f'point {k}: {name} has {len(row)} values for {n_joints} joints')
        bad = [j for j, v in enumerate(row) if not (isinstance(v, (int, float)) and math.isfinite(v))]
        if bad:
            raise PlanError(f'point {k}: {name}[{bad[0]}]={row[bad[0]]!r}; expected a finite number')


def make_plan(joint_names, time_from_start, positions, velocities=None, accelerations=None, stamp_ns=0,
              frame_id='', smoothing_pct=0.0):
    """Check and build a :class:`JointPlan`; PlanError names the point and field of the first fault.

    joint_names: n distinct names; time_from_start: N times [s];
    positions: N rows of n values; velocities, accelerations: None, or N
    rows each empty (the point carries none) or of n values.

    >>> make_plan(['a'], [0.0, 1.0], [[0.0], [1.0]]).has_velocities.tolist()
    [False, False]
    """
    names = tuple(joint_names)
    if not names:
        raise PlanError('joint_names is empty; expected the planned joints')
    for j, name in enumerate(names):
        if not isinstance(name, str) or not name:
            raise PlanError(f'joint_names[{j}]={name!r}; expected a joint name')
        if name in names[:j]:
            raise PlanError(f'joint_names[{j}]={name!r} appears twice')
    times = list(time_from_start)
    n_points, n_joints = len(times), len(names)
    if n_points < 1:
        raise PlanError('points is empty; expected at least one point')
    fields = {'positions': positions, 'velocities': velocities, 'accelerations': accelerations}
    for name, rows in fields.items():
        if rows is None:
            fields[name] = rows = [[]] * n_points
        if len(rows) != n_points:
            raise PlanError(f'{name} has {len(rows)} rows for {n_points} points')
        _check_values(name, rows, n_points, n_joints)
    for k, t in enumerate(times):
        if not (isinstance(t, (int, float)) and math.isfinite(t) and t >= 0):
            raise PlanError(f'point {k}: time_from_start={t!r}; expected a finite time >= 0 [s]')
        if k and t <= times[k - 1]:
            raise PlanError(f'point {k}: time_from_start={t!r} s is not after point {k - 1}\'s {times[k - 1]!r} s')
    for k, row in enumerate(fields['positions']):
        if len(row) == 0:
            raise PlanError(f'point {k}: positions is empty; expected {n_joints} values')
    has = {name: np.array([len(row) > 0 for row in rows]) for name, rows in fields.items()}
    for k in np.flatnonzero(has['accelerations'] & ~has['velocities']):
        raise PlanError(f'point {k}: accelerations without velocities; the controller needs both')
    arrays = {name: np.array([row if len(row) else [0.0] * n_joints for row in rows], dtype=float)
              for name, rows in fields.items()}
    return JointPlan(joint_names=names, time_from_start=np.array(times, dtype=float), positions=arrays['positions'],
                     velocities=arrays['velocities'], accelerations=arrays['accelerations'],
                     has_velocities=has['velocities'], has_accelerations=has['accelerations'],
                     stamp_ns=int(stamp_ns), frame_id=str(frame_id), smoothing_pct=float(smoothing_pct))


def with_start_state(plan, positions, velocities=None, accelerations=None):
    """The plan as the controller runs it from a current state: a point at t = 0 when the first is later.

    positions, velocities, accelerations: (n,) current state in plan joint
    order (velocities and accelerations default to rest). A plan whose first
    point is at 0 starts there and ignores the current state.
    """
    if plan.time_from_start[0] <= 0.0:
        return plan
    n = len(plan.joint_names)
    state = [np.zeros(n) if v is None else np.asarray(v, dtype=float) for v in (positions, velocities, accelerations)]
    for name, value in zip(('positions', 'velocities', 'accelerations'), state):
        if value.shape != (n,) or not np.all(np.isfinite(value)):
            raise PlanError(f'current state: {name} shape {value.shape}; expected ({n},) finite values')
    rows = {'positions': [state[0]], 'velocities': [state[1]], 'accelerations': [state[2]]}
    for name in rows:
        values, carried = getattr(plan, name), getattr(plan, f'has_{name}', None)
        rows[name] += [values[k] if carried is None or carried[k] else [] for k in range(plan.n_points)]
    return make_plan(plan.joint_names, np.r_[0.0, plan.time_from_start], rows['positions'], rows['velocities'],
                     rows['accelerations'], plan.stamp_ns, plan.frame_id, plan.smoothing_pct)


def segment_kinds(plan):
    """(N - 1,) interpolation of each segment: 'quintic', 'cubic' or 'linear', as the controller picks."""
    vel = plan.has_velocities[:-1] & plan.has_velocities[1:]
    acc = plan.has_accelerations[:-1] & plan.has_accelerations[1:]
    return np.where(vel & acc, QUINTIC, np.where(vel, CUBIC, LINEAR))


def segment_coefficients(plan):
    """Polynomial coefficients c_0..c_5 of every segment and joint, (N - 1, 6, n): q = sum c_m tau^m.

    Quintic, cubic or linear per :func:`segment_kinds`, tau [s] from the
    segment's first point.
    """
    T = np.diff(plan.time_from_start)[:, None]
    p0, p1 = plan.positions[:-1], plan.positions[1:]
    v0, v1 = plan.velocities[:-1], plan.velocities[1:]
    a0, a1 = plan.accelerations[:-1], plan.accelerations[1:]
    dp = p1 - p0
    kinds = segment_kinds(plan)[:, None]
    c = np.zeros((T.shape[0], 6, plan.positions.shape[1]))
    c[:, 0] = p0
    quintic = np.stack([v0, a0 / 2.0,
                        (20 * dp - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T ** 2) / (2 * T ** 3),
                        (-30 * dp + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T ** 2) / (2 * T ** 4),
                        (12 * dp - 6 * (v1 + v0) * T + (a1 - a0) * T ** 2) / (2 * T ** 5)], axis=1)
    cubic = np.stack([v0, (3 * dp - (2 * v0 + v1) * T) / T ** 2, (-2 * dp + (v0 + v1) * T) / T ** 3,
                      np.zeros_like(dp), np.zeros_like(dp)], axis=1)
    linear = np.stack([dp / T] + [np.zeros_like(dp)] * 4, axis=1)
    c[:, 1:] = np.where((kinds == QUINTIC)[:, :, None], quintic, np.where((kinds == CUBIC)[:, :, None], cubic, linear))
    return c


def interpolation_name(plan):
    """What evaluates the plan: one kind, 'smoothing spline', or 'mixed (quintic 3, linear 1)' per segment."""
    if plan.n_points >= 2 and not plan.has_velocities.any():
        return SMOOTHING_SPLINE
    kinds, counts = np.unique(segment_kinds(plan), return_counts=True)
    if kinds.size <= 1:
        return str(kinds[0]) if kinds.size else QUINTIC
    return 'mixed (' + ', '.join(f'{k} {n}' for k, n in zip(kinds, counts)) + ')'


def plan_grid(plan, step):
    """Times [s] over the plan, no more than step apart, with every point's time on the grid: (T,)."""
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f'step={step!r}; expected a finite step > 0 [s]')
    t0, t1 = float(plan.time_from_start[0]), plan.duration
    pieces = [plan.time_from_start]
    for a, b in zip(plan.time_from_start[:-1], plan.time_from_start[1:]):
        n = int(math.ceil((b - a) / step - 1e-9))
        pieces.append(a + (b - a) * np.arange(1, n) / n)
    grid = np.unique(np.concatenate(pieces))
    return grid[(grid >= t0) & (grid <= t1)]


def evaluate_plan(plan, t):
    """q, q_d, q_dd (T, n) of the plan at times t (T,) [s], as the controller interpolates it.

    Before the first point: its state; after the last: the last position at
    rest. Positions-only plans: the offline smoothing spline at
    plan.smoothing_pct of each joint's range.
    """
    t = np.asarray(t, dtype=float)
    n = len(plan.joint_names)
    if plan.n_points == 1:
        return np.tile(plan.positions[0], (t.size, 1)), np.zeros((t.size, n)), np.zeros((t.size, n))
    if interpolation_name(plan) == SMOOTHING_SPLINE:
        if plan.n_points < SPLINE_MIN_POINTS:
            raise PlanError(f'points: {plan.n_points} positions-only points; the smoothing spline needs '
                            f'{SPLINE_MIN_POINTS} (or give velocities)')
        fit = fit_joint_splines(plan.time_from_start, plan.positions, plan.smoothing_pct)
        inside = np.clip(t, fit.t_start, fit.t_end)
        q, qd, qdd = fit(inside)
        outside = (t != inside)[:, None]
        return q, np.where(outside, 0.0, qd), np.where(outside, 0.0, qdd)
    c = segment_coefficients(plan)
    times = plan.time_from_start
    k = np.clip(np.searchsorted(times, t, side='right') - 1, 0, times.size - 2)
    tau = np.clip(t - times[k], 0.0, times[k + 1] - times[k])[:, None]
    ck = c[k]
    powers = tau[:, :, None] ** np.arange(6)[None, None, :]  # (T, 1, 6)
    q = np.einsum('tjm,tmj->tj', np.broadcast_to(powers, (t.size, n, 6)), ck)
    m = np.arange(1, 6)
    qd = np.einsum('tjm,tmj->tj', np.broadcast_to(m * powers[..., :5], (t.size, n, 5)), ck[:, 1:])
    m2 = np.arange(2, 6) * np.arange(1, 5)
    qdd = np.einsum('tjm,tmj->tj', np.broadcast_to(m2 * powers[..., :4], (t.size, n, 4)), ck[:, 2:])
    after = (t > times[-1])[:, None]
    before = (t < times[0])[:, None]
    qd = np.where(after, 0.0, np.where(before, plan.velocities[0], qd))
    qdd = np.where(after, 0.0, np.where(before, plan.accelerations[0], qdd))
    return q, qd, qdd


@dataclass(frozen=True)
class JointMap:
    """How the plan's joints feed the model's q (T, n + 1): the n arm joints in the model's order and the finger gap.

    arm_joints: the arm joints' names (the IRB 140's q1..q6); gripper_joint: the finger gap's name
    ('' = never in a plan).
    """

    arm_joints: tuple
    gripper_joint: str = ''

    def columns(self, plan, hold=None):
        """Plan column of each model joint (n + 1,), -1 where the plan lacks it.

        hold: {name: value} of joints the plan may leave out (the current
        state); a missing arm joint without one is a PlanError.
        """
        known = set(self.arm_joints) | ({self.gripper_joint} if self.gripper_joint else set())
        for j, name in enumerate(plan.joint_names):
            if name not in known:
                raise PlanError(f'joint_names[{j}]={name!r} is not a monitored joint '
                                f'(arm: {", ".join(self.arm_joints)}; gripper: {self.gripper_joint or "none"})')
        index = {name: j for j, name in enumerate(plan.joint_names)}
        hold = hold or {}
        for name in self.arm_joints:
            if name not in index and name not in hold:
                raise PlanError(f'joint_names lacks arm joint {name!r} and no current state gives it')
        names = (*self.arm_joints, self.gripper_joint)
        return np.array([index.get(name, -1) if name else -1 for name in names])

    def model_joints(self, plan, values, gap, hold=None, derivative=0):
        """(T, n + 1) model joints from plan-joint values (T, m): q (derivative 0), q_d (1) or q_dd (2).

        gap: finger gap [m] when the plan has no gripper joint (a scalar or
        (T,)); held joints and the held gap have zero rates.
        """
        columns = self.columns(plan, hold)
        values = np.asarray(values, dtype=float)
        out = np.zeros((values.shape[0], columns.size))
        hold = hold or {}
        for i, (name, column) in enumerate(zip((*self.arm_joints, self.gripper_joint), columns)):
            if column >= 0:
                out[:, i] = values[:, column]
            elif derivative == 0:
                out[:, i] = gap if i == columns.size - 1 else hold[name]
        return out

    def has_gap(self, plan):
        return bool(self.gripper_joint) and self.gripper_joint in plan.joint_names
