"""slip-monitor closed-loop, live: the cell, the monitor and the grip controller as processes over DDS.

Its four runs take a minute and a half, so the colcon pass runs it (``install``), with the command as installed.
"""

import json
import subprocess

import numpy as np
import pytest

from slip_monitor.commands.closed_loop import SLIP_BOUND
from slip_monitor.share import executable



@pytest.mark.ros
@pytest.mark.system
@pytest.mark.install
def test_the_grip_controller_keeps_the_ball_that_the_open_loop_drops(tmp_path):
    """Runs a, b, c and d."""
    out = tmp_path / 'runs.json'
    done = subprocess.run([executable('slip-monitor'), 'closed-loop', '--runs', 'abcd', '--json', str(out), '--plot',
                           str(tmp_path / 'runs.png')], capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout + done.stderr
    runs = json.loads(out.read_text())['runs']
    open_loop, closed_loop, forecast, retimed = runs['a'], runs['b'], runs['c'], runs['d']
    # (a): the nominal grip cannot hold the motion's peaks; the monitor saw it coming.
    said = done.stdout     # the runs' summaries, for a failure on a loaded machine
    assert open_loop['max_slip'] > SLIP_BOUND and open_loop['first_slide'] is not None, said
    assert open_loop['monitor_first_slip'] is not None, said
    # (b): the advice closed the gripper in time, and the ball stayed put.
    assert closed_loop['max_slip'] < SLIP_BOUND and closed_loop['first_slide'] is None, said
    assert min(closed_loop['gap_actual']) < open_loop['gap_actual'][0] - 1e-3, said
    # (c): the guard's forecast advice keeps it too.
    assert forecast['max_slip'] < SLIP_BOUND and forecast['first_slide'] is None, said
    # (d): the guard's slip-safe retiming of the same path holds it at the nominal grip, and takes longer.
    assert retimed['max_slip'] < SLIP_BOUND and retimed['first_slide'] is None, said
    np.testing.assert_allclose(retimed['gap_actual'], open_loop['gap_actual'][0], atol=1e-6)
    assert retimed['motion_time'] > open_loop['motion_time'], said
    # The record replays elsewhere: the executed motion at the cell's 250 Hz, six joints.
    for run in runs.values():
        np.testing.assert_allclose(np.diff(run['t']), 0.004, atol=1e-6)
        assert np.array(run['q']).shape == (len(run['t']), 6)
    assert (tmp_path / 'runs.png').stat().st_size > 0
