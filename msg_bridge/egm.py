"""ABB IRC5 Externally Guided Motion (EGM): protobuf messages and stream bookkeeping.

No ROS here: this module turns UDP datagrams into plain records and keeps the
counts a bridge reports (including the kernel's count of datagrams lost to a
full receive buffer); :mod:`slip_monitor.nodes.egm_bridge` does the sockets
and publishing, :mod:`slip_monitor.commands.egm_simulator` the sending side.

The message classes are built at import time from a ``FileDescriptorProto``
assembled below, so no ``protoc`` is needed. Names, types and field numbers
follow ABB's ``egm.proto`` (protocol V1.1, package ``abb.egm``, proto2).
Fields added by later RobotWare releases arrive as unknown fields and are
ignored, so newer controllers decode the same way.

Units at this edge: the controller sends joints in degrees; every record
this module returns holds radians. Times are integer nanoseconds.

The bridge is passive: it only reads ``EgmRobot``. ``EgmSensor`` is built
so that tests and tools can encode it, never to command a robot.
"""

import math
import socket
import struct
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.message import DecodeError

PACKAGE = 'abb.egm'
SEQNO_MODULUS = 2 ** 32
TM_MODULUS = 2 ** 32

# (label, type, name, number): a scalar type by its proto name, an enum or
# message by its name in _ENUMS / _MESSAGES.
_MESSAGES = {
    'EgmHeader': (
        ('optional', 'uint32', 'seqno', 1),
        ('optional', 'uint32', 'tm', 2),
        ('optional', 'EgmHeader.MessageType', 'mtype', 3),
    ),
    'EgmCartesian': (
        ('required', 'double', 'x', 1),
        ('required', 'double', 'y', 2),
        ('required', 'double', 'z', 3),
    ),
    'EgmQuaternion': (
        ('required', 'double', 'u0', 1),
        ('required', 'double', 'u1', 2),
        ('required', 'double', 'u2', 3),
        ('required', 'double', 'u3', 4),
    ),
    'EgmEuler': (
        ('required', 'double', 'x', 1),
        ('required', 'double', 'y', 2),
        ('required', 'double', 'z', 3),
    ),
    'EgmClock': (
        ('required', 'uint64', 'sec', 1),
        ('required', 'uint64', 'usec', 2),
    ),
    'EgmPose': (
        ('optional', 'EgmCartesian', 'pos', 1),
        ('optional', 'EgmQuaternion', 'orient', 2),
        ('optional', 'EgmEuler', 'euler', 3),
    ),
    'EgmCartesianSpeed': (
        ('repeated', 'double', 'value', 1),
    ),
    'EgmJoints': (
        ('repeated', 'double', 'joints', 1),
    ),
    'EgmExternalJoints': (
        ('repeated', 'double', 'joints', 1),
    ),
    'EgmPlanned': (
        ('optional', 'EgmJoints', 'joints', 1),
        ('optional', 'EgmPose', 'cartesian', 2),
        ('optional', 'EgmJoints', 'externalJoints', 3),
        ('optional', 'EgmClock', 'time', 4),
    ),
    'EgmSpeedRef': (
        ('optional', 'EgmJoints', 'joints', 1),
        ('optional', 'EgmCartesianSpeed', 'cartesians', 2),
        ('optional', 'EgmJoints', 'externalJoints', 3),
    ),
    'EgmFeedBack': (
        ('optional', 'EgmJoints', 'joints', 1),
        ('optional', 'EgmPose', 'cartesian', 2),
        ('optional', 'EgmJoints', 'externalJoints', 3),
        ('optional', 'EgmClock', 'time', 4),
    ),
    'EgmMotorState': (
        ('required', 'EgmMotorState.MotorStateType', 'state', 1),
    ),
    'EgmMCIState': (
        ('required', 'EgmMCIState.MCIStateType', 'state', 1),
    ),
    'EgmRapidCtrlExecState': (
        ('required', 'EgmRapidCtrlExecState.RapidCtrlExecStateType', 'state', 1),
    ),
    'EgmTestSignals': (
        ('repeated', 'double', 'signals', 1),
    ),
    'EgmMeasuredForce': (
        ('repeated', 'double', 'force', 1),
    ),
    'EgmRobot': (
        ('optional', 'EgmHeader', 'header', 1),
        ('optional', 'EgmFeedBack', 'feedBack', 2),
        ('optional', 'EgmPlanned', 'planned', 3),
        ('optional', 'EgmMotorState', 'motorState', 4),
        ('optional', 'EgmMCIState', 'mciState', 5),
        ('optional', 'bool', 'mciConvergenceMet', 6),
        ('optional', 'EgmTestSignals', 'testSignals', 7),
        ('optional', 'EgmRapidCtrlExecState', 'rapidExecState', 8),
        ('optional', 'EgmMeasuredForce', 'measuredForce', 9),
        ('optional', 'double', 'utilizationRate', 10),
    ),
    'EgmSensor': (
        ('optional', 'EgmHeader', 'header', 1),
        ('optional', 'EgmPlanned', 'planned', 2),
        ('optional', 'EgmSpeedRef', 'speedRef', 3),
    ),
}

