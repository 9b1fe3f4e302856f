"""Throughput, losses, latency and CPU of irc5_egm_bridge, from the EGM rate up to a flood.

For each --rates value it starts the bridge as a subprocess (receive_time
stamps, egm_bridge.receive_buffer as given), sends encoded EgmRobot
datagrams from this process at that rate for --duration s, and receives the
JointStates here. Each datagram carries its index in joint 1, so every
arrival is matched to its send time. One row per rate:

- sent, and what the bridge counted: received, lost in the kernel's receive
  buffer (SO_RXQ_OVFL / /proc), published; arrived: JointStates here;
- send -> receipt p50/p99/max: sent here to stamped by the bridge (its
  receive_time stamp), i.e. the kernel's queue and the bridge's thread;
- the bridge process's CPU (user + system, /proc): per datagram it received,
  and as a share of a core over the streaming time.

Then the bridge's idle CPU, and irc5_egm_simulator's pacing: a 4 s log
streamed through the bridge, the JointStates' arrival rate against the 250 Hz
a controller sends (this was a timed assertion in the tests; timing belongs
here).

    .venv/bin/python bench/bench_egm_bridge.py --duration 10 --rates 250 1000 2000 5000
    .venv/bin/python bench/bench_egm_bridge.py --receive-buffer 4194304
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
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from slip_monitor.commands.processes import start_process, stop_process  # noqa: E402
from slip_monitor.commands.ros_session import READY_CAP, wait_until, WaitFailed  # noqa: E402
from slip_monitor.egm.wire import encode_egm_robot  # noqa: E402
from slip_monitor.logs.joint_log import write_joint_log  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
INDEX_STEP_RAD = 1e-6
EGM_RATE_HZ = 250.0
# The simulator's pacing is on target within this fraction of 250 Hz.
PACING_TOLERANCE = 0.1
SIMULATOR_LOG_S = 4.0
DEEP = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)


def cpu_seconds(pid):
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


def percentiles_ms(values_ns):
    if len(values_ns) == 0:
        return 'p50 -  p99 -  max - ms'
    p = np.percentile(np.asarray(values_ns) * 1e-6, [50, 99, 100])
    return 'p50 {:6.2f}  p99 {:7.2f}  max {:7.2f} ms'.format(*p)


class Listener:
    """This process's rclpy side: JointStates and the bridge's newest diagnostics, spun on a thread."""

    def __init__(self):
        rclpy.init()
        self.node = rclpy.create_node('bench_egm_bridge')
        self.arrivals = []
        self.values = {}
        self.node.create_subscription(
            JointState, 'joint_states',
            lambda m: self.arrivals.append((time.time_ns(), m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec,
                                            m.position[0])), DEEP)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.spinner = threading.Thread(target=self.executor.spin, daemon=True)
        self.spinner.start()

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name == '/irc5_egm_bridge: EGM input':
                self.values = {kv.key: kv.value for kv in status.values}

    def close(self):
        self.executor.shutdown(timeout_sec=2.0)
        self.spinner.join(timeout=2.0)
        self.node.destroy_node()
        rclpy.try_shutdown()


def start_bridge(listener, port, receive_buffer):
    listener.values = {}
    bridge = start_process(['irc5_egm_bridge', '--ros-args', '-p', f'egm_bridge.port:={port}',
                            '-p', 'egm_bridge.stamping:=receive_time', '-p', 'egm_bridge.diagnostics_period:=0.5',
                            '-p', 'egm_bridge.qos_depth:=10000', '-p', f'egm_bridge.receive_buffer:={receive_buffer}'],
                           output=subprocess.DEVNULL)
    try:
        wait_until(lambda: listener.values and listener.node.count_publishers('joint_states'), READY_CAP,
                   "the bridge's first report and publisher", watch=[bridge])
    except WaitFailed as err:
        raise SystemExit(f'bench_egm_bridge: {err}') from None
    time.sleep(0.5)
    return bridge


def wait_for_final_counts(listener, sent, timeout=10.0):
    """Until the bridge's received + lost covers every datagram sent (or timeout): its last values."""
    def counted():
        values = listener.values
        lost = values.get('lost_receive_buffer', 'unknown')
        return values and lost != 'unknown' and int(values['received']) + int(lost) >= sent
    try:
        wait_until(counted, timeout, 'the final counts')
    except WaitFailed:
        pass    # what the counts are then is the answer
    time.sleep(0.6)  # one more report, so published is final too
    return listener.values


