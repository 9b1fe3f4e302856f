"""``diagnostic_msgs`` builders, for nodes that report on ``/diagnostics``.

diagnostic_updater is not available as a wheel; these two functions are the
part of it the package needs. A node keeps its own counters and, on a timer,
publishes ``diagnostic_array(stamp_ns, [diagnostic_status(...), ...])``.
"""

import math
import numbers

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from msg_bridge.joint_state import ns_to_stamp

LEVELS = {
    'OK': DiagnosticStatus.OK,
    'WARN': DiagnosticStatus.WARN,
    'ERROR': DiagnosticStatus.ERROR,
    'STALE': DiagnosticStatus.STALE,
}


def _level_byte(level):
    if isinstance(level, str):
        if level.upper() not in LEVELS:
            raise ValueError(f'diagnostic level {level!r}; expected one of {", ".join(LEVELS)}')
        return LEVELS[level.upper()]
    if isinstance(level, bytes) and level in LEVELS.values():
        return level
    if isinstance(level, numbers.Integral) and not isinstance(level, bool) and 0 <= level <= 3:
        return bytes([level])
    raise ValueError(f'diagnostic level {level!r}; expected one of {", ".join(LEVELS)} or 0..3')


def _value_text(key, value):
    """Floats keep full precision (repr); ints, bools and strings as written."""
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, numbers.Integral)):
        return str(value) if isinstance(value, bool) else str(int(value))
    if isinstance(value, numbers.Real):
        value = float(value)
        return repr(value) if math.isfinite(value) else str(value)
    raise TypeError(f'diagnostic value {key}={value!r} is a {type(value).__name__}; expected a number or str')


def diagnostic_status(name, level, message, values=None, hardware_id=''):
    """Build a DiagnosticStatus.

    name: e.g. '/irc5_egm_bridge: EGM input'; level: 'OK', 'WARN', 'ERROR',
    'STALE' (any case), DiagnosticStatus.OK..STALE bytes, or 0..3;
    message: one human-readable line; values: {key: number or str}, in
    insertion order, written as KeyValue strings (floats via repr, so
    nothing is rounded); hardware_id: the device reported on.
    Raises ValueError for an unknown level, TypeError for a value that is
    neither number nor string.

    Example: diagnostic_status('egm', 'WARN', 'late', {'drops': 3, 'rate_hz': 249.5})
    -> level DiagnosticStatus.WARN, values [KeyValue('drops', '3'), KeyValue('rate_hz', '249.5')].
    """
    status = DiagnosticStatus()
    status.name = name
    status.level = _level_byte(level)
    status.message = message
    status.hardware_id = hardware_id
    status.values = [KeyValue(key=str(key), value=_value_text(key, value)) for key, value in (values or {}).items()]
    return status


def diagnostic_array(stamp, statuses):
    """DiagnosticArray holding ``statuses`` (a sequence of DiagnosticStatus).

    stamp: ROS time as integer ns, or a builtin_interfaces/Time.
    """
    array = DiagnosticArray()
    array.header.stamp = stamp if isinstance(stamp, Time) else ns_to_stamp(stamp)
    array.status = list(statuses)
    return array
