"""IRC5 EGM bridge: protobuf wire format, stream bookkeeping, and the node over real UDP and DDS.

The wire-format checks encode bytes by hand from the field numbers of ABB's
egm.proto, so they do not trust the descriptor built in msg_bridge.egm.
"""

import contextlib
import math
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from msg_bridge.egm import (
    ClockOffsetTracker,
    EgmDecodeError,
    EgmInput,
    EgmInputParams,
    SequenceTracker,
    decode_egm_robot,
    encode_egm_robot,
)
from slip_monitor.commands.egm_simulator import egm_datagrams, resample_to_egm_grid
from slip_monitor.logs.joint_log import read_joint_log, write_joint_log

ROOT = Path(__file__).resolve().parents[1]
ARM = [f'joint_{i}' for i in range(1, 7)]
WAIT_S = 15.0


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


# ---------------------------------------------------------------- bookkeeping without ROS

def test_sequence_gap_reorder_wrap_restart():
    tracker = SequenceTracker(reorder_window=16)
    kinds = [tracker.update(s) for s in (0, 1, 2, 5, 6, 4, 7, 7, 8)]
    assert kinds == ['first', 'next', 'next', 'gap', 'next', 'late', 'next', 'late', 'next']
    assert (tracker.gaps, tracker.missing, tracker.reorders, tracker.restarts) == (1, 2, 2, 0)
    wrap = SequenceTracker()
    assert [wrap.update(s) for s in (2 ** 32 - 2, 2 ** 32 - 1, 0, 2)] == ['first', 'next', 'next', 'gap']
    restart = SequenceTracker()
    assert [restart.update(s) for s in (5000, 5001, 0, 1)] == ['first', 'next', 'restart', 'next']


@pytest.mark.parametrize('drift', [20e-6, -20e-6, 0.0])
def test_clock_offset_tracks_minimum_delay_and_drift(drift):
    rng = np.random.default_rng(3)
    offset_ns = 1_797_000_000 * 10 ** 9
    min_delay_ns = 50_000
    window_s = 2.0
    tracker = ClockOffsetTracker(window_s=window_s)
    errors = []
    for k in range(250 * 30):
        robot_ns = 1000 * 10 ** 9 + k * 4_000_000
        true_offset = offset_ns + int(drift * k * 4_000_000)
        delay = min_delay_ns + int(rng.exponential(300_000))
        tracker.update(robot_ns, robot_ns + true_offset + delay)
        errors.append(tracker.offset_ns - true_offset)
    settled = np.array(errors[250 * 5:])
    # The estimate rides on the least delay; a rising offset is seen through a
    # window-long minimum, so it lags by up to drift * window (40 us here).
    lag_ns = max(drift, 0.0) * window_s * 1e9
    assert settled.min() >= min_delay_ns - lag_ns - 5_000, settled.min()
    assert settled.max() <= min_delay_ns + 30_000, settled.max()
    assert tracker.resets == 0


def test_clock_offset_restarts_when_robot_clock_runs_back_or_steps():
    tracker = ClockOffsetTracker(window_s=1.0, reset_s=0.5)
    for k in range(100):
        tracker.update(10 ** 12 + k * 4_000_000, 5 * 10 ** 9 + k * 4_000_000)
    assert tracker.offset_ns == 5 * 10 ** 9 - 10 ** 12
    tracker.update(10, 6 * 10 ** 9)
    assert tracker.resets == 1 and tracker.offset_ns == 6 * 10 ** 9 - 10
    for k in range(1, 400):
        tracker.update(10 + k * 4_000_000, 9 * 10 ** 9 + k * 4_000_000)
    assert tracker.resets == 2 and tracker.offset_ns == 9 * 10 ** 9 - 10


def test_egm_input_counts_every_datagram():
    egm_input = EgmInput(EgmInputParams(allowed_sender='127.0.0.1', stamping='receive_time'), start_ns=0)
    good = [encode_egm_robot(s, s * 4_000_000, np.full(6, 0.01 * s)) for s in range(4)]
    feeds = [(good[0], '127.0.0.1'), (b'\x0f', '127.0.0.1'), (good[1], '127.0.0.2'), (good[2], '127.0.0.1'),
             (good[2][:-2], '127.0.0.1'), (good[1], '127.0.0.1'), (good[3], '127.0.0.1')]
    results = [egm_input.feed(data, (addr, 6510), 10 ** 9 + i) for i, (data, addr) in enumerate(feeds)]
    assert [r[1].seqno if r else None for r in results] == [0, None, None, 2, None, None, 3]
    assert results[3][0] == 10 ** 9 + 3
    assert egm_input.received == 7 and egm_input.published == 3
    assert egm_input.received == egm_input.published + sum(egm_input.dropped.values())
    assert (egm_input.dropped['malformed'], egm_input.dropped['foreign_sender'], egm_input.dropped['truncated'],
            egm_input.dropped['out_of_order']) == (1, 1, 1, 1)
    level, message, values = egm_input.report(2 * 10 ** 9)
    assert level == 'WARN' and '4 dropped' in message and values['input_rate_hz'] == 3.5
    assert egm_input.report(3 * 10 ** 9)[0] == 'ERROR'
    with pytest.raises(ValueError, match="stamping='ros'"):
        EgmInputParams(stamping='ros')
    with pytest.raises(ValueError, match="allowed_sender='robot'"):
        EgmInputParams(allowed_sender='robot')


