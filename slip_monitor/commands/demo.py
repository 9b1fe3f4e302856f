"""``slip-monitor demo`` (``tools/demo``): a logged experiment through the live monitor, over real ROS.

Starts ``slip_monitor_node`` and ``slip_replay_node`` as two processes that
talk over DDS (namespace /slip_demo, localhost discovery unless
ROS_AUTOMATIC_DISCOVERY_RANGE is set), the replay driving /clock and the
monitor on sim time. The replay streams the log as the IRC5 would on line
(slip_monitor.logs.resample: positions of its offline spline every
1 / ``--resample-rate`` s), the monitor's estimator sized for that rate.
This process listens to the monitor's ``~/state``, prints each slip
region's start and end as it happens, then a summary (with the answer of
``slip-monitor analyze`` on the same log for comparison), and writes a
Figure 6.1-style plot: combined tangential force, friction limit and
predicted slip regions.

The default log is the reconstructed experiment UD-7 (data/experiments/)
when it exists, else the SYNTHETIC up-down log (slip_monitor.experiments.synthetic).
"""

import bisect
import math
import sys
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState

from msg_bridge.diagnostics_reader import read_diagnostic_array
from msg_bridge.grasp_outputs import read_state
from slip_monitor.commands.ros_session import READY_CAP, RosSession, WaitFailed
from slip_monitor.experiments.observations import EXPERIMENTS_DIR
from slip_monitor.experiments.synthetic import DEFAULT_LOG as SYNTHETIC_LOG
from slip_monitor.experiments.synthetic import write_updown_log
from slip_monitor.joints import stamp_to_ns
from slip_monitor.logs.joint_log import read_joint_log
from slip_monitor.logs.replay_schedule import ACK_SLACK_NS, load_replay_source
from slip_monitor.logs.resample import estimation_for_rate, resample_source
from slip_monitor.model import load_params
from slip_monitor.model.online import SlipEdgeTracker
from slip_monitor.model.params import default_params_path
from slip_monitor.report.log_analysis import analyze_log
from slip_monitor.report.plots import plot_live_run
from slip_monitor.settings import DemoSettings, node_defaults, ReplaySettings
from slip_monitor.units import NS_PER_S
from slip_monitor.warm_up import say_if_cold

# UD-7 rather than the thesis's Figure 6.1 experiment UD-5: in the reconstruction UD-5 (q7 = 45.70 mm)
# predicts no slip, UD-7 (47.65 mm) predicts it inside its observed slide (Table 5.1).
RECONSTRUCTED_LOG = EXPERIMENTS_DIR / 'UD-7.csv'
NAMESPACE = '/slip_demo'
# Wall-time limit [s] of the replay beyond the log's own duration and its node's start-up (READY_CAP).
REPLAY_MARGIN = 30.0
# After the replay ends: how long to keep listening for the last outputs [s]; and at most how long for the
# monitor's input report that counts every sample published (two of its 1 s diagnostics periods).
DRAIN_TIME = 1.0
REPORT_WAIT = 2.0
SPIN_STEP = 0.05
# Outputs the listener queues: 4 s at 250 Hz, so a slow plot start loses nothing.
STATE_DEPTH = 1000
INPUT_STATUS = f'{NAMESPACE}/slip_monitor: input'
# Readers of joint_states the replay's first sample waits for: the monitor and this listener (answer timing).
JOINT_STATE_READERS = 2


def default_log():
    """UD-7 when the reconstructed experiments exist, else the SYNTHETIC log (written to ./out/ if missing)."""
    if RECONSTRUCTED_LOG.exists():
        return RECONSTRUCTED_LOG
    return SYNTHETIC_LOG if SYNTHETIC_LOG.exists() else write_updown_log(Path.cwd() / 'out' / SYNTHETIC_LOG.name)


