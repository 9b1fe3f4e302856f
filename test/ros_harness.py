"""What the ROS tests share: the rclpy node and child-process fixtures, waiting and collecting helpers.

The fixtures ``ros`` (an rclpy node of the test) and ``processes`` (start
console-script nodes, stopped after the test, their output in tmp_path)
live in conftest.py, so every test module has them; the helpers here are
imported by name.
"""

import time
from pathlib import Path

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path

PARAMS_FILE = default_params_path()
PARAMS = load_params(PARAMS_FILE)
RELIABLE = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
STARTUP_S = 20.0
# [s] max_latency for tests that wait for particular answers, so a stall of a loaded machine drops none.
RELAXED_LATENCY = 10.0


def log_text(process_log_dir):
    """Everything the nodes started by ``processes`` printed, one file after the other."""
    return '\n'.join(p.read_text() for p in sorted(Path(process_log_dir).glob('*.log')))


def spin_until(node, predicate, timeout, what):
    """Spin node until predicate() holds; an assertion naming `what` after timeout [s]."""
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        rclpy.spin_once(node, timeout_sec=0.05)


def collect(node, msg_type, topic, qos=RELIABLE):
    """A list that every message on topic is appended to while node spins."""
    box = []
    node.create_subscription(msg_type, topic, box.append, qos)
    return box
