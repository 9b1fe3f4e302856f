r"""The probability of slip, P(Q_i >= 1), under what calibration knows (3.16-3.22, 4.1-4.2; doc/uncertainty.md).

For a fixed local wrench (f_t, m_n, lambda_n) the friction use (3.22) is

    Q_i = (f_t / (mu N))^2 + (m_n / (kappa_k mu a N))^2,   N = lambda_n + F_ob(dd),  a = c N^gamma,

so Q_i >= 1 exactly when mu <= g(theta) = mu_0 sqrt(Q_i): the friction the
wrench needs, a function of the grip polynomial p_ob, c, gamma and, through
the wrench (every term of the object's wrench is proportional to m_b), the
mass. With h = g - mu,

    P(slip) = P(h >= 0) = Phi((sqrt(Q_i) - 1) / sigma_h),

sigma_h^2 = J Sigma J^T over theta = (mu, p_ob, c, gamma, m_b), J the
gradient of h / mu_0 at the calibrated values. h is linear in mu, so with mu
the only uncertain parameter (the usual case: 4.2.1's pull test is the
loosest fit) this is exact; the other parameters enter to first order.
sigma = 0 (no uncertainty known) gives P = 1 at Q_i >= 1 and 0 below, the
monitor's slip flag.
"""

import math
from types import SimpleNamespace

import numpy as np
from scipy import special

from slip_monitor.model.friction import _polynomial_force
from slip_monitor.model.params import object_width
from slip_monitor.model.uncertainty import force_poly_key
from slip_monitor.model.vectors import compiled

SQRT2 = math.sqrt(2.0)
# Halvings of (0, width) that find the squeeze behind a grip force: 2^-50 of 5 cm is 4e-17 m.
SQUEEZE_BISECTIONS = 50


def parameter_keys(params):
    """The dotted keys of theta, in the compiled core's order: mu, p_ob (highest power first), c, gamma, m_b."""
    return ('friction.mu', *(force_poly_key(i) for i in range(len(params.object.force_poly))),
            'friction.contact_radius_c', 'friction.contact_radius_gamma', 'object.mass')


def parameter_covariance(params, uncertainty):
    """(K, K) covariance of theta = parameter_keys(params), zero where nothing is known."""
    return np.ascontiguousarray(uncertainty.covariance(parameter_keys(params)))


class SlipProbability:
    """P(slip) of model runs for one Params and Uncertainty, its constants built once (the live path's per-sample cost).

    known: False when no uncertainty is known; P is then the slip flag Q_i >= 1 as 0.0 or 1.0. The
    patch law (power_law or fixed) and the grip source (polynomial, constant, measured) set which
    parameters Q_i depends on. For friction.limit 'limit_surface' Q_i is the ellipsoid's times a
    factor of the direction of (f_t / f_t,max, m_n / m_n,max), which mu does not change: P stays
    exact in mu, and the other parameters' first-order terms hold that direction's factor fixed.
    """

    def __init__(self, params, uncertainty):
        self.known = uncertainty.known
        friction = params.friction
        self._force_poly = np.asarray(params.object.force_poly, dtype=float)
        self._covariance = parameter_covariance(params, uncertainty)
        power_law = friction.patch == 'power_law'
        # The squeeze behind a polynomial grip enters only p_ob's terms: without their covariance it is not sought.
        degree = len(params.object.force_poly)
        polynomial = (not params.gripper.grip_force.force_controlled
                      and bool(np.any(self._covariance[1:1 + degree])))
        # One array of scalars: each argument of a compiled call costs the live path a microsecond.
        self._scalars = np.array([friction.mu, friction.contact_radius_c if power_law else 0.0,
                                  friction.contact_radius_gamma if power_law else 0.0, params.object.mass,
                                  float(power_law), float(polynomial), object_width(params.object)])

    def __call__(self, result):
        """(P, sigma_Q, sigma_h), each (T, 2), of a GraspResult (its friction state; any object with its fields).

        sigma_h: the spread of h / mu_0 = sqrt(Q_i) - mu / mu_0, so that P = Phi((sqrt(Q_i) - 1) / sigma_h).
        """
        if not self.known:
            # What the core gives without a covariance: the slip flag, a lost grasp (non-finite Q_i) slipping.
            quality = np.asarray(result.quality_contacts, dtype=float)
            zeros = np.zeros(quality.shape)
            return np.where(~np.isfinite(quality) | (quality >= 1.0), 1.0, 0.0), zeros, zeros.copy()
        # Contiguous float arrays always: one compiled signature, loaded by warm_up, never compiled in the sample path.
        fields = (result.grip_force, result.normal_force, result.tangential_force, result.torsion, result.f_t_max,
                  result.m_n_max, result.quality_contacts)
        return _slip_probability(*(np.ascontiguousarray(x, dtype=float) for x in fields), self._force_poly,
                                 self._covariance, self._scalars)

    def warm_up(self):
        """Load the compiled core now (a held sample with no load), not at the first sample."""
        still = np.ones((1, 2))
        state = SimpleNamespace(grip_force=np.ones(1), normal_force=still, tangential_force=0 * still,
                                torsion=0 * still, f_t_max=still, m_n_max=still, quality_contacts=0 * still)
        return self(state)


