"""Grasp model results -> the monitor's output messages, and back for readers.

One sample k of a :class:`slip_monitor.model.GraspResult` becomes:

- :func:`sample_messages`, every answered sample: ``JointState`` "state",
  the per-sample numbers with a stamp (std_msgs scalars carry none), one
  named entry each in :data:`STATE_FIELDS`, and ``Bool`` slip (any contact);
- :func:`contact_messages`, per contact i, in frame ``contact_i`` (x = normal
  into the object, z = approach), or in finger link i of the robot's TF tree
  (its ``robot`` argument): ``WrenchStamped`` of the contact wrench,
  force (N_i, f_y, f_z) with N_i = lambda_i,fx + F_ob, torque (tau_x, 0, 0);
  ``WrenchStamped`` of the friction limit, the ellipsoid's semi-axes
  (N_i, f_t,max, f_t,max), (m_n,max, 0, 0); ``Float64`` friction use Q_i
  (3.22: dimensionless, 0 = no load, 1 = slip, higher is worse) and
  ``Bool`` slip; and for the grasp ``Float64`` grasp margin Q (7.1: N,
  higher is better, 0 when a contact slips);
- ``MarkerArray``: the friction ellipsoids at the contacts scaled by their
  limits (thesis Fig. 3.6) and the tangential force as an arrow; an arrow
  inside its ellipsoid holds;
- ``JointState`` grip advice of the gripper joint: position = gap [m],
  effort = F_ob at that gap [N].

Units SI; stamps are integer ns of ROS time.
"""

import math
from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import Point, WrenchStamped
from std_msgs.msg import Bool, ColorRGBA, Float64
from visualization_msgs.msg import Marker, MarkerArray

from msg_bridge.joint_state import joint_state_from_arrays, ns_to_stamp, read_record, record_message
from slip_monitor.model.rotations import rot_to_quat

CONTACT_FRAMES = ('contact_1', 'contact_2')
# grasp_margin = Q (7.1) [N]; friction_use_i = Q_i (3.22), 1 = slip; no_object: the gripper is closed;
# slip_probability_i = P(Q_i >= 1) under the calibrated uncertainty (doc/uncertainty.md), the slip flag without.
STATE_FIELDS = ('grasp_margin', 'friction_use_1', 'friction_use_2', 'slip', 'slip_1', 'slip_2', 'grasp_lost',
                'no_object', 'grip_force', 'normal_1', 'normal_2', 'tangential_1', 'tangential_2', 'f_t_max_1',
                'f_t_max_2', 'slip_probability_1', 'slip_probability_2')
FLAG_FIELDS = ('slip', 'slip_1', 'slip_2', 'grasp_lost', 'no_object')
# RGBA of the markers: holding well, near the limit (above warn_quality), slipping.
COLOR_OK = (0.1, 0.8, 0.1, 0.6)
COLOR_WARN = (1.0, 0.7, 0.0, 0.6)
COLOR_SLIP = (0.9, 0.1, 0.1, 0.8)
# An arrow's shaft and head diameters, as fractions of the friction ellipsoid's width.
ARROW_SHAFT, ARROW_HEAD = 0.1, 0.2


@dataclass(frozen=True)
class ContactMessages:
    """Per-contact messages of one sample, tuples of (contact 1, contact 2), and the grasp margin."""

    wrenches: tuple
    limits: tuple
    friction_use: tuple
    slips: tuple
    grasp_margin: Float64


def _wrench(stamp, frame_id, force, torque):
    msg = WrenchStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = (float(v) for v in force)
    msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = (float(v) for v in torque)
    return msg


def sample_messages(stamp_ns, result, k=0, slip_probability=None):
    """(state JointState, slip Bool) for sample k of a GraspResult, stamped stamp_ns [ns].

    slip_probability: (2,) P(slip) of the sample's contacts (slip_monitor.model.probability); None: the slip flags.
    """
    normal, f_t_max, slip = result.normal_force[k], result.f_t_max[k], result.slip[k]
    chance = slip if slip_probability is None else slip_probability
    numbers = (result.quality[k], result.quality_contacts[k, 0], result.quality_contacts[k, 1], bool(slip.any()),
               slip[0], slip[1], result.grasp_lost[k], result.mode == 'no_object', result.grip_force[k], normal[0],
               normal[1], result.tangential_force[k, 0], result.tangential_force[k, 1], f_t_max[0], f_t_max[1],
               chance[0], chance[1])
    state = record_message(stamp_ns, STATE_FIELDS, dict(zip(STATE_FIELDS, numbers)))
    return state, Bool(data=bool(slip.any()))


