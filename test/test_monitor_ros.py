"""The monitor and replay nodes as separate processes over real DDS (isolated domain, see conftest)."""

import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from region_match import assert_regions_match
from ros_harness import collect, log_text, PARAMS, PARAMS_FILE, RELAXED_LATENCY, RELIABLE, spin_until, STARTUP_S
from sensor_msgs.msg import JointState

from msg_bridge.diagnostics_reader import read_diagnostic_array
from msg_bridge.grasp_outputs import read_state
from slip_monitor.commands.demo import offline_regions
from slip_monitor.commands.processes import start_process, stop_process
from slip_monitor.experiments.synthetic import UpDownMotion, write_updown_log
from slip_monitor.joints import stamp_to_ns
from slip_monitor.logs.joint_log import read_joint_log, write_joint_log
from slip_monitor.logs.replay_schedule import load_replay_source
from slip_monitor.logs.resample import estimation_for_rate, resample_source
from slip_monitor.model.online import SlipEdgeTracker
from slip_monitor.report.log_analysis import analyze_log
from slip_monitor.settings import DemoSettings, node_defaults
from slip_monitor.share import executable

ARM = [f'joint_{i}' for i in range(1, 7)]
GAP_JOINT = 'gripper_finger_gap'
LEVEL = np.array([0.0, 0.0, 0.0, 0.0, 0.0, np.radians(-26.0)])
NS = 1_000_000_000
# An answer describes its sample through float seconds since the stream's first stamp: equal to within this [ns].
STAMP_SLACK_NS = 1000
UD_LOG = Path(__file__).resolve().parents[1] / 'data' / 'experiments' / 'UD-7.csv'
# [s] The replays' first stamp with /clock: not the default, so that the parameter is seen to act.
CLOCK_START_S = 2.5


@pytest.mark.ros
def test_replayed_log_gives_the_offline_slip_regions_with_sim_time(ros, processes, tmp_path):
    log_path = write_updown_log(tmp_path / 'chirp.csv', UpDownMotion(oscillation=6.0, f_start=2.5, f_end=3.8))
    states = collect(ros, JointState, '/slip_monitor/state')
    wrenches = collect(ros, WrenchStamped, '/slip_monitor/contact_1/wrench')
    reports = collect(ros, DiagnosticArray, '/diagnostics')
    monitor = processes('slip_monitor_node', '--params-file', str(PARAMS_FILE), '-p', 'use_sim_time:=true',
                        '-p', 'monitor.qos_reliability:=reliable')
    spin_until(ros, lambda: ros.count_publishers('/slip_monitor/state') > 0, STARTUP_S, 'the monitor')
    replay = processes('slip_replay_node', '-p', f'replay.log:={log_path}', '-p', 'replay.rate:=0.0',
                       '-p', 'replay.publish_clock:=true', '-p', f'replay.clock_start:={CLOCK_START_S!r}',
                       '-p', 'replay.wait_for_subscribers:=1', '-p', 'replay.linger:=0.5')
    spin_until(ros, lambda: replay.poll() is not None, 120.0, 'the replay to finish')
    assert replay.returncode == 0, log_text(tmp_path)
    log = read_joint_log(log_path)
    assert log.t[0] == 0.0    # a CSV log starts at 0, which as a stamp would be no time at all
    # Every sample is stamped and answered once the estimator's window is full.
    expected = log.t.size - PARAMS.estimation.window + 1
    spin_until(ros, lambda: len(states) >= expected, 10.0, f'{expected} outputs (have {len(states)})')
    spin_until(ros, lambda: int(input_status(reports)[2]['received']) == log.t.size, 10.0, 'the final counts')
    assert monitor.poll() is None
    values = input_status(reports)[2]
    assert 'skipped_bad_stamp' not in values and len(states) == expected, values

    tracker = SlipEdgeTracker()
    stamps = []
    for msg in states:
        stamp_ns, values = read_state(msg)
        stamps.append(stamp_ns)
        tracker.update(log_time(stamp_ns), (values['slip_1'], values['slip_2']),
                       (values['friction_use_1'], values['friction_use_2']))
    tracker.close()
    # Stamped with the sample each output describes: newest - delay, here a logged sample time.
    sample_ns = np.round(log.t * NS).astype(np.int64) + round(CLOCK_START_S * NS)
    described = np.array(stamps) + round(PARAMS.estimation.delay * NS)
    assert np.all(np.abs(described[:, None] - sample_ns[None, :]).min(axis=1) < 1000)
    step = float(np.max(np.diff(log.t)))
    assert_regions_match(tracker.regions, offline_regions(log, PARAMS, 'direct'), step + PARAMS.estimation.delay)
    assert wrenches and wrenches[0].header.frame_id == 'finger_1'  # the DH model's finger link, in the TF tree
    # The per-contact topics go every monitor.output_period of sample time, each stamped like a ~/state.
    assert {stamp_to_ns(w.header.stamp) for w in wrenches} <= set(stamps)
    period = node_defaults('monitor')['output_period']
    assert len(wrenches) >= (stamps[-1] - stamps[0]) / NS / max(period, step) * 0.9


