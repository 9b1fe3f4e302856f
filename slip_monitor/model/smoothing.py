"""Joint velocities and accelerations from logged joint positions (thesis 3.8.1, Ch. 6).

The IRC5 logs only joint positions, at irregular intervals (0.01-0.16 s,
Ch. 6). The thesis fits each joint with MATLAB's ``spaps``: the smoothest
cubic spline f (least integral of f''^2) whose error

    E(f) = sum_j w_j |y_j - f(t_j)|^2,   w = composite trapezoidal rule weights,

stays within a tolerance, and differentiates the spline. Two estimators:

* offline, :func:`fit_joint_splines` (:func:`spaps` underneath): one spline per
  joint over a whole log, its smoothing weight found by root finding so that
  E(f) meets the bound of :func:`spaps_bound`;
* online, :class:`JointStateWindow`: the same smoothing spline with a fixed
  smoothing weight over the last ``window`` samples, evaluated ``delay``
  seconds behind the newest sample.

How "percent of joint range" becomes the error bound (the thesis does not say):
the tolerance is read as a time-weighted RMS deviation of
``tol_abs = tolerance_pct / 100 * (max q - min q)`` per joint, so the bound on
E is ``tol_abs**2 * (t_end - t_start)`` (the trapezoidal weights sum to the
log's duration). This keeps the tolerance an angle, independent of the log's
length and sampling. MATLAB users passing ``tol_abs`` itself as ``spaps``'s
TOL get a different (duration dependent) fit; :func:`spaps` takes any absolute
bound, so that reading can still be reproduced.

Both estimators solve the penalised least-squares problem

    min_f  sum_j w_j (y_j - f(t_j))^2 + lam * integral f''(t)^2 dt

whose solution is the natural cubic spline with knots at the samples, by the
Reinsch algorithm (Green & Silverman, *Nonparametric Regression and
Generalized Linear Models*, 1994, ch. 2): a symmetric five-band system solved
by banded Cholesky, compiled with numba. It is
the problem :func:`scipy.interpolate.make_smoothing_spline` solves, at a cost
linear in the number of samples and small enough to repeat for every incoming
sample (make_smoothing_spline takes about 1.8 ms for 32 samples here, and
hundreds of ms for a 15000-sample log, once per root-finding step).

Units: t in s, q in the joint's unit (rad, or m for the finger gap); q_d per s,
q_dd per s^2. Arrays put time first: q is (T, J), J = 7 for the thesis's arm
and gripper.
"""

import math
from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from slip_monitor.model.vectors import compiled

# Fewer samples leave no interior knot, hence no curvature to penalise.
MIN_SAMPLES = 3

# Root finding on u = log(lam): brentq's absolute tolerance on u. E(lam) grows
# at most like lam**2, so this keeps E within 1e-5 (relative) of the bound.
_LOG_LAM_XTOL = 1e-6
# Bracket search for the root: steps in log(lam) and how far to search, as
# decades around the starting guess, before accepting a numerical limit.
_BRACKET_STEP = math.log(1e3)
_BRACKET_DECADES = 30
# ROS stamps resolve 1 ns: online samples closer than this are one sample
# stamped twice, and would make the smoothing system singular.
MIN_STEP = 1e-9


def _as_times(name, t):
    t = np.asarray(t, dtype=float)
    if t.ndim != 1:
        raise ValueError(f'{name} must be 1-D (T,); got {name}.shape={t.shape}')
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise ValueError(f'{name}[{bad[0]}]={t[bad[0]]!r}; expected finite times [s]')
    return t


def _as_samples(name, y, n_samples):
    y = np.asarray(y, dtype=float)
    if y.ndim != 2 or y.shape[0] != n_samples:
        raise ValueError(f'{name} must be (T, J) with T={n_samples} samples; got {name}.shape={y.shape}')
    bad = np.argwhere(~np.isfinite(y))
    if bad.size:
        i, j = bad[0]
        raise ValueError(f'{name}[{i}, {j}]={y[i, j]!r}; expected finite values')
    return y


