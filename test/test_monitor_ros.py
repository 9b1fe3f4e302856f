"""The monitor and replay nodes as separate processes over real DDS (isolated domain, see conftest)."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from region_match import assert_regions_match
from sensor_msgs.msg import JointState

from msg_bridge.diagnostics_reader import read_diagnostic_array
from msg_bridge.grasp_outputs import read_state
from msg_bridge.joint_state import joint_state_from_arrays
from slip_monitor.commands.demo import offline_regions
from slip_monitor.experiments.synthetic import UpDownMotion, write_updown_log
from slip_monitor.joints import stamp_to_ns
from slip_monitor.logs.joint_log import read_joint_log, write_joint_log
from slip_monitor.logs.replay_schedule import load_replay_source
from slip_monitor.logs.resample import estimation_for_rate, resample_source
from slip_monitor.model import load_params
from slip_monitor.model.online import SlipEdgeTracker
from slip_monitor.model.params import default_params_path
from slip_monitor.report.log_analysis import analyze_log
from slip_monitor.settings import DemoSettings, node_defaults

BIN = Path(sys.executable).parent
PARAMS_FILE = default_params_path()
PARAMS = load_params(PARAMS_FILE)
ARM = [f'joint_{i}' for i in range(1, 7)]
GAP_JOINT = 'gripper_finger_gap'
LEVEL = np.array([0.0, 0.0, 0.0, 0.0, 0.0, np.radians(-26.0)])
NS = 1_000_000_000
RELIABLE = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
STARTUP_S = 20.0
UD_LOG = Path(__file__).resolve().parents[1] / 'data' / 'experiments' / 'UD-7.csv'


@pytest.fixture
def ros():
    rclpy.init()
    node = Node('slip_monitor_test')
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


@pytest.fixture
def processes(tmp_path):
    started = []

    def start(name, *ros_args):
        out = open(tmp_path / f'{name}_{len(started)}.log', 'w+')
        process = subprocess.Popen([str(BIN / name), '--ros-args', *ros_args], stdout=out, stderr=subprocess.STDOUT,
                                   text=True)
        started.append((process, out))
        return process

    yield start
    for process, out in started:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        out.close()


def log_text(process_log_dir):
    return '\n'.join(p.read_text() for p in sorted(Path(process_log_dir).glob('*.log')))


def spin_until(node, predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        rclpy.spin_once(node, timeout_sec=0.05)


def collect(node, msg_type, topic, qos=RELIABLE):
    box = []
    node.create_subscription(msg_type, topic, box.append, qos)
    return box


@pytest.mark.ros
def test_replayed_log_gives_the_offline_slip_regions_with_sim_time(ros, processes, tmp_path):
    log_path = write_updown_log(tmp_path / 'chirp.csv', UpDownMotion(oscillation=6.0, f_start=2.5, f_end=3.8))
    states = collect(ros, JointState, '/slip_monitor/state')
    wrenches = collect(ros, WrenchStamped, '/slip_monitor/contact_1/wrench')
    monitor = processes('slip_monitor_node', '--params-file', str(PARAMS_FILE), '-p', 'use_sim_time:=true',
                        '-p', 'monitor.qos_reliability:=reliable')
    spin_until(ros, lambda: ros.count_publishers('/slip_monitor/state') > 0, STARTUP_S, 'the monitor')
    replay = processes('slip_replay_node', '-p', f'replay.log:={log_path}', '-p', 'replay.rate:=0.0',
                       '-p', 'replay.publish_clock:=true', '-p', 'replay.wait_for_subscribers:=1',
                       '-p', 'replay.linger:=0.5')
    spin_until(ros, lambda: replay.poll() is not None, 120.0, 'the replay to finish')
    assert replay.returncode == 0, log_text(tmp_path)
    log = read_joint_log(log_path)
    expected = log.t.size - PARAMS.estimation.window + 1
    spin_until(ros, lambda: len(states) >= expected, 10.0, f'{expected} outputs (have {len(states)})')
    assert monitor.poll() is None

    tracker = SlipEdgeTracker()
    stamps = []
    for msg in states:
        stamp_ns, values = read_state(msg)
        stamps.append(stamp_ns)
        tracker.update(stamp_ns / NS, (values['slip_1'], values['slip_2']),
                       (values['quality_1'], values['quality_2']))
    tracker.close()
    # Stamped with the sample each output describes: newest - delay, here a logged sample time.
    sample_ns = np.round(log.t * NS).astype(np.int64)
    described = np.array(stamps) + round(PARAMS.estimation.delay * NS)
    assert np.all(np.abs(described[:, None] - sample_ns[None, :]).min(axis=1) < 1000)
    step = float(np.max(np.diff(log.t)))
    assert_regions_match(tracker.regions, offline_regions(log, PARAMS, 'direct'), step + PARAMS.estimation.delay)
    assert wrenches and wrenches[0].header.frame_id == 'contact_1'
    assert stamp_to_ns(wrenches[-1].header.stamp) == stamps[-1]


def live_regions(states):
    tracker = SlipEdgeTracker()
    for msg in states:
        stamp_ns, values = read_state(msg)
        tracker.update(stamp_ns / NS, (values['slip_1'], values['slip_2']),
                       (values['quality_1'], values['quality_2']))
    tracker.close()
    return tracker.regions


@pytest.mark.ros
def test_resampled_ud_replay_gives_the_regions_of_analyze(ros, processes, tmp_path):
    # As tools/demo runs it, but paced by the monitor's answers (rate 0), so a loaded machine cannot drop samples.
    demo = DemoSettings(**node_defaults('demo'))
    rate = demo.resample_rate
    estimation = estimation_for_rate(PARAMS.estimation, rate, demo.delay_intervals, demo.window_span)
    states = collect(ros, JointState, '/slip_monitor/state')
    monitor = processes('slip_monitor_node', '--params-file', str(PARAMS_FILE), '-p', 'use_sim_time:=true',
                        '-p', 'monitor.qos_reliability:=reliable', '-p', f'estimation.delay:={estimation.delay!r}',
                        '-p', f'estimation.window:={estimation.window}')
    spin_until(ros, lambda: ros.count_publishers('/slip_monitor/state') > 0, STARTUP_S, 'the monitor')
    replay = processes('slip_replay_node', '-p', f'replay.log:={UD_LOG}', '-p', f'replay.resample_rate:={rate!r}',
                       '-p', 'replay.rate:=0.0', '-p', f'replay.ack_lag:={estimation.delay!r}',
                       '-p', 'replay.publish_clock:=true', '-p', 'replay.wait_for_subscribers:=1',
                       '-p', 'replay.linger:=0.5')
    spin_until(ros, lambda: replay.poll() is not None, 60.0, 'the replay to finish')
    assert replay.returncode == 0, log_text(tmp_path)
    source = load_replay_source(UD_LOG, ARM, GAP_JOINT)
    published = resample_source(source, rate, PARAMS).source.stamps_ns.size
    expected = published - estimation.window + 1
    spin_until(ros, lambda: len(states) >= expected, 10.0, f'{expected} outputs (have {len(states)})')
    assert monitor.poll() is None
    assert 'resampled at 100 Hz' in log_text(tmp_path) and '0.002 %' in log_text(tmp_path)

    live = live_regions(states)
    offline = analyze_log(read_joint_log(UD_LOG), PARAMS, mode='direct').result.regions
    # A live region starts on the resampled grid, estimation.delay behind the newest sample.
    assert_regions_match(live, offline, 1.0 / rate + estimation.delay)
    assert len(live) == len(offline) == 10


@pytest.mark.ros
def test_csv_and_bags_replay_the_same_joint_states(ros, processes, tmp_path):
    t = np.arange(60) * 0.01
    q = np.column_stack([np.sin(3 * t + i) for i in range(6)] + [np.full(t.size, 0.0457)])
    write_joint_log(tmp_path / 'log.csv', t, q)
    sources = [tmp_path / 'log.csv']
    for storage in ('mcap', 'sqlite3'):
        bag = tmp_path / f'bag_{storage}'
        subprocess.run([str(BIN / 'slip-monitor'), 'log-to-bag', str(tmp_path / 'log.csv'), str(bag), '--storage',
                        storage], check=True, capture_output=True, timeout=60)
        sources.append(bag)
    received = collect(ros, JointState, '/joint_states')
    streams = []
    for source in sources:
        del received[:]
        replay = processes('slip_replay_node', '-p', f'replay.log:={source}', '-p', 'replay.rate:=0.0',
                           '-p', "replay.ack_topic:=''", '-p', 'replay.ack_timeout:=0.005', '-p',
                           'replay.publish_clock:=true', '-p', 'replay.wait_for_subscribers:=1',
                           '-p', 'replay.linger:=0.3')
        spin_until(ros, lambda process=replay: process.poll() is not None, 60.0, f'the replay of {source.name}')
        assert replay.returncode == 0, log_text(tmp_path)
        spin_until(ros, lambda: len(received) >= t.size, 5.0, f'all of {source.name}')
        streams.append([(stamp_to_ns(m.header.stamp), tuple(m.name), tuple(m.position)) for m in received])
    assert len(streams[0]) == t.size
    assert [s[0] for s in streams[0]] == list(np.round(t * NS).astype(np.int64))
    assert streams[0][0][1] == tuple(ARM) + (GAP_JOINT,)
    for other in streams[1:]:
        assert [s[:2] for s in other] == [s[:2] for s in streams[0]]
        assert np.allclose([s[2] for s in other], [s[2] for s in streams[0]], atol=1e-9)


def _set_gap(node, client, value):
    request = SetParameters.Request(parameters=[Parameter(
        name='monitor.finger_gap', value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))])
    future = client.call_async(request)
    spin_until(node, future.done, 10.0, 'set_parameters')
    return future.result().results[0]


@pytest.mark.ros
def test_bad_input_is_skipped_counted_and_survived(ros, processes, tmp_path):
    monitor = processes('slip_monitor_node', '-p', 'monitor.qos_reliability:=reliable',
                        '-p', 'monitor.diagnostics_period:=0.2')
    states = collect(ros, JointState, '/slip_monitor/state')
    reports = collect(ros, DiagnosticArray, '/diagnostics')
    publisher = ros.create_publisher(JointState, '/joint_states', RELIABLE)
    spin_until(ros, lambda: publisher.get_subscription_count() > 0, STARTUP_S, 'the monitor to subscribe')
    clock = {'ns': 10 * NS}

    def send(names=ARM, positions=LEVEL, stamp_ns=None, step_ns=10_000_000):
        if stamp_ns is None:
            clock['ns'] += step_ns
            stamp_ns = clock['ns']
        msg = JointState(name=list(names), position=[float(v) for v in positions])
        msg.header.stamp = joint_state_from_arrays(stamp_ns, ['x'], [0.0]).header.stamp
        publisher.publish(msg)
        rclpy.spin_once(ros, timeout_sec=0.002)

    for _ in range(40):
        send()
    last_good = clock['ns']
    send(names=[n for n in ARM if n != 'joint_3'], positions=LEVEL[:5])       # missing joint
    send(positions=np.r_[LEVEL[:1], np.nan, LEVEL[2:]])                        # NaN
    send(positions=LEVEL[:4])                                                  # wrong lengths
    send(stamp_ns=last_good)                                                   # duplicated stamp
    send(stamp_ns=clock['ns'] - 200_000_000)                                   # backwards
    for _ in range(40):
        send()
    lost_from = clock['ns']
    for _ in range(40):
        send(names=ARM + [GAP_JOINT], positions=np.r_[LEVEL, PARAMS.object.diameter + 0.005])   # no squeeze

    def input_status():
        for msg in reversed(reports):
            status = read_diagnostic_array(msg).get('slip_monitor: input')
            if status and int(status[2]['skipped']) == 3 and int(status[2]['estimator_resets']) == 2 \
                    and any(stamp_to_ns(m.header.stamp) > lost_from for m in states):
                return status
        return None

    spin_until(ros, lambda: input_status() is not None, 10.0, 'a report of the skipped samples and resets')
    level, message, values = input_status()
    assert level == 'WARN' and '3 samples skipped' in message
    assert values['skipped_missing_joint'] == values['skipped_non_finite'] == values['skipped_length_mismatch'] == '1'
    assert int(values['estimator_resets']) == 2
    lost = [read_state(m)[1] for m in states if stamp_to_ns(m.header.stamp) > lost_from]
    assert lost and all(v['grasp_lost'] and v['slip'] for v in lost)
    spin_until(ros, lambda: any(read_diagnostic_array(m).get('slip_monitor: contact 1', ('',))[0] == 'ERROR'
                                for m in reports), 5.0, 'contact 1 reported ERROR')

    client = ros.create_client(SetParameters, '/slip_monitor/set_parameters')
    assert client.wait_for_service(timeout_sec=10.0)
    assert not _set_gap(ros, client, 0.7).successful                           # outside the descriptor's range
    assert _set_gap(ros, client, 0.046).successful
    del reports[:]
    spin_until(ros, lambda: any(read_diagnostic_array(m).get('slip_monitor: input', ('', '', {}))[2]
                                .get('finger_gap_m') == '0.046' for m in reports), 5.0, 'the new gap in diagnostics')
    assert monitor.poll() is None


@pytest.mark.ros
@pytest.mark.parametrize('override, named', [
    ('friction.mu:=-0.2', 'friction.mu=-0.2; expected 0 < mu <= 2'),
    ('friction.mu:=1', 'parameter friction.mu'),
    ('estimation.window:=3', 'estimation.window=3'),
    ('monitor.warn_quality:=1.5', 'monitor.warn_quality'),
    ("monitor.qos_reliability:=sometimes", 'monitor.qos_reliability'),
])
def test_parameter_out_of_range_refuses_to_start(override, named):
    result = subprocess.run([str(BIN / 'slip_monitor_node'), '--ros-args', '-p', override], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 2, result.stdout + result.stderr
    assert named in result.stderr


@pytest.mark.ros
def test_replay_of_a_missing_log_exits_naming_it(tmp_path):
    result = subprocess.run([str(BIN / 'slip_replay_node'), '--ros-args', '-p', f'replay.log:={tmp_path}/none.csv'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and 'none.csv' in result.stderr
