"""Every node's command line: arguments rcl or the node refuses end it with one line and exit 2, no traceback.

Real processes: each node is started as its console script would run it.
"""

import signal
import subprocess
import sys
from pathlib import Path

import pytest

from slip_monitor.commands.processes import start_process, stop_process

ROOT = Path(__file__).resolve().parents[1]
# Longest one-line answer we accept [characters].
SHORT = 300


def run_node(module, *ros_args):
    result = subprocess.run([sys.executable, '-m', module, '--ros-args', *ros_args], cwd=ROOT, capture_output=True,
                            text=True, timeout=60)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1 and len(lines[0]) < SHORT, result.stderr
    assert 'Traceback' not in result.stderr
    return lines[0]


SCRIPTS = {'slip_monitor.nodes.monitor': 'slip_monitor_node', 'slip_monitor.nodes.replay': 'slip_replay_node',
           'slip_monitor.nodes.egm_bridge': 'irc5_egm_bridge'}


@pytest.mark.ros
@pytest.mark.parametrize('module', SCRIPTS)
def test_an_empty_parameter_override_gets_one_line_from_every_node(module):
    line = run_node(module, '-p', 'x:=')
    assert line == f"{SCRIPTS[module]}: invalid ROS arguments: Couldn't parse parameter override rule: '-p x:='"


@pytest.mark.ros
@pytest.mark.parametrize('ros_args, words', [
    (('-p',), "invalid ROS arguments: Couldn't parse trailing -p flag"),
    (('--params-file', '/nonexistent/params.yaml'), "'--params-file /nonexistent/params.yaml'. Error: Error opening"),
    (('-r', 'bad'), "invalid ROS arguments: Couldn't parse remap rule: '-r bad'"),
])
def test_other_unparsable_ros_arguments_get_one_line(ros_args, words):
    line = run_node('slip_monitor.nodes.egm_bridge', *ros_args)
    assert words in line
    assert '.c:' not in line  # rcl's C source locations are cut


@pytest.mark.ros
def test_replay_without_a_usable_log_says_so_in_one_line(tmp_path):
    assert "replay.log=''; expected a CSV joint log or a rosbag2 bag" in run_node('slip_monitor.nodes.replay')
    (tmp_path / 'bag').mkdir()
    line = run_node('slip_monitor.nodes.replay', '-p', f'replay.log:={tmp_path / "bag"}')
    assert 'a folder without metadata.yaml, so not a rosbag2 bag' in line
    (tmp_path / 'log.csv').write_bytes(bytes(range(128)) * 40)
    line = run_node('slip_monitor.nodes.replay', '-p', f'replay.log:={tmp_path / "log.csv"}')
    assert f'{tmp_path / "log.csv"}:0: binary data (NUL bytes); expected a CSV joint log' in line


@pytest.mark.ros
def test_a_started_node_that_fails_leaves_its_one_line_to_stop_process(tmp_path):
    process = start_process(['slip_replay_node', '--ros-args', '-p', f'replay.log:={tmp_path}/none.csv'])
    process.wait(60)
    output = stop_process(process)
    assert process.returncode == 2 and 'none.csv' in output and 'Traceback' not in output


@pytest.mark.ros
def test_stop_process_ends_a_running_node_without_killing_it():
    process = start_process(['slip_monitor_node', '--ros-args', '-r', '__ns:=/stop_process_test'])
    assert 'slip_monitor' in process.stdout.readline()   # up: it has logged its settings
    stop_process(process)
    assert process.returncode not in (None, -signal.SIGKILL)


@pytest.mark.ros
def test_ctrl_c_while_the_monitor_starts_ends_it_quietly():
    # Waiting for a /robot_description that never comes: the node is still in its constructor.
    process = start_process(['slip_monitor_node', '--ros-args', '-r', '__ns:=/ctrl_c_test', '-p',
                             'robot.source:=robot_description', '-p', 'robot.description_timeout:=60.0'])
    assert 'waiting up to' in process.stdout.readline()
    process.send_signal(signal.SIGINT)
    output = process.communicate(timeout=30)[0]
    assert process.returncode == 0 and 'Traceback' not in output, output


@pytest.mark.ros
def test_a_probability_target_without_an_uncertainty_section_gets_one_line():
    line = run_node('slip_monitor.nodes.guard', '-p', 'guard.max_probability:=0.001')
    assert 'guard.max_probability=0.001' in line and 'uncertainty section' in line
