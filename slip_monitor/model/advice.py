"""Grip advice in the gripper's own terms: the gap or the force that keeps both contacts under a target Q_i.

Position-controlled soft object (gripper.grip_force.source 'polynomial'):
the widest finger gap, below. Force-controlled gripper ('constant' or
'measured'): the least grip force F with every Q_i <= target, bounded by
gripper.grip_force.max_force, found by bisection on F (Q_i falls as F
grows: N_i = lambda_i,fx + F raises both f_t,max and m_n,max), to within
FORCE_TOLERANCE of F; the answer's gap is NaN (no gap to command).

The thesis's outlook (Ch. 7) suggests using the friction ellipsoids online
to vary the grip. At the current contact wrench lambda (held fixed: the QP
answer does not depend on the grip force, and the small change of contact
geometry and inertia with q_7 is ignored), the gap q_7 enters only through
the grip force, N_i(q_7) = lambda_i,fx + F_ob(d_e - q_7) (4.3), and with it
f_t,max = mu N_i (3.16) and m_n,max (3.20). The advice is the *widest* gap,
i.e. the gentlest grip, whose Q_i (3.22) are all at or below the target.
Gaps are searched in (0, d_e): at d_e itself the fingers do not squeeze and
the monitor reports the grasp lost (Q_i = inf), so d_e is never advised;
when the wrench alone meets the target, the answer is the widest gap the
search resolves below d_e (the lightest touch).
"""

import math
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np

from slip_monitor.model.friction import GRIP_SOURCES, contact_friction, contact_friction_constants, grip_force
from slip_monitor.model.params import with_grip_force
from slip_monitor.model.probability import SlipProbability, quality_target
from slip_monitor.model.vectors import compiled

MEASURED = GRIP_SOURCES['measured']

# Gaps tried across (0, d_e), then across each refined bracket [lo, hi),
# hi excluded (infeasible, or d_e). F_ob of a fitted polynomial need not be
# monotone over the whole range; the first grid finds the widest feasible
# stretch, and every further grid narrows its upper edge 64-fold. Grids
# rather than brentq: one vectorised evaluation a level costs the monitor
# far less than a dozen scalar ones (it runs online), and each level is one
# compiled call (contact_friction), not a chain of small numpy ones.
GRID_POINTS = 64
# Upper edge to within 0.2 um (52.7 mm / 65 / 64^2), below what a gripper
# resolves (the PG 70 positions to 10 um); the feasible end is returned.
REFINEMENTS = 2
# Force mode: the bisection stops when the bracket is this fraction of the force (0.01 %), far below
# what a force-controlled gripper resolves; without max_force the search tops out at FORCE_CEILING [N],
# the schema's largest force.
FORCE_TOLERANCE = 1e-4
FORCE_CEILING = 1e4
# A probability target is met through a Q_i target, re-derived from the spread at each answer: the
# spread moves little with the grip, so a few rounds settle it (doc/uncertainty.md).
PROBABILITY_ROUNDS = 4


@dataclass(frozen=True)
class GripAdvice:
    """Answer of :func:`grip_advice`.

    gap: advised finger gap q_7 [m] (nan when none suffices, and in force
    mode); feasible: the target can be met; grip_force: F_ob at that gap, or
    the least grip force (force mode) [N]; quality_contacts: (Q_1, Q_2)
    there; reason: one line saying why when not feasible, or what limited
    the answer.
    """

    gap: float
    feasible: bool
    grip_force: float
    quality_contacts: tuple
    reason: str


def quality_at_gaps(gaps, lam, params):
    """Q_i (3.22) at the fixed local wrenches lam (2, 4) for finger gaps (G,) [m] -> (G, 2).

    lam: (f_x, f_y, f_z, tau_x) per contact in its frame, before the grip
    force (GraspResult.lam of one sample). Q_i = inf at a gap that squeezes
    nothing, as the monitor reports it.
    """
    gaps = np.array(gaps, dtype=float).reshape(-1)
    return _quality_at_gaps(gaps, _wrench_copy(lam), *contact_friction_constants(params))