def _check_increasing(name, t):
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        i = bad[0] + 1
        raise ValueError(f'{name} must be strictly increasing; {name}[{i}]={t[i]!r} <= {name}[{i - 1}]={t[i - 1]!r}')
    if t.size < MIN_SAMPLES:
        raise ValueError(f'{name} has {t.size} samples; need >= {MIN_SAMPLES}')


def drop_repeated_stamps(t, q):
    """Drop samples whose time stamp repeats the previous one (keep the first).

    Loggers repeat a stamp when they write a stale sample twice; a spline needs
    strictly increasing times. Time going backwards is a malformed log, not a
    repeat, and raises.

    :param t: (T,) sample times [s], non-decreasing.
    :param q: (T, J) joint positions.
    :return: (t, q, n_dropped): (T',) and (T', J) copies without the repeats,
        and T - T'.

    >>> drop_repeated_stamps([0.0, 0.1, 0.1, 0.2], [[1.0], [2.0], [9.0], [3.0]])[2]
    1
    """
    t = _as_times('t', t)
    q = _as_samples('q', q, t.size)
    steps = np.diff(t)
    back = np.flatnonzero(steps < 0)
    if back.size:
        i = back[0] + 1
        raise ValueError(f't must be non-decreasing; t[{i}]={t[i]!r} < t[{i - 1}]={t[i - 1]!r}')
    keep = np.r_[True, steps > 0]
    return t[keep], q[keep], int(t.size - np.count_nonzero(keep))


def trapezoid_weights(t):
    """Composite trapezoidal rule weights, MATLAB ``spaps``'s default error weights.

    With them E(f) = sum_j w_j r_j^2 approximates the integral of r(t)^2 over
    [t_0, t_{T-1}]; the weights sum to the duration.

    :param t: (T,) strictly increasing times [s], T >= 2.
    :return: w (T,) [s].

    >>> trapezoid_weights([0.0, 1.0, 3.0]).tolist()
    [0.5, 1.5, 1.0]
    """
    t = np.asarray(t, dtype=float)
    w = np.empty_like(t)
    w[0] = t[1] - t[0]
    w[1:-1] = t[2:] - t[:-2]
    w[-1] = t[-1] - t[-2]
    return w / 2


def spaps_bound(t, q, tolerance_pct):
    """Error bound E_max per joint for a tolerance in percent of the joint's range (3.8.1, Ch. 6).

    Interpretation (the thesis does not say): a time-weighted RMS deviation of
    tol_abs = tolerance_pct / 100 * (max q_j - min q_j), so
    E_max = tol_abs^2 * (t_end - t_start). A joint that does not move gets 0.

    :param t: (T,) sample times [s].
    :param q: (T, J) joint positions.
    :param tolerance_pct: tolerance in % of each joint's range, >= 0
        (0.002 for the thesis's linear motions, 5e-4 for the throws).
    :return: (J,) bounds on E, in (unit of q)^2 s.

    >>> spaps_bound([0.0, 10.0], [[0.0], [2.0]], 1.0).tolist()
    [0.004]
    """
    t = _as_times('t', t)
    q = _as_samples('q', q, t.size)
    if not (np.isfinite(tolerance_pct) and tolerance_pct >= 0):
        raise ValueError(f'tolerance_pct={tolerance_pct!r}; expected a finite tolerance_pct >= 0')
    tol_abs = tolerance_pct / 100 * np.ptp(q, axis=0)
    return tol_abs**2 * (t[-1] - t[0])


