"""IRC5 EGM bridge: stream bookkeeping, the simulator's stream, and the node over real UDP and DDS.

The protocol itself (wire format, the kernel's drop counters) is tested in
test_egm_protocol.py.
"""

import contextlib
import math
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from region_match import assert_regions_match

from slip_monitor.egm.clocks import ClockOffsetTracker, SequenceTracker
from slip_monitor.egm.stream import EgmInput
from slip_monitor.egm.wire import decode_egm_robot, encode_egm_robot
from slip_monitor.commands.egm_simulator import EGM_PERIOD_S, egm_datagrams, egm_stream
from slip_monitor.commands.processes import start_process, stop_process
from slip_monitor.logs.bag import write_joint_bag
from slip_monitor.logs.joint_log import read_joint_log, write_joint_log
from slip_monitor.logs.motion_log import fit_motion_log
from slip_monitor.logs.resample import estimation_for_rate
from slip_monitor.model import load_params
from slip_monitor.model.online import SlipEdgeTracker
from slip_monitor.model.params import default_params_path
from slip_monitor.report.log_analysis import analyze_log
from slip_monitor.settings import EgmBridgeSettings, node_defaults

ROOT = Path(__file__).resolve().parents[1]
ARM = [f'joint_{i}' for i in range(1, 7)]
WAIT_S = 15.0
UD7 = ROOT / 'data' / 'experiments' / 'UD-7.csv'
# The bridge's status on /diagnostics: its fully qualified node name first.
BRIDGE_STATUS = '/irc5_egm_bridge: EGM input'


def bridge_settings(**overrides):
    """The bridge's settings: config/nodes.yaml's egm_bridge section with overrides."""
    return EgmBridgeSettings(**{**node_defaults('egm_bridge'), **overrides})


# ---------------------------------------------------------------- bookkeeping without ROS

def test_sequence_gap_reorder_wrap_restart():
    tracker = SequenceTracker(reorder_window=16)
    kinds = [tracker.update(s).value for s in (0, 1, 2, 5, 6, 4, 7, 7, 8)]
    assert kinds == ['first', 'next', 'next', 'gap', 'next', 'late', 'next', 'late', 'next']
    assert (tracker.gaps, tracker.missing, tracker.reorders, tracker.restarts) == (1, 2, 2, 0)
    wrap = SequenceTracker()
    assert [wrap.update(s).value for s in (2 ** 32 - 2, 2 ** 32 - 1, 0, 2)] == ['first', 'next', 'next', 'gap']
    restart = SequenceTracker()
    assert [restart.update(s).value for s in (5000, 5001, 0, 1)] == ['first', 'next', 'restart', 'next']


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
    egm_input = EgmInput(bridge_settings(allowed_sender='127.0.0.1', stamping='receive_time'), start_ns=0)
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
    assert values['lost_receive_buffer'] == 'unknown'
    assert egm_input.report(3 * 10 ** 9)[0] == 'ERROR'
    with pytest.raises(ValueError, match="egm_bridge.stamping='ros'"):
        bridge_settings(stamping='ros')
    with pytest.raises(ValueError, match="egm_bridge.allowed_sender='robot'"):
        bridge_settings(allowed_sender='robot')
    with pytest.raises(ValueError, match='egm_bridge.joint_bound=0.0; expected 0 < joint_bound'):
        bridge_settings(joint_bound=0.0)


