"""Grip force, friction limits and grasp quality (thesis 3.6, 3.7, 4.1.3, 7.1), and the exact limit surface.

Each formula is written once, compiled (numba, as in vectors.py) on flat
float arrays; the public functions take any shape and give it back, and
:func:`contact_friction` runs them all for one model run in one call: a
dozen small numpy calls cost more than the arithmetic for one sample.
"""

from functools import lru_cache

import numpy as np
from scipy.special import beta

from slip_monitor.model.vectors import compiled


def polynomial_force(force_poly, squeeze):
    """The force polynomial F_ob(dd) of (4.1, 4.3) at squeeze dd [m], any sign: (T,) -> (T,) [N].

    force_poly p_ob: highest power first, no constant term [N/m^n ... N/m].

    >>> round(float(polynomial_force([2.0e4, 100.0], 0.01)), 9)   # 2e4 * 0.01^2 + 100 * 0.01
    3.0
    """
    return _elementwise(_polynomial_force, squeeze, np.asarray(force_poly, dtype=float))


def object_force(gap, diameter, force_poly):
    """Grip force from squeezing the object, F_ob(dd) with dd = d_e - q_7, eq. (4.3).

    gap (T,) [m]; diameter d_e [m]; force_poly p_ob highest power first,
    no constant term [N/m^n ... N/m]. A gap at or above d_e squeezes
    nothing: 0 N. Returns (T,) [N].

    >>> object_force([0.04, 0.06], 0.05, [100.0]).round(12).tolist()   # 100 N/m * 10 mm, and no squeeze
    [1.0, 0.0]
    """
    return _elementwise(_object_force, gap, float(diameter), np.asarray(force_poly, dtype=float))


# gripper.grip_force.source as the compiled code takes it.
GRIP_SOURCES = {'polynomial': 0, 'constant': 1, 'measured': 2}


def grip_constants(params):
    """(source code, object width [m], p_ob, set force [N]) of Params: what the compiled grip force takes."""
    grip = params.gripper.grip_force
    return (GRIP_SOURCES[grip.source], float(params.object.width_m), np.asarray(params.object.force_poly, dtype=float),
            float(grip.force))


def grip_force(gap, params, measured=None):
    """The grip force F added to both normals at finger gaps (T,) [m] -> (T,) [N], per gripper.grip_force.

    polynomial: F_ob(w - q_7) (4.3) with w the object's width (d_e for the
    thesis's ball); constant: the set force; measured: the readings
    measured (T,) [N], the set force where one is NaN (missing or stale).
    Every source gives 0 at a gap >= w: nothing is squeezed.

    >>> from slip_monitor.model import load_params
    >>> from slip_monitor.model.params import default_params_path
    >>> thesis = load_params(default_params_path())
    >>> grip_force([0.0527, 0.06], thesis).tolist()   # at and beyond d_e: no squeeze
    [0.0, 0.0]
    """
    gap = np.ascontiguousarray(gap, dtype=float).reshape(-1)
    readings = np.full(gap.shape, np.nan) if measured is None else np.ascontiguousarray(measured, dtype=float)
    if readings.shape != gap.shape:
        raise ValueError(f'measured.shape={readings.shape}; expected {gap.shape}, one reading per gap')
    return _grip_forces(gap, readings, *grip_constants(params))


@compiled
def _grip_forces(gap, measured, source, width, force_poly, force):
    if source == 0:
        return _object_force(gap, width, force_poly)
    squeeze = width - gap
    held = np.where(np.isnan(measured), force, measured) if source == 2 else np.full(gap.size, force)
    return np.where(squeeze > 0.0, held, 0.0)


def contact_radius(normal_force, c, gamma):
    """Power-law contact radius a = c N^gamma, eq. (3.18); N (T, 2) [N] -> a [m]."""
    return _elementwise(_contact_radius, normal_force, float(c), float(gamma))


def _elementwise(core, x, *args):
    """core(x.ravel(), *args) in x's shape: the compiled formulas below take flat float arrays only."""
    x = np.asarray(x, dtype=float)
    return core(np.ascontiguousarray(x).reshape(-1), *args).reshape(x.shape)