def smoothing_spline_knots(t, y, smoothing_lam, weights):
    """Cubic smoothing spline at its knots, by the Reinsch algorithm.

    Minimises sum_j w_j (y_j - f(t_j))^2 + smoothing_lam * integral f''^2 dt over f
    (w = weights); the
    minimiser is the natural cubic spline with knots t, given by its values g
    and second derivatives gamma there (gamma = 0 at both ends). It solves
    (R + lam Q^T W^-1 Q) gamma = Q^T y and g = y - lam W^-1 Q gamma
    (lam = smoothing_lam, W = diag(weights)), with Q the (T, T-2)
    second-divided-difference matrix and R the (T-2, T-2) integral of
    products of hat functions (Green & Silverman 1994, ch. 2).
    smoothing_lam = 0 gives the natural cubic interpolant.

    Inputs are trusted (no checks): this runs once per online sample.

    :param t: (T,) strictly increasing knots [s], T >= 3.
    :param y: (T, J) data, one column per joint.
    :param smoothing_lam: smoothing weight >= 0 [s^4 when weights are in s].
    :param weights: (T,) positive error weights w_j.
    :return: (g, gamma), both (T, J): values and second derivatives at t.
    """
    g, gamma, pivot = _reinsch(np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(y, dtype=float),
                               float(smoothing_lam), np.ascontiguousarray(weights, dtype=float))
    if pivot >= 0:
        raise np.linalg.LinAlgError(f'smoothing system not positive definite (pivot {pivot}); '
                                    f'are t strictly increasing and weights > 0?')
    return g, gamma


@compiled
def _reinsch(t, y, smoothing_lam, weights):
    """(g, gamma, -1) of :func:`smoothing_spline_knots`, or (., ., k) when pivot k of the Cholesky is not > 0.

    The five-band matrix R + lam Q^T W^-1 Q is factored as L L^T with L
    lower triangular of bandwidth 2 (diagonal l0, sub-diagonals l1, l2), one
    pass down and one back up for every column of y: compiled, because the
    monitor solves it for every sample and numpy's per-call cost dominates
    at window sizes.
    """
    n, joints = t.size - 2, y.shape[1]
    h = t[1:] - t[:-1]
    a = 1.0 / h
    lam_d = smoothing_lam / weights
    l0, l1, l2 = np.zeros(n), np.zeros(n), np.zeros(n)
    g, gamma = y.copy(), np.zeros_like(y)
    for i in range(n):
        a_sum = a[i] + a[i + 1]
        diagonal = (h[i] + h[i + 1]) / 3 + lam_d[i] * a[i]**2 + lam_d[i + 1] * a_sum**2 + lam_d[i + 2] * a[i + 1]**2
        pivot = diagonal - (l1[i - 1]**2 if i >= 1 else 0.0) - (l2[i - 2]**2 if i >= 2 else 0.0)
        if not pivot > 0.0:
            return g, gamma, i
        l0[i] = math.sqrt(pivot)
        if i + 1 < n:
            # A[i+1, i] and A[i+2, i] of the band.
            below = h[i + 1] / 6 - a[i + 1] * (lam_d[i + 1] * a_sum + lam_d[i + 2] * (a[i + 1] + a[i + 2]))
            l1[i] = (below - (l2[i - 1] * l1[i - 1] if i >= 1 else 0.0)) / l0[i]
        if i + 2 < n:
            l2[i] = lam_d[i + 2] * a[i + 1] * a[i + 2] / l0[i]
    z = np.zeros(n)
    for j in range(joints):
        for i in range(n):
            # Right-hand side Q^T y: the difference of consecutive slopes.
            rhs = (y[i + 2, j] - y[i + 1, j]) * a[i + 1] - (y[i + 1, j] - y[i, j]) * a[i]
            if i >= 1:
                rhs -= l1[i - 1] * z[i - 1]
            if i >= 2:
                rhs -= l2[i - 2] * z[i - 2]
            z[i] = rhs / l0[i]
        for i in range(n - 1, -1, -1):
            value = z[i]
            if i + 1 < n:
                value -= l1[i] * gamma[i + 2, j]
            if i + 2 < n:
                value -= l2[i] * gamma[i + 3, j]
            gamma[i + 1, j] = value / l0[i]
        # g = y - lam W^-1 Q gamma, Q gamma the differences of the curvature's slopes (zero beyond the ends).
        for k in range(t.size):
            before = (gamma[k, j] - gamma[k - 1, j]) * a[k - 1] if k >= 1 else 0.0
            after = (gamma[k + 1, j] - gamma[k, j]) * a[k] if k + 1 < t.size else 0.0
            g[k, j] = y[k, j] - lam_d[k] * (after - before)
    return g, gamma, -1