def slip_probability(result, params, uncertainty):
    """P(Q_i >= 1) and the first-order standard deviation of Q_i (3.22) under uncertainty, per sample and contact.

    :param result: GraspResult of a model run with params
    :param uncertainty: slip_monitor.model.uncertainty.Uncertainty
    :return: (P, sigma_Q, sigma_h), each (T, 2), as :meth:`SlipProbability.__call__`; where the grasp is
        lost (Q_i = inf) P = 1 and both spreads 0
    """
    return SlipProbability(params, uncertainty)(result)


def quality_target(max_probability, spread):
    """The Q_i at which P(slip) = max_probability for the spread sigma_h: (1 + Phi^-1(p) sigma_h)^2.

    P(slip) <= max_probability exactly when Q_i <= this, at that spread (at spread 0: 1, the slip
    boundary); 0 when the spread is so wide that no load keeps P that low.

    >>> round(quality_target(0.5, 0.02), 12), round(quality_target(0.02275, 0.05), 4)   # z = 0; z = -2
    (1.0, 0.81)
    """
    if not (isinstance(max_probability, (int, float)) and 0.0 < max_probability < 1.0):
        raise ValueError(f'max_probability={max_probability!r}; expected 0 < max_probability < 1')
    root = 1.0 + float(special.ndtri(max_probability)) * float(spread)
    return root * root if root > 0.0 else 0.0


@compiled
def _squeeze_of(force, force_poly, width):
    """The squeeze dd in (0, width) [m] with F_ob(dd) = force (4.3), by bisection; 0 for no force.

    The model's own grip force gives back the squeeze it was computed at: calibration keeps F_ob
    increasing over the measured range, so the root is that one.
    """
    if not force > 0.0:
        return 0.0
    lo, hi = 0.0, width
    for _ in range(SQUEEZE_BISECTIONS):
        middle = 0.5 * (lo + hi)
        if _polynomial_force(middle, force_poly) < force:
            lo = middle
        else:
            hi = middle
    return 0.5 * (lo + hi)


@compiled
def _normal_cdf(z):
    return 0.5 * math.erfc(-z / SQRT2)


@compiled
def _slip_probability(grip, normal, tangential, torsion, f_t_max, m_n_max, quality, force_poly, covariance, scalars):
    """P(slip), sigma_Q and sigma_h (T, 2) of one model run's friction state; theta as parameter_keys.

    scalars: (mu, c, gamma, m_b, power-law patch 1/0, polynomial grip 1/0, the object's width [m]).
    """
    mu, c, gamma, mass = scalars[0], scalars[1], scalars[2], scalars[3]
    power_law, polynomial = scalars[4] > 0.0, scalars[5] > 0.0
    degree = force_poly.size
    squeeze = np.zeros(grip.size)
    if polynomial:
        for k in range(grip.size):
            squeeze[k] = _squeeze_of(grip[k], force_poly, scalars[6])
    samples = normal.shape[0]
    probability = np.empty((samples, 2))
    sigma_q = np.zeros((samples, 2))
    sigma_h = np.zeros((samples, 2))
    gradient = np.zeros(covariance.shape[0])
    for k in range(samples):
        for i in range(2):
            q = quality[k, i]
            if not math.isfinite(q):
                probability[k, i] = 1.0
                continue
            n = normal[k, i]
            q_force = (tangential[k, i] / f_t_max[k, i]) ** 2 if q > 0.0 else 0.0
            q_torsion = (torsion[k, i] / m_n_max[k, i]) ** 2 if q > 0.0 else 0.0
            root = math.sqrt(q)
            ellipsoid = q_force + q_torsion
            # d sqrt(Q) = dQ / (2 sqrt(Q)); no load needs no friction. The limit surface's Q is the
            # ellipsoid's times a factor of the load's direction (1 for the ellipsoid), held fixed here.
            half = 0.5 / root * (q / ellipsoid) if root > 0.0 and ellipsoid > 0.0 else 0.0
            dq_dn = -(2.0 * q_force + (2.0 + 2.0 * gamma) * q_torsion) / n   # a fixed pad: gamma = 0
            gradient[0] = -1.0 / mu                         # h / mu_0 = sqrt(Q) - mu / mu_0
            for j in range(degree):                         # dN/dp_j = dd^(degree - j), F_ob linear in p_ob (4.3)
                active = polynomial and squeeze[k] > 0.0
                gradient[1 + j] = half * dq_dn * squeeze[k] ** (degree - j) if active else 0.0
            gradient[1 + degree] = half * (-2.0 * q_torsion / c) if power_law else 0.0
            gradient[2 + degree] = half * (-2.0 * q_torsion * math.log(n)) if power_law else 0.0
            # Every wrench term scales with m_b; N's share from lambda_n does, F_ob's does not.
            gradient[3 + degree] = half * (2.0 * ellipsoid + dq_dn * (n - grip[k])) / mass
            variance = 0.0
            for a in range(gradient.size):
                for b in range(gradient.size):
                    variance += gradient[a] * covariance[a, b] * gradient[b]
            if variance > 0.0:
                sigma_h[k, i] = math.sqrt(variance)
                probability[k, i] = _normal_cdf((root - 1.0) / sigma_h[k, i])
                # sqrt(Q) with mu free is g / mu: its mu-slope is -sqrt(Q) / mu_0, the others as above.
                gradient[0] = -root / mu
                spread = 0.0
                for a in range(gradient.size):
                    for b in range(gradient.size):
                        spread += gradient[a] * covariance[a, b] * gradient[b]
                sigma_q[k, i] = 2.0 * root * math.sqrt(spread)
            else:
                probability[k, i] = 1.0 if q >= 1.0 else 0.0
    return probability, sigma_q, sigma_h
