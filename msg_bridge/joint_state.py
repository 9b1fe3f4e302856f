"""``sensor_msgs/JointState``: the package's one place that builds them, and reads records back.

Two uses of the message: joints (:func:`joint_state_from_arrays`, values
checked) and stamped records, whose names label the numbers in
``position`` because std_msgs scalars carry no stamp (:func:`record_message`,
:func:`read_record`: the monitor's ``~/state``, the guard's verdicts and
forecasts). Joint samples are read through a joint map by
:mod:`slip_monitor.joints`, which takes any JointState-like message (a
rosbags one too) and so stays free of ROS. :func:`ns_to_stamp` makes a
``builtin_interfaces/Time``. Times: ``stamp_ns`` is integer nanoseconds of
ROS time.
"""

import math

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState

from slip_monitor.joints import JointStateError, stamp_to_ns, unique_names
from slip_monitor.units import NS_PER_S


def ns_to_stamp(stamp_ns):
    """``builtin_interfaces/Time`` for ``stamp_ns`` [ns]; ValueError if negative.

    Example: ns_to_stamp(1_500_000_001) -> Time(sec=1, nanosec=500_000_001).
    """
    stamp_ns = int(stamp_ns)
    if stamp_ns < 0:
        raise ValueError(f'stamp_ns={stamp_ns}; expected >= 0 (ROS time cannot be negative)')
    sec, nanosec = divmod(stamp_ns, NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def joint_state_from_arrays(stamp_ns, names, positions, velocities=None, efforts=None, frame_id=''):
    """Build a JointState stamped ``stamp_ns`` [ns of ROS time].

    names: n joint names; positions: (n,); velocities, efforts: (n,) or None
    (left empty, as JointState allows). All values must be finite.
    Raises JointStateError (duplicate_name, length_mismatch, non_finite) and
    ValueError for a negative stamp.

    Example: joint_state_from_arrays(1_000_000_001, ['a'], [0.5]) ->
    header.stamp (1 s, 1 ns), name ['a'], position [0.5], velocity [].
    """
    names = unique_names(names, 'joint_state_from_arrays')
    if positions is None:
        raise ValueError('joint_state_from_arrays: positions is None; expected (n,) values')
    msg = JointState()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.name = list(names)
    for field, values in (('position', positions), ('velocity', velocities), ('effort', efforts)):
        if values is None:
            continue
        values = np.asarray(values, dtype=np.float64)
        if values.shape != (len(names),):
            raise JointStateError('length_mismatch', f'joint_state_from_arrays: {field} shape {values.shape} '
                                  f'for {len(names)} names; expected ({len(names)},)')
        bad = ~np.isfinite(values)
        if bad.any():
            first = int(np.flatnonzero(bad)[0])
            raise JointStateError('non_finite', f'joint_state_from_arrays: {field} of joint '
                                  f'{names[first]!r} is {values[first]}')
        setattr(msg, field, values.tolist())
    return msg


def record_message(stamp_ns, fields, values, frame_id=''):
    """A stamped record: name = fields, position = values[field] for each (None -> NaN; inf kept)."""
    msg = JointState()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.name = list(fields)
    msg.position = [math.nan if values.get(f) is None else float(values[f]) for f in fields]
    return msg


def read_record(msg):
    """(stamp_ns, {field: value}) of a record (any JointState: its names and positions)."""
    return stamp_to_ns(msg.header.stamp), dict(zip(msg.name, msg.position))
