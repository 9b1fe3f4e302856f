"""Shared test set-up: isolate every ROS test run on its own DDS domain.

Set at import time, so in-process rclpy and any node started as a
subprocess inherit the same isolated, localhost-only domain. Under
pytest-xdist each worker takes a domain of its own after the run's, so
two tests running at once never hear each other's topics.
"""

import os
import tempfile

import pytest

# Domains 0-101 are the ones whose ports never collide with the ephemeral range on Linux.
DOMAINS = 101
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % (DOMAINS - 1)))
# 'gw0', 'gw1', ... in a pytest-xdist worker, which inherits the run's ROS_DOMAIN_ID from the controller.
_worker = os.environ.get('PYTEST_XDIST_WORKER')
if _worker:
    os.environ['ROS_DOMAIN_ID'] = str((int(os.environ['ROS_DOMAIN_ID']) + 1 + int(_worker.removeprefix('gw')))
                                      % DOMAINS)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='slip_monitor_roslog_'))
os.environ.setdefault('MPLBACKEND', 'Agg')


@pytest.fixture
def ros():
    """An rclpy node of the test's own, on the isolated domain."""
    # Imported here: the ROS-free tests never load rclpy.
    from slip_monitor.commands.ros_session import RosSession
    with RosSession('slip_monitor_test') as session:
        yield session.node


@pytest.fixture
def processes(tmp_path):
    """start(name, *ros_args): a console-script node, its output in tmp_path/<name>_<k>.log, stopped at the end."""
    from slip_monitor.commands.processes import start_process, stop_process
    started = []

    def start(name, *ros_args):
        out = open(tmp_path / f'{name}_{len(started)}.log', 'w+')
        process = start_process([name, '--ros-args', *ros_args], output=out)
        started.append((process, out))
        return process

    yield start
    for process, out in started:
        stop_process(process)
        out.close()