def quality_at_forces(forces, lam, params):
    """Q_i (3.22) at the fixed local wrenches lam (2, 4) for grip forces (G,) [N] -> (G, 2), at a squeezing gap."""
    forces = np.array(forces, dtype=float).reshape(-1)
    return _quality_at_forces(forces, _wrench_copy(lam), *contact_friction_constants(params)[1:])


def _wrench_copy(lam):
    return np.array(np.broadcast_to(np.asarray(lam, dtype=float), (2, 4)))  # a copy, not a view, for numba


def _advice(gap, lam, params, reason):
    quality = quality_at_gaps([gap], lam, params)[0]
    grip = float(grip_force([gap], params)[0])
    return GripAdvice(gap=float(gap), feasible=True, grip_force=grip,
                      quality_contacts=tuple(float(x) for x in quality), reason=reason)


def grip_advice(lam, params, target):
    """The gentlest grip whose Q_1 and Q_2 are both <= target at the wrench lam: a gap, or a force.

    :param lam: (2, 4) local contact wrenches before the grip force [N, N m].
    :param params: Params (object, gripper.grip_force, friction).
    :param target: the margin, 0 < target < 1 (Q_i = 1 is slip).
    :return: :class:`GripAdvice`. Source 'polynomial': the widest finger gap
        in (0, d_e); ``feasible`` False, gap nan, when even the tightest gap
        tried (d_e / (GRID_POINTS + 1)) leaves a Q_i above target. Sources
        'constant' and 'measured': the least grip force (:func:`force_advice`).

    Level static hold of the thesis's ball (lambda_i = (0, m g / 2, 0, 0)),
    target 0.25: F_ob = m g / (2 mu sqrt(0.25)) = 2.109 N, which the force
    polynomial (4.6) reaches at d_e - q_7 = 4.98 mm, so gap = 47.72 mm.
    """
    if not (isinstance(target, (int, float)) and 0.0 < target < 1.0):
        raise ValueError(f'target={target!r}; expected 0 < target < 1')
    lam = np.asarray(lam, dtype=float)
    if lam.shape != (2, 4) or not np.all(np.isfinite(lam)):
        raise ValueError(f'lam.shape={lam.shape}; expected (2, 4) finite local wrenches')
    if params.gripper.grip_force.force_controlled:
        return force_advice(lam, params, target)
    diameter = params.object.width_m
    constants = contact_friction_constants(params)
    lo, hi, tightest = _widest_gap(lam.copy(), float(target), GRID_POINTS, REFINEMENTS, *constants)
    if math.isnan(lo):
        return GripAdvice(gap=math.nan, feasible=False, grip_force=math.nan, quality_contacts=(math.nan, math.nan),
                          reason=f'no gap in (0, d_e={diameter:g} m) brings both Q_i to <= {target:g}; the '
                                 f'tightest tried, {diameter / (GRID_POINTS + 1):.4g} m, leaves max Q_i = '
                                 f'{tightest:.3g}')
    reason = f'widest gap with max Q_i <= {target:g}'
    if hi == diameter:
        reason += ': the wrench alone meets it, so the lightest touch below d_e holds'
    return _advice(lo, lam, params, reason)


def force_advice(lam, params, target):
    """Least grip force F in (0, max_force] whose Q_1 and Q_2 are both <= target at the wrench lam (2, 4).

    Static hold of a box lambda_i = (0, m g / 2, 0, 0) with the ellipsoid:
    Q_i = (m g / (2 mu F))^2 <= target gives F = m g / (2 mu sqrt(target)).
    Infeasible (grip_force nan) when max_force (or FORCE_CEILING) leaves a
    Q_i above target.
    """
    force, reason = least_force(np.asarray(lam, dtype=float)[None], params, target)
    if math.isnan(force):
        return GripAdvice(gap=math.nan, feasible=False, grip_force=math.nan, quality_contacts=(math.nan, math.nan),
                          reason=reason)
    quality = quality_at_forces([force], lam, params)[0]
    return GripAdvice(gap=math.nan, feasible=True, grip_force=float(force),
                      quality_contacts=tuple(float(x) for x in quality),
                      reason=f'least grip force with max Q_i <= {target:g}')