# Nested enums, keyed 'Message.Enum'; the first value is the proto2 default.
_ENUMS = {
    'EgmHeader.MessageType': (
        ('MSGTYPE_UNDEFINED', 0), ('MSGTYPE_COMMAND', 1), ('MSGTYPE_DATA', 2),
        ('MSGTYPE_CORRECTION', 3), ('MSGTYPE_PATH_CORRECTION', 4)),
    'EgmMotorState.MotorStateType': (
        ('MOTORS_UNDEFINED', 0), ('MOTORS_ON', 1), ('MOTORS_OFF', 2)),
    'EgmMCIState.MCIStateType': (
        ('MCI_UNDEFINED', 0), ('MCI_ERROR', 1), ('MCI_STOPPED', 2), ('MCI_RUNNING', 3)),
    'EgmRapidCtrlExecState.RapidCtrlExecStateType': (
        ('RAPID_UNDEFINED', 0), ('RAPID_STOPPED', 1), ('RAPID_RUNNING', 2)),
}

_F = descriptor_pb2.FieldDescriptorProto
_SCALARS = {'double': _F.TYPE_DOUBLE, 'uint32': _F.TYPE_UINT32, 'uint64': _F.TYPE_UINT64, 'bool': _F.TYPE_BOOL}
_LABELS = {'optional': _F.LABEL_OPTIONAL, 'required': _F.LABEL_REQUIRED, 'repeated': _F.LABEL_REPEATED}


def egm_file_descriptor():
    """The ``egm.proto`` description as a ``FileDescriptorProto`` (proto2, package abb.egm)."""
    proto = descriptor_pb2.FileDescriptorProto(name='abb/egm.proto', package=PACKAGE, syntax='proto2')
    for message_name, fields_ in _MESSAGES.items():
        message = proto.message_type.add(name=message_name)
        for enum_key, values in _ENUMS.items():
            owner, _, enum_name = enum_key.partition('.')
            if owner == message_name:
                enum = message.enum_type.add(name=enum_name)
                for value_name, number in values:
                    enum.value.add(name=value_name, number=number)
        for label, type_name, name, number in fields_:
            entry = message.field.add(name=name, number=number, label=_LABELS[label])
            if type_name in _SCALARS:
                entry.type = _SCALARS[type_name]
            else:
                entry.type = _F.TYPE_ENUM if type_name in _ENUMS else _F.TYPE_MESSAGE
                entry.type_name = f'.{PACKAGE}.{type_name}'
    return proto


def _message_class_factory(pool):
    """The factory descriptor -> message class, with whichever API this protobuf has.

    ``message_factory.GetMessageClass`` is missing from protobuf 3.21
    (Ubuntu 24.04's; PyPI 4.21.12), which has only
    ``MessageFactory.GetPrototype``; today's releases have only the former.
    """
    get_message_class = getattr(message_factory, 'GetMessageClass', None)
    if get_message_class is not None:
        return get_message_class
    return message_factory.MessageFactory(pool).GetPrototype


