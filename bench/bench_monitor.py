"""End-to-end latency of slip_monitor_node: JointState in at a fixed rate, ~/state out, separate processes.

    .venv/bin/python bench/bench_monitor.py                      # 250 Hz for 60 s, then a rate sweep
    .venv/bin/python bench/bench_monitor.py --rate 250 --duration 60 --sweep

This script publishes JointState (a level-gripper up-down motion, stamped
with wall time) from a thread and listens to the monitor's ~/state in its
main thread. Latency = arrival of the output - (its stamp + estimation.delay),
i.e. from the stamp of the input sample that produced it to the output on
the reader's side, including both DDS hops and this process's executor.
Dropped = inputs the monitor did not answer (after its warm-up window).
CPU = the monitor process's user + system time over the run's wall time.
"""

import argparse
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from msg_bridge.joint_state import joint_state_from_arrays  # noqa: E402
from slip_monitor.joints import stamp_to_ns  # noqa: E402
from slip_monitor.model import load_params  # noqa: E402
from slip_monitor.model.params import default_params_path  # noqa: E402

ARM = [f'joint_{i}' for i in range(1, 7)]
PARAMS = load_params(default_params_path())
DELAY_NS = round(PARAMS.estimation.delay * 1e9)
CLK_TCK = os.sysconf('SC_CLK_TCK')
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
# Seconds without output that mark the monitor idle between runs.
QUIET_S = 1.0


def cpu_seconds(pid):
    fields = open(f'/proc/{pid}/stat').read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def run(rate, duration, node, monitor_pid):
    arrivals, stamps = [], []

    def on_state(msg):
        arrivals.append(time.time_ns())
        stamps.append(stamp_to_ns(msg.header.stamp))

    subscription = node.create_subscription(JointState, '/slip_monitor/state', on_state, QOS)
    publisher = node.create_publisher(JointState, '/joint_states', QOS)
    deadline = time.monotonic() + 10
    while publisher.get_subscription_count() == 0 or node.count_publishers('/slip_monitor/state') == 0:
        if time.monotonic() > deadline:
            raise RuntimeError('the monitor did not come up')
        time.sleep(0.05)
    n = int(rate * duration)
    period = 1.0 / rate
    sent = []

    def publish():
        start = time.monotonic()
        for k in range(n):
            target = start + k * period
            while time.monotonic() < target:
                time.sleep(min(period / 4, max(0.0, target - time.monotonic())))
            t = k * period
            q = np.r_[0.0, 0.15 * np.sin(2 * np.pi * 0.8 * t), -0.1 * np.sin(2 * np.pi * 0.8 * t), 0.0,
                      -0.05 * np.sin(2 * np.pi * 0.8 * t), np.radians(-26.0)]
            stamp = time.time_ns()
            publisher.publish(joint_state_from_arrays(stamp, ARM, q))
            sent.append(stamp)

    executor = SingleThreadedExecutor()
    executor.add_node(node)
    # The previous run's backlog must be out of the monitor before this one starts.
    quiet_since, count = time.monotonic(), 0
    while time.monotonic() - quiet_since < QUIET_S:
        executor.spin_once(timeout_sec=0.05)
        if len(stamps) != count:
            quiet_since, count = time.monotonic(), len(stamps)
    del arrivals[:], stamps[:]
    cpu0, wall0 = cpu_seconds(monitor_pid), time.monotonic()
    thread = threading.Thread(target=publish)
    thread.start()
    while thread.is_alive():
        executor.spin_once(timeout_sec=0.01)
    drain = time.monotonic() + 1.0
    while time.monotonic() < drain:
        executor.spin_once(timeout_sec=0.01)
    cpu = (cpu_seconds(monitor_pid) - cpu0) / (time.monotonic() - wall0)
    executor.remove_node(node)
    node.destroy_subscription(subscription)
    node.destroy_publisher(publisher)
    answered = set(s + DELAY_NS for s in stamps)
    stamps_arr, arrivals_arr = np.array(stamps), np.array(arrivals)
    mine = stamps_arr + DELAY_NS >= sent[0]
    expected = sent[PARAMS.estimation.window - 1:]
    dropped = sum(1 for s in expected if s not in answered)
    latency_ms = (arrivals_arr[mine] - stamps_arr[mine] - DELAY_NS) / 1e6
    return dict(rate=rate, duration=duration, sent=len(sent), outputs=int(mine.sum()), dropped=dropped,
                p50=np.percentile(latency_ms, 50), p99=np.percentile(latency_ms, 99), max=latency_ms.max(),
                cpu=100 * cpu)


def report(r):
    print(f"{r['rate']:6.0f} Hz {r['duration']:4.0f} s  sent {r['sent']:6d}  outputs {r['outputs']:6d}  "
          f"dropped {r['dropped']:5d}  latency p50 {r['p50']:7.2f} ms  p99 {r['p99']:7.2f} ms  "
          f"max {r['max']:7.2f} ms  monitor CPU {r['cpu']:5.1f} %", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rate', type=float, default=250.0)
    parser.add_argument('--duration', type=float, default=60.0)
    parser.add_argument('--sweep', action='store_true', help='then try higher rates for --sweep-duration each')
    parser.add_argument('--sweep-rates', type=float, nargs='+', default=[300.0, 400.0, 500.0])
    parser.add_argument('--sweep-duration', type=float, default=15.0)
    parser.add_argument('--mode', choices=('direct', 'reference'), default='direct')
    args = parser.parse_args()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', str(150 + os.getpid() % 80)))
    os.environ.update(env)
    monitor = subprocess.Popen([os.path.join(os.path.dirname(sys.executable), 'slip_monitor_node'), '--ros-args',
                                '-p', 'monitor.qos_reliability:=reliable', '-p', 'monitor.qos_depth:=1000',
                                '-p', f'simulation.mode:={args.mode}'], env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rclpy.init()
    node = Node('bench_monitor')
    try:
        print(f'slip_monitor_node ({args.mode} mode), window {PARAMS.estimation.window}, '
              f'delay {PARAMS.estimation.delay} s, on {os.cpu_count()} cores; load average {os.getloadavg()}')
        rates = [(args.rate, args.duration)] + ([(r, args.sweep_duration) for r in args.sweep_rates]
                                                if args.sweep else [])
        for rate, duration in rates:
            # A fresh window each run: a gap > max_gap resets the estimator.
            time.sleep(PARAMS.estimation.max_gap * 2)
            report(run(rate, duration, node, monitor.pid))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        monitor.send_signal(signal.SIGINT)
        try:
            monitor.wait(10)
        except subprocess.TimeoutExpired:
            monitor.kill()
    return 0


if __name__ == '__main__':
    sys.exit(main())