def log_time(stamp_ns):
    """Log time [s] of a stamp of a replay with replay.clock_start = CLOCK_START_S (its logs start at 0)."""
    return stamp_ns / NS - CLOCK_START_S


def live_regions(states):
    tracker = SlipEdgeTracker()
    for msg in states:
        stamp_ns, values = read_state(msg)
        tracker.update(log_time(stamp_ns), (values['slip_1'], values['slip_2']),
                       (values['friction_use_1'], values['friction_use_2']))
    tracker.close()
    return tracker.regions


@pytest.mark.ros
@pytest.mark.system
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
                       '-p', 'replay.publish_clock:=true', '-p', f'replay.clock_start:={CLOCK_START_S!r}',
                       '-p', 'replay.wait_for_subscribers:=1', '-p', 'replay.linger:=0.5')
    spin_until(ros, lambda: replay.poll() is not None, 60.0, 'the replay to finish')
    assert replay.returncode == 0, log_text(tmp_path)
    source = load_replay_source(UD_LOG, ARM, GAP_JOINT)
    published = resample_source(source, rate, PARAMS).source.stamps_ns
    expected = published.size - estimation.window + 1
    spin_until(ros, lambda: len(states) >= expected, 10.0, f'{expected} outputs (have {len(states)})')
    assert monitor.poll() is None
    assert 'resampled at 100 Hz' in log_text(tmp_path) and '0.002 %' in log_text(tmp_path)

    live = live_regions(states)
    offline = analyze_log(read_joint_log(UD_LOG), PARAMS, mode='direct').result.regions
    # A live region starts on the resampled grid, estimation.delay behind the newest sample.
    assert_regions_match(live, offline, 1.0 / rate + estimation.delay)
    assert len(live) == len(offline) == 10


@pytest.mark.ros
@pytest.mark.system
def test_csv_and_bags_replay_the_same_joint_states(ros, processes, tmp_path):
    t = np.arange(60) * 0.01
    q = np.column_stack([np.sin(3 * t + i) for i in range(6)] + [np.full(t.size, 0.0457)])
    write_joint_log(tmp_path / 'log.csv', t, q)
    sources = [tmp_path / 'log.csv']
    for storage in ('mcap', 'sqlite3'):
        bag = tmp_path / f'bag_{storage}'
        subprocess.run([executable('slip-monitor'), 'log-to-bag', str(tmp_path / 'log.csv'), str(bag), '--storage',
                        storage], check=True, capture_output=True, timeout=60)
        sources.append(bag)
    received = collect(ros, JointState, '/joint_states')
    streams = []
    for source in sources:
        del received[:]
        replay = processes('slip_replay_node', '-p', f'replay.log:={source}', '-p', 'replay.rate:=0.0',
                           '-p', "replay.ack_topic:=''", '-p', 'replay.ack_timeout:=0.005', '-p',
                           'replay.publish_clock:=true', '-p', f'replay.clock_start:={CLOCK_START_S!r}',
                           '-p', 'replay.wait_for_subscribers:=1', '-p', 'replay.linger:=0.3')
        spin_until(ros, lambda process=replay: process.poll() is not None, 60.0, f'the replay of {source.name}')
        assert replay.returncode == 0, log_text(tmp_path)
        spin_until(ros, lambda: len(received) >= t.size, 5.0, f'all of {source.name}')
        streams.append([(stamp_to_ns(m.header.stamp), tuple(m.name), tuple(m.position)) for m in received])
    assert len(streams[0]) == t.size
    assert [s[0] for s in streams[0]] == list(np.round(t * NS).astype(np.int64) + round(CLOCK_START_S * NS))
    assert streams[0][0][1] == tuple(ARM) + (GAP_JOINT,)
    for other in streams[1:]:
        assert [s[:2] for s in other] == [s[:2] for s in streams[0]]
        assert np.allclose([s[2] for s in other], [s[2] for s in streams[0]], atol=1e-9)


