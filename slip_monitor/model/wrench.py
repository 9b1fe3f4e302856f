"""Local contact wrenches from the total one: QP (3.15) of thesis 3.5.1.

    min lambda^T lambda  subject to  G lambda = w,  lambda_i,fx >= 0

Gauss's principle of least constraint picks the smallest wrenches that
produce w; only the contact normals are bounded (lb of 3.8.4), so friction
never makes the problem infeasible. Two solvers that must agree:

- exact_contact_wrenches: the min-norm solution lambda* = G^+ w plus the
  smallest correction inside the null space of G that makes the bounded
  normals non-negative, found by trying the four sets of active bounds,
  batched over samples, for any G; exact_contact_wrench: the same without
  forming G, for the gripper's two soft contacts, one sample at a time
  (compiled; exact_two_soft_contact_wrenches runs it over a log).
- OsqpContactWrenches: the same QP with OSQP, warm-started from the
  previous sample as the thesis warm-starts quadprog.
"""

import numpy as np
import scipy.sparse as sp

from slip_monitor.model import vectors as vec
from slip_monitor.model.grasp import contact, grasp_gram, grasp_transpose_apply, gram_solve
from slip_monitor.model.vectors import compiled

NORMAL_ROWS = (0, 4)  # lambda_1,fx and lambda_2,fx in lambda (8,)
FEASIBILITY_TOL = 1e-12  # N: how negative a bounded normal may be from round-off


@compiled
def _with_step(lam, mu, column):
    out = np.empty(lam.size)
    for j in range(lam.size):
        out[j] = lam[j] + mu * column[j]
    return out


@compiled
def smallest_feasible_correction(lam_star, P):
    """Add the smallest null-space step that makes both bounded normals >= 0, for one sample.

    lam_star (m,): min-norm solution G^+ w; P (2, m): the columns of the
    null-space projector P = I - G^+ G at the two bounded entries.
    With lambda = lambda* + P y the objective is |lambda*|^2 + |P y|^2, so the
    answer is the smallest step satisfying the bounds. For an active set A the
    step is P E_A (E_A^T P E_A)^{-1} (-lambda*_A), with KKT multipliers
    mu_A = -(E_A^T P E_A)^{-1} lambda*_A >= 0; the QP is strictly convex, so
    one of the four sets {}, {1}, {2}, {1, 2} is feasible, tried in that order.
    Returns lambda (m,), NaNs when none is (a rank-deficient G).
    """
    b0, b1 = lam_star[NORMAL_ROWS[0]], lam_star[NORMAL_ROWS[1]]
    solution = np.full(lam_star.size, np.nan)
    if b0 >= -FEASIBILITY_TOL and b1 >= -FEASIBILITY_TOL:
        solution = lam_star.copy()
    else:
        for k in range(2):
            pivot = P[k, NORMAL_ROWS[k]]
            mu = -lam_star[NORMAL_ROWS[k]] / pivot if pivot > FEASIBILITY_TOL else -1.0
            trial = _with_step(lam_star, mu, P[k])
            if mu >= -FEASIBILITY_TOL and trial[NORMAL_ROWS[1 - k]] >= -FEASIBILITY_TOL:
                solution = trial
                break
        # Both bounds active; for two opposed normals the squeeze is their only
        # null-space direction, so P_bb is singular and this set never applies.
        p11, p12, p22 = P[0, NORMAL_ROWS[0]], P[1, NORMAL_ROWS[0]], P[1, NORMAL_ROWS[1]]
        determinant = p11 * p22 - p12 * p12
        if np.isnan(solution[0]) and abs(determinant) > FEASIBILITY_TOL:
            mu1, mu2 = (-p22 * b0 + p12 * b1) / determinant, (p12 * b0 - p11 * b1) / determinant
            if mu1 >= -FEASIBILITY_TOL and mu2 >= -FEASIBILITY_TOL:
                solution = _with_step(_with_step(lam_star, mu1, P[0]), mu2, P[1])
    for row in NORMAL_ROWS:
        solution[row] = max(solution[row], 0.0)
    return solution


def checked_wrenches(lam, wrench):
    """The exact solver's lambda (T, 8) as it is, or ValueError naming the first sample it found none for."""
    bad = np.flatnonzero(np.isnan(lam[:, 0]))
    if bad.size:
        raise ValueError(f'QP (3.15) has no solution with both normals >= 0 at sample {bad[0]} '
                         f'(w={np.asarray(wrench)[bad[0]].tolist()}); is G rank-deficient?')
    return lam


@compiled
def _corrections(lam_star, P):
    out = np.empty_like(lam_star)
    for k in range(lam_star.shape[0]):
        out[k] = smallest_feasible_correction(lam_star[k], P[k])
    return out


