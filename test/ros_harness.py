"""What the ROS tests share: the rclpy node and child-process fixtures, waiting and collecting helpers.

The fixtures ``ros`` (an rclpy node of the test) and ``processes`` (start
console-script nodes, stopped after the test, their output in tmp_path)
live in conftest.py, so every test module has them; the helpers here are
imported by name. Waits are the package's own (slip_monitor.commands.ros_session):
spin_until(node, predicate, timeout, what) raises WaitFailed naming what it
waited for; a node's start-up is waited for by its readiness under STARTUP_S.
"""

from pathlib import Path

from rclpy.qos import QoSProfile, ReliabilityPolicy

from slip_monitor.commands.ros_session import READY_CAP, spin_until  # noqa: F401  (the tests' wait)
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path

PARAMS_FILE = default_params_path()
PARAMS = load_params(PARAMS_FILE)
RELIABLE = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
# [s] The cap of a wait for started nodes' topics: the package's readiness cap, as a first start compiles the model.
STARTUP_S = READY_CAP
# [s] max_latency for tests that wait for particular answers, so a stall of a loaded machine drops none.
RELAXED_LATENCY = 10.0


def log_text(process_log_dir):
    """Everything the nodes started by ``processes`` printed, one file after the other."""
    return '\n'.join(p.read_text() for p in sorted(Path(process_log_dir).glob('*.log')))


def collect(node, msg_type, topic, qos=RELIABLE):
    """A list that every message on topic is appended to while node spins."""
    box = []
    node.create_subscription(msg_type, topic, box.append, qos)
    return box