def input_status(reports, node='/slip_monitor'):
    """The newest '<node>: input' status (level, message, values) in reports, or None."""
    for msg in reversed(reports):
        status = read_diagnostic_array(msg).get(f'{node}: input')
        if status:
            return status
    return None


def accounted(values):
    """received = processed + decimated + skipped, from one input status's totals."""
    return int(values['received']) == int(values['processed']) + int(values['decimated']) + int(values['skipped'])


class Feeder:
    """Publishes JointState to the monitor stamped on the wall clock, 10 ms apart, and waits for its answers."""

    STEP_NS = 10_000_000

    def __init__(self, node, states, topic='/joint_states'):
        self.node, self.states = node, states
        self.publisher = node.create_publisher(JointState, topic, RELIABLE)
        self.ns = time.time_ns()
        self.last_good = None

    def wait_for_monitor(self):
        spin_until(self.node, lambda: self.publisher.get_subscription_count() > 0, STARTUP_S, 'the monitor')
        self.ns = time.time_ns()

    def send(self, names=ARM, positions=LEVEL, velocity=(), effort=(), stamp_ns=None, sec=None, spin=True):
        if stamp_ns is None:
            self.ns += self.STEP_NS
            stamp_ns = self.ns
        msg = JointState(name=list(names), position=[float(v) for v in positions], velocity=list(velocity),
                         effort=list(effort))
        if sec is None:
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, NS)
        else:
            msg.header.stamp.sec = sec
        self.publisher.publish(msg)
        if spin:
            rclpy.spin_once(self.node, timeout_sec=0.001)
        return stamp_ns

    def good(self, n=1, gap=None, wait=True):
        """n good samples (gap [m] in the message if given); with wait, until the last one is answered."""
        for _ in range(n):
            if gap is None:
                self.last_good = (self.send(), LEVEL)
            else:
                self.last_good = (self.send(names=ARM + [GAP_JOINT], positions=np.r_[LEVEL, gap]), np.r_[LEVEL, gap])
        if wait:
            stamp = self.last_good[0]
            spin_until(self.node, lambda: any(answers(m, stamp) for m in self.states), 10.0,
                       f'the answer to the sample stamped {stamp}')
        return self.last_good[0]


def described(state):
    """The stamp of the input sample a ~/state answers (its stamp + estimation.delay) [ns]."""
    return stamp_to_ns(state.header.stamp) + round(PARAMS.estimation.delay * NS)


def answers(state, stamp_ns):
    """The ~/state answers the sample stamped stamp_ns: its stamp went through float seconds (the node's t)."""
    return abs(described(state) - stamp_ns) <= STAMP_SLACK_NS


def _set_gap(node, client, value):
    request = SetParameters.Request(parameters=[Parameter(
        name='monitor.finger_gap', value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))])
    future = client.call_async(request)
    spin_until(node, future.done, 10.0, 'set_parameters')
    return future.result().results[0]


def _with_joint(value, joint=1):
    positions = LEVEL.copy()
    positions[joint] = value
    return positions


# Each sample that crashed the node before, and the reason it is now counted under.
BAD_SAMPLES = [
    ('missing_joint', dict(names=ARM[:2] + ARM[3:], positions=LEVEL[:5])),
    ('non_finite', dict(positions=_with_joint(np.nan))),
    ('length_mismatch', dict(positions=LEVEL[:4])),
    ('length_mismatch', dict(velocity=[0.0] * 3)),
    ('length_mismatch', dict(effort=[0.0] * 7)),
    ('out_of_range', dict(positions=_with_joint(1e155))),
    ('out_of_range', dict(positions=_with_joint(1e308))),
    ('out_of_range', dict(positions=_with_joint(-1e308))),
    ('out_of_range', dict(names=ARM + [GAP_JOINT], positions=np.r_[LEVEL, 1e6])),
    ('bad_stamp', dict(sec=-5)),
    ('bad_stamp', dict(stamp_ns=0)),
]


