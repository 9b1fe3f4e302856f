"""Parameter estimation from measurements, thesis Chapter 4 (4.1.2, 4.1.3, 4.2.1, 4.2.2).

Arrays in SI units (N, m, kg) in, frozen result dataclasses out; one function
per fit. Every fit reports its uncertainty, which the thesis does not
("rough estimates"): standard errors from the least-squares covariance and
two-sided Student-t intervals at ``confidence``. Bad input raises ValueError
naming the argument, the offending index and value.

    >>> round(object_mass([0.7866, 0.7870, 0.7874]).mass, 6)   # 4.1.2: 0.7870 N / 9.81 m/s^2
    0.080224
"""

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

# polynomial_force is the model's F_ob (4.3); calibration fits and plots with the same function.
from slip_monitor.model.friction import object_force, polynomial_force  # noqa: F401

STANDARD_GRAVITY = 9.81  # [m/s^2], the value 4.1.2 and 4.2.2 divide and multiply by
CONFIDENCE = 0.95
IC_CRITERIA = ('aic', 'bic')


def _samples(name, values, min_n=1):
    """Check values: a finite 1-D float array of at least min_n entries."""
    array = np.asarray(values, dtype=float)
    if array.ndim != 1:
        raise ValueError(f'{name} has shape {array.shape}; expected a 1-D array')
    if array.size < min_n:
        raise ValueError(f'{name} has {array.size} values; expected at least {min_n}')
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise ValueError(f'{name}[{bad[0]}]={array[bad[0]]}; expected a finite number')
    return array


def _at_least(name, array, lo, strict=False):
    bad = np.flatnonzero(array <= lo if strict else array < lo)
    if bad.size:
        raise ValueError(f'{name}[{bad[0]}]={array[bad[0]]:g}; expected {name} {">" if strict else ">="} {lo:g}')


def _same_length(name_a, a, name_b, b):
    if a.size != b.size:
        raise ValueError(f'{name_a} has {a.size} values and {name_b} {b.size}; expected one each per measurement')


def _spread(name, array):
    # A regressor that never changes cannot fix a slope or an exponent.
    if np.ptp(array) == 0.0:
        raise ValueError(f'{name} is {array[0]:g} in every measurement; expected at least two different values')


def _confidence(confidence):
    if not 0.0 < confidence < 1.0:
        raise ValueError(f'confidence={confidence!r}; expected 0 < confidence < 1')
    return confidence


def _t_intervals(values, stderr, dof, confidence):
    """Two-sided Student-t intervals, one (lo, hi) per value."""
    half = stats.t.ppf(0.5 + confidence / 2.0, dof) * np.asarray(stderr)
    return tuple((float(v - h), float(v + h)) for v, h in zip(values, half, strict=True))


def _rows(matrix):
    """A square matrix as a tuple of row tuples, so a frozen fit holds it."""
    return tuple(tuple(float(v) for v in row) for row in np.asarray(matrix))


def _least_squares(X, y):
    """Ordinary least squares y ~ X beta: (beta, covariance, residual sum of squares).

    Columns are scaled to unit norm before solving, because the regressors of
    4.1 span many decades (dd^4 ~ 1e-7 m^4 next to dd ~ 1e-2 m).
    """
    scale = np.linalg.norm(X, axis=0)
    scaled = X / scale
    beta_scaled, _, rank, _ = np.linalg.lstsq(scaled, y, rcond=None)
    if rank < X.shape[1]:
        raise ValueError(f'the {X.shape[1]} regressors are linearly dependent on these measurements (rank {rank})')
    residual = y - scaled @ beta_scaled
    rss = float(residual @ residual)
    dof = X.shape[0] - X.shape[1]
    covariance_scaled = rss / dof * np.linalg.inv(scaled.T @ scaled)
    return beta_scaled / scale, covariance_scaled / np.outer(scale, scale), rss


# --- 4.1.2 Object mass ------------------------------------------------------

@dataclass(frozen=True)
class MassFit:
    """Object mass m_b from a load cell carrying only the object (4.1.2)."""

    mass: float          # m_b [kg]
    stderr: float        # standard error of m_b [kg]
    mean_load: float     # sample mean F-bar [N]
    n: int               # number of readings
    gravity: float       # g used [m/s^2]