def _state_at(advice, lam, params):
    """The friction state (GraspResult fields) of lam (2, 4) under an advised grip, and the Params it holds for."""
    if not params.gripper.grip_force.force_controlled:
        gap, at = advice.gap, params
    else:
        # The advised force as the set force, at a gap that squeezes.
        gap, at = 0.0, with_grip_force(params, source='constant', force=advice.grip_force, max_force=0.0)
    grip, normal, tangential, torsion, f_t_max, m_n_max, quality, _, _ = contact_friction(
        np.array(lam, dtype=float).reshape(1, 2, 4), np.array([gap]), np.full(1, np.nan),
        *contact_friction_constants(at))
    state = SimpleNamespace(grip_force=grip, normal_force=normal, tangential_force=tangential, torsion=torsion,
                            f_t_max=f_t_max, m_n_max=m_n_max, quality_contacts=quality)
    return state, at


def probability_advice(lam, params, uncertainty, max_probability):
    """The gentlest grip whose P(slip) (slip_monitor.model.probability) is <= max_probability at both contacts.

    :func:`grip_advice` with the Q_i target :func:`quality_target` gives for the spread sigma_h at
    the previous answer (mu's alone to start), for PROBABILITY_ROUNDS rounds. The answer's reason
    states the P(slip) it reaches, which the last round's spread may leave a little above the target.
    Without a known uncertainty the target is Q_i < 1 itself, so use grip_advice with a margin.
    """
    mu = uncertainty.covariance(('friction.mu',))[0, 0]
    spread = math.sqrt(mu) / params.friction.mu
    advice = None
    for _ in range(PROBABILITY_ROUNDS):
        target = min(quality_target(max_probability, spread), 1.0 - FORCE_TOLERANCE)
        if target <= 0.0:
            return GripAdvice(gap=math.nan, feasible=False, grip_force=math.nan,
                              quality_contacts=(math.nan, math.nan),
                              reason=f'the uncertainty is too wide for P(slip) <= {max_probability:g} at any grip')
        advice = grip_advice(lam, params, target)
        if not advice.feasible:
            return advice
        state, at = _state_at(advice, lam, params)
        probability, _, spreads = SlipProbability(at, uncertainty)(state)
        spread = float(spreads.max())
    return replace(advice, reason=f'{advice.reason} (Q_i target {target:.4g}): P(slip) '
                                  f'{float(probability.max()):.3g} <= {max_probability:g} asked')


@compiled
def _tiled(lam, count):
    """The same lam (2, 4) count times: contact_friction takes one wrench per sample."""
    tiled = np.empty((count, 2, 4))
    for k in range(count):
        tiled[k] = lam
    return tiled


@compiled
def _quality_at_gaps(gaps, lam, source, width, force_poly, force, mu, c, gamma, kappa, limit):
    """Q_i (3.22) at the fixed local wrenches lam (2, 4) for each of the gaps (G,) [m] -> (G, 2), compiled."""
    return contact_friction(_tiled(lam, gaps.size), gaps, np.full(gaps.size, np.nan), source, width, force_poly, force,
                            mu, c, gamma, kappa, limit)[6]


@compiled
def _quality_at_forces(forces, lam, width, force_poly, force, mu, c, gamma, kappa, limit):
    """Q_i (3.22) at the fixed local wrenches lam (2, 4) for each grip force (G,) [N] -> (G, 2), compiled.

    The forces go in as readings of source 'measured' at a gap that squeezes (0).
    """
    return contact_friction(_tiled(lam, forces.size), np.zeros(forces.size), forces, MEASURED, width, force_poly,
                            force, mu, c, gamma, kappa, limit)[6]


