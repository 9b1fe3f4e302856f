"""Grip force, friction limits and grasp quality (thesis 3.6, 3.7, 4.1.3, 7.1)."""

from functools import lru_cache

import numpy as np
from scipy.special import beta


def polynomial_force(force_poly, squeeze):
    """The force polynomial F_ob(dd) of (4.1, 4.3) at squeeze dd [m], any sign: (T,) -> (T,) [N].

    force_poly p_ob: highest power first, no constant term [N/m^n ... N/m].

    >>> round(float(polynomial_force([2.0e4, 100.0], 0.01)), 9)   # 2e4 * 0.01^2 + 100 * 0.01
    3.0
    """
    squeeze = np.asarray(squeeze, dtype=float)
    force = 0.0
    for coefficient in force_poly:  # Horner; the missing constant term is the last multiplication
        force = (force + coefficient) * squeeze
    return force


def object_force(gap, diameter, force_poly):
    """Grip force from squeezing the object, F_ob(dd) with dd = d_e - q_7, eq. (4.3).

    gap (T,) [m]; diameter d_e [m]; force_poly p_ob highest power first,
    no constant term [N/m^n ... N/m]. A gap at or above d_e squeezes
    nothing: 0 N. Returns (T,) [N].

    >>> object_force([0.04, 0.06], 0.05, [100.0]).round(12).tolist()   # 100 N/m * 10 mm, and no squeeze
    [1.0, 0.0]
    """
    squeeze = diameter - np.asarray(gap, dtype=float)
    return np.where(squeeze > 0.0, polynomial_force(force_poly, squeeze), 0.0)


def contact_radius(normal_force, c, gamma):
    """Power-law contact radius a = c N^gamma, eq. (3.18); N (T, 2) [N] -> a [m]."""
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
    normal = np.maximum(normal_force, 0.0)
    f_t_max = friction.mu * normal
    radius = contact_radius(normal, friction.contact_radius_c, friction.contact_radius_gamma)
    m_n_max = torsion_coefficient(friction.pressure_exponent) * friction.mu * radius * normal
    return f_t_max, m_n_max


def friction_quality(f_t, m_n, f_t_max, m_n_max):
    """Q_i = (f_t / f_t,max)^2 + (m_n / m_n,max)^2, eq. (3.22); Q_i >= 1 is slip (3.7).

    All (T, 2). A contact with no normal force can hold nothing: Q_i = inf.
    (Unit denominators stand in where the limits vanish, so nothing divides by zero.)
    """
    holds = (f_t_max > 0.0) & (m_n_max > 0.0)
    quality = (f_t / np.where(holds, f_t_max, 1.0)) ** 2 + (m_n / np.where(holds, m_n_max, 1.0)) ** 2
    return np.where(holds, quality, np.inf)


def grasp_quality(quality_contacts, tightness):
    """Q = (1 - Q_1)(1 - Q_2) f, eq. (7.1), for 0 <= Q_i < 1, else 0 (a slipping grasp).

    quality_contacts (T, 2); tightness f (T,), by default F_ob [N].
    """
    margin = np.maximum(1.0 - quality_contacts, 0.0)
    return np.multiply.reduce(margin, axis=-1) * tightness
