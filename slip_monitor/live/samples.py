"""A joint message -> one model sample, or the reason it is not one (no ROS here).

The monitor's single guarded path for what arrives on ``joint_states``:
:meth:`SampleReader.read` either returns a :class:`Sample` the model can use
or raises :class:`~slip_monitor.joints.JointStateError` whose ``reason`` the
monitor counts. Reasons, besides those of :func:`~slip_monitor.joints.read_joint_state`
(``missing_joint``, ``duplicate_name``, ``length_mismatch``, ``non_finite``):

- ``bad_stamp``: a stamp at or before time zero (ROS time starts there; a
  bag offset or an unset clock gives these);
- ``out_of_range``: an arm joint beyond ``joint_bound`` or a finger gap
  beyond ``gap_bound``, values no robot reports (a 1e308 from a broken
  driver);
- ``malformed``: fields of the wrong type (a message built by hand).

A usable sample also says which grasp state its gap means: ``closed`` (gap
<= gap_min: an empty gripper, nothing to model), ``open`` (gap >= the
object's width: the object is not squeezed), or '' (held). Those are
states, not errors; a negative gap reads as 0 (closed).

With a :class:`GripReading` (gripper.grip_force.source 'measured') the
reader also takes the grip force from the finger joint's ``effort``:
scale * effort + offset [N] into :attr:`Sample.grip_force`. A message
without that effort (or a non-finite or negative one) keeps the last
reading while it is younger than stale_after; past that the reading is
stale: the sample's ``grip_state`` says so (``grip_stale``, counted by the
monitor) and grip_force is NaN, so the model uses the configured force, or
with on_stale 'skip' the sample is refused as ``grip_stale``. Never a
silent zero.
"""

import math
from dataclasses import dataclass

import numpy as np

from slip_monitor.joints import JointNameMap, JointStateError, read_joint_state, stamp_to_ns
from slip_monitor.units import NS_PER_S


@dataclass(frozen=True)
class Sample:
    """stamp_ns [ns]; q (n + 1,): the arm joints [rad] and the finger gap [m]; grasp: '', 'closed' or 'open'.

    grip_force [N]: the measured grip (NaN: none read, or stale); grip_state:
    '' or 'grip_stale' (no fresh reading within stale_after).
    """

    stamp_ns: int
    q: np.ndarray
    grasp: str
    grip_force: float = math.nan
    grip_state: str = ''


@dataclass(frozen=True)
class GripReading:
    """How a measured grip force is read: joint's effort * scale + offset [N], stale after stale_after [s].

    on_stale: 'fallback' (grip_force NaN: the model's set force) or 'skip'
    (the sample is refused, reason ``grip_stale``).
    """

    joint: str
    scale: float = 1.0
    offset: float = 0.0
    stale_after: float = 0.1
    on_stale: str = 'fallback'

    @classmethod
    def from_params(cls, params):
        """The reading of Params' gripper.grip_force when its source is 'measured', else None."""
        grip = params.gripper.grip_force
        if grip.source != 'measured':
            return None
        return cls(params.gripper.effort_joint, grip.effort_scale, grip.effort_offset, grip.stale_after,
                   grip.on_stale)