def register(subparsers):
    parser = subparsers.add_parser('demo', help='replay a logged experiment through the live monitor (ROS)',
                                   description=__doc__.split('\n\n')[0])
    parser.add_argument('--log', type=Path, help=f'CSV joint log (default {RECONSTRUCTED_LOG.name} if '
                                                 f'present, else {SYNTHETIC_LOG.name})')
    parser.add_argument('--params', type=Path, default=None, help='parameter file (default the thesis set-up)')
    parser.add_argument('--rate', type=float, default=1.0,
                        help='replay speed: 1 real time (default), 0 as fast as the monitor keeps up')
    resample_rate = DemoSettings(**node_defaults('demo')).resample_rate
    parser.add_argument('--resample-rate', type=float, default=resample_rate, metavar='HZ',
                        help='stream the log as the robot would, positions of its offline spline at this rate; 0 '
                             f'replays the logged samples as they are (default {resample_rate:g}, config/nodes.yaml)')
    parser.add_argument('--mode', choices=('direct', 'reference'), help='model mode (default: the parameter file)')
    parser.add_argument('--plot', type=Path, help='PNG to write (default ./out/<log name>_live_slip.png)')
    parser.set_defaults(func=run)


class _Listener:
    """The demo's rclpy side: collects ~/state, prints slip edges as they come, times the answers.

    log_origin_ns: the stamp of log time 0 [ns]; times are the log's [s].
    delay_ns: the monitor's estimation.delay [ns]: an answer stamped s
    answers the sample stamped s + delay_ns.
    """

    def __init__(self, node, log_origin_ns, delay_ns):
        self.log_origin_ns, self.delay_ns = log_origin_ns, delay_ns
        self.node = node
        self.node.create_subscription(JointState, 'joint_states', self._on_sample, STATE_DEPTH)
        self.node.create_subscription(JointState, 'slip_monitor/state', self._on_state, STATE_DEPTH)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, STATE_DEPTH)
        self.rows = []
        self.tracker = SlipEdgeTracker()
        self.input_status = {}
        self._sample_stamps, self._sample_sent_ns = [], []
        self._answers = []   # (the answered sample's stamp, the answer's arrival) [ns]

    def publishers(self):
        return self.node.count_publishers(f'{NAMESPACE}/slip_monitor/state')

    def _on_diagnostics(self, msg):
        status = read_diagnostic_array(msg).get(INPUT_STATUS)
        if status is not None:
            self.input_status = status[2]

    def received(self):
        """Samples the monitor has received, as its newest input report counts them."""
        return int(self.input_status.get('received', 0))

    def _on_sample(self, msg, info):
        self._sample_stamps.append(stamp_to_ns(msg.header.stamp))
        self._sample_sent_ns.append(info['source_timestamp'])

    def _on_state(self, msg, info):
        stamp_ns, values = read_state(msg)
        self._answers.append((stamp_ns + self.delay_ns, info['received_timestamp']))
        t = (stamp_ns - self.log_origin_ns) / NS_PER_S
        self.rows.append((t, values['tangential_1'] + values['tangential_2'], values['f_t_max_1'] + values['f_t_max_2'],
                          values['friction_use_1'], values['friction_use_2'], values['slip_1'], values['slip_2']))
        for event in self.tracker.update(t, (values['slip_1'], values['slip_2']),
                                         (values['friction_use_1'], values['friction_use_2']), values['grasp_lost']):
            print(_describe(event), flush=True)

    def latencies_ms(self):
        """Per answer, the wall time from the replay publishing its sample to the answer arriving here [ms].

        From the DDS source and reception timestamps, so the listener's own
        spinning adds nothing; matched once the run is over, as the listener
        may take an answer before its sample.
        """
        latencies = []
        for sample_ns, arrived_ns in self._answers:
            k = bisect.bisect_left(self._sample_stamps, sample_ns - ACK_SLACK_NS)
            if k < len(self._sample_stamps) and self._sample_stamps[k] <= sample_ns + ACK_SLACK_NS:
                latencies.append((arrived_ns - self._sample_sent_ns[k]) * 1e-6)   # ns -> ms
        return latencies