@pytest.mark.parametrize('absurd_deg', [1e308, -1e308, 1e155, 5800.0])
def test_a_joint_beyond_the_sanity_bound_is_dropped(absurd_deg):
    """100 rad is 5729.6 deg: the smallest case is just beyond it, so the bound is the one configured."""
    egm_input = EgmInput(bridge_settings(joint_bound=100.0), start_ns=0)
    q = np.zeros(6)
    results = []
    for s in range(6):
        data = encode_egm_robot(s, 10 ** 12 + s * 4_000_000, q)
        if s == 2:
            data = encode_egm_robot(s, 10 ** 12 + s * 4_000_000, [0.0, 0.0, math.radians(absurd_deg), 0, 0, 0])
        results.append(egm_input.feed(data, ('127.0.0.1', 6510), 10 ** 9 + s * 4_000_000))
    assert [r is None for r in results] == [False, False, True, False, False, False]
    assert egm_input.dropped['out_of_range'] == 1 and egm_input.published == 5
    assert 'joint 3' in egm_input.last_error and 'joint_bound' in egm_input.last_error
    assert egm_input.sequence.gaps == 0  # its seqno was seen: no gap where it was dropped
    edge = EgmInput(bridge_settings(joint_bound=100.0), start_ns=0)
    assert edge.feed(encode_egm_robot(0, 0, np.full(6, -100.0)), ('127.0.0.1', 1), 1) is not None


def test_stalled_robot_clock_gives_no_repeated_stamp():
    """feedBack.time stalling under new seqnos: those datagrams are dropped (stale_time), never re-stamped."""
    egm_input = EgmInput(bridge_settings(), start_ns=0)
    robot_ms = [0, 4, 8, 8, 8, 8, 24, 28, 26, 32]  # a stall of three datagrams, then a step back of 2 ms
    stamps = []
    for s, t_ms in enumerate(robot_ms):
        result = egm_input.feed(encode_egm_robot(s, 10 ** 12 + t_ms * 1_000_000, np.full(6, 0.01 * s)),
                                ('127.0.0.1', 6510), 5 * 10 ** 9 + s * 4_000_000)
        stamps.append(None if result is None else result[0])
    published = [st for st in stamps if st is not None]
    assert [st is None for st in stamps] == [False, False, False, True, True, True, False, False, False, False]
    assert egm_input.dropped['stale_time'] == 3
    assert 'does not advance' in egm_input.last_error
    assert np.all(np.diff(published) > 0)
    # Published stamps keep the robot clock's spacing (the offset is the first datagram's: none came quicker).
    assert np.diff(published[:3]).tolist() == [4_000_000, 4_000_000]


def test_offset_correction_larger_than_a_sample_never_runs_stamps_back():
    """A first datagram delayed 50 ms: the offset drops when quicker ones come; stamps still only increase."""
    egm_input = EgmInput(bridge_settings(), start_ns=0)
    stamps = []
    for s in range(30):
        robot_ns = 10 ** 12 + s * 4_000_000
        delay_ns = 50_000_000 if s == 0 else 100_000
        result = egm_input.feed(encode_egm_robot(s, robot_ns, np.zeros(6)), ('127.0.0.1', 6510),
                                robot_ns + 7 * 10 ** 9 + delay_ns)
        stamps.append(None if result is None else result[0])
    published = np.array([st for st in stamps if st is not None])
    assert np.all(np.diff(published) > 0)
    # 49.9 ms of correction at 4 ms per datagram: datagrams 1..12 map at or before the first one's stamp.
    assert egm_input.dropped['stale_time'] == 12
    assert published[-1] == 10 ** 12 + 29 * 4_000_000 + 7 * 10 ** 9 + 100_000


def test_published_stamps_strictly_increase_whatever_arrives():
    """Seeded fuzz of seqnos, robot times and arrival times: every published stamp beats the one before."""
    rng = np.random.default_rng(11)
    for stamping in ('robot_clock', 'receive_time'):
        egm_input = EgmInput(bridge_settings(stamping=stamping), start_ns=0)
        last = None
        receive_ns = 10 ** 9
        robot_ns = 10 ** 12
        for s in range(3000):
            seqno = int(rng.choice([s, s, s, s - 3, s + 40, 0]))
            robot_ns = max(0, robot_ns + int(rng.choice([4_000_000, 0, -2_000_000, 4_000_000, -10 ** 11])))
            receive_ns += int(rng.choice([4_000_000, 0, 100, 30_000_000]))
            result = egm_input.feed(encode_egm_robot(seqno, robot_ns, rng.normal(size=6)), ('127.0.0.1', 1),
                                    receive_ns)
            if result is not None:
                assert last is None or result[0] > last
                last = result[0]
        assert egm_input.received == egm_input.published + sum(egm_input.dropped.values())
        assert egm_input.published > 300


