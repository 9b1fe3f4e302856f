"""EGM datagrams <-> records: :func:`decode_egm_robot`, :func:`encode_egm_robot` (rad here, degrees on the wire)."""

from dataclasses import dataclass

import numpy as np
from google.protobuf.message import DecodeError

from slip_monitor.egm.proto import CLASSES, EgmHeader, EgmRobot

SEQNO_MODULUS = 2 ** 32
TM_MODULUS = 2 ** 32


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
    message.motorState.state = CLASSES['EgmMotorState'].MOTORS_ON
    message.mciState.state = CLASSES['EgmMCIState'].MCI_RUNNING
    message.rapidExecState.state = CLASSES['EgmRapidCtrlExecState'].RAPID_RUNNING
    return message.SerializeToString()