def _describe(event):
    if event.kind == 'start':
        note = ', grasp lost' if event.grasp_lost else ''
        return (f'  {event.t:8.3f} s  slip START  contact {event.contact}  '
                f'(friction use Q_{event.contact} = {event.quality:.3g}{note})')
    region = event.region
    return (f'  {event.t:8.3f} s  slip END    contact {event.contact}  ({region.start:.3f} -> {region.end:.3f} s, '
            f'peak friction use {region.peak_quality:.3g})')


def offline_regions(log, params, mode):
    """The slip regions ``slip-monitor analyze`` finds in the log (3.8.1 splines, the model on its grid)."""
    return analyze_log(log, params, mode=mode).result.regions


def _starts(regions, contact):
    return ' '.join(f'{r.start:.3f}' for r in regions if r.contact == contact) or 'none'


def _stream(log_path, resample_rate, params):
    """(samples the replay publishes, how, the monitor's EstimationParams) for the demo's resample_rate."""
    if not (math.isfinite(resample_rate) and resample_rate >= 0.0):
        raise ValueError(f'--resample-rate={resample_rate!r}; expected >= 0 [Hz] (0 = the logged samples)')
    if resample_rate == 0.0:
        return read_joint_log(log_path).t.size, 'the logged samples as they are', params.estimation
    defaults = node_defaults('replay')
    source = load_replay_source(log_path, defaults['joint_names'], defaults['gripper_joint'])
    resampled = resample_source(source, resample_rate, params)
    demo = DemoSettings(**node_defaults('demo'))
    estimation = estimation_for_rate(params.estimation, resample_rate, demo.delay_intervals, demo.window_span)
    return resampled.source.stamps_ns.size, resampled.describe(), estimation