def least_force(lams, params, target):
    """Least grip force F [N] with every Q_i <= target at all the wrenches lams (T, 2, 4), and a reason.

    Bounded by gripper.grip_force.max_force (FORCE_CEILING when 0); F is
    nan, the reason saying why, when the bound does not suffice.
    """
    grip = params.gripper.grip_force
    ceiling = grip.max_force if grip.max_force > 0.0 else FORCE_CEILING
    lams = np.ascontiguousarray(lams, dtype=float)
    force, worst = _least_force(lams, float(target), ceiling, FORCE_TOLERANCE, *contact_friction_constants(params)[1:])
    if math.isnan(force):
        limit = f'max_force={ceiling:g} N' if grip.max_force > 0.0 else f'{ceiling:g} N'
        return force, f'no grip force up to {limit} brings every Q_i to <= {target:g}: max Q_i = {worst:.3g} there'
    return force, f'least grip force with max Q_i <= {target:g}'


@compiled
def _worst_at_force(lams, grip, width, force_poly, force, mu, c, gamma, kappa, limit):
    """The largest Q_i over all samples and contacts of the wrenches lams (T, 2, 4) held with grip force grip [N]."""
    samples = lams.shape[0]
    quality = contact_friction(lams, np.zeros(samples), np.full(samples, grip), MEASURED, width, force_poly, force,
                               mu, c, gamma, kappa, limit)[6]
    return quality.max()


@compiled
def _least_force(lams, target, ceiling, tolerance, width, force_poly, force, mu, c, gamma, kappa, limit):
    """Bisection of :func:`least_force`, compiled: (least force meeting target [N] or nan, max Q_i at the ceiling)."""
    constants = (width, force_poly, force, mu, c, gamma, kappa, limit)
    worst = _worst_at_force(lams, ceiling, *constants)
    if not worst <= target:
        return np.nan, worst
    lo, hi = 0.0, ceiling   # no force holds nothing (Q_i = inf): lo is infeasible, hi feasible
    while hi - lo > tolerance * hi:
        middle = 0.5 * (lo + hi)
        if _worst_at_force(lams, middle, *constants) <= target:
            hi = middle
        else:
            lo = middle
    return hi, worst


@compiled
def _worst_quality(gaps, lam, source, width, force_poly, force, mu, c, gamma, kappa, limit):
    """max(Q_1, Q_2) (3.22) at the fixed local wrenches lam (2, 4) for each of the gaps (G,) [m]."""
    quality = _quality_at_gaps(gaps, lam, source, width, force_poly, force, mu, c, gamma, kappa, limit)
    return np.maximum(quality[:, 0], quality[:, 1])


@compiled
def _last_at_most(values, bound):
    """Index of the last value <= bound, -1 if none."""
    for k in range(values.size - 1, -1, -1):
        if values[k] <= bound:
            return k
    return -1


@compiled
def _widest_gap(lam, target, grid_points, refinements, source, diameter, force_poly, force, mu, c, gamma, kappa,
                limit):
    """The search of :func:`grip_advice`, compiled: (widest feasible gap [m], upper edge, tightest max Q_i).

    The gap is nan if none is feasible; the upper edge is the bracket's
    (infeasible, or d_e); the last is max Q_i at the tightest gap tried.
    """
    gaps = diameter * np.arange(1, grid_points + 1) / (grid_points + 1)
    constants = (source, diameter, force_poly, force, mu, c, gamma, kappa, limit)
    worst = _worst_quality(gaps, lam, *constants)
    last = _last_at_most(worst, target)
    if last < 0:
        return np.nan, np.nan, worst[0]
    lo = gaps[last]
    hi = gaps[last + 1] if last + 1 < grid_points else diameter
    for _ in range(refinements):
        # Inside the bracket Q_i grows with the gap (less squeeze), so the feasible points come first; the
        # first, lo, is feasible already.
        grid = lo + (hi - lo) * np.arange(grid_points) / grid_points
        last = _last_at_most(_worst_quality(grid, lam, *constants), target)
        lo, hi = grid[last], grid[last + 1] if last + 1 < grid_points else hi
    return lo, hi, worst[0]