def natural_spline_at(t, g, gamma, t_eval):
    """Value, first and second derivative at one time of the cubic spline given at its knots.

    :param t: (T,) strictly increasing knots [s].
    :param g: (T, J) spline values at t.
    :param gamma: (T, J) second derivatives at t.
    :param t_eval: time [s]; outside [t_0, t_{T-1}] the end pieces extend.
    :return: (q, q_d, q_dd), each (J,): the spline and its derivatives
        [unit, unit/s, unit/s^2].

    >>> t = np.array([0.0, 1.0, 2.0]); g = np.array([[0.0], [1.0], [4.0]])
    >>> [x.tolist() for x in natural_spline_at(t, g, np.array([[0.0], [3.0], [0.0]]), 1.0)]
    [[1.0], [2.0], [3.0]]
    """
    i = min(max(int(np.searchsorted(t, t_eval, side='right')) - 1, 0), t.size - 2)
    h = float(t[i + 1] - t[i])
    b = (t_eval - float(t[i])) / h
    a = 1 - b
    # Rows: value, slope, curvature, as weights on (g_i, g_i+1, gamma_i, gamma_i+1).
    weights = np.array([[a, b, (a**3 - a) * h * h / 6, (b**3 - b) * h * h / 6],
                        [-1 / h, 1 / h, -(3 * a * a - 1) * h / 6, (3 * b * b - 1) * h / 6],
                        [0.0, 0.0, a, b]])
    q, q_d, q_dd = weights @ np.concatenate((g[i:i + 2], gamma[i:i + 2]))
    return q, q_d, q_dd


def _weighted_error(t, y, w, smoothing_lam):
    g, _ = smoothing_spline_knots(t, y, smoothing_lam, w)
    return float(np.sum(w[:, None] * (y - g)**2))


def _line_error(t, y, w):
    """E of the weighted least-squares straight line, the limit lam -> infinity."""
    basis = np.column_stack([np.ones_like(t), t - t.mean()]) * np.sqrt(w)[:, None]
    target = y * np.sqrt(w)[:, None]
    coef, *_ = np.linalg.lstsq(basis, target, rcond=None)
    return float(np.sum((target - basis @ coef)**2))


def _spaps_lam(t, y, w, tol):
    """Smoothing weight of the smoothest spline with E <= tol, for one column y (T, 1)."""
    if tol == 0:
        return 0.0
    if _line_error(t, y, w) <= tol:
        return math.inf
    log_tol = math.log(tol)
    tiny = np.finfo(float).tiny

    def excess(u):
        return math.log(max(_weighted_error(t, y, w, math.exp(u)), tiny)) - log_tol

    # The penalty balances the error at lam ~ h^4 (lam's unit is s^4).
    u0 = 4 * math.log(np.median(np.diff(t)))
    lo = hi = u0
    for _ in range(_BRACKET_DECADES):
        if excess(lo) < 0:
            break
        lo -= _BRACKET_STEP
    else:
        return 0.0  # bound below round-off: interpolate
    for _ in range(_BRACKET_DECADES):
        if excess(hi) > 0:
            break
        hi += _BRACKET_STEP
    else:
        return math.exp(hi)  # E cannot be told from the line's: as smooth as representable
    root = brentq(excess, lo, hi, xtol=_LOG_LAM_XTOL)
    # E rises with lam: step below brentq's error so that E <= tol holds.
    return math.exp(max(root - 2 * _LOG_LAM_XTOL, lo))