def object_mass(load, gravity=STANDARD_GRAVITY):
    """Object mass m_b = F-bar / g with its standard error, thesis 4.1.2 (4.5).

    :param load: (n,) load-cell readings with only the object on the cell [N], n >= 2
    :param gravity: g [m/s^2]
    :return: MassFit; the standard error is s / sqrt(n) / g, s the sample standard deviation
    """
    load = _samples('load', load, min_n=2)
    _at_least('load', load, 0.0)
    if not gravity > 0.0:
        raise ValueError(f'gravity={gravity!r}; expected gravity > 0 [m/s^2]')
    mean = float(load.mean())
    if mean <= 0.0:
        raise ValueError(f'mean load={mean:g} N; expected > 0 with the object on the cell')
    stderr = float(load.std(ddof=1) / math.sqrt(load.size))
    return MassFit(mass=mean / gravity, stderr=stderr / gravity, mean_load=mean, n=int(load.size),
                   gravity=float(gravity))


# --- 4.1.3 Force and displacement -------------------------------------------

@dataclass(frozen=True)
class ForcePolyFit:
    """Least-squares F_ob(dd) = p_n dd^n + ... + p_1 dd, no constant term (4.1)."""

    coefficients: tuple   # p_ob, highest power first [N/m^n ... N/m]
    stderr: tuple         # standard error of each coefficient, same order and units
    covariance: tuple     # (degree, degree) covariance of the coefficients, rows as coefficients
    intervals: tuple      # (lo, hi) of each coefficient at `confidence`
    residual_rms: float   # sqrt(mean squared residual) [N]
    aic: float            # n ln(RSS/n) + 2 k, k = degree
    bic: float            # n ln(RSS/n) + k ln n
    n: int
    displacement_range: tuple  # (min, max) measured dd [m]
    decreasing: tuple     # (start, end) [m] sub-ranges of the measured range where dF/d(dd) < 0
    confidence: float

    @property
    def degree(self):
        return len(self.coefficients)

    @property
    def monotonic(self):
        return not self.decreasing


def _stiffness_coefficients(coefficients):
    return np.polyder(np.append(np.asarray(coefficients, dtype=float), 0.0))


def polynomial_force_slope(coefficients, displacement):
    """Stiffness dF_ob/d(dd) of the polynomial (4.3): (n,) dd [m] -> (n,) [N/m]."""
    return np.polyval(_stiffness_coefficients(coefficients), displacement)


def decreasing_intervals(coefficients, lo, hi):
    """Sub-ranges of [lo, hi] [m] where the polynomial F_ob of (4.1) has dF/d(dd) < 0.

    :return: tuple of (start, end) [m], empty when F_ob increases over all of [lo, hi]
    """
    slope = _stiffness_coefficients(coefficients)
    roots = np.roots(slope) if slope.size > 1 else np.array([])
    # Every root's real part is an edge: a spurious one (complex root) only splits an interval whose sign the
    # midpoint test below then decides, while a strict realness test could drop a true sign change.
    edges = [lo, *sorted(r.real for r in roots if lo < r.real < hi), hi]
    intervals = []
    for start, end in zip(edges[:-1], edges[1:], strict=True):
        if polynomial_force_slope(coefficients, 0.5 * (start + end)) < 0.0:
            if intervals and intervals[-1][1] == start:
                start = intervals.pop()[0]
            intervals.append((float(start), float(end)))
    return tuple(intervals)


