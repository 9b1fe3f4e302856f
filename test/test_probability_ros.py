"""The monitor node's P(slip) outputs over real DDS, from a parameter file calibrated on the SYNTHETIC files."""

import shutil
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ros_harness import collect, log_text, spin_until, STARTUP_S
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from msg_bridge.diagnostics_reader import read_diagnostic_array
from msg_bridge.grasp_outputs import read_state
from slip_monitor.cli import main
from slip_monitor.experiments.synthetic import UpDownMotion, write_updown_log

ROOT = Path(__file__).resolve().parents[1]
TOPICS = {'state': (JointState, '/slip_monitor/state'),
          'chance': (Float64, '/slip_monitor/contact_1/slip_probability'),
          'diagnostics': (DiagnosticArray, '/diagnostics')}


def _calibrated(folder):
    path = folder / 'params.yaml'
    shutil.copy(ROOT / 'config' / 'irb140_pg70_ball.yaml', path)
    for step, name in (('mass', 'object_mass.csv'), ('friction', 'friction_pull.csv')):
        assert main(['calibrate', step, str(ROOT / 'data' / 'calibration' / name), '--params', str(path)]) == 0
    return path


@pytest.mark.ros
def test_the_monitor_reads_the_uncertainty_and_publishes_the_slip_probability(ros, processes, tmp_path):
    params = _calibrated(tmp_path)
    log_path = write_updown_log(tmp_path / 'chirp.csv', UpDownMotion(oscillation=6.0, f_start=2.5, f_end=3.8))
    received = {name: collect(ros, kind, topic) for name, (kind, topic) in TOPICS.items()}
    states, chances, reports = received['state'], received['chance'], received['diagnostics']
    replay_args = [f'replay.log:={log_path}', 'replay.rate:=0.0', 'replay.publish_clock:=true',
                   'replay.wait_for_subscribers:=1', 'replay.linger:=0.5']
    monitor = processes('slip_monitor_node', '--params-file', str(params), '-p', 'use_sim_time:=true',
                        '-p', 'monitor.qos_reliability:=reliable')
    spin_until(ros, lambda: ros.count_publishers('/slip_monitor/state') > 0, STARTUP_S, 'the monitor')
    replay = processes('slip_replay_node', *(arg for setting in replay_args for arg in ('-p', setting)))
    spin_until(ros, lambda: replay.poll() is not None, 120.0, 'the replay to finish')
    assert replay.returncode == 0, log_text(tmp_path)
    spin_until(ros, lambda: _status(reports) is not None and 'up to' in _status(reports)[1], 10.0,
               'a slip probability status')
    assert monitor.poll() is None
    values = [read_state(msg)[1] for msg in states]
    probabilities = [v['slip_probability_1'] for v in values]
    assert chances and all(0.0 <= msg.data <= 1.0 for msg in chances)
    # Strictly between the flags: the uncertainty was read, and P follows Q_1 (larger P at larger Q_1).
    assert any(0.0 < p < 1.0 for p in probabilities)
    ordered = sorted(zip((v['friction_use_1'] for v in values), probabilities))
    assert all(a[1] <= b[1] + 1e-12 for a, b in zip(ordered, ordered[1:]))
    level, message, status = _status(reports)
    assert 'friction (' in status['uncertainty'] and 'SYNTHETIC' in status['uncertainty']


def _status(reports, name='/slip_monitor: slip probability'):
    """The newest status called name in reports (level, message, values), or None."""
    found = (read_diagnostic_array(msg).get(name) for msg in reversed(reports))
    return next((status for status in found if status), None)
