"""3-vectors as tuples of three floats, compiled with numba, for the per-sample model.

The model's formulas are written once, for one sample, on these tuples;
numba compiles them (:func:`compiled`), and a log is a compiled loop over
its samples, so one sample and a whole log run the same code at compiled
speed. The machine code is kept between runs in :func:`cache_dir` (see
:func:`source_key` for why a folder of its own). Importing the model
changes nothing in numba's configuration: each of the model's functions is
pointed at that folder as it is decorated, and numba's cache folder for
everyone else's functions stays what it was.
"""

import functools
import hashlib
import os
from pathlib import Path
import sys

import numba
from numba import config, njit
import numpy


def source_key(folder=Path(__file__).parent):
    """A digest of the model's sources (the folder's .py files, this one by default) and versions: 16 hex digits.

    The versions are those of the Python, numpy and numba the code is
    compiled for. numba checks a cached function against its own file only, not against
    the files of the functions it calls; after an update that changed only
    a callee, the stale machine code is loaded and can fail at run time
    ("NRT_adapt_ndarray_to_python: descr is NULL"). Nor does it tell numpy
    versions apart (Ubuntu 24.04's 1.26 and PyPI's 2.x). So the cache lives
    in a folder named for all of them at once.
    """
    digest = hashlib.sha256(f'{sys.version} numpy {numpy.__version__} numba {numba.__version__}'.encode())
    for path in sorted(Path(folder).glob('*.py')):
        digest.update(path.name.encode() + b'\0' + path.read_bytes())
    return digest.hexdigest()[:16]


@functools.cache
def cache_dir():
    """The folder of the model's compiled machine code: ``numba-<source_key()>`` under NUMBA_CACHE_DIR if set.

    Else under the user's cache folder (``$XDG_CACHE_HOME`` or ``~/.cache``)
    in ``slip_monitor``. Fixed for the life of the process.
    """
    user_cache = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    return Path(config.CACHE_DIR or os.path.join(user_cache, 'slip_monitor'), f'numba-{source_key()}')


def compiled(func):
    """Decorator: func compiled by numba, its machine code cached in :func:`cache_dir`.

    numba reads its cache folder once, as it decorates a function: it is
    set to the model's for that moment only, so the process's other numba
    functions keep theirs. The first run compiles (about 25 s for the whole
    model), later ones load the machine code.
    """
    others = config.CACHE_DIR
    config.CACHE_DIR = str(cache_dir())
    try:
        return njit(cache=True, fastmath=False)(func)
    finally:
        config.CACHE_DIR = others


@compiled
def add(a, b):
    """Sum a + b."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@compiled
def sub(a, b):
    """Difference a - b."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@compiled
def scale(s, a):
    """Product s a with a scalar s."""
    return (s * a[0], s * a[1], s * a[2])


@compiled
def cross(a, b):
    """Cross product a x b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@compiled
def dot(a, b):
    """Dot product a . b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@compiled
def at(x, k):
    """The vector x[k], x[k + 1], x[k + 2] of a flat array."""
    return (x[k], x[k + 1], x[k + 2])