def force_poly_fit(displacement, force, degree, confidence=CONFIDENCE):
    """Least-squares p_ob of F_ob(dd) without constant term, thesis eq. (4.1).

    :param displacement: (n,) dd = d_e - d [m], strictly increasing, >= 0
    :param force: (n,) measured force F_s [N], >= 0
    :param degree: polynomial degree, 1 <= degree <= n - 1 (one residual degree of freedom at least)
    :return: ForcePolyFit
    """
    displacement = _samples('displacement', displacement)
    force = _samples('force', force)
    _same_length('displacement', displacement, 'force', force)
    _at_least('displacement', displacement, 0.0)
    _at_least('force', force, 0.0)
    steps = np.flatnonzero(np.diff(displacement) <= 0.0)
    if steps.size:
        i = steps[0] + 1
        raise ValueError(f'displacement[{i}]={displacement[i]:g} m after displacement[{i - 1}]='
                         f'{displacement[i - 1]:g} m; expected strictly increasing values')
    if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)) or degree < 1:
        raise ValueError(f'degree={degree!r}; expected an integer >= 1')
    if displacement.size < degree + 1:
        raise ValueError(f'{displacement.size} measurements for degree {degree}; '
                         f'expected at least {degree + 1} (degree + 1)')
    confidence = _confidence(confidence)
    regressors = displacement[:, None] ** np.arange(degree, 0, -1)   # phi of 4.1, one row per measurement
    p, covariance, rss = _least_squares(regressors, force)
    n = displacement.size
    stderr = np.sqrt(np.diag(covariance))
    # A perfect fit (rss = 0) has no finite information criterion: -inf ranks it first.
    log_likelihood_term = n * math.log(rss / n) if rss > 0.0 else -math.inf
    lo, hi = float(displacement[0]), float(displacement[-1])
    return ForcePolyFit(
        coefficients=tuple(float(v) for v in p), stderr=tuple(float(v) for v in stderr),
        covariance=_rows(covariance),
        intervals=_t_intervals(p, stderr, n - degree, confidence),
        residual_rms=math.sqrt(rss / n),
        aic=log_likelihood_term + 2 * degree, bic=log_likelihood_term + degree * math.log(n),
        n=int(n), displacement_range=(lo, hi), decreasing=decreasing_intervals(p, lo, hi),
        confidence=confidence)


def _band(value, gradient, covariance, dof, confidence):
    """(lo, hi) of a fitted curve: value -/+ t * sqrt(g Sigma g^T), first order in the parameters."""
    half = stats.t.ppf(0.5 + confidence / 2.0, dof) * np.sqrt(np.einsum('ni,ij,nj->n', gradient,
                                                                         np.asarray(covariance), gradient))
    return value - half, value + half


def force_poly_band(fit, displacement):
    """Confidence band of F_ob (4.1) over (n,) dd [m] from the coefficients' covariance: (lo, hi), each (n,) [N]."""
    displacement = np.asarray(displacement, dtype=float)
    powers = displacement[:, None] ** np.arange(fit.degree, 0, -1)   # dF/dp, exact: F is linear in p
    return _band(powers @ np.asarray(fit.coefficients), powers, fit.covariance, fit.n - fit.degree, fit.confidence)


def force_poly_fits(displacement, force, max_degree, confidence=CONFIDENCE):
    """The fits of (4.1) for every degree 1..max_degree, the thesis's "trial and error" as a table.

    :return: tuple of ForcePolyFit, index i holding degree i + 1
    """
    if isinstance(max_degree, bool) or not isinstance(max_degree, (int, np.integer)) or max_degree < 1:
        raise ValueError(f'max_degree={max_degree!r}; expected an integer >= 1')
    return tuple(force_poly_fit(displacement, force, degree, confidence) for degree in range(1, max_degree + 1))


def select_force_poly(fits, criterion='bic'):
    """The fit with the lowest information criterion among those monotonic over the measured range (4.1.3).

    :param fits: ForcePolyFit candidates, e.g. from force_poly_fits
    :param criterion: 'aic' or 'bic'
    :return: the chosen ForcePolyFit; ValueError when none is monotonic
    """
    if criterion not in IC_CRITERIA:
        raise ValueError(f'criterion={criterion!r}; expected one of {", ".join(IC_CRITERIA)}')
    monotonic = [fit for fit in fits if fit.monotonic]
    if not monotonic:
        raise ValueError(f'no degree among {", ".join(str(f.degree) for f in fits)} gives a force '
                         'that increases over the whole measured range')
    return min(monotonic, key=lambda fit: getattr(fit, criterion))


# --- 4.2.1 Static friction coefficient --------------------------------------

@dataclass(frozen=True)
class FrictionFit:
    """Line F_s = 2 mu N - G_ob through pull tests at the load of slip (4.2.1)."""

    mu: float             # half the slope
    mu_stderr: float
    mu_interval: tuple    # (lo, hi) at `confidence`
    weight: float         # G_ob = minus the intercept [N]
    weight_stderr: float  # [N]
    residual_rms: float   # [N]
    n: int
    confidence: float