def test_receive_buffer_losses_are_reported():
    egm_input = EgmInput(bridge_settings(), start_ns=0)
    egm_input.feed(encode_egm_robot(0, 10 ** 12, np.zeros(6)), ('127.0.0.1', 1), 10 ** 9)
    egm_input.note_receive_buffer_drops(0)
    assert egm_input.report(2 * 10 ** 9)[0] == 'OK'
    egm_input.feed(encode_egm_robot(1, 10 ** 12 + 4_000_000, np.zeros(6)), ('127.0.0.1', 1), 2 * 10 ** 9 + 1)
    egm_input.note_receive_buffer_drops(17)
    egm_input.note_receive_buffer_drops(None)
    level, message, values = egm_input.report(3 * 10 ** 9)
    assert level == 'WARN' and '17 lost in the receive buffer' in message and values['lost_receive_buffer'] == 17
    egm_input.feed(encode_egm_robot(2, 10 ** 12 + 8_000_000, np.zeros(6)), ('127.0.0.1', 1), 3 * 10 ** 9 + 1)
    level, _, values = egm_input.report(4 * 10 ** 9)
    assert level == 'OK' and values['lost_receive_buffer'] == 17  # cumulative count, per-period level


# ---------------------------------------------------------------- the simulator's stream

def test_simulator_streams_the_offline_spline_of_the_log():
    """UD-7 on the 4 ms grid: the positions of the very spline slip-monitor analyze fits, not straight lines."""
    log = read_joint_log(UD7)
    stream = egm_stream(UD7).source
    params = load_params(default_params_path())
    fit, tolerance = fit_motion_log(log.t - log.t[0], log.q, log.meta.get('motion'), params)
    assert tolerance == 0.002  # UD-7 is a linear motion (6.1)
    t_grid = np.arange(stream.stamps_ns.size) * EGM_PERIOD_S
    assert np.all(np.diff(stream.stamps_ns) == 4_000_000)
    assert t_grid[-1] <= log.t[-1] - log.t[0] < t_grid[-1] + EGM_PERIOD_S
    np.testing.assert_allclose(stream.positions, fit(t_grid)[0][:, :6], rtol=0, atol=1e-12)
    # Straight lines between the logged samples would have kinks: velocity steps at the logged times.
    linear = np.column_stack([np.interp(t_grid, log.t - log.t[0], log.q[:, j]) for j in range(6)])
    def worst_velocity_step(q):
        return np.abs(np.diff(q, n=2, axis=0)).max() / EGM_PERIOD_S
    assert worst_velocity_step(stream.positions) < 0.1 * worst_velocity_step(linear)


def test_simulator_streams_a_bag_as_its_csv(tmp_path):
    """A bag written from UD-7 (its metadata as custom_data) gives the very stream of the CSV."""
    log = read_joint_log(UD7)
    stamps_ns = np.round(log.t * 1e9).astype(np.int64) + 5 * 10 ** 9
    write_joint_bag(tmp_path / 'ud7', stamps_ns, ARM, log.q[:, :6], meta=log.meta)
    from_bag = egm_stream(tmp_path / 'ud7')
    from_csv = egm_stream(UD7)
    assert from_bag.tolerance_pct == from_csv.tolerance_pct == 0.002
    np.testing.assert_allclose(from_bag.source.positions, from_csv.source.positions, rtol=0, atol=1e-9)