def _build_classes():
    pool = descriptor_pool.DescriptorPool()
    pool.Add(egm_file_descriptor())
    make_class = _message_class_factory(pool)
    return {name: make_class(pool.FindMessageTypeByName(f'{PACKAGE}.{name}')) for name in _MESSAGES}


_CLASSES = _build_classes()
EgmRobot = _CLASSES['EgmRobot']
EgmSensor = _CLASSES['EgmSensor']
EgmHeader = _CLASSES['EgmHeader']


# ---------------------------------------------------------------- decoding

DROP_REASONS = ('malformed', 'truncated', 'foreign_sender', 'wrong_joint_count', 'out_of_order',
                'out_of_range', 'stale_time')


class EgmDecodeError(ValueError):
    """A datagram that is not a usable ``EgmRobot``.

    ``reason`` is one of ``malformed`` (not protobuf; lacking header.seqno,
    header.tm, feedBack.joints or a required field; a non-finite joint),
    ``truncated`` (the bytes end inside a field) or ``wrong_joint_count``.
    """

    def __init__(self, reason, detail):
        super().__init__(f'{reason}: {detail}')
        self.reason = reason
        self.detail = detail


@dataclass(frozen=True)
class EgmSample:
    """One decoded ``EgmRobot`` datagram.

    seqno: header.seqno; tm_ms: header.tm, the controller's send time [ms]
    (wraps at 2**32).
    robot_time_ns: feedBack.time (sec, usec) in ns when the controller sends
    it, else header.tm in ns.
    q: (n,) feedBack.joints in rad.
    sender: (address, port) of the datagram, or None.
    """

    seqno: int
    tm_ms: int
    robot_time_ns: int
    q: np.ndarray
    sender: tuple = None


def _read_varint(data, pos):
    """Return (value, next position), or None if the bytes end inside the varint."""
    value = 0
    shift = 0
    while pos < len(data):
        byte = data[pos]
        pos += 1
        value |= (byte & 0x7F) << shift
        if byte < 0x80:
            return value, pos
        shift += 7
    return None


def wire_ends_inside_field(data):
    """True if ``data`` is protobuf wire format cut short in a top-level field.

    Only the top level is walked: a datagram cut anywhere inside a nested
    message cuts the length-delimited top-level field that holds it. Used to
    tell a truncated datagram from garbage once the parser has refused it.
    """
    pos = 0
    while pos < len(data):
        tag = _read_varint(data, pos)
        if tag is None:
            return True
        key, pos = tag
        wire_type = key & 7
        if wire_type == 0:
            value = _read_varint(data, pos)
            if value is None:
                return True
            pos = value[1]
        elif wire_type in (1, 5):
            pos += 8 if wire_type == 1 else 4
            if pos > len(data):
                return True
        elif wire_type == 2:
            length = _read_varint(data, pos)
            if length is None or length[1] + length[0] > len(data):
                return True
            pos = length[1] + length[0]
        else:
            return False
    return False


