"""Grip advice: the finger gap that keeps both contacts under a target quality (3.22, 4.3, 7.1).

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
from dataclasses import dataclass

import numpy as np

from slip_monitor.model.friction import contact_friction, contact_friction_constants, object_force
from slip_monitor.model.vectors import compiled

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


@dataclass(frozen=True)
class GripAdvice:
    """Answer of :func:`grip_advice`.

    gap: advised finger gap q_7 [m] (nan when none suffices); feasible: a gap
    in (0, d_e) meets the target; grip_force: F_ob at that gap [N];
    quality_contacts: (Q_1, Q_2) there; reason: one line saying why when not
    feasible, or what limited the gap.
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
    lam = np.array(np.broadcast_to(np.asarray(lam, dtype=float), (2, 4)))  # a copy, not a view, for numba
    return _quality_at_gaps(gaps, lam, *contact_friction_constants(params))


def _advice(gap, lam, params, reason):
    quality = quality_at_gaps([gap], lam, params)[0]
    grip = float(object_force([gap], params.object.diameter, params.object.force_poly)[0])
    return GripAdvice(gap=float(gap), feasible=True, grip_force=grip,
                      quality_contacts=tuple(float(x) for x in quality), reason=reason)


def grip_advice(lam, params, target):
    """Widest finger gap in (0, d_e) whose Q_1 and Q_2 are both <= target, at the wrench lam.

    :param lam: (2, 4) local contact wrenches before the grip force [N, N m].
    :param params: Params (object.diameter, object.force_poly, friction).
    :param target: the margin, 0 < target < 1 (Q_i = 1 is slip).
    :return: :class:`GripAdvice`; ``feasible`` False, gap nan, when even the
        tightest gap tried (d_e / (GRID_POINTS + 1)) leaves a Q_i above target.

    Level static hold of the thesis's ball (lambda_i = (0, m g / 2, 0, 0)),
    target 0.25: F_ob = m g / (2 mu sqrt(0.25)) = 2.109 N, which the force
    polynomial (4.6) reaches at d_e - q_7 = 4.98 mm, so gap = 47.72 mm.
    """
    if not (isinstance(target, (int, float)) and 0.0 < target < 1.0):
        raise ValueError(f'target={target!r}; expected 0 < target < 1')
    lam = np.asarray(lam, dtype=float)
    if lam.shape != (2, 4) or not np.all(np.isfinite(lam)):
        raise ValueError(f'lam.shape={lam.shape}; expected (2, 4) finite local wrenches')
    diameter = params.object.diameter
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


@compiled
def _quality_at_gaps(gaps, lam, diameter, force_poly, mu, c, gamma, kappa):
    """Q_i (3.22) at the fixed local wrenches lam (2, 4) for each of the gaps (G,) [m] -> (G, 2), compiled."""
    # contact_friction takes one wrench per gap: the same lam G times.
    tiled = np.empty((gaps.size, 2, 4))
    for k in range(gaps.size):
        tiled[k] = lam
    return contact_friction(tiled, gaps, diameter, force_poly, mu, c, gamma, kappa)[6]


@compiled
def _worst_quality(gaps, lam, diameter, force_poly, mu, c, gamma, kappa):
    """max(Q_1, Q_2) (3.22) at the fixed local wrenches lam (2, 4) for each of the gaps (G,) [m]."""
    quality = _quality_at_gaps(gaps, lam, diameter, force_poly, mu, c, gamma, kappa)
    return np.maximum(quality[:, 0], quality[:, 1])


@compiled
def _last_at_most(values, bound):
    """Index of the last value <= bound, -1 if none."""
    for k in range(values.size - 1, -1, -1):
        if values[k] <= bound:
            return k
    return -1


@compiled
def _widest_gap(lam, target, grid_points, refinements, diameter, force_poly, mu, c, gamma, kappa):
    """The search of :func:`grip_advice`, compiled: (widest feasible gap [m], upper edge, tightest max Q_i).

    The gap is nan if none is feasible; the upper edge is the bracket's
    (infeasible, or d_e); the last is max Q_i at the tightest gap tried.
    """
    gaps = diameter * np.arange(1, grid_points + 1) / (grid_points + 1)
    worst = _worst_quality(gaps, lam, diameter, force_poly, mu, c, gamma, kappa)
    last = _last_at_most(worst, target)
    if last < 0:
        return np.nan, np.nan, worst[0]
    lo = gaps[last]
    hi = gaps[last + 1] if last + 1 < grid_points else diameter
    for _ in range(refinements):
        # Inside the bracket Q_i grows with the gap (less squeeze), so the feasible points come first; the
        # first, lo, is feasible already.
        grid = lo + (hi - lo) * np.arange(grid_points) / grid_points
        last = _last_at_most(_worst_quality(grid, lam, diameter, force_poly, mu, c, gamma, kappa), target)
        lo, hi = grid[last], grid[last + 1] if last + 1 < grid_points else hi
    return lo, hi, worst[0]