def test_simulator_datagrams_loop_with_clock_and_seqno_counting_on():
    rows = np.arange(12.0).reshape(2, 6) * 0.01
    stream = egm_datagrams(rows, clock_start_ns=10 ** 12, period_ns=4_000_000, seqno_start=7, loop=True)
    samples = [decode_egm_robot(data) for _, (_, data) in zip(range(5), stream)]
    assert [x.seqno for x in samples] == [7, 8, 9, 10, 11]
    assert [x.robot_time_ns for x in samples] == [10 ** 12 + k * 4_000_000 for k in range(5)]
    np.testing.assert_allclose([x.q for x in samples], rows[[0, 1, 0, 1, 0]], rtol=1e-15)


# ---------------------------------------------------------------- the node over UDP and DDS

def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


@pytest.fixture(scope='module')
def ros_node():
    rclpy = pytest.importorskip('rclpy')
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    rclpy.init()
    node = rclpy.create_node('egm_bridge_test')
    node.joint_states = []
    node.diagnostics = []
    node.states = []
    deep = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(JointState, 'joint_states', lambda m: node.joint_states.append((time.monotonic(), m)),
                             deep)
    node.create_subscription(JointState, '/slip_monitor/state', node.states.append, deep)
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
            if status.name == BRIDGE_STATUS:
                return {kv.key: kv.value for kv in status.values}
    return {}


@pytest.mark.ros
def test_the_bridge_names_its_status_after_its_fully_qualified_name(ros_node, tmp_path):
    ros_node.diagnostics.clear()
    names = set()

    def named():
        names.update(status.name for array in ros_node.diagnostics for status in array.status)
        return bool(names)

    with open(tmp_path / 'bridge.log', 'w') as log:
        process = start_process(['irc5_egm_bridge', '--ros-args', '-r', '__ns:=/cell_2', '-p',
                                 'egm_bridge.diagnostics_period:=0.2', '-p', f'egm_bridge.port:={free_udp_port()}'],
                                output=log)
        try:
            assert ros_node.spin_until(named), (tmp_path / 'bridge.log').read_text()
        finally:
            stop_process(process)
    assert names == {'/cell_2/irc5_egm_bridge: EGM input'}


@contextlib.contextmanager
def bridge(node, tmp_path, *params):
    """Start irc5_egm_bridge as a subprocess (params: egm_bridge.NAME:=VALUE) and wait until it reaches ``node``."""
    node.joint_states.clear()
    node.diagnostics.clear()
    log = open(tmp_path / 'bridge.log', 'w')
    args = ['irc5_egm_bridge', '--ros-args', '-p', 'egm_bridge.diagnostics_period:=0.2']
    for param in params:
        args += ['-p', f'egm_bridge.{param}']
    process = start_process(args, output=log)
    try:
        ready = node.spin_until(lambda: bridge_values(node) and node.count_publishers('joint_states') > 0
                                or process.poll() is not None)
        assert ready and process.poll() is None, (tmp_path / 'bridge.log').read_text()
        # Diagnostics arriving shows discovery is done; let joint_states finish matching too.
        node.spin_until(lambda: False, timeout=0.3)
        yield process
    finally:
        stop_process(process)
        log.close()


def wait_for_counts(node, timeout=WAIT_S, **expected):
    done = node.spin_until(lambda: all(bridge_values(node).get(k) == str(v) for k, v in expected.items()), timeout)
    assert done, f'diagnostics never reached {expected}: {bridge_values(node)}'
    return bridge_values(node)


def stamp_ns(msg):
    return msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec


def synthetic_log(path, seconds=1.6):
    """A SYNTHETIC joint log sampled every 4 ms: six phase-shifted 0.7 Hz sines."""
    t = np.round(np.arange(0.0, seconds, 0.004), 6)
    phase = np.arange(6)[None, :]
    q = np.column_stack([0.8 * np.sin(2 * np.pi * 0.7 * t[:, None] + phase), np.full(t.size, 0.0457)])
    write_joint_log(path, t, q, meta={'source': 'SYNTHETIC test log'})
    return read_joint_log(path)


