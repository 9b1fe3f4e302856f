"""3-vectors as tuples of three floats, compiled with numba, for the per-sample model.

The model's formulas are written once, for one sample, on these tuples;
numba compiles them (cache=True keeps the machine code between runs), and a
log is a compiled loop over its samples, so one sample and a whole log run
the same code at compiled speed.
"""

from numba import njit

# Compiled code is cached next to the sources: the first run compiles (a few seconds), later ones load it.
compiled = njit(cache=True, fastmath=False)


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