def normal_from_gap(coefficients, diameter, gap):
    """Grip force N = F_ob(d_e - d) of (4.3) from measured finger gaps, as the 4.2.1 diameter route.

    :param coefficients: p_ob, highest power first [N/m^n ... N/m]
    :param diameter: d_e [m]
    :param gap: (n,) finger gaps d [m], each < d_e (a wider gap does not squeeze the object)
    :return: (n,) N [N]
    """
    gap = _samples('gap', gap)
    wide = np.flatnonzero(gap >= diameter)
    if wide.size:
        raise ValueError(f'gap[{wide[0]}]={gap[wide[0]]:g} m; expected gap < d_e={diameter:g} m '
                         '(a wider gap does not squeeze the object)')
    # The grip force the monitor itself uses, so mu_d is judged with the model's F_ob.
    return object_force(gap, diameter, coefficients)


def friction_coefficient(normal, slip_load, confidence=CONFIDENCE):
    """Static friction mu as half the slope of F_s = 2 mu N - G_ob, thesis 4.2.1 (4.7).

    :param normal: (n,) grip force N per finger at slip [N], > 0
    :param slip_load: (n,) load F_s hung under the object when it slipped [N], >= 0
    :return: FrictionFit with the intercept freed, as the thesis ignores the weight term
    """
    normal = _samples('normal', normal, min_n=3)
    slip_load = _samples('slip_load', slip_load, min_n=3)
    _same_length('normal', normal, 'slip_load', slip_load)
    _at_least('normal', normal, 0.0, strict=True)
    _at_least('slip_load', slip_load, 0.0)
    _spread('normal', normal)
    confidence = _confidence(confidence)
    beta, covariance, rss = _least_squares(np.column_stack([normal, np.ones_like(normal)]), slip_load)
    mu = beta[0] / 2.0
    mu_stderr = math.sqrt(covariance[0, 0]) / 2.0
    return FrictionFit(mu=float(mu), mu_stderr=mu_stderr,
                       mu_interval=_t_intervals([mu], [mu_stderr], normal.size - 2, confidence)[0],
                       weight=float(-beta[1]), weight_stderr=math.sqrt(covariance[1, 1]),
                       residual_rms=math.sqrt(rss / normal.size), n=int(normal.size), confidence=confidence)


# --- 4.2.2 Contact area and normal force ------------------------------------

@dataclass(frozen=True)
class PowerLawFit:
    """Nonlinear least squares a = c N^gamma of the contact radius (3.18, 4.2.2)."""

    c: float              # [m/N^gamma]
    gamma: float
    c_stderr: float       # [m/N^gamma]
    gamma_stderr: float
    covariance: tuple     # (2, 2) covariance of (c, gamma) [m^2/N^(2 gamma), m/N^gamma, 1]
    c_interval: tuple     # (lo, hi) at `confidence`, from the covariance
    gamma_interval: tuple
    residual_rms: float   # [m]
    n: int
    confidence: float


@dataclass(frozen=True)
class BootstrapIntervals:
    """Percentile intervals of (c, gamma) over case-resampled power-law fits (4.2.2)."""

    c_interval: tuple      # [m/N^gamma]
    gamma_interval: tuple
    covariance: tuple      # (2, 2) sample covariance of (c, gamma) over the resamples, as PowerLawFit's
    resamples: int         # fits that converged
    failed: int            # resamples dropped: all N equal, or the fit did not converge
    confidence: float


def normal_from_load(load, mass, gravity=STANDARD_GRAVITY):
    """Normal force N = m_b g + F_s on the imprinted contact, thesis 4.2.2.

    :param load: (n,) sensor reading F_s [N]
    :param mass: m_b [kg]
    :return: (n,) N [N]
    """
    if not mass > 0.0:
        raise ValueError(f'mass={mass!r}; expected mass > 0 [kg]')
    return mass * gravity + _samples('load', load)


def _power_law(normal, c, gamma):
    return c * normal ** gamma


def _fit_power_law(normal, radius):
    """(c, gamma), covariance; started from the straight line through log a against log N."""
    gamma0, log_c0 = np.polyfit(np.log(normal), np.log(radius), 1)
    # Radii are millimetres to a few centimetres: fitting in mm keeps c near 1 for the solver's tolerances.
    (c_mm, gamma), covariance = optimize.curve_fit(_power_law, normal, radius * 1e3,
                                                   p0=(math.exp(log_c0) * 1e3, gamma0))
    return np.array([c_mm * 1e-3, gamma]), covariance * np.outer([1e-3, 1.0], [1e-3, 1.0])