@pytest.mark.ros
def test_bad_samples_are_counted_by_reason_and_the_node_answers_after_each(ros, processes, tmp_path):
    # A generous max_latency: on a loaded machine no answer here may be dropped as late.
    monitor = processes('slip_monitor_node', '-p', 'monitor.qos_reliability:=reliable',
                        '-p', 'monitor.diagnostics_period:=0.2', '-p', f'monitor.max_latency:={RELAXED_LATENCY}')
    states = collect(ros, JointState, '/slip_monitor/state')
    reports = collect(ros, DiagnosticArray, '/diagnostics')
    feed = Feeder(ros, states)
    feed.wait_for_monitor()
    feed.good(PARAMS.estimation.window + 5)
    expected = {}
    for reason, sample in BAD_SAMPLES:
        feed.send(**sample)
        expected[reason] = expected.get(reason, 0) + 1
        after = feed.good(2)
        assert any(answers(m, after) for m in states), f'no answer after a {reason} sample'
    stamp, positions = feed.last_good
    feed.send(stamp_ns=stamp, positions=positions)                                  # an exact repeat: dropped
    feed.send(stamp_ns=stamp, positions=_with_joint(1e-4, joint=0))                 # a correction: kept
    expected['duplicate'] = 1
    feed.good(2)

    # A closed, empty gripper for a whole window (0, -0.0, 1e-12 m, negative): a state, answered as such.
    closed_from = feed.ns
    for gap in [0.0, -0.0, 1e-12, -0.01] * 12:
        feed.good(gap=gap, wait=False)
    feed.good(gap=0.0)
    closed = [read_state(m)[1] for m in states if described(m) > closed_from + 0.2 * NS]
    assert closed and all(v['no_object'] and v['grasp_lost'] and v['slip'] and v['friction_use_1'] == np.inf
                          for v in closed)
    # Open beyond the object: no squeeze, a lost grasp with the object still there.
    open_from = feed.ns
    for _ in range(40):
        feed.good(gap=PARAMS.object.diameter + 0.005, wait=False)
    feed.good(gap=PARAMS.object.diameter + 0.005)
    lost = [read_state(m)[1] for m in states if described(m) > open_from + 0.2 * NS]
    assert lost and all(v['grasp_lost'] and not v['no_object'] and v['friction_use_2'] == np.inf for v in lost)
    held_from = feed.ns
    feed.good(40, gap=0.0457)
    held = [read_state(m)[1] for m in states if described(m) > held_from + 0.2 * NS]
    assert held and not any(v['grasp_lost'] or v['slip'] for v in held)

    def counted():
        status = input_status(reports)
        if status is None:
            return False
        values = status[2]
        return all(int(values.get(f'skipped_{reason}', 0)) == count for reason, count in expected.items()) \
            and int(values['processed']) >= len(states) and accounted(values)

    spin_until(ros, counted, 10.0, f'a report counting {expected}')
    level, message, values = input_status(reports)
    assert int(values['state_restamped']) == 1 and int(values['state_gripper_closed']) == 49
    assert int(values['state_no_squeeze']) == 41 and int(values['estimator_resets']) == 0
    assert values['last_model_error'] == ''

    client = ros.create_client(SetParameters, '/slip_monitor/set_parameters')
    assert client.wait_for_service(timeout_sec=10.0)
    for refused in (1e-300, 0.0, PARAMS.object.diameter, 0.7):
        result = _set_gap(ros, client, refused)
        assert not result.successful, refused
    assert 'gap_min' in _set_gap(ros, client, 1e-300).reason
    assert _set_gap(ros, client, 0.046).successful
    spin_until(ros, lambda: input_status(reports)[2].get('finger_gap_m') == '0.046', 5.0, 'the new gap reported')
    # With nothing arriving the input is WARN, not OK.
    del reports[:]
    spin_until(ros, lambda: input_status(reports) is not None and input_status(reports)[0] == 'WARN'
               and 'no joint_states sample' in input_status(reports)[1], 5.0, 'an idle input reported WARN')
    assert monitor.poll() is None


