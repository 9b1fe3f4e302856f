"""IRC5 EGM protocol: protobuf wire format and the kernel's count of lost datagrams.

The wire-format checks encode bytes by hand from the field numbers of ABB's
egm.proto, so they do not trust the descriptor built in slip_monitor.egm.proto.
This file needs only protobuf and numpy, so it runs as it is under the
protobuf Ubuntu 24.04 ships (3.21, PyPI 4.21.12) as well as today's.
"""

import math
import os
import socket
import struct

import numpy as np
import pytest

from slip_monitor.egm.kernel import SO_RXQ_OVFL, proc_udp_drops, receive_buffer_drops
from slip_monitor.egm.proto import EgmRobot
from slip_monitor.egm.wire import EgmDecodeError, decode_egm_robot, encode_egm_robot

# ---------------------------------------------------------------- wire format by hand

def varint(value):
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def field_varint(number, value):
    return varint(number << 3 | 0) + varint(value)


def field_double(number, value):
    return varint(number << 3 | 1) + struct.pack('<d', value)


def field_bytes(number, payload):
    return varint(number << 3 | 2) + varint(len(payload)) + payload


def hand_egm_robot(seqno, tm, joints_deg, sec=None, usec=None, packed=False, extra=b''):
    """EgmRobot: header=1 {seqno=1, tm=2, mtype=3}, feedBack=2 {joints=1 {joints=1}, time=4 {sec=1, usec=2}}."""
    header = field_varint(1, seqno) + field_varint(2, tm) + field_varint(3, 2)
    if packed:
        joints = field_bytes(1, b''.join(struct.pack('<d', v) for v in joints_deg))
    else:
        joints = b''.join(field_double(1, v) for v in joints_deg)
    feedback = field_bytes(1, joints)
    if sec is not None:
        feedback += field_bytes(4, field_varint(1, sec) + field_varint(2, usec))
    return field_bytes(1, header) + field_bytes(2, feedback) + extra


def read_fields(data):
    """{field number: [raw values]} of one protobuf message level (varint, 64-bit and bytes only)."""
    fields = {}
    pos = 0
    while pos < len(data):
        key, pos = _read_varint(data, pos)
        number, wire_type = key >> 3, key & 7
        if wire_type == 0:
            value, pos = _read_varint(data, pos)
        elif wire_type == 1:
            value, pos = struct.unpack('<d', data[pos:pos + 8])[0], pos + 8
        elif wire_type == 2:
            length, pos = _read_varint(data, pos)
            value, pos = data[pos:pos + length], pos + length
        else:
            raise AssertionError(f'unexpected wire type {wire_type}')
        fields.setdefault(number, []).append(value)
    return fields


def _read_varint(data, pos):
    value = shift = 0
    while True:
        byte = data[pos]
        pos += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, pos


JOINTS_DEG = [10.0, -20.5, 30.25, -179.0, 90.0, 359.875]


@pytest.mark.parametrize('packed', [False, True])
def test_decode_hand_encoded_datagram(packed):
    unknown = field_varint(15, 1) + field_bytes(13, b'\x08\x01')
    data = hand_egm_robot(42, 123_456, JOINTS_DEG, sec=1_700_000_000, usec=250_000, packed=packed, extra=unknown)
    sample = decode_egm_robot(data, 6, sender=('10.0.0.5', 6510))
    assert sample.seqno == 42
    assert sample.tm_ms == 123_456
    assert sample.robot_time_ns == 1_700_000_000_250_000_000
    np.testing.assert_allclose(sample.q, np.array(JOINTS_DEG) * math.pi / 180, rtol=1e-15)
    assert sample.sender == ('10.0.0.5', 6510)


def test_decode_docstring_example_and_tm_fallback():
    data = bytes.fromhex('0a0408071064' '120b0a09' '090000000000806640')
    assert data == field_bytes(1, field_varint(1, 7) + field_varint(2, 100)) + field_bytes(
        2, field_bytes(1, field_double(1, 180.0)))
    sample = decode_egm_robot(data, expected_joints=1)
    assert (sample.seqno, sample.tm_ms, sample.robot_time_ns) == (7, 100, 100_000_000)
    assert sample.q[0] == pytest.approx(math.pi, rel=1e-15)


def test_encode_uses_official_field_numbers():
    q = np.radians(JOINTS_DEG)
    data = encode_egm_robot(2 ** 32 + 5, 1_234_567_891_250_000, q)
    top = read_fields(data)
    header = read_fields(top[1][0])
    assert header[1] == [5] and header[2] == [1_234_567_891 % 2 ** 32] and header[3] == [2]
    feedback = read_fields(top[2][0])
    np.testing.assert_allclose(read_fields(feedback[1][0])[1], JOINTS_DEG, rtol=1e-15)
    clock = read_fields(feedback[4][0])
    assert clock == {1: [1_234_567], 2: [891_250]}
    assert read_fields(top[4][0]) == {1: [1]}  # motorState MOTORS_ON
    assert read_fields(top[5][0]) == {1: [3]}  # mciState MCI_RUNNING


