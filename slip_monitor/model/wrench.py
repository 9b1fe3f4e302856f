"""Local contact wrenches from the total one: QP (3.15) of thesis 3.5.1.

    min lambda^T lambda  subject to  G lambda = w,  lambda_i,fx >= 0

Gauss's principle of least constraint picks the smallest wrenches that
produce w; only the contact normals are bounded (lb of 3.8.4), so friction
never makes the problem infeasible. Two solvers that must agree:

- exact_contact_wrenches: the min-norm solution lambda* = G^+ w plus the
  smallest correction inside the null space of G that makes the bounded
  normals non-negative, found by trying every set of active bounds
  (2^k sets for k contacts; 4 here), batched over samples.
- OsqpContactWrenches: the same QP with OSQP, warm-started from the
  previous sample as the thesis warm-starts quadprog.
"""

from itertools import combinations

import numpy as np
import osqp
import scipy.sparse as sp

NORMAL_ROWS = (0, 4)  # lambda_1,fx and lambda_2,fx in lambda (8,)
FEASIBILITY_TOL = 1e-12  # N: how negative a bounded normal may be from round-off


def _active_sets(n_bounds):
    return [subset for size in range(n_bounds + 1) for subset in combinations(range(n_bounds), size)]


def exact_contact_wrenches(G, w, bounded=NORMAL_ROWS):
    """Solve QP (3.15) exactly for every sample.

    G (T, 6, m) grasp matrix, w (T, 6) total contact wrench; bounded: the
    entries of lambda held >= 0. Returns lambda (T, m).

    With lambda = lambda* + P y (P the projector on null(G)) the objective is
    |lambda*|^2 + |P y|^2, so the answer is the smallest null-space step that
    satisfies the bounds. For an active set A the step is
    P E_A (E_A^T P E_A)^{-1} (-lambda*_A), with multipliers
    mu_A = -(E_A^T P E_A)^{-1} lambda*_A that must be >= 0 (KKT); the QP is
    strictly convex, so exactly one set is feasible with mu_A >= 0.
    """
    G = np.asarray(G, dtype=float)
    w = np.asarray(w, dtype=float)
    bounded = np.asarray(bounded)
    GGt = G @ np.swapaxes(G, -1, -2)
    dual = np.linalg.solve(GGt, w[..., None])[..., 0]
    lam_star = np.einsum('tij,ti->tj', G, dual)
    # P[:, b] = e_b - G^T (G G^T)^{-1} G e_b, the null-space projector's bounded columns.
    G_b = G[:, :, bounded]
    P_cols = -np.swapaxes(G, -1, -2) @ np.linalg.solve(GGt, G_b)
    P_cols[:, bounded, np.arange(bounded.size)] += 1.0
    P_bb = P_cols[:, bounded, :]
    solution = np.full_like(lam_star, np.nan)
    unsolved = np.ones(lam_star.shape[0], dtype=bool)
    for active in _active_sets(bounded.size):
        active = list(active)
        candidate = lam_star.copy()
        ok = unsolved.copy()
        if active:
            P_aa = P_bb[:, active][:, :, active]
            # A bound whose null-space column vanishes cannot be moved (singular P_aa).
            solvable = np.abs(np.linalg.det(P_aa)) > 1e-14
            ok &= solvable
            mu = np.zeros((lam_star.shape[0], len(active)))
            mu[solvable] = np.linalg.solve(P_aa[solvable], -lam_star[solvable][:, bounded[active], None])[..., 0]
            ok &= np.all(mu >= -FEASIBILITY_TOL, axis=-1)
            candidate += np.einsum('tma,ta->tm', P_cols[:, :, active], mu)
            candidate[:, bounded[active]] = 0.0
        ok &= np.all(candidate[:, bounded] >= -FEASIBILITY_TOL, axis=-1)
        solution[ok] = candidate[ok]
        unsolved &= ~ok
    if np.any(unsolved):
        first = int(np.argmax(unsolved))
        raise ValueError(f'exact_contact_wrenches: no feasible active set at sample {first} '
                         f'(w={w[first].tolist()}); is G rank-deficient?')
    return solution


class OsqpContactWrenches:
    """QP (3.15) with OSQP, warm-started from the previous sample (3.8.4).

    One solver object per stream: call :meth:`solve` sample by sample.
    eps: OSQP's absolute and relative tolerance; with polishing the answer
    matches the exact solver to about 1e-9 N.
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
        self._solver = osqp.OSQP()
        self._solver.setup(P=sp.identity(n_wrench, format='csc'), q=np.zeros(n_wrench), A=self._A,
                           l=np.r_[np.zeros(6), np.zeros(len(self._bounded))],
                           u=np.r_[np.zeros(6), np.full(len(self._bounded), np.inf)],
                           eps_abs=eps, eps_rel=eps, polishing=True, max_iter=max_iter, verbose=False,
                           warm_starting=True)

    def solve(self, G, w):
        """Lambda (m,) for one sample: G (6, m), w (6,)."""
        self._A.data[self._g_slots] = np.asarray(G, dtype=float).T.reshape(-1)
        bound_low = np.zeros(len(self._bounded))
        bound_high = np.full(len(self._bounded), np.inf)
        self._solver.update(Ax=self._A.data, l=np.r_[w, bound_low], u=np.r_[w, bound_high])
        result = self._solver.solve(raise_error=False)
        if result.info.status_val not in (1, 2):  # solved, solved inaccurate
            raise ValueError(f'OSQP failed on QP (3.15): {result.info.status}')
        return np.array(result.x)

    def solve_all(self, G, w):
        """Lambda (T, m) for a stream of samples, each warm-started by the previous."""
        return np.stack([self.solve(G_t, w_t) for G_t, w_t in zip(G, w)])
