"""``trajectory_msgs/JointTrajectory`` <-> :class:`slip_monitor.planning.plan.JointPlan`, and the guard's records.

A JointTrajectory's header stamp is the plan's start (0 = "start when
received", as joint_trajectory_controller reads it); each point's
``time_from_start`` is seconds from there. Empty velocity or acceleration
arrays mean the point carries none. Faults are PlanError lines naming the
point and field.

The guard's stamped records are ``sensor_msgs/JointState`` messages whose
names label the numbers in ``position`` (std_msgs carry no stamp), as the
monitor's ``~/state``: :data:`PLAN_FIELDS` for a plan's verdict and
:data:`FORECAST_FIELDS` for a forecast (built and read by
:mod:`msg_bridge.joint_state`). Unknown values are NaN.

:func:`joint_trajectory_message` builds one from arrays (the closed loop's
motion), :func:`gripper_command_message` a gripper command: one point for
the finger joint, position = gap [m], effort = the largest grip force [N],
time_from_start 0 = at the gripper's own speed. :func:`read_gripper_command`
reads one back (its last point) through :func:`plan_from_trajectory`, the
one reader of a JointTrajectory.
"""

import math

from builtin_interfaces.msg import Duration
import numpy as np
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from msg_bridge.joint_state import ns_to_stamp, record_message
from slip_monitor.joints import stamp_to_ns
from slip_monitor.planning.plan import make_plan, PlanError
from slip_monitor.units import NS_PER_S

# verdict: 0 ok, 1 over target, 2 slip; times in s from the plan's start; gaps in m, forces in N.
VERDICT_CODES = {'ok': 0.0, 'over target': 1.0, 'slip': 2.0}
PLAN_FIELDS = ('verdict', 'first_slip', 'peak_quality', 'peak_time', 'peak_contact', 'margin', 'target',
               'duration', 'grip_gap', 'grip_force', 'retimed_duration', 'check_seconds')
# on_plan, alarm, advice_feasible: 0 or 1; time_to_slip: s (inf: none within the horizon); plan_time: s.
FORECAST_FIELDS = ('max_quality', 'time_to_slip', 'alarm', 'on_plan', 'tracking_error', 'plan_time', 'horizon',
                   'advice_gap', 'advice_force', 'advice_feasible')


def plan_from_trajectory(msg):
    """JointPlan of a JointTrajectory message (PlanError naming point and field)."""
    return make_plan(
        list(msg.joint_names),
        [p.time_from_start.sec + p.time_from_start.nanosec / NS_PER_S for p in msg.points],
        [list(p.positions) for p in msg.points], [list(p.velocities) for p in msg.points],
        [list(p.accelerations) for p in msg.points], stamp_ns=stamp_to_ns(msg.header.stamp),
        frame_id=msg.header.frame_id)


def trajectory_from_plan(plan, stamp_ns=None):
    """JointTrajectory of a JointPlan, stamped stamp_ns (default the plan's own stamp)."""
    msg = JointTrajectory()
    msg.header.stamp = ns_to_stamp(plan.stamp_ns if stamp_ns is None else stamp_ns)
    msg.header.frame_id = plan.frame_id
    msg.joint_names = list(plan.joint_names)
    for k in range(plan.n_points):
        point = JointTrajectoryPoint()
        point.positions = [float(v) for v in plan.positions[k]]
        if plan.has_velocities[k]:
            point.velocities = [float(v) for v in plan.velocities[k]]
        if plan.has_accelerations[k]:
            point.accelerations = [float(v) for v in plan.accelerations[k]]
        sec, nanosec = divmod(int(round(plan.time_from_start[k] * NS_PER_S)), NS_PER_S)
        point.time_from_start.sec, point.time_from_start.nanosec = sec, nanosec
        msg.points.append(point)
    return msg


def plan_record(stamp_ns, assessment, check_seconds):
    """The verdict of one plan (PlanAssessment) as a PLAN_FIELDS record stamped with the plan's start."""
    check, grip, retiming = assessment.check, assessment.grip, assessment.retiming
    values = dict(verdict=VERDICT_CODES[check.verdict], first_slip=check.first_slip, peak_quality=check.peak_quality,
                  peak_time=check.peak_time, peak_contact=check.peak_contact, margin=check.margin,
                  target=check.target, duration=float(check.t[-1]), grip_gap=grip.gap, grip_force=grip.grip_force,
                  retimed_duration=None if retiming is None or retiming.plan is None else retiming.duration,
                  check_seconds=check_seconds)
    return record_message(stamp_ns, PLAN_FIELDS, values, frame_id='plan')


def forecast_record(stamp_ns, forecast, horizon):
    """A Forecast as a FORECAST_FIELDS record; frame_id = its source ('plan' or 'reactive')."""
    values = dict(max_quality=forecast.max_quality, time_to_slip=forecast.time_to_slip, alarm=forecast.alarm,
                  on_plan=forecast.on_plan, tracking_error=forecast.tracking_error, plan_time=forecast.plan_time,
                  horizon=horizon, advice_gap=forecast.advice_gap, advice_force=forecast.advice_force,
                  advice_feasible=forecast.advice_feasible)
    return record_message(stamp_ns, FORECAST_FIELDS, values, frame_id=forecast.source)


def joint_trajectory_message(stamp_ns, names, times, positions, velocities=None, accelerations=None,
                             efforts=None):
    """JointTrajectory stamped stamp_ns [ns] (0 = start on arrival).

    names: n joint names; times (P,): time from start [s]; positions (P, n);
    velocities, accelerations, efforts: (P, n) or None (left empty).
    """
    msg = JointTrajectory()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.joint_names = list(names)
    rows = {'positions': positions, 'velocities': velocities, 'accelerations': accelerations, 'effort': efforts}
    rows = {field: np.asarray(values, dtype=float) for field, values in rows.items() if values is not None}
    for k, t in enumerate(np.asarray(times, dtype=float)):
        point = JointTrajectoryPoint()
        sec, nanosec = divmod(int(round(t * NS_PER_S)), NS_PER_S)
        point.time_from_start = Duration(sec=sec, nanosec=nanosec)
        for field, values in rows.items():
            setattr(point, field, values[k].tolist())
        msg.points.append(point)
    return msg


def gripper_command_message(stamp_ns, joint, gap, max_force):
    """The gripper command: one point, position [gap] [m], effort [max_force] [N], at once."""
    return joint_trajectory_message(stamp_ns, [joint], [0.0], [[gap]], efforts=[[max_force]])


def read_gripper_command(msg, joint):
    """(gap [m], max_force [N] or None) of a gripper command: its last point's position and effort of joint.

    PlanError naming the point and field: a trajectory plan_from_trajectory
    refuses, no such joint, an effort that is not one finite number per joint.
    """
    plan = plan_from_trajectory(msg)
    if joint not in plan.joint_names:
        raise PlanError(f'joint_names={list(plan.joint_names)}; expected the gripper joint {joint!r}')
    j, last = plan.joint_names.index(joint), plan.n_points - 1
    effort = list(msg.points[last].effort)
    if not effort:
        return float(plan.positions[last, j]), None
    if len(effort) != len(plan.joint_names) or not all(math.isfinite(value) for value in effort):
        raise PlanError(f'point {last}: effort={effort!r}; expected {len(plan.joint_names)} finite values [N]')
    return float(plan.positions[last, j]), float(effort[j])