def run(args):
    log_path = args.log or default_log()
    params_path = args.params or default_params_path()
    params = load_params(params_path)
    mode = args.mode or params.simulation.mode
    log = read_joint_log(log_path)
    synthetic = 'SYNTHETIC' in ' '.join(log.meta.values())
    plot_path = args.plot or Path.cwd() / 'out' / f'{Path(log_path).stem}_live_slip.png'
    plot_path.parent.mkdir(parents=True, exist_ok=True)
    duration = float(log.t[-1] - log.t[0])
    print(f'slip-monitor demo: {log_path}{" (SYNTHETIC)" if synthetic else ""}, {log.t.size} samples, '
          f'{duration:.1f} s, {mode} mode, rate {args.rate:g}')
    say_if_cold('slip-monitor demo', '; the demo waits for the monitor to be ready')
    published, stream, estimation = _stream(log_path, args.resample_rate, params)
    print(f'replay: {stream}')
    print(f'monitor: estimator delay {estimation.delay:g} s, window {estimation.window} samples'
          f'{" (the parameter file)" if estimation == params.estimation else " (for the resampled rate)"}')
    monitor_overrides = ['-p', f'estimation.delay:={estimation.delay!r}',
                         '-p', f'estimation.window:={estimation.window}']
    clock_start = ReplaySettings(**node_defaults('replay')).clock_start
    replay_overrides = ['-p', f'replay.resample_rate:={float(args.resample_rate)!r}',
                        '-p', f'replay.ack_lag:={estimation.delay!r}', '-p', f'replay.clock_start:={clock_start!r}']

    # The replay stamps the log's first sample clock_start.
    with RosSession('slip_demo_listener', namespace=NAMESPACE, step=SPIN_STEP) as session:
        listener = _Listener(session.node, round(clock_start * NS_PER_S) - round(float(log.t[0]) * NS_PER_S),
                             round(estimation.delay * NS_PER_S))
        ros = ['--ros-args', '-r', f'__ns:={NAMESPACE}']
        monitor = session.start(['slip_monitor_node', *ros, '--params-file', str(params_path),
                                 '-p', 'use_sim_time:=true', '-p', f'simulation.mode:={mode}',
                                 '-p', 'monitor.qos_reliability:=reliable', *monitor_overrides])
        session.wait_ready(lambda: listener.publishers() > 0, f'slip_monitor_node\'s {NAMESPACE}/slip_monitor/state')
        print(f'monitor up (namespace {NAMESPACE}); replaying; slip regions as the monitor reports them:')
        replay = session.start(['slip_replay_node', *ros, '-p', f'replay.log:={log_path}',
                                '-p', f'replay.rate:={args.rate}', '-p', 'replay.publish_clock:=true',
                                '-p', f'replay.wait_for_subscribers:={JOINT_STATE_READERS}', *replay_overrides])
        replay_cap = READY_CAP + REPLAY_MARGIN + duration / max(args.rate, 1.0)
        session.spin_until(lambda: replay.poll() is not None, replay_cap, 'the replay to finish', watch=[monitor])
        if replay.returncode != 0:
            raise RuntimeError(f'slip_replay_node exited {replay.returncode}:\n{session.stop(replay)}')
        session.spin_for(DRAIN_TIME)
        # At most REPORT_WAIT more for the monitor's input report that counts every sample published.
        try:
            session.spin_until(lambda: listener.received() >= published, REPORT_WAIT - DRAIN_TIME,
                               'the input report', watch=())
        except WaitFailed:
            pass
        for event in listener.tracker.close():
            print(_describe(event) + '  (open at the end)')
        monitor_output = session.stop(monitor)

    regions = listener.tracker.regions
    if not listener.rows:
        print(f'no output from the monitor; its log:\n{monitor_output}', file=sys.stderr)
        return 1
    first = min((r.start for r in regions), default=None)
    offline = offline_regions(log, params, mode)
    print('\nsummary')
    print(f'  monitor outputs      {len(listener.rows)} of {published} samples '
          f'(the estimator needs {estimation.window} to start)')
    print(f'  slip regions (live)  {sum(r.contact == 1 for r in regions)} at contact 1, '
          f'{sum(r.contact == 2 for r in regions)} at contact 2; '
          f'first slip {"none" if first is None else f"at {first:.3f} s"}; '
          f'{sum(r.end - r.start for r in regions if r.contact == 1):.3f} s slipping at contact 1')
    first_offline = min((r.start for r in offline), default=None)
    print(f'  offline (analyze)    {sum(r.contact == 1 for r in offline)} at contact 1, '
          f'{sum(r.contact == 2 for r in offline)} at contact 2; first slip '
          f'{"none" if first_offline is None else f"at {first_offline:.3f} s"}; '
          f'{sum(r.end - r.start for r in offline if r.contact == 1):.3f} s slipping at contact 1')
    print(f'  starts at contact 1  live {_starts(regions, 1)} s')
    print(f'                       offline {_starts(offline, 1)} s')
    status = listener.input_status
    if status:
        print(f'  monitor input        {status.get("received")} received, {status.get("skipped")} skipped, '
              f'{status.get("decimated")} decimated, {status.get("estimator_resets")} estimator resets')
    latencies = listener.latencies_ms()
    if latencies:
        # Wall time, not the monitor's own latency figure: on the replay's /clock, the sim time the monitor
        # reads is its newest sample's stamp, so stamp to answer is 0 there (or one clock step).
        p50, p99, worst = np.percentile(latencies, [50, 99, 100])
        print(f'  answer latency       p50 {p50:.2f} ms, p99 {p99:.2f} ms, max {worst:.2f} ms over {len(latencies)} '
              'answers (wall time from the replay publishing a sample to its answer arriving here)')
    title = f'{Path(log_path).name}{" (SYNTHETIC)" if synthetic else ""}: live monitor, {mode} mode'
    plot_live_run(plot_path, listener.rows, title)
    print(f'  plot                 {plot_path}')
    return 0