@dataclass(frozen=True)
class JointSplines:
    """Smoothing splines of all joints over one log; call it for q, q_d, q_dd.

    Attributes:
        spline: :class:`scipy.interpolate.CubicSpline` over (T', J) values;
            ``spline.x`` holds the sample times used.
        smoothing_lam: (J,) smoothing weight per joint [s^4]; 0 = interpolation,
            inf = least-squares straight line.
        error: (J,) achieved E = sum w (q - f)^2 [(unit)^2 s].
        bound: (J,) the bound E was held to.
        n_dropped: samples dropped for a repeated time stamp.

    """

    spline: CubicSpline
    smoothing_lam: np.ndarray
    error: np.ndarray
    bound: np.ndarray
    n_dropped: int = 0

    @property
    def t_start(self):
        return float(self.spline.x[0])

    @property
    def t_end(self):
        return float(self.spline.x[-1])

    def __call__(self, t):
        """Joint positions, velocities and accelerations at times t.

        :param t: (N,) times [s] within [t_start, t_end].
        :return: (q, q_d, q_dd), each (N, J) [unit, unit/s, unit/s^2].
        """
        t = _as_times('t', t)
        outside = np.flatnonzero((t < self.t_start) | (t > self.t_end))
        if outside.size:
            i = outside[0]
            raise ValueError(f't[{i}]={t[i]!r}; expected {self.t_start!r} <= t <= {self.t_end!r}')
        return self.spline(t), self.spline(t, 1), self.spline(t, 2)


def spaps(t, y, tol, weights=None):
    """Smoothest cubic spline per column with E(f) <= tol, MATLAB ``spaps`` semantics (3.8.1).

    For each column, minimises the integral of f''^2 subject to
    E(f) = sum_j w_j |y_j - f(t_j)|^2 <= tol. The smoothing weight smoothing_lam of the
    penalised problem (see :func:`smoothing_spline_knots`) is found by
    :func:`scipy.optimize.brentq` on log(lam), E rising with lam. tol = 0
    interpolates (natural cubic spline); a tol at or above the error of the
    weighted least-squares line gives that line.

    :param t: (T,) strictly increasing times [s], T >= 3.
    :param y: (T, J) data.
    :param tol: bound on E, scalar or (J,), >= 0 [(unit of y)^2 s with the
        default weights]; :func:`spaps_bound` turns a percentage into it.
    :param weights: (T,) positive error weights w_j; default :func:`trapezoid_weights`.
    :return: :class:`JointSplines`.

    >>> fit = spaps([0.0, 1.0, 2.0, 3.0], [[0.0], [1.0], [0.0], [1.0]], 1e3)
    >>> fit.smoothing_lam.tolist(), round(float(fit([1.5])[1][0, 0]), 6)
    ([inf], 0.090909)
    """
    t = _as_times('t', t)
    _check_increasing('t', t)
    y = _as_samples('y', y, t.size)
    tol = np.broadcast_to(np.asarray(tol, dtype=float), (y.shape[1],)) if np.ndim(tol) == 0 \
        else np.asarray(tol, dtype=float)
    if tol.shape != (y.shape[1],):
        raise ValueError(f'tol must be scalar or (J,) with J={y.shape[1]}; got tol.shape={tol.shape}')
    if not np.all(np.isfinite(tol) & (tol >= 0)):
        raise ValueError(f'tol={tol.tolist()}; expected finite tol >= 0')
    if weights is None:
        w = trapezoid_weights(t)
    else:
        w = np.asarray(weights, dtype=float)
        if w.shape != t.shape:
            raise ValueError(f'weights must match t; got weights.shape={w.shape}, t.shape={t.shape}')
        if not np.all(np.isfinite(w) & (w > 0)):
            raise ValueError(f'weights has an entry {w[~(np.isfinite(w) & (w > 0))][0]!r}; '
                             'expected finite weights > 0')
    lam = np.array([_spaps_lam(t, y[:, [j]], w, float(tol[j])) for j in range(y.shape[1])])
    g = np.empty_like(y)
    error = np.empty(y.shape[1])
    for j, lam_j in enumerate(lam):
        if math.isinf(lam_j):
            basis = np.column_stack([np.ones_like(t), t - t.mean()])
            coef, *_ = np.linalg.lstsq(basis * np.sqrt(w)[:, None], y[:, j] * np.sqrt(w), rcond=None)
            g[:, j] = basis @ coef
        else:
            g[:, [j]], _ = smoothing_spline_knots(t, y[:, [j]], lam_j, w)
        error[j] = np.sum(w * (y[:, j] - g[:, j])**2)
    # The smoothing spline is the natural cubic interpolant of its own values.
    spline = CubicSpline(t, g, axis=0, bc_type='natural')
    return JointSplines(spline=spline, smoothing_lam=lam, error=error, bound=tol.copy())