def test_round_trip_to_float_precision():
    rng = np.random.default_rng(7)
    for seqno in range(50):
        q = rng.uniform(-math.pi, math.pi, 6)
        sample = decode_egm_robot(encode_egm_robot(seqno, seqno * 4_000_000 + 10 ** 15, q))
        np.testing.assert_allclose(sample.q, q, rtol=1e-14, atol=1e-15)
        assert sample.seqno == seqno
        assert sample.robot_time_ns == seqno * 4_000_000 + 10 ** 15


def _reason(data, expected_joints=6):
    with pytest.raises(EgmDecodeError) as err:
        decode_egm_robot(data, expected_joints)
    return err.value.reason


def test_bad_datagrams_get_a_reason():
    good = encode_egm_robot(1, 4_000_000, np.zeros(6))
    assert _reason(good[:-1]) == 'truncated'
    assert _reason(good[:3]) == 'truncated'
    assert _reason(hand_egm_robot(1, 2, JOINTS_DEG)[:-4]) == 'truncated'
    assert _reason(b'\x0f') == 'malformed'
    assert _reason(b'hello world') == 'malformed'
    assert _reason(b'') == 'malformed'
    assert _reason(field_bytes(2, field_bytes(1, field_double(1, 1.0)))) == 'malformed'
    assert _reason(hand_egm_robot(1, 2, [math.nan] * 6)) == 'malformed'
    clock_without_usec = field_bytes(1, field_varint(1, 1) + field_varint(2, 2)) + field_bytes(
        2, field_bytes(1, b''.join(field_double(1, v) for v in JOINTS_DEG)) + field_bytes(4, field_varint(1, 5)))
    assert _reason(clock_without_usec) == 'malformed'
    assert _reason(encode_egm_robot(1, 0, np.zeros(7))) == 'wrong_joint_count'
    assert _reason(good, expected_joints=7) == 'wrong_joint_count'


def test_message_classes_follow_egm_proto():
    descriptor = EgmRobot.DESCRIPTOR
    assert descriptor.full_name == 'abb.egm.EgmRobot'
    assert {f.name: f.number for f in descriptor.fields}['feedBack'] == 2
    joints = descriptor.fields_by_name['feedBack'].message_type.fields_by_name['joints']
    assert joints.message_type.fields_by_name['joints'].number == 1


# ---------------------------------------------------------------- datagrams the kernel drops

@pytest.mark.skipif(not os.path.exists('/proc/net/udp'), reason='Linux only: SO_RXQ_OVFL and /proc/net/udp')
def test_kernel_counts_datagrams_lost_to_a_full_receive_buffer():
    """Flood a socket nobody reads, with the smallest receive buffer; the kernel's two counts agree."""
    datagram = encode_egm_robot(1, 4_000_000, np.zeros(6))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as bridge, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as robot:
        bridge.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1)  # the kernel rounds it up to its minimum
        bridge.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)
        bridge.bind(('127.0.0.1', 0))
        inode = os.fstat(bridge.fileno()).st_ino
        assert proc_udp_drops(inode) == 0
        sent = 2000
        for _ in range(sent):
            robot.sendto(datagram, bridge.getsockname())
        lost = proc_udp_drops(inode)
        bridge.setblocking(False)
        queued = []
        while True:
            try:
                queued.append(bridge.recvmsg(65535, socket.CMSG_SPACE(4)))
            except BlockingIOError:
                break
        assert 0 < len(queued) < sent
        assert lost == sent - len(queued)
        robot.sendto(datagram, bridge.getsockname())
        _, ancdata, _, _ = bridge.recvmsg(65535, socket.CMSG_SPACE(4))
        assert receive_buffer_drops(ancdata) == lost
    assert receive_buffer_drops([]) is None
    assert proc_udp_drops(inode) is None  # closed: no longer listed


def _ipv6_loopback():
    try:
        with socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as sock:
            sock.bind(('::1', 0))
        return True
    except OSError:
        return False


@pytest.mark.skipif(not (os.path.exists('/proc/net/udp6') and _ipv6_loopback()), reason='needs IPv6 loopback')
def test_ipv6_sockets_are_found_in_proc_net_udp6():
    with socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as bridge:
        bridge.bind(('::1', 0))
        inode = os.fstat(bridge.fileno()).st_ino
        assert proc_udp_drops(inode, ipv6=True) == 0
        assert proc_udp_drops(inode, ipv6=False) is None
