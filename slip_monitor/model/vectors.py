"""3-vectors as tuples of components, for the per-sample pipeline.

Each component is a float (one sample, as the online monitor runs) or a
(T,) array (a whole log). The same arithmetic then serves both: numpy's
call overhead would dominate a single sample, and contiguous (T,) arrays
are faster than (T, 3) stacks for long logs on a memory-bound machine.
"""

import math

import numpy as np

# The zero vector as a sentinel: the operations below pass it through without
# array work, so a robot base at rest or an unused term costs nothing.
ZERO = (0.0, 0.0, 0.0)


def add(a, b):
    """Sum a + b."""
    if a is ZERO:
        return b
    if b is ZERO:
        return a
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    """Difference a - b."""
    if b is ZERO:
        return a
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(s, a):
    """Product s a with a scalar (or (T,) array) s."""
    if a is ZERO:
        return ZERO
    return (s * a[0], s * a[1], s * a[2])


def cross(a, b):
    """Cross product a x b."""
    if a is ZERO or b is ZERO:
        return ZERO
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    """Dot product a . b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def combine(coefficients, vectors):
    """Sum of c_k v_k, skipping float coefficients that are exactly 0 and not scaling by 1.

    Frame axis permutations and DH twists of 0 or 90 deg then cost no array work.
    """
    total = None
    for c, v in zip(coefficients, vectors):
        if isinstance(c, float) and c == 0.0 or v is ZERO:
            continue
        term = v if isinstance(c, float) and c == 1.0 else scale(c, v)
        total = term if total is None else add(total, term)
    return ZERO if total is None else total


def columns(x):
    """Columns of a (T, n) array as components: floats when T == 1, contiguous (T,) arrays otherwise."""
    x = np.asarray(x, dtype=float)
    if x.shape[0] == 1:
        return x[0].tolist()
    return list(np.ascontiguousarray(x.T))


def cos_sin(theta):
    """(cos, sin) of a float or an array."""
    if isinstance(theta, float):
        return math.cos(theta), math.sin(theta)
    return np.cos(theta), np.sin(theta)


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