@compiled
def _polynomial_force(squeeze, force_poly):
    force = squeeze * 0.0
    for coefficient in force_poly:  # Horner; the missing constant term is the last multiplication
        force = (force + coefficient) * squeeze
    return force


@compiled
def _object_force(gap, diameter, force_poly):
    squeeze = diameter - gap
    return np.where(squeeze > 0.0, _polynomial_force(squeeze, force_poly), 0.0)


@compiled
def _contact_radius(normal_force, c, gamma):
    return c * np.power(np.maximum(normal_force, 0.0), gamma)


def _radial_moment(m, k):
    """Integral over 0..1 of rho^m (1 - rho^k)^(1/k), a Beta function."""
    return beta((m + 1.0) / k, 1.0 + 1.0 / k) / k


def pressure_coefficient(k):
    """C_k of (3.19), from the equilibrium condition: the integral of p(r) over the patch is N."""
    return 1.0 / (2.0 * _radial_moment(1, k))


@lru_cache(maxsize=8)
def torsion_coefficient(k):
    """m_n,max / (mu a N) for pressure exponent k, eq. (3.20); k = 4 gives 0.635 (3.21)."""
    return 2.0 * pressure_coefficient(k) * _radial_moment(2, k)


def friction_limits(normal_force, friction):
    """f_t,max = mu N (3.16) and m_n,max = kappa_k mu a N (3.20); N (T, 2) [N].

    Returns (f_t_max [N], m_n_max [N m]), each (T, 2).
    """
    normal = np.asarray(normal_force, dtype=float)
    mu, c, gamma, kappa, _ = friction_constants(friction)
    f_t_max, m_n_max = _friction_limits(np.ascontiguousarray(normal).reshape(-1), mu, c, gamma, kappa)
    return f_t_max.reshape(normal.shape), m_n_max.reshape(normal.shape)


def friction_constants(friction):
    """(mu, c, gamma, kappa_k, limit table) of FrictionParams: what the compiled limits take.

    A fixed pad of radius a is the power law with c = a, gamma = 0. The
    limit table is :func:`limit_surface_table` for limit 'limit_surface',
    empty for the ellipsoid.
    """
    c, gamma = ((friction.contact_radius_c, friction.contact_radius_gamma) if friction.patch == 'power_law'
                else (friction.pad_radius, 0.0))
    table = (limit_surface_table(float(friction.pressure_exponent)) if friction.limit == 'limit_surface'
             else np.empty(0))
    return (float(friction.mu), float(c), float(gamma), float(torsion_coefficient(friction.pressure_exponent)), table)


def contact_friction_constants(params):
    """grip_constants, then friction_constants, of Params: what :func:`contact_friction` takes after its arrays."""
    return (*grip_constants(params), *friction_constants(params.friction))


@compiled
def _friction_limits(normal_force, mu, c, gamma, kappa):
    normal = np.maximum(normal_force, 0.0)
    return mu * normal, kappa * mu * _contact_radius(normal, c, gamma) * normal


def friction_quality(f_t, m_n, f_t_max, m_n_max, limit=None):
    """Q_i = (f_t / f_t,max)^2 + (m_n / m_n,max)^2, eq. (3.22); Q_i >= 1 is slip (3.7).

    All (T, 2). A contact with no normal force can hold nothing: Q_i = inf.
    (Unit denominators stand in where the limits vanish, so nothing divides by zero.)
    limit: a :func:`limit_surface_table`, for the exact limit's Q_i instead
    (:func:`limit_surface_quality`).
    """
    arrays = [np.asarray(x, dtype=float) for x in (f_t, m_n, f_t_max, m_n_max)]
    shape = np.broadcast_shapes(*(x.shape for x in arrays))
    table = np.empty(0) if limit is None else np.asarray(limit, dtype=float)
    # Copies, not broadcast views: numba reads a view's writeable flag, which numpy 1.26 warns about.
    flat = (np.array(np.broadcast_to(x, shape)).reshape(-1) for x in arrays)
    return _friction_quality(*flat, table).reshape(shape)