def run_simulator(node, log_path, port, outputs, n, timeout=WAIT_S):
    """Stream a log with irc5_egm_simulator; spin until ``outputs`` holds n messages. Returns its stderr."""
    sim = subprocess.Popen([sys.executable, '-m', 'slip_monitor.commands.egm_simulator', str(log_path),
                            '--port', str(port)], cwd=ROOT, stderr=subprocess.PIPE, text=True)
    try:
        arrived = node.spin_until(lambda: len(outputs) >= n and sim.poll() is not None, timeout)
    finally:
        sim.kill()
        _, sim_err = sim.communicate(timeout=5)
    assert sim.returncode == 0, sim_err
    assert arrived, f'{len(outputs)} of {n} messages arrived; {bridge_values(node)}'
    return sim_err


@pytest.mark.ros
def test_simulator_through_bridge_reproduces_the_stream(ros_node, tmp_path):
    log = synthetic_log(tmp_path / 'log.csv')
    expected = egm_stream(tmp_path / 'log.csv').source.positions
    n = expected.shape[0]
    port = free_udp_port()
    with bridge(ros_node, tmp_path, f'port:={port}'):
        sim_err = run_simulator(ros_node, tmp_path / 'log.csv', port, ros_node.joint_states, n)
        values = wait_for_counts(ros_node, received=n, published=n)
    assert 'offline smoothing spline' in sim_err
    assert len(ros_node.joint_states) == n
    messages = [m for _, m in ros_node.joint_states]
    assert all(list(m.name) == ARM for m in messages)
    q = np.array([m.position for m in messages])
    np.testing.assert_allclose(q, expected, rtol=1e-14, atol=1e-15)
    # The spline keeps the README's bound on the logged samples (3.8.1): sum w (q - f)^2 <= tol^2 (t_end - t_start),
    # w the trapezoidal weights, tol the parameter file's tolerance_pct of each joint's range (no motion metadata).
    tol = load_params(default_params_path()).estimation.tolerance_pct / 100 * np.ptp(log.q[:, :6], axis=0)
    dt = np.diff(log.t)
    w = np.r_[dt[0], dt[:-1] + dt[1:], dt[-1]] / 2
    assert n == log.t.size
    assert np.all(w @ (q - log.q[:, :6]) ** 2 <= tol ** 2 * (log.t[-1] - log.t[0]) * (1 + 1e-6))
    stamps = np.array([stamp_ns(m) for m in messages])
    assert np.all(np.diff(stamps) > 0)
    assert np.median(np.diff(stamps)) == pytest.approx(4e6, rel=0.01)
    assert values['sequence_gaps'] == '0' and values['sequence_reorders'] == '0'
    assert values['lost_receive_buffer'] == '0'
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
def test_a_1e308_degree_joint_is_dropped_and_the_stream_goes_on(ros_node, tmp_path):
    port = free_udp_port()
    with bridge(ros_node, tmp_path, f'port:={port}'), socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as robot:
        for s in range(20):
            joints = np.full(6, 0.1 + 0.001 * s)
            if s == 5:
                joints[0] = math.radians(1e308)
            robot.sendto(encode_egm_robot(s, 10 ** 12 + s * 4_000_000, joints), ('127.0.0.1', port))
            time.sleep(0.004)
        values = wait_for_counts(ros_node, received=20, published=19)
        assert ros_node.spin_until(lambda: len(ros_node.joint_states) >= 19, timeout=5)
    assert values['dropped_out_of_range'] == '1'
    assert 'joint 1 = 1e+308 deg beyond the sanity bound' in values['last_error']
    assert values['sequence_gaps'] == '0'
    positions = np.array([m.position for _, m in ros_node.joint_states])
    np.testing.assert_allclose(positions[:, 1], 0.1 + 0.001 * np.array([s for s in range(20) if s != 5]),
                               rtol=1e-14)
    stamps = [stamp_ns(m) for _, m in ros_node.joint_states]
    assert np.all(np.diff(stamps) > 0)


