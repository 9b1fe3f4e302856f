"""``trajectory_msgs/JointTrajectory`` from arrays; reading one back is :mod:`slip_monitor.sim.trajectory`.

Plans for the arm (``joint_trajectory``, as joint_trajectory_controller
takes them) and gripper commands (one point for the finger joint: position =
gap [m], effort = the largest grip force [N], time_from_start 0 = at the
gripper's own speed) share the message.
"""

from builtin_interfaces.msg import Duration
import numpy as np
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from msg_bridge.joint_state import ns_to_stamp
from slip_monitor.units import NS_PER_S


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