@compiled
def _friction_quality(f_t, m_n, f_t_max, m_n_max, limit):
    holds = (f_t_max > 0.0) & (m_n_max > 0.0)
    translation, torsion = f_t / np.where(holds, f_t_max, 1.0), m_n / np.where(holds, m_n_max, 1.0)
    quality = translation**2 + torsion**2
    if limit.size:
        for k in range(quality.size):
            quality[k] *= _limit_scale(translation[k], torsion[k], limit)
    return np.where(holds, quality, np.inf)


# --- the exact soft-finger limit surface ----------------------------------

# Rotation centres c / a = tan(phi), phi uniform over [0, pi/2): pure torsion (c = 0) to nearly pure
# translation; the curve's end (1, 0), c = inf, is appended. Dense where the curve turns (c ~ a).
LIMIT_CENTRES = 257
# Midpoint rule over the patch in polar coordinates; the same sums normalise f_t and m_n, so the
# curve's ends are (1, 0) and (0, 1) exactly and the sampling error cancels to first order.
LIMIT_RADII, LIMIT_ANGLES = 160, 256
# Entries of the table over the polar angle of (f_t / f_t,max, m_n / m_n,max) in [0, pi/2].
LIMIT_TABLE_POINTS = 257


def power_law_pressure(k):
    """The pressure profile (3.19) over the patch, p(rho) / p(0) = (1 - rho^k)^(1/k), rho = r / a."""
    return lambda rho: np.power(np.clip(1.0 - np.power(rho, k), 0.0, None), 1.0 / k)


def limit_surface_curve(pressure, centres=LIMIT_CENTRES, radii=LIMIT_RADII, angles=LIMIT_ANGLES):
    """The soft finger's exact limit curve (f_t / mu N, m_n / m_n,max): (centres + 1,) each, torsion to translation.

    Coulomb friction integrated over a disc of radius a with pressure
    pressure(rho) (rho = r / a, any scale), sliding as a rigid rotation
    about an instantaneous centre at distance c from the patch centre: each
    patch element pushes back with mu p dA against its own velocity. With
    the centre at (0, -c) and d the element's distance from it,
    f_t = mu sum p (y + c) / d dA and m_n = mu sum p (r^2 + c y) / d dA;
    divided by mu N = mu sum p dA and m_n,max = mu sum p r dA (3.20, c = 0).
    c runs from 0 (pure torsion, (0, 1)) to infinity (pure translation, (1, 0)).
    """
    rho = (np.arange(radii) + 0.5) / radii
    theta = 2.0 * np.pi * (np.arange(angles) + 0.5) / angles
    x, y = np.outer(rho, np.cos(theta)).ravel(), np.outer(rho, np.sin(theta)).ravel()
    weight = np.repeat(pressure(rho) * rho, angles)
    r = np.hypot(x, y)
    load, moment_max = weight.sum(), (weight * r).sum()
    distance_from_centre = np.tan(0.5 * np.pi * np.arange(centres) / centres)
    translation, torsion = np.empty(centres + 1), np.empty(centres + 1)
    for j, c in enumerate(distance_from_centre):
        d = np.hypot(x, y + c)
        translation[j] = (weight * (y + c) / d).sum() / load
        torsion[j] = (weight * (r * r + c * y) / d).sum() / moment_max
    translation[-1], torsion[-1] = 1.0, 0.0
    return translation, torsion


def limit_table(translation, torsion, points=LIMIT_TABLE_POINTS):
    """1 / rho_L(theta)^2 at theta = (0 .. pi/2) in `points` steps, rho_L the limit curve's distance from the origin.

    translation, torsion: the curve (f_t / f_t,max, m_n / m_n,max) from pure
    torsion to pure translation (its polar angle falls monotonically: limit
    curves are convex).
    """
    angle = np.arctan2(torsion, translation)[::-1]
    radius_squared = (translation**2 + torsion**2)[::-1]
    return 1.0 / np.interp(np.linspace(0.0, 0.5 * np.pi, points), angle, radius_squared)


