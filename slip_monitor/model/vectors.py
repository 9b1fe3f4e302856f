"""3-vectors as tuples of components, for the per-sample pipeline.

Each component is a float (one sample, as the online monitor runs) or a
(T,) array (a whole log). The same arithmetic then serves both: numpy's
call overhead would dominate a single sample, and contiguous (T,) arrays
are faster than (T, 3) stacks for long logs on a memory-bound machine.
"""

import numpy as np


def add(a, b):
    """Sum a + b."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    """Difference a - b."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(s, a):
    """Product s a with a scalar (or (T,) array) s."""
    return (s * a[0], s * a[1], s * a[2])


def cross(a, b):
    """Cross product a x b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    """Dot product a . b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def columns(x):
    """Columns of a (T, n) array as components: floats when T == 1, contiguous (T,) arrays otherwise."""
    x = np.asarray(x, dtype=float)
    if x.shape[0] == 1:
        return x[0].tolist()
    return list(np.ascontiguousarray(x.T))


def to_array(vectors, samples):
    """Stack a list of vectors into a (T, len(vectors), 3) array, broadcasting constant components."""
    return scalars_to_array([c for vector in vectors for c in vector], samples).reshape(samples, len(vectors), 3)


def vector_to_array(vector, samples):
    """One vector as a (T, 3) array."""
    return to_array([vector], samples)[:, 0]


def rotation_to_array(axes, samples):
    """Rotation matrices (T, 3, 3) whose columns are the axis vectors (x, y, z)."""
    return np.swapaxes(to_array(axes, samples), 1, 2)


def scalars_to_array(values, samples):
    """Stack floats or (T,) arrays into a (T, len(values)) array, broadcasting constants."""
    out = np.empty((samples, len(values)))
    for k, value in enumerate(values):
        out[:, k] = value
    return out


def from_array(x):
    """Vectors of a (T, 3) array as components (floats when T == 1)."""
    return tuple(columns(x))