def contact_radius_power_law(normal, radius, confidence=CONFIDENCE):
    """Nonlinear least-squares c and gamma of a = c N^gamma, thesis eq. (3.18), (4.8), (4.9).

    :param normal: (n,) normal force N [N], > 0, not all equal, n >= 3
    :param radius: (n,) contact radius a [m], > 0
    :return: PowerLawFit; intervals from the covariance with n - 2 degrees of freedom
    """
    normal = _samples('normal', normal, min_n=3)
    radius = _samples('radius', radius, min_n=3)
    _same_length('normal', normal, 'radius', radius)
    _at_least('normal', normal, 0.0, strict=True)
    _at_least('radius', radius, 0.0, strict=True)
    _spread('normal', normal)
    confidence = _confidence(confidence)
    params, covariance = _fit_power_law(normal, radius)
    stderr = np.sqrt(np.diag(covariance))
    residual = radius - _power_law(normal, *params)
    c_interval, gamma_interval = _t_intervals(params, stderr, normal.size - 2, confidence)
    return PowerLawFit(c=float(params[0]), gamma=float(params[1]), c_stderr=float(stderr[0]),
                       gamma_stderr=float(stderr[1]), covariance=_rows(covariance), c_interval=c_interval,
                       gamma_interval=gamma_interval,
                       residual_rms=float(np.sqrt(np.mean(residual ** 2))), n=int(normal.size),
                       confidence=confidence)


def power_law_band(fit, normal, covariance=None):
    """Confidence band of a = c N^gamma (3.18) over (n,) N [N]: (lo, hi) [m].

    covariance: (2, 2) of (c, gamma), the fit's own by default (a bootstrap's, BootstrapIntervals.covariance).
    """
    normal = np.asarray(normal, dtype=float)
    power = normal ** fit.gamma
    gradient = np.column_stack([power, fit.c * power * np.log(normal)])   # da/dc, da/dgamma
    return _band(fit.c * power, gradient, fit.covariance if covariance is None else covariance, fit.n - 2,
                 fit.confidence)


def power_law_bootstrap(normal, radius, resamples=2000, seed=0, confidence=CONFIDENCE, progress=None):
    """Case-resampling bootstrap percentile intervals of c and gamma in a = c N^gamma, thesis eq. (3.18).

    :param normal: (n,) normal force N [N]; radius: (n,) contact radius a [m]; as contact_radius_power_law
    :param resamples: number of resamples, >= 100
    :param seed: seed of numpy's default generator, so the intervals are reproducible
    :param progress: optional wrapper of the resample iterator (e.g. a progress bar); called as progress(range)
    :return: BootstrapIntervals
    """
    contact_radius_power_law(normal, radius)  # same input checks, and the fit must exist on the full data
    normal = np.asarray(normal, dtype=float)
    radius = np.asarray(radius, dtype=float)
    if isinstance(resamples, bool) or not isinstance(resamples, (int, np.integer)) or resamples < 100:
        raise ValueError(f'resamples={resamples!r}; expected an integer >= 100')
    confidence = _confidence(confidence)
    rng = np.random.default_rng(seed)
    indices = rng.integers(0, normal.size, size=(resamples, normal.size))
    estimates = []
    for row in (progress or iter)(range(resamples)):
        pick = indices[row]
        if np.ptp(normal[pick]) == 0.0:
            continue
        try:
            with warnings.catch_warnings():
                # A resample with few distinct N fits but has no covariance; only the estimate is kept.
                warnings.simplefilter('ignore', optimize.OptimizeWarning)
                params, _ = _fit_power_law(normal[pick], radius[pick])
        except RuntimeError:
            continue
        estimates.append(params)
    if len(estimates) < resamples // 2:
        raise ValueError(f'only {len(estimates)} of {resamples} bootstrap fits converged; '
                         'too few distinct measurements')
    tails = 100.0 * np.array([0.5 - confidence / 2.0, 0.5 + confidence / 2.0])
    estimates = np.array(estimates)
    c_lo, c_hi = np.percentile(estimates[:, 0], tails)
    gamma_lo, gamma_hi = np.percentile(estimates[:, 1], tails)
    return BootstrapIntervals(c_interval=(float(c_lo), float(c_hi)),
                              gamma_interval=(float(gamma_lo), float(gamma_hi)),
                              covariance=_rows(np.cov(estimates, rowvar=False)),
                              resamples=len(estimates), failed=resamples - len(estimates), confidence=confidence)