@lru_cache(maxsize=8)
def limit_surface_table(k):
    """limit_table of the power-law profile (3.19) with exponent k, computed once per k (under a second)."""
    # Writeable, as every other array the compiled model takes: numba compiles a read-only one apart.
    return limit_table(*limit_surface_curve(power_law_pressure(k)))


@compiled
def _limit_scale(translation, torsion, table):
    """1 / rho_L^2 at the polar angle of (|f_t| / f_t,max, |m_n| / m_n,max), linear in the table."""
    position = np.arctan2(abs(torsion), abs(translation)) / (0.5 * np.pi) * (table.size - 1)
    j = min(int(position), table.size - 2)
    fraction = position - j
    return table[j] + fraction * (table[j + 1] - table[j])


def limit_surface_quality(f_t, m_n, f_t_max, m_n_max, k):
    """Q_i against the exact limit surface of pressure exponent k: the squared radial scale to the limit.

    With u = f_t / f_t,max, w = m_n / m_n,max and rho_L(theta) the exact
    limit curve's distance from the origin in the direction of (u, w),
    Q_i = (u^2 + w^2) / rho_L^2: the square of the factor by which the
    friction use (u, w) sits inside (< 1) or outside (> 1) the limit along
    its own ray. On the axes rho_L = 1, so pure translation gives u^2 and
    pure torsion w^2, the ellipsoid's (3.22); everywhere Q_i = 1 is the
    limit. Arrays of any one shape; a :func:`friction_quality` with the table.
    """
    return friction_quality(f_t, m_n, f_t_max, m_n_max, limit_surface_table(float(k)))


def grasp_quality(quality_contacts, tightness):
    """Q = (1 - Q_1)(1 - Q_2) f, eq. (7.1), for 0 <= Q_i < 1, else 0 (a slipping grasp).

    quality_contacts (T, 2); tightness f (T,), by default F_ob [N].
    """
    quality_contacts = np.asarray(quality_contacts, dtype=float)
    samples = quality_contacts.shape[:-1]
    tightness = np.array(np.broadcast_to(np.asarray(tightness, dtype=float), samples))  # a copy, as above
    return _grasp_quality(np.ascontiguousarray(quality_contacts).reshape(-1, quality_contacts.shape[-1]),
                          tightness.reshape(-1)).reshape(samples)


@compiled
def _grasp_quality(quality_contacts, tightness):
    margins = np.ones(quality_contacts.shape[0])
    for i in range(quality_contacts.shape[1]):
        margins *= np.maximum(1.0 - quality_contacts[:, i], 0.0)
    return margins * tightness


@compiled
def contact_friction(lam, gap, measured, source, width, force_poly, force, mu, c, gamma, kappa, limit):
    """F, N, f_t, m_n, f_t,max, m_n,max, Q_i and Q (4.3, 3.15, 3.16, 3.20, 3.22, 7.1) of local wrenches, compiled.

    lam (T, 2, 4) per sample and contact at gaps (T,) [m]; measured (T,):
    the grip readings [N] of source 'measured' (NaN: use the set force;
    ignored by the other sources); then contact_friction_constants.
    Returns the grip force F (T,) [N], N, f_t, m_n, f_t,max, m_n,max, Q_i
    (T, 2; Q_i = inf where nothing is squeezed), Q (T,) and that grasp-lost
    flag (T,): what one model run's friction state needs, in one call
    instead of a dozen small numpy ones.
    """
    grip = _grip_forces(gap, measured, source, width, force_poly, force)
    normal = lam[:, :, 0] + grip.reshape(-1, 1)
    tangential = np.hypot(lam[:, :, 1], lam[:, :, 2])
    torsion = lam[:, :, 3].copy()
    f_t_max, m_n_max = _friction_limits(normal.ravel(), mu, c, gamma, kappa)
    shape = normal.shape
    quality = _friction_quality(tangential.ravel(), torsion.ravel(), f_t_max, m_n_max, limit).reshape(shape)
    lost = grip <= 0.0
    for k in range(grip.size):
        if lost[k]:
            quality[k, :] = np.inf
    return (grip, normal, tangential, torsion, f_t_max.reshape(shape), m_n_max.reshape(shape), quality,
            _grasp_quality(quality, grip), lost)