def exact_contact_wrenches(G, wrench):
    """Solve QP (3.15) exactly for every sample, any grasp matrix G (T, 6, 8); wrench w (T, 6) -> lambda (T, 8)."""
    G = np.asarray(G, dtype=float)
    GGt = G @ np.swapaxes(G, -1, -2)
    rhs = np.concatenate([np.asarray(wrench, dtype=float)[..., None], G[:, :, NORMAL_ROWS]], axis=-1)
    solved = np.linalg.solve(GGt, rhs)
    lam_star = np.einsum('tij,ti->tj', G, solved[..., 0])
    P_cols = -np.einsum('tij,tik->tjk', G, solved[..., 1:])
    P_cols[:, NORMAL_ROWS, [0, 1]] += 1.0
    return checked_wrenches(_corrections(lam_star, np.ascontiguousarray(np.swapaxes(P_cols, 1, 2))), wrench)


@compiled
def exact_contact_wrench(arm, p, force, torque):
    """QP (3.15) exactly for one sample of the gripper's two soft contacts, without forming G.

    arm: one arm row (grasp.py); p: object CoM; force, torque: the total
    contact wrench w at p (vectors). lambda* = G^T (G G^T)^{-1} w; G e_b for
    a bounded normal is the unit wrench (x_b, r_b x x_b) of that contact's
    normal force, so the null-space projector's columns there are
    P e_b = e_b - G^T (G G^T)^{-1} G e_b. Returns lambda (8,) (NaNs: see
    smallest_feasible_correction).
    """
    gram = grasp_gram(arm, p)
    lam_star = np.array(grasp_transpose_apply(arm, p, *gram_solve(gram, force, torque)))
    P = np.empty((2, lam_star.size))
    for k in range(2):
        c, x, _, _, _ = contact(arm, k)
        P[k] = -np.array(grasp_transpose_apply(arm, p, *gram_solve(gram, x, vec.cross(vec.sub(c, p), x))))
        P[k, NORMAL_ROWS[k]] += 1.0
    return smallest_feasible_correction(lam_star, P)


@compiled
def exact_all(arms, p_wo, wrench):
    """exact_contact_wrench for every sample, compiled: arms (T, ARM_WIDTH), p_wo (T, 3), wrench (T, 6) -> (T, 8)."""
    out = np.empty((arms.shape[0], 8))
    for k in range(arms.shape[0]):
        out[k] = exact_contact_wrench(arms[k], vec.at(p_wo[k], 0), vec.at(wrench[k], 0), vec.at(wrench[k], 3))
    return out


def exact_two_soft_contact_wrenches(arms, p_wo, wrench):
    """exact_contact_wrench for every sample: arms (T, ARM_WIDTH), p_wo (T, 3), wrench (T, 6) -> lambda (T, 8)."""
    return checked_wrenches(exact_all(arms, p_wo, wrench), wrench)


class OsqpContactWrenches:
    """QP (3.15) with OSQP, warm-started from the previous sample (3.8.4).

    One solver object per stream: call :meth:`solve` sample by sample.
    eps: OSQP's absolute and relative tolerance; with polishing the answer
    matches the exact solver to about 1e-8 N.
    """

    def __init__(self, n_wrench=8, bounded=NORMAL_ROWS, eps=1e-10, max_iter=20000):
        self._m = n_wrench
        self._bounded = tuple(bounded)
        # A = [G; E_b]: G stored dense in CSC order so Ax updates keep the pattern.
        rows, cols = [], []
        for j in range(n_wrench):
            rows += list(range(6))
            cols += [j] * 6
            if j in self._bounded:
                rows.append(6 + self._bounded.index(j))
                cols.append(j)
        values = np.ones(len(rows))
        self._A = sp.csc_matrix((values, (rows, cols)), shape=(6 + len(self._bounded), n_wrench))
        self._A.sort_indices()
        self._g_slots = np.array([k for k in range(len(self._A.data)) if self._A.indices[k] < 6])
        try:  # optional: only simulation.wrench_solver osqp needs it, and rosdep has no key for it
            import osqp
        except ImportError:
            raise ImportError('simulation.wrench_solver: osqp needs the osqp package: pip install osqp') from None
        self._solver = osqp.OSQP()
        self._solver.setup(P=sp.identity(n_wrench, format='csc'), q=np.zeros(n_wrench), A=self._A,
                           l=np.r_[np.zeros(6), np.zeros(len(self._bounded))],
                           u=np.r_[np.zeros(6), np.full(len(self._bounded), np.inf)],
                           eps_abs=eps, eps_rel=eps, polishing=True, max_iter=max_iter, verbose=False,
                           warm_starting=True)

    def solve(self, G, wrench):
        """Lambda (m,) for one sample: G (6, m), wrench w (6,)."""
        self._A.data[self._g_slots] = np.asarray(G, dtype=float).T.reshape(-1)
        bound_low = np.zeros(len(self._bounded))
        bound_high = np.full(len(self._bounded), np.inf)
        self._solver.update(Ax=self._A.data, l=np.r_[wrench, bound_low], u=np.r_[wrench, bound_high])
        result = self._solver.solve(raise_error=False)
        if result.info.status_val not in (1, 2):  # solved, solved inaccurate
            raise ValueError(f'OSQP failed on QP (3.15): {result.info.status}')
        return np.array(result.x)

    def solve_all(self, G, wrench):
        """Lambda (T, m) for a stream of samples, each warm-started by the previous."""
        return np.stack([self.solve(G_t, w_t) for G_t, w_t in zip(G, wrench)])
