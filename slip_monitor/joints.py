"""Joint samples as the package reads them, from any JointState-like message; free of ROS.

:func:`read_joint_state` / :func:`read_joint_velocities` read a message (a
``sensor_msgs/JointState``, or the same fields deserialised by ``rosbags``)
through a :class:`JointNameMap`, which picks the joints the caller wants, in
the caller's order, from whatever order and extra joints a driver sends.
Building messages is ``msg_bridge.joint_state``'s job.

Every refusal is a :class:`JointStateError` (a ``ValueError``) whose
``reason`` a node can count and whose text says what was wrong:

- ``missing_joint``: a mapped joint is not in the message;
- ``duplicate_name``: a name appears twice (in the message or the map);
- ``length_mismatch``: position / velocity / effort lengths disagree with the names
  (velocity and effort may be empty, as JointState allows);
- ``non_finite``: a mapped value is NaN or infinite.

Units are whatever the message carries (rad, m, rad/s, m/s for JointState
by REP 103); nothing is converted here. Times: ``stamp_ns`` is integer
nanoseconds of ROS time, ``t`` float seconds.
"""

from collections import OrderedDict

import numpy as np

from slip_monitor.units import NS_PER_S

# Name orders remembered per map: a driver sends one, a bag a few; a stream
# whose order changes every message must not grow memory without bound.
NAME_ORDERS_CACHED = 32


class JointStateError(ValueError):
    """A JointState that cannot be read or built; ``reason`` names the kind (see module doc)."""

    def __init__(self, reason, message):
        super().__init__(message)
        self.reason = reason


def stamp_to_ns(stamp):
    """Integer nanoseconds of a ``builtin_interfaces/Time``."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def unique_names(names, what):
    """Names as a tuple; JointStateError(duplicate_name) naming ``what`` if one repeats."""
    names = tuple(names)
    seen = set()
    for name in names:
        if name in seen:
            raise JointStateError('duplicate_name', f'{what} names joint {name!r} twice')
        seen.add(name)
    return names


class JointNameMap:
    """Which message joint feeds which array column.

    names: the joint names in the order the caller's arrays use, e.g.
    ``('joint_1', ..., 'joint_6')``; column i of the result is joint names[i].
    The index lookup is cached per message name order (the last
    :data:`NAME_ORDERS_CACHED` orders, least recently used dropped), so
    reading a stream from one driver costs one dict lookup per message.

    Example: JointNameMap(['b', 'a']).indices(['a', 'x', 'b']) -> array([2, 0]).
    """

    def __init__(self, names):
        self.names = unique_names(names, 'the joint map')
        if not self.names:
            raise ValueError('JointNameMap: no joint names; expected at least one')
        self._cache = OrderedDict()

    def __len__(self):
        return len(self.names)

    def __repr__(self):
        return f'JointNameMap({list(self.names)!r})'

    def indices(self, message_names):
        """(n,) int indices into a message's arrays for each mapped joint.

        Raises JointStateError (missing_joint, duplicate_name).
        """
        key = tuple(message_names)
        found = self._cache.get(key)
        if found is not None:
            self._cache.move_to_end(key)
        else:
            position = {name: i for i, name in enumerate(unique_names(key, 'JointState'))}
            missing = [name for name in self.names if name not in position]
            if missing:
                raise JointStateError('missing_joint', f'JointState lacks joint {missing[0]!r} '
                                      f'(mapped: {", ".join(missing)} missing; message has: '
                                      f'{", ".join(key) or "no joints"})')
            found = np.array([position[name] for name in self.names], dtype=np.intp)
            found.flags.writeable = False
            self._cache[key] = found
            if len(self._cache) > NAME_ORDERS_CACHED:
                self._cache.popitem(last=False)
        return found


def _as_map(joint_map):
    return joint_map if isinstance(joint_map, JointNameMap) else JointNameMap(joint_map)


def _values(msg, field):
    try:
        values = np.asarray(getattr(msg, field), dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise JointStateError('non_finite', f'JointState {field} is not numeric ({err})') from None
    if values.ndim != 1 or values.size != len(msg.name):
        raise JointStateError('length_mismatch', f'JointState has {len(msg.name)} names but '
                              f'{values.size} {field} values')
    return values


def check_lengths(msg):
    """JointStateError(length_mismatch) unless velocity and effort are empty or one per name."""
    for field in ('velocity', 'effort'):
        if len(getattr(msg, field)):
            _values(msg, field)


def _mapped(msg, joint_map, field):
    values = _values(msg, field)
    index = joint_map.indices(msg.name)
    picked = values[index]
    bad = ~np.isfinite(picked)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise JointStateError('non_finite', f'JointState {field} of joint {joint_map.names[first]!r} '
                              f'is {picked[first]}')
    return picked


def read_joint_state(msg, joint_map):
    """(t, q) from a JointState: t = header.stamp [s], q (n,) positions in joint_map order.

    joint_map: a JointNameMap, or a sequence of names (a map is then built
    each call; keep a JointNameMap for streams). Extra joints in the message
    are ignored, as are their values (NaN there is fine). Velocity and
    effort are not read, but must be empty or one per name.
    Raises JointStateError (missing_joint, duplicate_name, length_mismatch,
    non_finite).

    Example: names ['j2', 'j1', 'gripper'], position [0.2, 0.1, nan], stamp
    (3 s, 5e8 ns), joint_map ['j1', 'j2'] -> (3.5, array([0.1, 0.2])).
    """
    joint_map = _as_map(joint_map)
    q = _mapped(msg, joint_map, 'position')
    check_lengths(msg)
    return stamp_to_ns(msg.header.stamp) / NS_PER_S, q


def read_joint_velocities(msg, joint_map):
    """(n,) velocities in joint_map order; JointStateError as read_joint_state.

    A message without velocities (empty array, allowed by JointState) is a
    length_mismatch here: the caller asked for them.
    """
    return _mapped(msg, _as_map(joint_map), 'velocity')


def read_joint_efforts(msg, joint_map):
    """(n,) efforts in joint_map order; JointStateError as read_joint_velocities (an empty effort is a mismatch)."""
    return _mapped(msg, _as_map(joint_map), 'effort')