@pytest.mark.ros
def test_stalled_feedback_time_is_dropped_not_restamped(ros_node, tmp_path):
    port = free_udp_port()
    robot_ms = [0, 4, 8, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 16, 20, 24]  # 10 repeats, as in the issue
    with bridge(ros_node, tmp_path, f'port:={port}'), socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as robot:
        for s, t_ms in enumerate(robot_ms):
            robot.sendto(encode_egm_robot(s, 10 ** 12 + t_ms * 1_000_000, np.full(6, 0.01 * s)), ('127.0.0.1', port))
            time.sleep(0.004)
        values = wait_for_counts(ros_node, received=len(robot_ms), published=len(robot_ms) - 10)
        assert ros_node.spin_until(lambda: len(ros_node.joint_states) >= len(robot_ms) - 10, timeout=5)
    assert values['dropped_stale_time'] == '10'
    stamps = [stamp_ns(m) for _, m in ros_node.joint_states]
    assert len(stamps) == len(set(stamps)) == len(robot_ms) - 10
    assert np.all(np.diff(stamps) > 0)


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
    stamps = [stamp_ns(m) for _, m in ros_node.joint_states]
    assert len(stamps) == 9 and stamps == sorted(stamps)


@pytest.mark.ros
@pytest.mark.skipif(not os.path.exists('/proc/net/udp'), reason='Linux only: SO_RXQ_OVFL and /proc/net/udp')
def test_datagrams_lost_in_the_receive_buffer_are_counted(ros_node, tmp_path):
    """A burst far faster than the bridge reads, into the smallest buffer: every datagram is accounted for."""
    port = free_udp_port()
    sent = 3001
    datagrams = [data for _, data in egm_datagrams(np.zeros((sent, 6)), clock_start_ns=10 ** 12)]
    with bridge(ros_node, tmp_path, f'port:={port}', 'receive_buffer:=1'), \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as robot:
        for data in datagrams[:-1]:
            robot.sendto(data, ('127.0.0.1', port))
        time.sleep(0.5)
        robot.sendto(datagrams[-1], ('127.0.0.1', port))  # after the burst: it arrives, and closes the gap
        done = ros_node.spin_until(lambda: bridge_values(ros_node).get('lost_receive_buffer', 'unknown') != 'unknown'
                                   and int(bridge_values(ros_node)['received'])
                                   + int(bridge_values(ros_node)['lost_receive_buffer']) == sent)
        values = bridge_values(ros_node)
    assert done, values
    lost = int(values['lost_receive_buffer'])
    assert 0 < lost < sent
    assert int(values['published']) == int(values['received'])
    # The kernel dropped them, so the bridge also saw them as gaps in the sequence.
    assert int(values['sequence_missing']) == lost and values['sequence_reorders'] == '0'
    assert int(values['receive_buffer_bytes']) < 10_000


@pytest.mark.ros
@pytest.mark.parametrize('param, words', [
    ('egm_bridge.port:=70000', ['egm_bridge.port', '65535']),
    ('egm_bridge.stamping:=ros', ['egm_bridge.stamping', 'robot_clock', 'receive_time']),
    ('egm_bridge.joint_names:=[a,a]', ['egm_bridge.joint_names', 'distinct']),
    ('egm_bridge.bind_address:=localhost6', ['egm_bridge.bind_address', 'IP address']),
])
def test_bad_parameter_refuses_to_start(param, words):
    result = subprocess.run([sys.executable, '-m', 'slip_monitor.nodes.egm_bridge', '--ros-args', '-p', param],
                            cwd=ROOT, capture_output=True, text=True, timeout=30)
    assert result.returncode == 2, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    for word in words:
        assert word in result.stderr, result.stderr


# ---------------------------------------------------------------- simulator -> bridge -> monitor

# Wall time [s] without a new monitor output after which its answers are taken as complete.
SETTLE_S = 3.0