def test_resample_to_egm_grid():
    t_grid, q_grid = resample_to_egm_grid([0.0, 0.01], np.array([[0.0] * 7, [1.0] * 7]))
    np.testing.assert_allclose(t_grid, [0.0, 0.004, 0.008])
    np.testing.assert_allclose(q_grid[:, 0], [0.0, 0.4, 0.8])
    assert q_grid.shape == (3, 6)
    with pytest.raises(ValueError, match='strictly increase'):
        resample_to_egm_grid([0.0, 0.0], np.zeros((2, 7)))


# ---------------------------------------------------------------- the node over UDP and DDS

def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


@pytest.fixture(scope='module')
def ros_node():
    rclpy = pytest.importorskip('rclpy')
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    rclpy.init()
    node = rclpy.create_node('egm_bridge_test')
    node.joint_states = []
    node.diagnostics = []
    node.create_subscription(JointState, 'joint_states', lambda m: node.joint_states.append((time.monotonic(), m)),
                             1000)
    node.create_subscription(DiagnosticArray, '/diagnostics', node.diagnostics.append, 100)
    node.spin_until = lambda done, timeout=WAIT_S: _spin_until(rclpy, node, done, timeout)
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def _spin_until(rclpy, node, done, timeout):
    deadline = time.monotonic() + timeout
    while not done():
        if time.monotonic() > deadline:
            return False
        rclpy.spin_once(node, timeout_sec=0.02)
    return True


def bridge_values(node):
    """Key-values of the newest bridge diagnostics status, or {}."""
    for array in reversed(node.diagnostics):
        for status in array.status:
            if status.name.startswith('irc5_egm_bridge'):
                return {kv.key: kv.value for kv in status.values}
    return {}


@contextlib.contextmanager
def bridge(node, tmp_path, *params):
    """Start irc5_egm_bridge as a subprocess and wait until its topics reach ``node``."""
    node.joint_states.clear()
    node.diagnostics.clear()
    log = open(tmp_path / 'bridge.log', 'w')
    args = [sys.executable, '-m', 'slip_monitor.nodes.egm_bridge', '--ros-args', '-p', 'diagnostics_period:=0.2']
    for param in params:
        args += ['-p', param]
    process = subprocess.Popen(args, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)
    try:
        ready = node.spin_until(lambda: bridge_values(node) and node.count_publishers('joint_states') > 0
                                or process.poll() is not None)
        assert ready and process.poll() is None, (tmp_path / 'bridge.log').read_text()
        # Diagnostics arriving shows discovery is done; let joint_states finish matching too.
        node.spin_until(lambda: False, timeout=0.3)
        yield process
    finally:
        process.terminate()
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=5)
        log.close()


def wait_for_counts(node, **expected):
    done = node.spin_until(lambda: all(bridge_values(node).get(k) == str(v) for k, v in expected.items()))
    assert done, f'diagnostics never reached {expected}: {bridge_values(node)}'
    return bridge_values(node)


def synthetic_log(path, seconds=1.6):
    """A joint log already on the 4 ms grid, so EGM samples equal log samples."""
    t = np.round(np.arange(0.0, seconds, 0.004), 6)
    phase = np.arange(6)[None, :]
    q = np.column_stack([0.8 * np.sin(2 * np.pi * 0.7 * t[:, None] + phase), np.full(t.size, 0.0457)])
    write_joint_log(path, t, q, meta={'source': 'synthetic test log'})
    return read_joint_log(path)