def fit_joint_splines(t, q, tolerance_pct):
    """Offline q, q_d, q_dd of a whole log: ``spaps`` per joint at a % of its range (3.8.1, Ch. 6).

    Drops repeated time stamps, bounds each joint's error by
    :func:`spaps_bound` and fits :func:`spaps` with trapezoidal weights. A joint
    that does not move gets a constant spline.

    :param t: (T,) sample times [s], non-decreasing, at least 3 distinct.
    :param q: (T, J) joint positions [rad; m for the finger gap].
    :param tolerance_pct: tolerance in % of each joint's range (0.002 or 5e-4
        in the thesis), >= 0.
    :return: :class:`JointSplines`; ``fit(t_new)`` gives (q, q_d, q_dd), each (N, J).

    >>> t = np.linspace(0.0, 1.0, 11); fit = fit_joint_splines(t, np.c_[t**2, 0 * t], 0.0)
    >>> [round(float(x), 6) for x in fit([0.5])[1][0]]
    [1.0, 0.0]
    """
    t, q, n_dropped = drop_repeated_stamps(t, q)
    fit = spaps(t, q, spaps_bound(t, q, tolerance_pct))
    return JointSplines(spline=fit.spline, smoothing_lam=fit.smoothing_lam, error=fit.error, bound=fit.bound,
                        n_dropped=n_dropped)


def cutoff_to_lam(cutoff):
    """Smoothing weight smoothing_lam whose spline halves a sinusoid of frequency ``cutoff``.

    With trapezoidal weights the penalised problem is, for densely sampled
    data, min integral (y - f)^2 + lam (f'')^2 dt, whose gain at angular
    frequency omega is 1 / (1 + lam omega^4): one half at omega = lam^(-1/4).

    :param cutoff: frequency [Hz], > 0.
    :return: lam = (2 pi cutoff)^-4 [s^4].

    >>> round(cutoff_to_lam(1 / (2 * math.pi)), 12)
    1.0
    """
    return (2 * math.pi * cutoff) ** -4


class JointEstimate(NamedTuple):
    """Online estimate: joint state at time t.

    t [s]; q, q_d, q_dd: (J,) [unit, unit/s, unit/s^2].
    """

    t: float
    q: np.ndarray
    q_d: np.ndarray
    q_dd: np.ndarray


class SampleOutcome(Enum):
    """What :meth:`JointStateWindow.add` did with a sample; the value names it in logs."""

    ADDED = 'added'
    DUPLICATE = 'duplicate'      # an exact repeat of the newest sample, dropped
    RESTAMPED = 'restamped'      # the newest sample's stamp with other values, which replace it
    RESET = 'reset'              # backwards or gapped time: the window restarted with this sample
    REJECTED = 'rejected'        # non-numeric, non-finite or wrongly shaped, dropped

    @property
    def taken(self):
        """The window holds the sample now (added, restamped or starting a new window)."""
        return self not in (SampleOutcome.DUPLICATE, SampleOutcome.REJECTED)