def contact_messages(stamp_ns, result, k=0, robot=None, frame_prefix=''):
    """:class:`ContactMessages` for sample k of a GraspResult, stamped stamp_ns [ns].

    robot: the model's Robot; then the wrenches and limits are expressed in
    the finger links of the robot's TF tree (frame_prefix + link, as
    robot_state_publisher names them): the wrench moved to the link's origin,
    the limits' semi-axes turned onto its axes. Without it, in contact_i.
    """
    stamp = ns_to_stamp(stamp_ns)
    lam = result.lam[k]
    normal, f_t_max, m_n_max = result.normal_force[k], result.f_t_max[k], result.m_n_max[k]
    local = [((normal[i], lam[i, 1], lam[i, 2]), (lam[i, 3], 0.0, 0.0)) for i in range(2)]
    semi_axes = [((normal[i], f_t_max[i], f_t_max[i]), (m_n_max[i], 0.0, 0.0)) for i in range(2)]
    if robot is None:
        frames = CONTACT_FRAMES
    else:
        frames = robot.tf_frames(frame_prefix)
        local = [robot.wrench_in_finger(i, (*force, torque[0])) for i, (force, torque) in enumerate(local)]
        semi_axes = [robot.limit_in_finger(i, *axes) for i, axes in enumerate(semi_axes)]
    wrenches = tuple(_wrench(stamp, frames[i], *local[i]) for i in range(2))
    limits = tuple(_wrench(stamp, frames[i], *semi_axes[i]) for i in range(2))
    return ContactMessages(wrenches=wrenches, limits=limits,
                           friction_use=tuple(Float64(data=float(v)) for v in result.quality_contacts[k]),
                           slips=tuple(Bool(data=bool(v)) for v in result.slip[k]),
                           grasp_margin=Float64(data=float(result.quality[k])))


def read_state(msg):
    """(stamp_ns, {field: value}) of a "state" JointState; flags come back as bool."""
    stamp_ns, values = read_record(msg)
    for name in FLAG_FIELDS:
        if name in values:
            values[name] = values[name] != 0.0
    return stamp_ns, values


def _color(rgba):
    return ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _contact_color(quality, slip, warn_quality):
    return _color(COLOR_SLIP if slip else COLOR_WARN if quality > warn_quality else COLOR_OK)


def friction_markers(stamp_ns, result, frame_id, force_scale, torque_scale, warn_quality, k=0):
    """MarkerArray for sample k: per contact an ellipsoid (ns 'friction_ellipsoid') and an arrow ('tangential_force').

    The ellipsoid sits at the contact, axes along the contact frame: along
    the normal m_n,max * torque_scale, across it f_t,max * force_scale [m].
    The arrow is the tangential force (f_y, f_z) * force_scale from the
    contact. frame_id: the model's world frame (robot base).
    """
    stamp = ns_to_stamp(stamp_ns)
    markers = MarkerArray()
    quaternions = rot_to_quat(result.T_wc[k, :, :3, :3])  # both contacts in one call: it is most of the cost
    for i in range(2):
        R_wc = result.T_wc[k, i, :3, :3]
        p_wc = result.T_wc[k, i, :3, 3]
        color = _contact_color(result.quality_contacts[k, i], result.slip[k, i], warn_quality)
        width = float(result.f_t_max[k, i]) * force_scale
        ellipsoid = Marker(ns='friction_ellipsoid', id=i + 1, type=Marker.SPHERE, action=Marker.ADD, color=color)
        ellipsoid.header.stamp, ellipsoid.header.frame_id = stamp, frame_id
        ellipsoid.pose.position = Point(x=float(p_wc[0]), y=float(p_wc[1]), z=float(p_wc[2]))
        w, x, y, z = (float(v) for v in quaternions[i])
        ellipsoid.pose.orientation.w, ellipsoid.pose.orientation.x = w, x
        ellipsoid.pose.orientation.y, ellipsoid.pose.orientation.z = y, z
        ellipsoid.scale.x = float(result.m_n_max[k, i]) * torque_scale
        ellipsoid.scale.y = ellipsoid.scale.z = width
        tip = p_wc + R_wc @ np.array([0.0, result.lam[k, i, 1], result.lam[k, i, 2]]) * force_scale
        arrow = Marker(ns='tangential_force', id=i + 1, type=Marker.ARROW, action=Marker.ADD, color=color)
        arrow.header.stamp, arrow.header.frame_id = stamp, frame_id
        arrow.pose.orientation.w = 1.0
        arrow.points = [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in (p_wc, tip)]
        arrow.scale.x, arrow.scale.y = ARROW_SHAFT * width, ARROW_HEAD * width
        markers.markers.extend([ellipsoid, arrow])
    return markers


def grip_advice_message(stamp_ns, joint_name, advice):
    """JointState of the gripper joint: position [advice.gap] [m], effort [advice.grip_force] [N].

    A position-controlled soft object's advice is the widest gap (position)
    with F_ob there (effort); a force-controlled gripper's is the least grip
    force (effort) with position empty, as JointState allows: there is no
    gap to command (advice.gap is NaN). None when the advice is not feasible
    (no gap, or no force up to max_force, meets the target): a controller
    gets no message rather than a number it must not use.
    """
    if not advice.feasible:
        return None
    return grip_message(stamp_ns, joint_name, advice.gap, advice.grip_force)


def grip_message(stamp_ns, joint_name, gap, force, frame_id=''):
    """JointState of a grip to command: position [gap] [m], empty when gap is NaN (a set force); effort [force] [N]."""
    set_force = math.isnan(gap)
    msg = joint_state_from_arrays(stamp_ns, [joint_name], [0.0 if set_force else gap], efforts=[force],
                                  frame_id=frame_id)
    if set_force:
        msg.position = []
    return msg