@pytest.mark.ros
def test_simulator_through_bridge_reproduces_the_log(ros_node, tmp_path):
    log = synthetic_log(tmp_path / 'log.csv')
    port = free_udp_port()
    with bridge(ros_node, tmp_path, f'port:={port}'):
        sim = subprocess.Popen([sys.executable, '-m', 'slip_monitor.commands.egm_simulator', str(tmp_path / 'log.csv'),
                                '--port', str(port)], cwd=ROOT, stderr=subprocess.PIPE, text=True)
        n = log.t.size
        try:
            # Spin while the simulator sends, so that arrival times show the rate.
            arrived = ros_node.spin_until(lambda: len(ros_node.joint_states) >= n and sim.poll() is not None)
        finally:
            sim.kill()
            _, sim_err = sim.communicate(timeout=5)
        assert sim.returncode == 0, sim_err
        assert arrived, f'{len(ros_node.joint_states)} of {n} JointStates arrived; {bridge_values(ros_node)}'
        values = wait_for_counts(ros_node, received=n, published=n)
    assert len(ros_node.joint_states) == n
    arrivals = np.array([a for a, _ in ros_node.joint_states])
    messages = [m for _, m in ros_node.joint_states]
    assert all(list(m.name) == ARM for m in messages)
    q = np.array([m.position for m in messages])
    np.testing.assert_allclose(q, log.q[:, :6], rtol=1e-14, atol=1e-15)
    stamps = np.array([m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for m in messages])
    assert np.all(np.diff(stamps) > 0)
    assert np.median(np.diff(stamps)) == pytest.approx(4e6, rel=0.01)
    rate = (n - 1) / (arrivals[-1] - arrivals[0])
    assert 225 < rate < 275, rate
    assert values['sequence_gaps'] == '0' and values['sequence_reorders'] == '0'
    assert abs(float(values['clock_offset_s']) - (time.time() - 1000.0 - 1.6)) < 5.0


@pytest.mark.ros
def test_bad_datagrams_are_dropped_and_counted(ros_node, tmp_path):
    port = free_udp_port()
    with bridge(ros_node, tmp_path, f'port:={port}', 'allowed_sender:=127.0.0.1', 'stamping:=receive_time'), \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as robot, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as stranger:
        robot.bind(('127.0.0.1', 0))
        stranger.bind(('127.0.0.2', 0))
        target = ('127.0.0.1', port)
        good = [encode_egm_robot(s, 10 ** 12 + s * 4_000_000, np.full(6, 0.001 * s)) for s in range(40)]
        bad = [(robot, b'hello world'), (robot, good[0][:-5]), (stranger, good[0]),
               (robot, encode_egm_robot(99, 0, np.zeros(5)))]
        for s, datagram in enumerate(good):
            robot.sendto(datagram, target)
            sock, junk = bad[s % len(bad)]
            sock.sendto(junk, target)
            time.sleep(0.004)
        values = wait_for_counts(ros_node, received=80, published=40)
        assert ros_node.spin_until(lambda: len(ros_node.joint_states) >= 40, timeout=5)
    assert values['dropped_malformed'] == '10'
    assert values['dropped_truncated'] == '10'
    assert values['dropped_foreign_sender'] == '10'
    assert values['dropped_wrong_joint_count'] == '10'
    assert values['stamping'] == 'receive_time' and values['last_sender'] == '127.0.0.1'
    q = np.array([m.position for _, m in ros_node.joint_states])
    np.testing.assert_allclose(q[:, 0], 0.001 * np.arange(40), rtol=1e-14, atol=1e-15)


@pytest.mark.ros
def test_sequence_gaps_and_reorders_are_counted(ros_node, tmp_path):
    port = free_udp_port()
    seqnos = [0, 1, 2, 5, 6, 4, 7, 7, 8, 12, 13]
    datagrams = {s: data for s, (_, data) in enumerate(egm_datagrams(np.zeros((14, 6)), clock_start_ns=10 ** 12))}
    with bridge(ros_node, tmp_path, f'port:={port}'), socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as robot:
        for s in seqnos:
            robot.sendto(datagrams[s], ('127.0.0.1', port))
            time.sleep(0.004)
        values = wait_for_counts(ros_node, received=len(seqnos), published=9)
    assert values['sequence_gaps'] == '2'
    assert values['sequence_missing'] == '5'
    assert values['sequence_reorders'] == '2'
    assert values['dropped_out_of_order'] == '2'
    stamps = [m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for _, m in ros_node.joint_states]
    assert len(stamps) == 9 and stamps == sorted(stamps)


@pytest.mark.ros
@pytest.mark.parametrize('param, words', [
    ('port:=70000', ['port', '65535']),
    ('stamping:=ros', ['stamping', 'robot_clock', 'receive_time']),
    ('diagnostics_period:=0.0', ['diagnostics_period', '0.1', '60']),
    ('expected_joints:=7', ['joint_names', 'expected_joints=7']),
    ('bind_address:=localhost6', ['bind_address', 'IP address']),
])
def test_bad_parameter_refuses_to_start(param, words):
    result = subprocess.run([sys.executable, '-m', 'slip_monitor.nodes.egm_bridge', '--ros-args', '-p', param],
                            cwd=ROOT, capture_output=True, text=True, timeout=30)
    assert result.returncode == 2, result.stderr
    for word in words:
        assert word in result.stderr, result.stderr