class Settled:
    """Called repeatedly: True once ``outputs`` is not empty and has not grown for SETTLE_S."""

    def __init__(self, outputs):
        self.outputs = outputs
        self.count = -1
        self.since = time.monotonic()

    def __call__(self):
        now = time.monotonic()
        if len(self.outputs) != self.count:
            self.count, self.since = len(self.outputs), now
            return False
        return self.count > 0 and now - self.since >= SETTLE_S


@pytest.mark.ros
@pytest.mark.system
def test_ud7_through_simulator_bridge_and_monitor_gives_the_regions_of_analyze(ros_node, tmp_path):
    """Real UDP and DDS, the monitor a subprocess: the live regions are analyze's, starts within 4 ms + delay."""
    from msg_bridge.grasp_outputs import read_state

    params = load_params(default_params_path())
    log = read_joint_log(UD7)
    assert np.ptp(log.q[:, 6]) == 0.0  # one finger gap: the IRC5 does not stream it, the monitor has it as a parameter
    rate = 1.0 / EGM_PERIOD_S
    demo = node_defaults('demo')
    estimation = estimation_for_rate(params.estimation, rate, demo['delay_intervals'], demo['window_span'])
    n = egm_stream(UD7).source.stamps_ns.size
    ros_node.states.clear()
    monitor_log = open(tmp_path / 'monitor.log', 'w')
    # Reliable and deep on both sides, no deadline and no decimation: on a loaded machine the monitor may fall
    # behind 250 Hz, but answers every sample.
    monitor = start_process(
        ['slip_monitor_node', '--ros-args', '--params-file', str(default_params_path()),
         '-p', 'monitor.qos_reliability:=reliable', '-p', 'monitor.qos_depth:=10000', '-p', 'monitor.max_latency:=10.0',
         '-p', 'monitor.decimate:=false',
         '-p', f'monitor.finger_gap:={float(log.q[0, 6])!r}', '-p', 'simulation.mode:=direct',
         '-p', f'estimation.delay:={estimation.delay!r}', '-p', f'estimation.window:={estimation.window}'],
        output=monitor_log)
    try:
        assert ros_node.spin_until(lambda: ros_node.count_publishers('/slip_monitor/state') > 0
                                   or monitor.poll() is not None, 30.0), 'the monitor did not come up'
        port = free_udp_port()
        with bridge(ros_node, tmp_path, f'port:={port}', 'qos_depth:=10000'):
            assert ros_node.spin_until(lambda: ros_node.count_subscribers('joint_states') >= 2, 10.0)
            run_simulator(ros_node, UD7, port, ros_node.joint_states, n, timeout=60.0)
            expected = n - estimation.window + 1
            settled = Settled(ros_node.states)
            got = ros_node.spin_until(lambda: len(ros_node.states) >= expected or settled(), 90.0)
            counts = wait_for_counts(ros_node, received=n, published=n)
        assert got, f'{len(ros_node.states)} of {expected} monitor outputs; {(tmp_path / "monitor.log").read_text()}'
        assert monitor.poll() is None, (tmp_path / 'monitor.log').read_text()
    finally:
        stop_process(monitor)
        monitor_log.close()
    assert counts['lost_receive_buffer'] == '0' and counts['sequence_gaps'] == '0'
    # Bridge stamps are ROS time; the first is the log's first sample.
    t0_ns = stamp_ns(ros_node.joint_states[0][1])
    tracker = SlipEdgeTracker()
    for msg in ros_node.states:
        out_ns, values = read_state(msg)
        # Q_i is friction_use_i in ~/state (the monitor's branch that renames it from quality_i may land first).
        use = [values.get(f'friction_use_{i}', values.get(f'quality_{i}')) for i in (1, 2)]
        tracker.update(log.t[0] + (out_ns - t0_ns) / 1e9, (values['slip_1'], values['slip_2']), use)
    tracker.close()
    live = tracker.regions
    offline = analyze_log(log, params, mode='direct').result.regions
    assert_regions_match(live, offline, EGM_PERIOD_S + estimation.delay)
    assert len(live) == len(offline)
