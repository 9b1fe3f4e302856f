"""End-to-end latency of slip_monitor_node: JointState in at a fixed rate, ~/state out, separate processes.

    .venv/bin/python bench/bench_monitor.py                          # 250 Hz, 1, 2 and 5 kHz, 30 s each
    .venv/bin/python bench/bench_monitor.py --rates 1000 --duration 10
    .venv/bin/python bench/bench_monitor.py --soak 600               # 10 min at 250 Hz, one line per minute
    .venv/bin/python bench/bench_monitor.py --pin                    # the monitor on a core of its own
    .venv/bin/python bench/bench_monitor.py --floor                  # an empty rclpy relay in its place

A publisher process sends JointState (a level-gripper up-down motion,
stamped with wall time when sent) at the given rate; this process listens
to the monitor's ~/state and /diagnostics. Per run:

- answered: inputs the monitor answered (an output describing their stamp);
- decimated, skipped, lost: the monitor's own counts over the run (from its
  /diagnostics totals), lost = samples that never reached its callback
  (publication sequence gaps);
- latency: arrival of the output here - (its stamp + estimation.delay), i.e.
  from the stamp of the input it answers to the output on the reader's
  side, both DDS hops and this process's executor included; and the
  node's own p99 (the worst of its report periods) and maximum, stamp to
  hand-over, which max_latency bounds;
- CPU: the monitor process's user + system time over the run's wall time;
- RSS: the monitor's resident memory at the start and the end of the run.

With --floor an empty rclpy node (relay_node.py) answers each sample at
once in the monitor's place: the same publisher, reader and DDS, no model.
Its latency is the floor of this machine under any Python node's; the
monitor's own counts are then absent (nan).
"""

import argparse
import gc
import multiprocessing
import os
import subprocess
import sys
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from msg_bridge.diagnostics_reader import read_diagnostic_array  # noqa: E402
from msg_bridge.joint_state import joint_state_from_arrays  # noqa: E402
from slip_monitor.joints import stamp_to_ns  # noqa: E402
from slip_monitor.model import load_params  # noqa: E402
from slip_monitor.model.params import default_params_path  # noqa: E402
from slip_monitor.commands.ros_session import READY_CAP, RosSession, wait_until  # noqa: E402

ARM = [f'joint_{i}' for i in range(1, 7)]
PARAMS = load_params(default_params_path())
DELAY_NS = round(PARAMS.estimation.delay * 1e9)
CLK_TCK = os.sysconf('SC_CLK_TCK')
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
INPUT_STATUS = '/slip_monitor: input'
# Seconds without output that mark the monitor idle between runs; the window restarts after max_gap.
QUIET_S = 1.0
COUNTS = ('received', 'processed', 'decimated', 'skipped', 'lost')


def cpu_seconds(pid):
    fields = open(f'/proc/{pid}/stat').read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def rss_mib(pid):
    for line in open(f'/proc/{pid}/status'):
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024
    return float('nan')


def publish(rate, duration, ready, sent):
    """Publisher process: rate [Hz] for duration [s] once `ready` is set; the count goes to `sent`."""
    rclpy.init()
    node = Node('bench_monitor_publisher')
    publisher = node.create_publisher(JointState, '/joint_states', QOS)
    while publisher.get_subscription_count() == 0:
        time.sleep(0.05)
    ready.wait()
    n, period = int(rate * duration), 1.0 / rate
    start = time.monotonic()
    for k in range(n):
        target = start + k * period
        left = target - time.monotonic()
        if left > 0:
            time.sleep(left)
        t = k * period
        swing = np.sin(2 * np.pi * 0.8 * t)
        q = np.r_[0.0, 0.15 * swing, -0.1 * swing, 0.0, -0.05 * swing, np.radians(-26.0)]
        publisher.publish(joint_state_from_arrays(time.time_ns(), ARM, q))
    sent.value = n
    time.sleep(0.5)
    node.destroy_node()
    rclpy.try_shutdown()


