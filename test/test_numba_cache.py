"""Where the compiled model is cached: a folder named for all the model's sources, so a changed callee is seen."""

import os
from pathlib import Path
import shutil
import subprocess
import sys

from slip_monitor.model import vectors

MODEL = Path(vectors.__file__).parent


def test_the_key_covers_every_model_source(tmp_path):
    copy = tmp_path / 'model'
    shutil.copytree(MODEL, copy, ignore=shutil.ignore_patterns('__pycache__'))
    key = vectors.source_key(copy)
    assert key == vectors.source_key() and len(key) == 16
    # A change in a file that only others call (friction.py's formulas are called from analysis.py).
    friction = copy / 'friction.py'
    friction.write_text(friction.read_text() + '\n')
    assert vectors.source_key(copy) != key


def test_the_cache_folder_is_named_for_the_sources_under_numba_cache_dir(tmp_path):
    code = 'from numba import config; import slip_monitor.model.vectors as v; print(config.CACHE_DIR, v.source_key())'
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    folder, key = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                                 check=True).stdout.split()
    assert folder == str(tmp_path / f'numba-{key}')


def test_a_new_online_grasp_has_its_estimator_compiled_before_the_first_sample():
    # In a process of its own: in this one, other tests may have run the spline already.
    code = ('from slip_monitor.model import load_params; from slip_monitor.model.params import default_params_path; '
            'from slip_monitor.model.online import OnlineGrasp; from slip_monitor.model.smoothing import _reinsch; '
            'OnlineGrasp(load_params(default_params_path())); print(len(_reinsch.signatures))')
    loaded = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, check=True).stdout
    assert int(loaded) >= 1