def run_rate(listener, rate, duration, receive_buffer):
    port = free_udp_port()
    bridge = start_bridge(listener, port, receive_buffer)
    del listener.arrivals[:]
    count = int(duration * rate)
    period = 1.0 / rate
    q = np.zeros(6)
    sent_ns = np.zeros(count, dtype=np.int64)
    try:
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
        values = wait_for_final_counts(listener, count)
        cpu = cpu_seconds(bridge.pid) - cpu_start
        booked = values.get('receive_buffer_bytes', '?')
    finally:
        stop_process(bridge)
    arrivals = list(listener.arrivals)
    index = np.rint(np.array([p for _, _, p in arrivals]) / INDEX_STEP_RAD).astype(np.int64)
    receipt_ns = np.array([r for _, r, _ in arrivals], dtype=np.int64)
    receipt = receipt_ns - sent_ns[index] if arrivals else []
    received = int(values.get('received', 0))
    print(f'{rate:7g} Hz  achieved {count / wall:7.1f} Hz  sent {count:6d}  received {received:6d}  '
          f'lost in buffer {values.get("lost_receive_buffer"):>5}  published {values.get("published"):>6}  '
          f'arrived {len(set(index.tolist())):6d}  send->receipt {percentiles_ms(receipt)}  '
          f'bridge CPU {1e3 * cpu / max(received, 1):.3f} ms/datagram, {100 * cpu / wall:5.1f} % of a core '
          f'(receive buffer {booked} B booked)', flush=True)


def idle_cpu(listener, seconds):
    bridge = start_bridge(listener, free_udp_port(), 0)
    try:
        start = cpu_seconds(bridge.pid)
        time.sleep(seconds)
        return (cpu_seconds(bridge.pid) - start) / seconds
    finally:
        stop_process(bridge)


def simulator_pacing(listener):
    """irc5_egm_simulator -> bridge: the JointStates' arrival rate [Hz] and how many arrived."""
    t = np.round(np.arange(0.0, SIMULATOR_LOG_S, 1.0 / EGM_RATE_HZ), 6)
    q = np.column_stack([0.5 * np.sin(2 * np.pi * 0.5 * t[:, None] + np.arange(6)), np.full(t.size, 0.0457)])
    with tempfile.TemporaryDirectory() as folder:
        log = Path(folder) / 'pacing_SYNTHETIC.csv'
        write_joint_log(log, t, q, meta={'source': 'SYNTHETIC pacing log of bench_egm_bridge'})
        port = free_udp_port()
        bridge = start_bridge(listener, port, 0)
        del listener.arrivals[:]
        try:
            subprocess.run([sys.executable, '-m', 'slip_monitor.commands.egm_simulator', str(log), '--port', str(port)],
                           cwd=ROOT, check=True, capture_output=True, timeout=60)
            time.sleep(1.0)
        finally:
            stop_process(bridge)
    arrivals = np.array([a for a, _, _ in listener.arrivals], dtype=np.int64)
    return (arrivals.size - 1) / ((arrivals[-1] - arrivals[0]) * 1e-9), arrivals.size, t.size


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=10.0, help='seconds of streaming per rate (default 10)')
    parser.add_argument('--rates', type=float, nargs='+', default=[250.0, 1000.0, 2000.0, 5000.0],
                        help='datagrams per second (default 250 1000 2000 5000)')
    parser.add_argument('--receive-buffer', type=int, default=0,
                        help='egm_bridge.receive_buffer [bytes] (default 0: the OS default)')
    parser.add_argument('--idle', type=float, default=5.0, help='seconds of idle CPU measurement (default 5)')
    args = parser.parse_args()

    print(f'bench_egm_bridge: load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores at the start '
          '(shared machine)', flush=True)
    listener = Listener()
    try:
        for rate in args.rates:
            run_rate(listener, rate, args.duration, args.receive_buffer)
        print(f'bridge CPU idle: {100 * idle_cpu(listener, args.idle):.1f} % of one core', flush=True)
        rate, arrived, logged = simulator_pacing(listener)
        verdict = 'on target' if abs(rate - EGM_RATE_HZ) <= PACING_TOLERANCE * EGM_RATE_HZ else 'OFF TARGET'
        print(f'irc5_egm_simulator pacing: {arrived} of {logged} JointStates arrived at {rate:.1f} Hz '
              f'({verdict}: {EGM_RATE_HZ:g} Hz +- {100 * PACING_TOLERANCE:g} %)')
    finally:
        listener.close()
    print(f'bench_egm_bridge: load average {os.getloadavg()[0]:.2f} at the end')


if __name__ == '__main__':
    main()
