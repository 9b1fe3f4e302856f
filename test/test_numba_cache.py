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


def test_the_cache_folder_is_named_for_the_sources_and_importing_the_model_leaves_numba_alone(tmp_path):
    # numba's own setting is the same before and after the whole model is imported, and a compiled function's
    # machine code lands in the model's folder.
    code = ('from numba import config; before = config.CACHE_DIR; import slip_monitor.model; '
            'import slip_monitor.model.vectors as v; after = config.CACHE_DIR; '
            'v.add((1.0, 2.0, 3.0), (1.0, 1.0, 1.0)); print(before, after, v.cache_dir(), v.source_key())')
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    before, after, folder, key = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                                                check=True).stdout.split()
    assert before == after == str(tmp_path)
    assert folder == str(tmp_path / f'numba-{key}')
    assert any(path.name.startswith('vectors.add') for path in Path(folder).rglob('*.nbi'))


def test_a_new_online_grasp_has_its_estimator_compiled_before_the_first_sample():
    # In a process of its own: in this one, other tests may have run the spline already.
    code = ('from slip_monitor.model import load_params; from slip_monitor.model.params import default_params_path; '
            'from slip_monitor.model.online import OnlineGrasp; from slip_monitor.model.smoothing import _reinsch; '
            'OnlineGrasp(load_params(default_params_path())); print(len(_reinsch.signatures))')
    loaded = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, check=True).stdout
    assert int(loaded) >= 1