def reader_executor():
    """rclpy's EventsExecutor where it has one (Jazzy 7.1.6 does): it takes messages in C++, so less of the
    reader's own cost is in what it measures; its callbacks get the message only, all the reader needs."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        return SingleThreadedExecutor()
    return EventsExecutor()


class Listener:
    """The bench's reader of ~/state and /diagnostics."""

    def __init__(self, node):
        self.arrivals, self.stamps, self.totals, self.node_max, self.node_p99 = [], [], {}, [], []
        node.create_subscription(JointState, '/slip_monitor/state', self._on_state, QOS)
        node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, QOS)
        self.executor = reader_executor()
        self.executor.add_node(node)

    def _on_state(self, msg):
        self.arrivals.append(time.time_ns())
        self.stamps.append(stamp_to_ns(msg.header.stamp))

    def _on_diagnostics(self, msg):
        status = read_diagnostic_array(msg).get(INPUT_STATUS)
        if status:
            self.totals = {key: int(status[2][key]) for key in COUNTS}
            if 'latency_max_ms' in status[2]:
                self.node_max.append(float(status[2]['latency_max_ms']))
                self.node_p99.append(float(status[2]['latency_p99_ms']))

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def wait_quiet(self):
        quiet_since, count = time.monotonic(), len(self.stamps)
        while time.monotonic() - quiet_since < QUIET_S:
            self.executor.spin_once(timeout_sec=0.05)
            if len(self.stamps) != count:
                quiet_since, count = time.monotonic(), len(self.stamps)

    def latencies_ms(self, since_ns, until_ns=None):
        stamps, arrivals = np.array(self.stamps, dtype=np.int64), np.array(self.arrivals, dtype=np.int64)
        mine = stamps + DELAY_NS >= since_ns
        if until_ns is not None:
            mine &= arrivals < until_ns
        return (arrivals[mine] - stamps[mine] - DELAY_NS) / 1e6


def percentiles(latency_ms):
    if latency_ms.size == 0:
        return dict(p50=float('nan'), p99=float('nan'), max=float('nan'))
    return dict(p50=np.percentile(latency_ms, 50), p99=np.percentile(latency_ms, 99), max=latency_ms.max())


def start_publisher(rate, duration):
    context = multiprocessing.get_context('spawn')
    ready, sent = context.Event(), context.Value('l', 0)
    process = context.Process(target=publish, args=(rate, duration, ready, sent), daemon=True)
    process.start()
    return process, ready, sent


def run(rate, duration, listener, monitor_pid, report_period):
    listener.wait_quiet()
    process, ready, sent = start_publisher(rate, duration)
    time.sleep(2.0)                                    # discovery of the publisher
    listener.spin_for(report_period * 1.5)
    before = dict(listener.totals)
    del listener.node_max[:]
    del listener.node_p99[:]
    rss0, cpu0, wall0 = rss_mib(monitor_pid), cpu_seconds(monitor_pid), time.monotonic()
    since_ns = time.time_ns()
    ready.set()
    while process.is_alive():
        listener.spin_for(0.1)
    listener.spin_for(report_period * 2.5)
    cpu = (cpu_seconds(monitor_pid) - cpu0) / (time.monotonic() - wall0)
    after = listener.totals
    counts = {key: after.get(key, 0) - before.get(key, 0) for key in COUNTS}
    latency = listener.latencies_ms(since_ns)
    return dict(rate=rate, duration=duration, sent=sent.value, answered=latency.size, cpu=100 * cpu, rss0=rss0,
                rss1=rss_mib(monitor_pid), node_max=max(listener.node_max, default=float('nan')),
                node_p99=max(listener.node_p99, default=float('nan')), **counts,
                **percentiles(latency))


def report(r):
    print(f"{r['rate']:6.0f} Hz {r['duration']:4.0f} s  sent {r['sent']:6d}  answered {r['answered']:6d}  "
          f"decimated {r['decimated']:6d}  skipped {r['skipped']:5d}  lost {r['lost']:5d}  "
          f"latency p50 {r['p50']:6.2f} p99 {r['p99']:6.2f} max {r['max']:6.2f} ms "
          f"(node's p99 {r['node_p99']:5.2f} max {r['node_max']:5.2f})  "
          f"CPU {r['cpu']:5.1f} %  "
          f"RSS {r['rss0']:.1f} -> {r['rss1']:.1f} MiB", flush=True)


