"""``slip-monitor demo`` end to end, as a first run after an install: its own monitor and replay processes over
real DDS, the package's data from where it is installed, its summary read back.

One demo run makes every check: it is the slowest way to start the model, so it runs once, in the colcon pass
(``install``: the package as installed, as a user's first run has it).
"""

import os
import re
import subprocess

import pytest

from slip_monitor.logs.joint_log import read_joint_log
from slip_monitor.share import executable, share_dir, share_path

UD7 = share_path('data', 'experiments', 'UD-7.csv')


def _tree(folder):
    return {path: (path.stat().st_size, path.stat().st_mtime_ns) for path in folder.rglob('*') if path.is_file()}


@pytest.mark.ros
@pytest.mark.install
def test_the_first_demo_after_an_install_compiles_finds_its_data_and_counts_every_sample(tmp_path):
    samples = read_joint_log(UD7).t.size
    share = share_dir()
    before = _tree(share / 'data'), _tree(share / 'config')
    # The user's cache folder empty, so the monitor compiles before its topics appear.
    env = {key: value for key, value in os.environ.items() if key != 'NUMBA_CACHE_DIR'}
    env['XDG_CACHE_HOME'] = str(tmp_path / 'cache')
    # The default log (UD-7 from share/slip_monitor/data) as logged; rate 0: each sample waits for its answer,
    # so a loaded machine decimates none and every one is answered.
    result = subprocess.run([executable('slip-monitor'), 'demo', '--rate', '0', '--resample-rate', '0'],
                            capture_output=True, text=True, timeout=600, cwd=tmp_path, env=env)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = result.stdout
    assert str(UD7) in summary.splitlines()[0]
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
    # It writes to the current folder only.
    assert (tmp_path / 'out' / 'UD-7_live_slip.png').stat().st_size > 0
    assert (_tree(share / 'data'), _tree(share / 'config')) == before
