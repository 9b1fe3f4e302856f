"""A parameter file is replaced whole or not at all, and no temporary file is left, whatever stops the write.

Real signals: the writing process sends itself one in the middle of the
write (inside fsync), as a Ctrl-C or a ``kill`` from outside would arrive.
SIGHUP takes the same path as SIGTERM.
"""

import os
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

from slip_monitor.calibration.files import update_parameters

ROOT = Path(__file__).resolve().parents[1]
PARAMS = ROOT / 'config' / 'irb140_pg70_ball.yaml'

WRITER = textwrap.dedent('''
    import os, signal, sys
    from slip_monitor.calibration.files import update_parameters
    path, how = sys.argv[1], sys.argv[2]
    real_fsync = os.fsync
    def interrupted_fsync(fd):
        os.kill(os.getpid(), getattr(signal, how))
        real_fsync(fd)
    os.fsync = interrupted_fsync
    update_parameters(path, {'object.mass': 0.125}, 'calibrated from a test')
    print('went on after the write')
''')


def mass(path):
    return yaml.safe_load(path.read_text())['/**']['ros__parameters']['object']['mass']


@pytest.mark.parametrize('how', ['SIGTERM', 'SIGINT'])
def test_a_signal_mid_write_ends_the_program_after_it_and_leaves_no_temp_file(tmp_path, how):
    path = shutil.copy(PARAMS, tmp_path / 'params.yaml')
    result = subprocess.run([sys.executable, '-c', WRITER, str(path), how], cwd=ROOT, capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == -getattr(signal, how), result.stderr
    assert 'went on' not in result.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ['params.yaml']
    assert mass(path) == 0.125  # the write was finished, then the signal was delivered


def test_a_failing_write_leaves_the_file_as_it_was_and_no_temp_file(tmp_path, monkeypatch):
    path = shutil.copy(PARAMS, tmp_path / 'params.yaml')
    before = path.read_text()

    def full_disk(fd):
        raise OSError(28, 'No space left on device')

    monkeypatch.setattr(os, 'fsync', full_disk)
    with pytest.raises(OSError, match='No space left on device'):
        update_parameters(path, {'object.mass': 0.125}, 'calibrated from a test')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['params.yaml']
    assert path.read_text() == before