def decode_egm_robot(data, expected_joints=6, sender=None):
    """Decode one ``EgmRobot`` datagram into an :class:`EgmSample` (joints in rad).

    data: the datagram's bytes; expected_joints: how many entries
    feedBack.joints must have; sender: (address, port), copied into the record.
    Raises EgmDecodeError with ``reason`` malformed, truncated or
    wrong_joint_count.

    Example: the bytes ``0a 04 08 07 10 64  12 0b 0a 09 09 00..00 80 66 40``
    (header seqno 7, tm 100; feedBack.joints [180.0]) decode with
    expected_joints=1 to seqno=7, tm_ms=100, robot_time_ns=100_000_000,
    q=[pi].
    """
    message = EgmRobot()
    try:
        message.ParseFromString(bytes(data))
    except DecodeError:
        if wire_ends_inside_field(data):
            raise EgmDecodeError('truncated', f'{len(data)} bytes end inside a field') from None
        raise EgmDecodeError('malformed', f'{len(data)} bytes are not protobuf wire format') from None
    if not (message.HasField('header') and message.header.HasField('seqno') and message.header.HasField('tm')):
        raise EgmDecodeError('malformed', 'no header.seqno/header.tm')
    if not (message.HasField('feedBack') and message.feedBack.HasField('joints')):
        raise EgmDecodeError('malformed', 'no feedBack.joints')
    if not message.IsInitialized():
        raise EgmDecodeError('malformed', 'missing required ' + ', '.join(message.FindInitializationErrors()))
    joints = message.feedBack.joints.joints
    if len(joints) != expected_joints:
        raise EgmDecodeError('wrong_joint_count', f'{len(joints)} joints; expected {expected_joints}')
    q = np.radians(np.asarray(joints, dtype=float))
    if not np.all(np.isfinite(q)):
        raise EgmDecodeError('malformed', f'non-finite joint value in {list(joints)}')
    if message.feedBack.HasField('time'):
        clock = message.feedBack.time
        robot_time_ns = clock.sec * 1_000_000_000 + clock.usec * 1_000
    else:
        robot_time_ns = message.header.tm * 1_000_000
    return EgmSample(seqno=message.header.seqno, tm_ms=message.header.tm, robot_time_ns=robot_time_ns,
                     q=q, sender=sender)