def soak(duration, listener, monitor_pid, rate, minute=60.0):
    listener.wait_quiet()
    process, ready, sent = start_publisher(rate, duration)
    time.sleep(2.0)
    start_ns, start = time.time_ns(), time.monotonic()
    cpu0 = cpu_seconds(monitor_pid)
    print(f'soak {rate:g} Hz for {duration:g} s; RSS at start {rss_mib(monitor_pid):.1f} MiB', flush=True)
    ready.set()
    for k in range(int(np.ceil(duration / minute))):
        begin_ns = time.time_ns()
        listener.spin_for(min(minute, duration - k * minute))
        latency = listener.latencies_ms(begin_ns, time.time_ns())
        stats = percentiles(latency)
        print(f'  minute {k + 1:2d}: answered {latency.size:6d}  latency p50 {stats["p50"]:6.2f} p99 '
              f'{stats["p99"]:6.2f} max {stats["max"]:6.2f} ms  RSS {rss_mib(monitor_pid):.1f} MiB', flush=True)
    process.join(10)
    listener.spin_for(2.0)
    total = listener.latencies_ms(start_ns)
    stats = percentiles(total)
    print(f'soak total: sent {sent.value}  answered {total.size}  latency p50 {stats["p50"]:.2f} p99 '
          f'{stats["p99"]:.2f} max {stats["max"]:.2f} ms  CPU '
          f'{100 * (cpu_seconds(monitor_pid) - cpu0) / (time.monotonic() - start):.1f} %  monitor totals '
          f'{listener.totals}', flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rates', type=float, nargs='+', default=[250.0, 1000.0, 2000.0, 5000.0])
    parser.add_argument('--duration', type=float, default=30.0)
    parser.add_argument('--soak', type=float, default=0.0, help='instead: run this long [s] at --soak-rate')
    parser.add_argument('--soak-rate', type=float, default=250.0)
    parser.add_argument('--mode', choices=('direct', 'reference'), default='direct')
    parser.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                        help='a parameter for the monitor, as with ros2 run (repeatable), e.g. monitor.max_batch:=1')
    parser.add_argument('--pin', action='store_true',
                        help='the monitor alone on the last core, this bench and its publisher on the others: '
                             'what the node does with a core of its own')
    parser.add_argument('--floor', action='store_true',
                        help='an empty rclpy relay in place of the monitor: the latency floor of this machine')
    args = parser.parse_args()
    cores = sorted(os.sched_getaffinity(0))
    if args.pin and len(cores) > 1:
        # Set before the publisher is spawned, which inherits it; the monitor gets its core below.
        os.sched_setaffinity(0, cores[:-1])
    # Set here, so the monitor started below and the publisher spawned later inherit them.
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                      ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', str(150 + os.getpid() % 80)))
    report_period = 1.0
    if args.floor:
        command = [sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)), 'relay_node.py')]
    else:
        command = ['slip_monitor_node', '--ros-args',
                   '-p', 'monitor.qos_reliability:=reliable', '-p', 'monitor.qos_depth:=1000',
                   '-p', f'monitor.diagnostics_period:={report_period}', '-p', f'simulation.mode:={args.mode}',
                   *[word for param in args.param for word in ('-p', param)]]
    with RosSession('bench_monitor') as session:
        monitor = session.start(command, output=subprocess.DEVNULL)
        if args.pin and len(cores) > 1:
            os.sched_setaffinity(monitor.pid, cores[-1:])
        listener = Listener(session.node)
        wait_until(lambda: session.node.count_publishers('/slip_monitor/state'), READY_CAP,
                   "the monitor's /slip_monitor/state", watch=[monitor],
                   pause=lambda: listener.executor.spin_once(timeout_sec=0.05))
        # The reader's own start-up objects out of the collector, so its full collections do not add to what it
        # measures (as the nodes do, slip_monitor.nodes.run).
        gc.collect()
        gc.freeze()
        pinned = f', pinned to core {cores[-1]}' if args.pin and len(cores) > 1 else ''
        what = 'empty relay (--floor)' if args.floor else f'slip_monitor_node ({args.mode} mode)'
        print(f'{what}, delay {PARAMS.estimation.delay} s, on {os.cpu_count()} '
              f'cores{pinned}; load average {os.getloadavg()}; {" ".join(args.param) or "default parameters"}',
              flush=True)
        if args.soak:
            soak(args.soak, listener, monitor.pid, args.soak_rate)
        else:
            for rate in args.rates:
                # A fresh window each run: a gap > max_gap resets the estimator.
                time.sleep(PARAMS.estimation.max_gap * 2)
                report(run(rate, args.duration, listener, monitor.pid, report_period))
        print(f'load average {os.getloadavg()}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
