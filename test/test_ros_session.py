"""The ROS session helper that the commands, benches and tests share: its waits end, its teardown runs on every path."""

import os
import subprocess
import sys

import pytest

from slip_monitor.commands import closed_loop
from slip_monitor.commands.ros_session import READY_CAP, RosSession, wait_until, WaitFailed

pytestmark = pytest.mark.ros
# A node that refuses its settings at once: exit 2 (run_node), before it would spin.
REFUSING = ['grip_controller_node', '--ros-args', '-p', 'grip_controller.nominal_gap:=-1.0']


def test_a_wait_ends_when_a_watched_process_exits_and_says_what_it_waited_for():
    with RosSession('session_test') as session:
        session.start(REFUSING)
        # The cap is far beyond any start-up: only the exit can end this wait.
        with pytest.raises(WaitFailed, match=r'grip_controller_node exited \(2\) while waiting for the controller') \
                as failed:
            session.wait_ready(lambda: False, 'the controller')
    assert 'nominal_gap' in str(failed.value)     # what the node said


def test_a_wait_past_its_deadline_names_what_it_waited_for():
    with RosSession('session_test') as session:
        with pytest.raises(WaitFailed, match='timed out after 0.2 s waiting for nothing'):
            session.spin_until(lambda: False, 0.2, 'nothing')


def test_the_session_stops_its_processes_and_rclpy_when_its_body_raises():
    import rclpy
    with pytest.raises(KeyError, match='the body'):
        with RosSession('session_test') as session:
            running = session.start(['grip_controller_node'], output=subprocess.DEVNULL)
            raise KeyError('the body')
    assert running.poll() is not None and not rclpy.ok()


def test_a_closed_loop_run_whose_recorder_fails_raises_the_recorders_error(monkeypatch):
    import rclpy

    def failing_recorder(*args):
        raise OSError('the recorder could not start')
    monkeypatch.setattr(closed_loop, '_Recorder', failing_recorder)
    with pytest.raises(OSError, match='the recorder could not start'):
        closed_loop._run_one(closed_loop.SCENARIOS['a'], closed_loop._thesis_play(0.04765, 2.5, 0.1), 0.5)
    assert not rclpy.ok()


def test_a_node_started_by_a_killed_parent_stops_too(tmp_path):
    # The parent (a command, a test's subprocess) SIGKILLed, as subprocess.run's timeout does: no teardown of its own.
    parent = subprocess.Popen([sys.executable, '-c', 'import time; from slip_monitor.commands.processes import '
                               'start_process; print(start_process(["grip_controller_node"]).pid, flush=True); '
                               'time.sleep(600)'], stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    parent.kill()
    parent.wait()
    wait_until(lambda: not _running(child), READY_CAP, 'the orphaned node to end')


def _running(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True