def encode_egm_robot(seqno, robot_time_ns, q, tm_ms=None):
    """Encode an ``EgmRobot`` datagram as a controller streaming positions sends it.

    seqno: header.seqno (taken modulo 2**32); robot_time_ns: the controller
    clock, written to feedBack.time (sec, usec: sub-microsecond digits are
    dropped, as the protocol has no finer field); q: (n,) joints in rad,
    written in degrees; tm_ms: header.tm, by default robot_time_ns in ms
    modulo 2**32. Motors on, EGM and RAPID running. Returns bytes.
    """
    q = np.asarray(q, dtype=float)
    if q.ndim != 1:
        raise ValueError(f'encode_egm_robot: q.shape={q.shape}; expected (n,)')
    robot_time_ns = int(robot_time_ns)
    if robot_time_ns < 0:
        raise ValueError(f'encode_egm_robot: robot_time_ns={robot_time_ns}; expected >= 0')
    message = EgmRobot()
    message.header.seqno = int(seqno) % SEQNO_MODULUS
    message.header.tm = (robot_time_ns // 1_000_000 if tm_ms is None else int(tm_ms)) % TM_MODULUS
    message.header.mtype = EgmHeader.MSGTYPE_DATA
    message.feedBack.joints.joints.extend(np.degrees(q).tolist())
    message.feedBack.time.sec = robot_time_ns // 1_000_000_000
    message.feedBack.time.usec = robot_time_ns % 1_000_000_000 // 1_000
    message.motorState.state = _CLASSES['EgmMotorState'].MOTORS_ON
    message.mciState.state = _CLASSES['EgmMCIState'].MCI_RUNNING
    message.rapidExecState.state = _CLASSES['EgmRapidCtrlExecState'].RAPID_RUNNING
    return message.SerializeToString()


# ---------------------------------------------------------------- clock and sequence

class ClockOffsetTracker:
    """Maps the controller clock onto ROS time: t_ros = t_robot + offset.

    Every datagram gives ``o = t_receive - t_robot = offset + delay`` with
    delay >= 0, so the least-delayed datagram bounds the offset best
    (minimum-delay filter). The estimate drops at once to the minimum of
    ``o`` over the last ``window_s`` of robot time, and rises towards it no
    faster than ``max_slew`` (s per s of robot time), which follows the ppm
    drift between two clocks without following bursts of delay. It restarts
    when the robot clock runs backwards or the window minimum sits more
    than ``reset_s`` above the estimate (a clock was stepped).
    """

    def __init__(self, window_s=2.0, max_slew=1e-4, reset_s=0.5):
        if not window_s > 0:
            raise ValueError(f'clock window_s={window_s}; expected > 0')
        if not max_slew >= 0:
            raise ValueError(f'clock max_slew={max_slew}; expected >= 0')
        if not reset_s > 0:
            raise ValueError(f'clock reset_s={reset_s}; expected > 0')
        self.window_ns = int(window_s * 1e9)
        self.max_slew = max_slew
        self.reset_ns = int(reset_s * 1e9)
        self.offset_ns = None
        self.delay_ns = 0
        self.resets = 0
        self._window = deque()
        self._last_robot_ns = None

    def update(self, robot_ns, receive_ns):
        """Feed one datagram's robot time and receive time [ns]; return offset_ns."""
        sample = receive_ns - robot_ns
        if self.offset_ns is not None and robot_ns < self._last_robot_ns:
            self.resets += 1
            self.offset_ns = None
        if self.offset_ns is None:
            self._window.clear()
            self.offset_ns = sample
            self._last_robot_ns = robot_ns
        while self._window and self._window[-1][1] >= sample:
            self._window.pop()
        self._window.append((robot_ns, sample))
        while robot_ns - self._window[0][0] > self.window_ns:
            self._window.popleft()
        target = self._window[0][1]
        if target - self.offset_ns > self.reset_ns:
            self.resets += 1
            self.offset_ns = target
        elif target <= self.offset_ns:
            self.offset_ns = target
        else:
            step = int(self.max_slew * (robot_ns - self._last_robot_ns))
            self.offset_ns = min(target, self.offset_ns + step)
        self._last_robot_ns = robot_ns
        self.delay_ns = sample - self.offset_ns
        return self.offset_ns

    def to_ros_ns(self, robot_ns):
        """Robot time [ns] on the ROS clock, with the current offset."""
        if self.offset_ns is None:
            raise ValueError('ClockOffsetTracker.to_ros_ns: no datagram seen yet')
        return robot_ns + self.offset_ns


class SequenceTracker:
    """Counts gaps and reordering in header.seqno (uint32, wraps).

    A seqno up to ``reorder_window`` behind the newest is late (reordered or
    duplicated); further behind, or more than half the range ahead, the
    controller restarted its count. :meth:`update` returns one of
    'first', 'next', 'gap', 'late', 'restart'.
    """

    def __init__(self, reorder_window=16):
        if not 1 <= reorder_window < SEQNO_MODULUS // 2:
            raise ValueError(f'reorder_window={reorder_window}; expected 1 <= reorder_window < 2**31')
        self.reorder_window = reorder_window
        self.newest = None
        self.gaps = 0
        self.missing = 0
        self.reorders = 0
        self.restarts = 0

    def update(self, seqno):
        """Classify ``seqno`` against the newest seen so far and count it."""
        if self.newest is None:
            self.newest = seqno
            return 'first'
        ahead = (seqno - self.newest) % SEQNO_MODULUS
        behind = (self.newest - seqno) % SEQNO_MODULUS
        if behind <= self.reorder_window:
            self.reorders += 1
            return 'late'
        self.newest = seqno
        if ahead == 1:
            return 'next'
        if ahead < SEQNO_MODULUS // 2:
            self.gaps += 1
            self.missing += ahead - 1
            return 'gap'
        self.restarts += 1
        return 'restart'


# ---------------------------------------------------------------- the kernel's count of lost datagrams

# Linux's SO_RXQ_OVFL (asm-generic/socket.h); Python's socket module does not always name it.
SO_RXQ_OVFL = getattr(socket, 'SO_RXQ_OVFL', 40)
# Its ancillary data is one native __u32.
RXQ_OVFL_FORMAT = '=I'
ANCILLARY_BYTES = socket.CMSG_SPACE(struct.calcsize(RXQ_OVFL_FORMAT))
# /proc/net/udp(6) columns (after splitting on blanks) of the socket's inode and its drop count.
PROC_INODE_COLUMN = 9
PROC_DROPS_COLUMN = 12


def receive_buffer_drops(ancdata):
    """Datagrams the socket lost so far to a full receive buffer, from recvmsg's ancillary data.

    ancdata: the list of (level, type, bytes) of ``socket.recvmsg`` on a
    socket with SO_RXQ_OVFL set; the kernel attaches its running count
    (sk_drops, since the socket was opened) to each datagram. Returns the
    count, or None when the datagram carries none.
    """
    size = struct.calcsize(RXQ_OVFL_FORMAT)
    for level, kind, data in ancdata:
        if level == socket.SOL_SOCKET and kind == SO_RXQ_OVFL and len(data) >= size:
            return struct.unpack(RXQ_OVFL_FORMAT, data[:size])[0]
    return None


def proc_udp_drops(inode, ipv6=False, proc_net='/proc/net'):
    """The ``drops`` column of /proc/net/udp (udp6) for the socket with this inode; None if not listed."""
    try:
        lines = Path(proc_net, 'udp6' if ipv6 else 'udp').read_text().splitlines()[1:]
    except OSError:
        return None
    for line in lines:
        columns = line.split()
        if len(columns) > PROC_DROPS_COLUMN and columns[PROC_INODE_COLUMN] == str(inode):
            return int(columns[PROC_DROPS_COLUMN])
    return None


# ---------------------------------------------------------------- stream

@dataclass
class _Period:
    start_ns: int
    lost_before: int
    received: int = 0
    dropped: int = 0
    gaps: int = 0


class EgmInput:
    """Every datagram a bridge receives goes through :meth:`feed`, and is counted.

    settings: slip_monitor.settings.EgmBridgeSettings (allowed_sender,
    joint_names, stamping, joint_bound, reorder_window, clock_window);
    start_ns: ROS time [ns] at which the first reporting period starts.
    received == published + sum(dropped.values()) at all times. Datagrams
    the kernel dropped before the bridge could read them are counted apart
    (``lost_receive_buffer``, from :meth:`note_receive_buffer_drops`).

    The stamps it returns strictly increase: a datagram whose stamp would
    not be later than the last published one is dropped as ``stale_time``.
    With robot_clock that is a feedBack.time that does not advance (a
    controller resending old feedback under a new seqno; its positions
    cannot be placed in time), or a clock-offset correction larger than the
    sample interval (a first datagram that was delayed); late seqnos are
    dropped before (``out_of_order``), so reordering never makes stamps run
    backwards either.
    """

    def __init__(self, settings, start_ns=0):
        self.settings = settings
        self.received = 0
        self.published = 0
        self.dropped = dict.fromkeys(DROP_REASONS, 0)
        self.lost_receive_buffer = None
        self.last_error = ''
        self.last_sender = ''
        self.last_receive_ns = None
        self.last_stamp_ns = None
        self._last_robot_ns = None
        self.sequence = SequenceTracker(settings.reorder_window)
        self.clock = ClockOffsetTracker(window_s=settings.clock_window)
        self._period = _Period(start_ns=start_ns, lost_before=0)

    def _drop(self, reason, detail):
        self.dropped[reason] += 1
        self.last_error = detail
        self._period.dropped += 1

    def note_receive_buffer_drops(self, total):
        """The kernel's running count of datagrams lost to a full receive buffer (None: not known)."""
        if total is not None:
            self.lost_receive_buffer = max(total, self.lost_receive_buffer or 0)

    def _out_of_bounds(self, sample):
        beyond = np.flatnonzero(np.abs(sample.q) > self.settings.joint_bound)
        if beyond.size == 0:
            return None
        j = int(beyond[0])
        return (f'seqno {sample.seqno}: joint {j + 1} = {np.degrees(sample.q[j]):.6g} deg beyond the sanity bound '
                f'+-{self.settings.joint_bound:g} rad (joint_bound)')

    def _stale(self, sample, stamp_ns):
        if self.last_stamp_ns is None or stamp_ns > self.last_stamp_ns:
            return None
        if self.settings.stamping == 'robot_clock' and sample.robot_time_ns <= self._last_robot_ns:
            return (f'seqno {sample.seqno}: feedBack.time {sample.robot_time_ns * 1e-9:.6f} s does not advance past '
                    f'the last published datagram\'s {self._last_robot_ns * 1e-9:.6f} s')
        return f'seqno {sample.seqno}: stamp {stamp_ns} ns not after the last published {self.last_stamp_ns} ns'

    def feed(self, data, sender, receive_ns):
        """Handle one datagram received at ``receive_ns`` (ROS time) from ``sender`` (address, port).

        Returns (stamp_ns, EgmSample) for a datagram to publish, or None if it
        was dropped (the reason is counted in ``dropped``).
        """
        self.received += 1
        self.last_receive_ns = receive_ns
        self._period.received += 1
        address = sender[0] if sender else ''
        allowed = self.settings.allowed_sender
        if allowed and address != allowed:
            self._drop('foreign_sender', f'datagram from {address}, allowed {allowed}')
            return None
        try:
            sample = decode_egm_robot(data, len(self.settings.joint_names), sender)
        except EgmDecodeError as err:
            self._drop(err.reason, f'from {address}: {err}')
            return None
        gaps_before = self.sequence.gaps
        if self.sequence.update(sample.seqno) == 'late':
            self._drop('out_of_order', f'seqno {sample.seqno} after {self.sequence.newest}')
            return None
        self._period.gaps += self.sequence.gaps - gaps_before
        beyond = self._out_of_bounds(sample)
        if beyond:
            self._drop('out_of_range', beyond)
            return None
        self.clock.update(sample.robot_time_ns, receive_ns)
        stamp_ns = self.clock.to_ros_ns(sample.robot_time_ns) if self.settings.stamping == 'robot_clock' else receive_ns
        stale = self._stale(sample, stamp_ns)
        if stale:
            self._drop('stale_time', stale)
            return None
        self.last_stamp_ns = stamp_ns
        self._last_robot_ns = sample.robot_time_ns
        self.last_sender = address
        self.published += 1
        return stamp_ns, sample

    def report(self, now_ns):
        """Close a reporting period: (level, message, values) for a diagnostic status.

        level is 'OK', 'WARN' (waiting for a first datagram, or drops,
        sequence gaps or datagrams lost in the receive buffer in the period)
        or 'ERROR' (the stream stopped: nothing in a whole period after
        datagrams had arrived). values: counters and the input rate over the
        period [Hz], the clock offset [s].
        """
        period = self._period
        lost = self.lost_receive_buffer or 0
        self._period = _Period(start_ns=now_ns, lost_before=lost)
        lost_now = lost - period.lost_before
        span_s = (now_ns - period.start_ns) * 1e-9
        rate = period.received / span_s if span_s > 0 else 0.0
        values = {
            'received': self.received,
            'published': self.published,
            **{f'dropped_{reason}': count for reason, count in self.dropped.items()},
            'lost_receive_buffer': 'unknown' if self.lost_receive_buffer is None else self.lost_receive_buffer,
            'sequence_gaps': self.sequence.gaps,
            'sequence_missing': self.sequence.missing,
            'sequence_reorders': self.sequence.reorders,
            'sequence_restarts': self.sequence.restarts,
            'input_rate_hz': round(rate, 3),
            'clock_offset_s': math.nan if self.clock.offset_ns is None else self.clock.offset_ns * 1e-9,
            'clock_delay_s': self.clock.delay_ns * 1e-9,
            'clock_resets': self.clock.resets,
            'stamping': self.settings.stamping,
            'last_sender': self.last_sender,
            'last_error': self.last_error,
        }
        if self.received == 0:
            return 'WARN', 'waiting for EGM datagrams', values
        if period.received == 0:
            silent_s = (now_ns - self.last_receive_ns) * 1e-9
            return 'ERROR', f'no EGM datagram for {silent_s:.1f} s', values
        if period.dropped or period.gaps or lost_now:
            return 'WARN', (f'{period.dropped} dropped, {period.gaps} sequence gaps, {lost_now} lost in the receive '
                            f'buffer in the last {span_s:.1f} s; {rate:.0f} Hz'), values
        return 'OK', f'streaming at {rate:.0f} Hz', values
