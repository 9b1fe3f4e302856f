"""``slip-monitor demo`` end to end: its own monitor and replay processes over real DDS, its summary read back."""

import os
import re
import subprocess

import pytest

from slip_monitor.experiments.synthetic import UpDownMotion, write_updown_log
from slip_monitor.logs.joint_log import read_joint_log
from slip_monitor.share import executable


@pytest.mark.ros
def test_demo_from_an_empty_cache_says_it_compiles_then_counts_every_sample_and_times_every_answer(tmp_path):
    log_path = write_updown_log(tmp_path / 'short.csv', UpDownMotion(oscillation=2.0, rest_after=0.5))
    samples = read_joint_log(log_path).t.size
    # A first run after an install: the user's cache folder empty, so the monitor compiles before its topics appear.
    env = {key: value for key, value in os.environ.items() if key != 'NUMBA_CACHE_DIR'}
    env['XDG_CACHE_HOME'] = str(tmp_path / 'cache')
    # Rate 0: each sample waits for its answer, so a loaded machine decimates none and every one is answered.
    result = subprocess.run([executable('slip-monitor'), 'demo', '--log', str(log_path), '--rate', '0',
                             '--resample-rate', '0', '--plot', str(tmp_path / 'live.png')],
                            capture_output=True, text=True, timeout=600, cwd=tmp_path, env=env)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = result.stdout
    assert 'compiling the model (first start after an install' in summary.splitlines()[1], summary
    assert list((tmp_path / 'cache' / 'slip_monitor').glob('numba-*/**/*.nbi'))
    outputs = int(re.search(r'monitor outputs +(\d+) of (\d+) samples', summary).group(1))
    received, skipped = map(int, re.search(r'monitor input +(\d+) received, (\d+) skipped', summary).groups())
    answers = int(re.search(r'answer latency +p50 [\d.]+ ms, p99 [\d.]+ ms, max [\d.]+ ms over (\d+) answers',
                            summary).group(1))
    # The warm-up is the only skip: the first sample, at log time 0, is stamped too.
    window = int(re.search(r'estimator delay [\d.]+ s, window (\d+) samples', summary).group(1))
    assert received == samples and skipped == window - 1 and outputs == samples - window + 1
    assert answers == outputs
    assert (tmp_path / 'live.png').stat().st_size > 0