class JointStateWindow:
    """Online q, q_d, q_dd from a sliding smoothing spline (3.8.1; doc/estimation.md).

    The window is the newest samples covering ``span`` seconds, and never
    fewer than ``window`` samples: at a low rate the sample count rules, at
    a high one the time, so any input rate gets estimates over the same
    stretch of motion. It holds at most ``capacity`` samples (a ring
    buffer); beyond that the span it covers shrinks.

    :meth:`add` stores a sample (cheap: a copy); :meth:`estimate` refits the
    cubic smoothing spline over the window (:func:`smoothing_spline_knots`,
    trapezoidal weights, fixed smoothing_lam = :func:`cutoff_to_lam` of
    ``cutoff``) and evaluates it ``delay`` seconds behind the newest sample.
    A caller that falls behind adds every pending sample and estimates once.
    :meth:`push` does both. A fixed smoothing_lam, rather than the offline
    tolerance search, keeps the cost bounded and the smoothing the same in
    every window; trapezoidal weights in seconds make it rate-independent.

    The natural spline has zero curvature at its ends, so q_dd at delay = 0
    is 0 by construction. The end's pull decays over about 0.7 / cutoff
    seconds (to 5 %) when the cutoff is below the sampling rate, else over
    about three sample intervals: delay should exceed both. q_d is usable at
    delay = 0 (a few % off, bench/bench_smoothing.py).

    Repeated stamps (closer than :data:`MIN_STEP`) are one sample sent
    twice, not a new start: an exact repeat is dropped (``duplicates``), a
    repeat with other values replaces the newest sample, the later message
    being the correction (``restamped``). Time going backwards or jumping by
    more than ``max_gap`` empties the window (``resets``,
    ``last_reset_reason``); the sample that caused it starts the new window.
    Samples with a non-finite value or the wrong shape are skipped
    (``rejected``, ``last_reject_reason``). None of it raises.

    :param window: fewest samples per fit, >= 5.
    :param delay: evaluation time behind the newest sample [s], >= 0.
    :param max_gap: longest accepted interval between samples [s], > 0.
    :param cutoff: smoothing cutoff frequency [Hz], > 0 (see :func:`cutoff_to_lam`).
    :param n_joints: J, joints per sample, >= 1.
    :param span: time the window covers [s], >= 0 (0: ``window`` samples only).
    :param capacity: most samples held, >= window.
    """

    def __init__(self, window=32, delay=0.02, max_gap=0.25, cutoff=50.0, n_joints=7, span=0.0, capacity=None):
        capacity = window if capacity is None else capacity
        for name, value, least in (('window', window, 5), ('n_joints', n_joints, 1), ('capacity', capacity, window)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not value >= least:
                raise ValueError(f'{name}={value!r}; expected an integer {name} >= {least!r}')
        for name, value, ok, bound in (('delay', delay, lambda v: v >= 0, '>= 0'),
                                       ('max_gap', max_gap, lambda v: v > 0, '> 0'),
                                       ('cutoff', cutoff, lambda v: v > 0, '> 0'),
                                       ('span', span, lambda v: v >= 0, '>= 0')):
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(value) or not ok(value):
                raise ValueError(f'{name}={value!r}; expected a finite {name} {bound}')
        self.window = int(window)
        self.delay = float(delay)
        self.max_gap = float(max_gap)
        self.cutoff = float(cutoff)
        self.n_joints = int(n_joints)
        self.span = float(span)
        self.capacity = int(capacity)
        self.smoothing_lam = cutoff_to_lam(self.cutoff)
        # Each sample is written twice, capacity apart, so the newest n
        # samples are always one contiguous slice: no copy, no reordering.
        self._t = np.zeros(2 * self.capacity)
        self._q = np.zeros((2 * self.capacity, self.n_joints))
        self._count = 0
        self._t_last = None
        self.resets = 0
        self.last_reset_reason = ''
        self.rejected = 0
        self.last_reject_reason = ''
        self.duplicates = 0
        self.restamped = 0

    @classmethod
    def from_params(cls, params, n_joints=7, span=0.0, capacity=None):
        """Build from :class:`slip_monitor.model.params.EstimationParams` (and the time span, capacity)."""
        return cls(window=params.window, delay=params.delay, max_gap=params.max_gap,
                   cutoff=params.online_cutoff, n_joints=n_joints, span=span, capacity=capacity)

    def warm_up(self):
        """Fit a throwaway still window once, so the compiled spline is loaded (or compiled) now.

        Otherwise the first :meth:`estimate` pays for it: a live monitor's
        first answer seconds late after an install. The window is untouched.
        """
        t = np.arange(float(self.window))
        g, gamma = smoothing_spline_knots(t, np.zeros((self.window, self.n_joints)), self.smoothing_lam,
                                          trapezoid_weights(t))
        natural_spline_at(t, g, gamma, t[-1])

    def __len__(self):
        """Samples held now (0 after a reset, at most ``capacity``)."""
        return min(self._count, self.capacity)

    def reset(self, reason='requested'):
        """Empty the window; count it and remember why."""
        self._count = 0
        self._t_last = None
        self.resets += 1
        self.last_reset_reason = reason

    def _reject(self, reason):
        self.rejected += 1
        self.last_reject_reason = reason
        return SampleOutcome.REJECTED

    def add(self, t, q):
        """Store one sample; returns what became of it, a :class:`SampleOutcome`.

        :param t: sample time [s].
        :param q: (J,) joint positions.
        """
        try:
            t = float(t)
            q = np.asarray(q, dtype=float)
        except (TypeError, ValueError, OverflowError):
            return self._reject(f'not numeric: t={t!r}')
        if q.shape != (self.n_joints,):
            return self._reject(f'q.shape={q.shape}; expected ({self.n_joints},)')
        if not (math.isfinite(t) and np.isfinite(q).all()):
            return self._reject(f'non-finite sample at t={t!r}')
        outcome = SampleOutcome.ADDED
        if self._t_last is not None:
            if abs(t - self._t_last) < MIN_STEP:
                newest = (self._count - 1) % self.capacity
                if np.array_equal(self._q[newest], q):
                    self.duplicates += 1
                    return SampleOutcome.DUPLICATE
                self._q[newest] = self._q[newest + self.capacity] = q
                self.restamped += 1
                return SampleOutcome.RESTAMPED
            if t < self._t_last:
                self.reset(f'time went backwards: t={t!r} < previous {self._t_last!r}')
                outcome = SampleOutcome.RESET
            elif t - self._t_last > self.max_gap:
                self.reset(f'gap {t - self._t_last:g} s > max_gap={self.max_gap:g} s at t={t!r}')
                outcome = SampleOutcome.RESET
        slot = self._count % self.capacity
        self._t[slot] = self._t[slot + self.capacity] = t
        self._q[slot] = self._q[slot + self.capacity] = q
        self._count += 1
        self._t_last = t
        return outcome

    def _window_slice(self):
        """Slice of the doubled buffers holding the window, oldest first, or None while it fills."""
        held = len(self)
        if held < self.window:
            return None
        end = (self._count - 1) % self.capacity + self.capacity + 1
        times = self._t[end - held:end]
        covered = times[-1] - times[0]
        if covered < self.span - MIN_STEP and held < self.capacity:
            return None
        # The newest samples within span, but at least `window` of them.
        first = min(int(np.searchsorted(times, times[-1] - self.span, side='left')), held - self.window)
        return slice(end - held + first, end)

    @property
    def short(self):
        """The window is at capacity yet spans less than ``delay``: it cannot answer until the rate drops."""
        window = self._window_slice()
        return len(self) == self.capacity and (window is None or
                                               self._t[window.stop - 1] - self._t[window.start] < self.delay)

    @property
    def covered_span(self):
        """Time [s] the current window covers (0 while it fills)."""
        window = self._window_slice()
        return 0.0 if window is None else float(self._t[window.stop - 1] - self._t[window.start])

    def estimate(self):
        """The estimate at newest - delay over the current window, or None.

        None while the window fills (fewer than ``window`` samples or less
        than ``span`` seconds since the start or the last reset, unless
        ``capacity`` is reached) and while it spans less than ``delay``.

        :return: :class:`JointEstimate` or None.
        """
        window = self._window_slice()
        if window is None:
            return None
        t_win = self._t[window]
        t_eval = t_win[-1] - self.delay
        if t_eval < t_win[0]:
            return None
        g, gamma = smoothing_spline_knots(t_win, self._q[window], self.smoothing_lam, trapezoid_weights(t_win))
        return JointEstimate(t_eval, *natural_spline_at(t_win, g, gamma, t_eval))

    def push(self, t, q):
        """:meth:`add` then :meth:`estimate`; None for a sample that was not added or replaced.

        :param t: sample time [s].
        :param q: (J,) joint positions.
        :return: :class:`JointEstimate` or None.
        """
        if not self.add(t, q).taken:
            return None
        return self.estimate()
