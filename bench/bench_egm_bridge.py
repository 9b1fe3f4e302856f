"""Latency and CPU of irc5_egm_bridge at the EGM rate.

Starts the bridge as a subprocess (receive_time stamps), sends encoded
EgmRobot datagrams from this process at --rate Hz for --duration s, and
receives the JointStates here. Each datagram carries its index in joint 1,
so every arrival is matched to its send time. Reports, p50/p90/p99/max:

- send -> arrival: the whole path, UDP + bridge + DDS to a subscriber;
- receipt -> arrival: header.stamp (the bridge's receive time) to arrival,
  i.e. queueing, decoding, publishing and DDS;
- and the bridge process's CPU (user + system, /proc) while streaming and idle.

    .venv/bin/python bench/bench_egm_bridge.py --duration 20
"""

import argparse
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

os.environ.setdefault('ROS_DOMAIN_ID', str(101 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='bench_egm_roslog_'))

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from msg_bridge.egm import encode_egm_robot  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
INDEX_STEP_RAD = 1e-6


def cpu_seconds(pid):
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


def percentiles_ms(values_ns):
    p = np.percentile(np.asarray(values_ns) * 1e-6, [50, 90, 99, 100])
    return 'p50 {:.3f}  p90 {:.3f}  p99 {:.3f}  max {:.3f} ms'.format(*p)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=20.0, help='seconds of streaming (default 20)')
    parser.add_argument('--rate', type=float, default=250.0, help='datagrams per second (default 250)')
    parser.add_argument('--idle', type=float, default=5.0, help='seconds of idle CPU measurement (default 5)')
    args = parser.parse_args()

    port = free_udp_port()
    bridge = subprocess.Popen(
        [sys.executable, '-m', 'slip_monitor.nodes.egm_bridge', '--ros-args', '-p', f'port:={port}',
         '-p', 'stamping:=receive_time', '-p', 'diagnostics_period:=1.0'],
        cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rclpy.init()
    node = rclpy.create_node('bench_egm_bridge')
    arrivals = []
    diagnostics = []
    node.create_subscription(
        JointState, 'joint_states',
        lambda m: arrivals.append((time.time_ns(), m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec,
                                   m.position[0])), 1000)
    node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        deadline = time.monotonic() + 20.0
        while not (diagnostics and node.count_publishers('joint_states')):
            if time.monotonic() > deadline or bridge.poll() is not None:
                raise SystemExit('bench_egm_bridge: the bridge did not come up')
            time.sleep(0.05)
        time.sleep(0.5)

        cpu_idle_start = cpu_seconds(bridge.pid)
        time.sleep(args.idle)
        cpu_idle = (cpu_seconds(bridge.pid) - cpu_idle_start) / args.idle

        count = int(args.duration * args.rate)
        period = 1.0 / args.rate
        q = np.zeros(6)
        sent_ns = np.zeros(count, dtype=np.int64)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            cpu_start = cpu_seconds(bridge.pid)
            wall_start = time.perf_counter()
            due = wall_start
            for k in range(count):
                q[0] = k * INDEX_STEP_RAD
                data = encode_egm_robot(k, k * int(period * 1e9), q)
                now = time.perf_counter()
                if due > now:
                    time.sleep(due - now)
                sent_ns[k] = time.time_ns()
                sock.sendto(data, ('127.0.0.1', port))
                due += period
            wall = time.perf_counter() - wall_start
            cpu_busy = (cpu_seconds(bridge.pid) - cpu_start) / wall
        time.sleep(1.0)
    finally:
        executor.shutdown(timeout_sec=2.0)
        node.destroy_node()
        rclpy.try_shutdown()
        bridge.terminate()
        try:
            bridge.wait(timeout=5)
        except subprocess.TimeoutExpired:
            bridge.kill()

    got = np.array(arrivals, dtype=float) if arrivals else np.zeros((0, 3))
    index = np.rint(got[:, 2] / INDEX_STEP_RAD).astype(np.int64)
    arrival_ns = np.array([a for a, _, _ in arrivals], dtype=np.int64)
    stamp_ns = np.array([s for _, s, _ in arrivals], dtype=np.int64)
    print(f'bench_egm_bridge: {count} datagrams at {args.rate:g} Hz for {wall:.2f} s '
          f'({count / wall:.1f} Hz achieved); {len(arrivals)} JointStates arrived, '
          f'{count - len(set(index.tolist()))} missing')
    print(f'  send    -> arrival : {percentiles_ms(arrival_ns - sent_ns[index])}')
    print(f'  receipt -> arrival : {percentiles_ms(arrival_ns - stamp_ns)}')
    print(f'  send    -> receipt : {percentiles_ms(stamp_ns - sent_ns[index])}')
    print(f'  bridge CPU: {100 * cpu_busy:.1f} % of one core streaming, {100 * cpu_idle:.1f} % idle')
    print(f'  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (shared machine)')


if __name__ == '__main__':
    main()