class SampleReader:
    """Reads JointState-like messages through the monitor's joint map and bounds.

    :param joint_names: the arm joints in model order.
    :param gripper_joint: name of the finger gap joint ('' never reads it).
    :param joint_bound: largest believable |q_i| of an arm joint [rad].
    :param gap_min: gap [m] at or below which the gripper is closed.
    :param gap_bound: largest believable gap [m].
    :param diameter: the object's width along the closing axis [m] (d_e for the thesis's ball).
    :param robot: the model's Robot, whose finger joints give the gap when
        the message has no ``gripper_joint`` (a URDF gripper); None: never.
    :param grip: GripReading, to read a measured grip force; None: never.
    """

    def __init__(self, joint_names, gripper_joint, joint_bound, gap_min, gap_bound, diameter, robot=None, grip=None):
        self._arm = JointNameMap(joint_names)
        self._gripper_joint = gripper_joint
        self._gap = JointNameMap([gripper_joint]) if gripper_joint else None
        self.joint_bound = joint_bound
        self.gap_min = gap_min
        self.gap_bound = gap_bound
        self.diameter = diameter
        self._robot = robot
        self._finger_joints = frozenset(robot.finger_joints) if robot is not None else frozenset()
        self.grip = grip
        self._last_grip = None   # (stamp_ns, force [N]) of the newest usable effort reading

    def read(self, msg, finger_gap):
        """:class:`Sample` of msg; the gap from its gripper joint, else its finger joints, else finger_gap [m].

        Raises JointStateError (see the module's reasons); nothing else.
        """
        try:
            return self._read(msg, finger_gap)
        except JointStateError:
            raise
        except (TypeError, ValueError, AttributeError, OverflowError, IndexError) as err:
            raise JointStateError('malformed', f'JointState not readable: {type(err).__name__}: {err}') from None

    def _read(self, msg, finger_gap):
        stamp_ns = stamp_to_ns(msg.header.stamp)
        if stamp_ns <= 0:
            raise JointStateError('bad_stamp', f'stamp {stamp_ns} ns; expected > 0 (after time zero)')
        _, q_arm = read_joint_state(msg, self._arm)
        beyond = np.flatnonzero(np.abs(q_arm) > self.joint_bound)
        if beyond.size:
            i = int(beyond[0])
            raise JointStateError('out_of_range', f'joint {self._arm.names[i]!r} at {q_arm[i]:g} rad; expected '
                                  f'|q| <= joint_bound={self.joint_bound:g}')
        if self._gap is not None and self._gripper_joint in msg.name:
            gap = float(read_joint_state(msg, self._gap)[1][0])
        else:
            fingers = {name: value for name, value in zip(msg.name, msg.position) if name in self._finger_joints}
            from_fingers = self._robot.gap_from_joints(fingers) if fingers else None
            gap = float(finger_gap if from_fingers is None else from_fingers)
        if not np.isfinite(gap):
            raise JointStateError('non_finite', f'finger gap from the message is {gap}')
        if gap > self.gap_bound:
            raise JointStateError('out_of_range', f'finger gap {gap:g} m; expected <= gap_bound={self.gap_bound:g}')
        grasp = 'closed' if gap <= self.gap_min else 'open' if gap >= self.diameter else ''
        grip_force, grip_state = self._grip(msg, stamp_ns) if self.grip is not None else (math.nan, '')
        # A negative reading is a closed gripper too; the estimator sees it closed, not beyond.
        return Sample(stamp_ns=stamp_ns, q=np.append(q_arm, max(gap, 0.0)), grasp=grasp, grip_force=grip_force,
                      grip_state=grip_state)

    def _grip(self, msg, stamp_ns):
        """(grip force [N] or NaN, grip_state) of a message: its effort reading, else the last one while fresh."""
        grip = self.grip
        if grip.joint in msg.name and len(msg.effort) == len(msg.name):
            force = grip.scale * float(msg.effort[list(msg.name).index(grip.joint)]) + grip.offset
            if math.isfinite(force) and force >= 0.0:
                self._last_grip = (stamp_ns, force)
        if self._last_grip is not None and (stamp_ns - self._last_grip[0]) <= grip.stale_after * NS_PER_S:
            return self._last_grip[1], ''
        if grip.on_stale == 'skip':
            age = 'none yet' if self._last_grip is None else \
                f'the last is {(stamp_ns - self._last_grip[0]) / NS_PER_S:.3g} s old'
            raise JointStateError('grip_stale', f'no grip reading from {grip.joint!r} effort within stale_after='
                                  f'{grip.stale_after:g} s ({age})')
        return math.nan, 'grip_stale'