@pytest.mark.ros
def test_a_burst_queued_behind_a_callback_is_taken_and_answered_in_one_model_run(ros, processes):
    # 40 samples published back to back, stamped on the wall clock, queue behind the first callback; within
    # backlog_age the node takes them all from the queue and answers every one. The wiring of the node's take;
    # which of a backlog is answered, decimated or late is test_pipeline.py's, on a fake clock.
    burst, backlog_age = 40, 1.0
    monitor = processes('slip_monitor_node', '-p', 'monitor.qos_reliability:=reliable',
                        '-p', 'monitor.qos_depth:=1000', '-p', 'monitor.diagnostics_period:=0.2',
                        '-p', f'monitor.max_batch:={burst}', '-p', f'monitor.backlog_age:={backlog_age}',
                        '-p', f'monitor.max_latency:={RELAXED_LATENCY}')
    states = collect(ros, JointState, '/slip_monitor/state')
    reports = collect(ros, DiagnosticArray, '/diagnostics')
    feed = Feeder(ros, states)
    feed.wait_for_monitor()
    warm_up = PARAMS.estimation.window + 5

    def fill_window():
        for _ in range(warm_up):
            feed.send(stamp_ns=time.time_ns())
            time.sleep(0.005)
    fill_window()
    spin_until(ros, lambda: states, 10.0, 'the first answer')
    # That wait may outlast estimation.max_gap, and a burst after such a gap would reset the window and find
    # it too short to answer: a fresh run of samples right before the burst keeps it whole.
    fill_window()
    last = time.time_ns()
    stamps = []
    for _ in range(burst):
        last = max(time.time_ns(), last + 1)
        stamps.append(feed.send(stamp_ns=last, spin=False))
    spin_until(ros, lambda: any(answers(m, stamps[-1]) for m in states), 10.0, 'the answer to the burst')
    answered = [s for s in stamps if any(answers(m, s) for m in states)]

    def reported():
        status = input_status(reports)
        return status and int(status[2]['received']) >= 2 * warm_up + burst
    spin_until(ros, reported, 5.0, 'the burst reported')
    values = input_status(reports)[2]
    assert accounted(values) and answered == stamps and int(values['decimated']) == 0
    assert monitor.poll() is None


@pytest.mark.ros
def test_two_monitors_in_two_namespaces_report_distinct_names(ros, processes):
    for ns in ('left', 'right'):
        processes('slip_monitor_node', '-r', f'__ns:=/{ns}', '-p', 'monitor.diagnostics_period:=0.2')
    reports = collect(ros, DiagnosticArray, '/diagnostics')
    names = set()

    def both():
        for msg in reports:
            names.update(read_diagnostic_array(msg))
        return {'/left/slip_monitor: input', '/right/slip_monitor: input'} <= names

    spin_until(ros, both, STARTUP_S, 'reports of both monitors')
    assert {'/left/slip_monitor: contact 1', '/right/slip_monitor: contact 1'} <= names
    # Stamped with the report's time, not a sample's: wall time here, as no sample came.
    assert abs(stamp_to_ns(reports[-1].header.stamp) - time.time_ns()) < 60 * NS


@pytest.mark.ros
def test_a_misspelt_key_is_named_and_refused_when_strict(tmp_path):
    params = tmp_path / 'params.yaml'
    params.write_text('/**:\n  ros__parameters:\n    object:\n      mas: 0.08\n    monitor:\n      finger_gapp: 0.04\n'
                      '    replay:\n      rate: 2.0\n')
    node = start_process(['slip_monitor_node', '--ros-args', '--params-file', str(params)])
    try:
        deadline = time.monotonic() + STARTUP_S
        lines = []
        while not any('unknown parameter' in line for line in lines):
            assert time.monotonic() < deadline and node.poll() is None, '\n'.join(lines)
            lines.append(node.stdout.readline())
    finally:
        stop_process(node)
    warning = next(line for line in lines if 'unknown parameter' in line)
    assert 'object.mas' in warning and 'monitor.finger_gapp' in warning and 'replay.rate' not in warning
    result = subprocess.run([executable('slip_monitor_node'), '--ros-args', '--params-file', str(params),
                             '-p', 'monitor.strict_parameters:=true'], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and 'object.mas' in result.stderr


@pytest.mark.ros
@pytest.mark.parametrize('override, named', [
    ('friction.mu:=-0.2', 'friction.mu=-0.2; expected 0 < mu <= 2'),
    ('friction.mu:=1', 'parameter friction.mu'),
    ('estimation.window:=3', 'estimation.window=3'),
    ('monitor.warn_quality:=1.5', 'monitor.warn_quality'),
    ("monitor.qos_reliability:=sometimes", 'monitor.qos_reliability'),
])
def test_parameter_out_of_range_refuses_to_start(override, named):
    result = subprocess.run([executable('slip_monitor_node'), '--ros-args', '-p', override], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 2, result.stdout + result.stderr
    assert named in result.stderr


@pytest.mark.ros
def test_replay_of_a_missing_log_exits_naming_it(tmp_path):
    result = subprocess.run([executable('slip_replay_node'), '--ros-args', '-p', f'replay.log:={tmp_path}/none.csv'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and 'none.csv' in result.stderr
