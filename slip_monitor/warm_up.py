"""The compiled model's cache, filled once after an install, so that no node compiles at its first start.

numba compiles the model the first time each function runs (about 30 s
for all of it on a 2-core machine) and keeps the machine code in a cache
folder named for the model's sources and the Python, numpy and numba
versions (:func:`slip_monitor.model.vectors.source_key`). :func:`warm_up`
runs what the package's nodes and commands run at their start, so the
code is compiled then; a marker in the cache folder records that it was,
for this installation (numba keys its entries by the sources' location
too). :func:`cold_cache_note` is what a node or a command says at once
when no warm-up was recorded: it is about to compile.
"""

import hashlib
from pathlib import Path
import time

# [s] What a first start compiles for, on an idle 2-core machine; said when the cache is cold.
COMPILE_S = 30
MARKER_PREFIX = 'warmed-'
# The guard's first plan, as the warm-up checks it: the package's SYNTHETIC plan.
PLAN = ('data', 'plans', 'pick_and_place_SYNTHETIC.yaml')


def cache_folder():
    """The folder numba keeps the compiled model in (for these sources and versions)."""
    from numba import config
    from slip_monitor.model import vectors
    # vectors.cache_dir() where the model names its folder without setting numba's; before, importing it set it.
    return Path(vectors.cache_dir()) if hasattr(vectors, 'cache_dir') else Path(config.CACHE_DIR)


def _marker():
    # numba finds an entry by the path of its source file: a second installation of the same sources (the colcon
    # install tree beside the source tree) compiles again into the same folder.
    from slip_monitor.model import vectors
    model_folder = str(Path(vectors.__file__).resolve().parent)
    return cache_folder() / (MARKER_PREFIX + hashlib.sha256(model_folder.encode()).hexdigest()[:16])


def is_warm():
    """True when :func:`warm_up` ran to its end for this installation of these sources and versions."""
    return _marker().exists()


def cold_cache_note():
    """What to say before a start that will compile the model: '' when the cache is warm."""
    if is_warm():
        return ''
    return f'compiling the model (first start after an install, about {COMPILE_S} s)'


def say_if_cold(prog, more=''):
    """Print "<prog>: compiling the model (...)<more>" when the cache is cold, before a command compiles."""
    note = cold_cache_note()
    if note:
        print(f'{prog}: {note}{more}', flush=True)


def warm_up(params=None):
    """Compile what the nodes and commands run at their start into the cache, then record that it is there.

    The model in each mode and the grip advice (analysis.warm_up), the
    online estimator's spline (what OnlineGrasp loads at start-up), the
    replay's resampling of a log and the guard's check of a plan, on the
    package's SYNTHETIC log and plan. params: the model's (default: the
    package's parameter file). Returns the seconds it took.
    """
    from slip_monitor.experiments.synthetic import DEFAULT_LOG
    from slip_monitor.logs.plan_file import read_plan
    from slip_monitor.logs.replay_schedule import load_replay_source
    from slip_monitor.logs.resample import resample_source
    from slip_monitor.model import load_params
    from slip_monitor.model.analysis import warm_up as load_model
    from slip_monitor.model.online import OnlineGrasp
    from slip_monitor.model.params import default_params_path
    from slip_monitor.planning.assess import assess_plan, joint_map
    from slip_monitor.planning.forecast import PlanForecaster
    from slip_monitor.settings import DemoSettings, GuardSettings, node_defaults, ReplaySettings
    from slip_monitor.share import share_path
    started = time.monotonic()
    params = load_params(default_params_path()) if params is None else params
    load_model(params)
    OnlineGrasp(params)
    replay = ReplaySettings(**node_defaults('replay'))
    resample_source(load_replay_source(DEFAULT_LOG, replay.joint_names, replay.gripper_joint),
                    DemoSettings(**node_defaults('demo')).resample_rate, params)
    guard = GuardSettings(**node_defaults('guard'))
    plan = read_plan(share_path(*PLAN), guard.joint_names, guard.gripper_joint)
    assessment = assess_plan(plan, params, guard)
    PlanForecaster(plan, params, joint_map(guard), guard.finger_gap, guard.target, guard.min_gap,
                   guard.forecast_horizon, guard.gripper_speed, guard.tracking_tolerance, check=assessment.check)
    marker = _marker()
    marker.parent.mkdir(parents=True, exist_ok=True)
    seconds = time.monotonic() - started
    marker.write_text(f'{seconds:.1f}\n')
    return seconds
