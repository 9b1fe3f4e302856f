"""Local contact wrenches from the total one: QP (3.15) of thesis 3.5.1.

    min lambda^T lambda  subject to  G lambda = w,  lambda_i,fx >= 0

Gauss's principle of least constraint picks the smallest wrenches that
produce w; only the contact normals are bounded (lb of 3.8.4), so friction
never makes the problem infeasible. Two solvers that must agree:

- exact_contact_wrenches: the min-norm solution lambda* = G^+ w plus the
  smallest correction inside the null space of G that makes the bounded
  normals non-negative, found by trying the four sets of active bounds,
  batched over samples (exact_two_soft_contact_wrenches: the same without
  forming G, for the gripper's two soft contacts).
- OsqpContactWrenches: the same QP with OSQP, warm-started from the
  previous sample as the thesis warm-starts quadprog.
"""

import numpy as np
import osqp
import scipy.sparse as sp

from slip_monitor.model import vectors as vec
from slip_monitor.model.grasp import GraspGram, grasp_transpose_apply

NORMAL_ROWS = (0, 4)  # lambda_1,fx and lambda_2,fx in lambda (8,)
FEASIBILITY_TOL = 1e-12  # N: how negative a bounded normal may be from round-off


def smallest_feasible_correction(lam_star, P_cols):
    """Add the smallest null-space step that makes both bounded normals >= 0.

    lam_star (T, m): min-norm solution G^+ w; P_cols (T, m, 2): the columns
    of the null-space projector P = I - G^+ G at the two bounded entries.
    With lambda = lambda* + P y the objective is |lambda*|^2 + |P y|^2, so the
    answer is the smallest step satisfying the bounds. For an active set A the
    step is P E_A (E_A^T P E_A)^{-1} (-lambda*_A), with KKT multipliers
    mu_A = -(E_A^T P E_A)^{-1} lambda*_A >= 0; the QP is strictly convex, so
    one of the four sets {}, {1}, {2}, {1, 2} is feasible, tried in that order.
    """
    rows = np.asarray(NORMAL_ROWS)
    b = lam_star[:, rows]
    P = P_cols[:, rows, :]
    p11, p12, p22 = P[:, 0, 0], P[:, 0, 1], P[:, 1, 1]
    solution = lam_star.copy()
    done = np.all(b >= -FEASIBILITY_TOL, axis=1)
    for k in (0, 1):
        pivot = P[:, k, k]
        with np.errstate(divide='ignore', invalid='ignore'):
            mu = np.where(pivot > FEASIBILITY_TOL, -b[:, k] / pivot, -1.0)
        trial = lam_star + mu[:, None] * P_cols[:, :, k]
        ok = ~done & (mu >= -FEASIBILITY_TOL) & (trial[:, rows[1 - k]] >= -FEASIBILITY_TOL)
        solution[ok] = trial[ok]
        done |= ok
    # Both bounds active; for two opposed normals the squeeze is their only
    # null-space direction, so P_bb is singular and this set never applies.
    determinant = p11 * p22 - p12 * p12
    regular = np.abs(determinant) > FEASIBILITY_TOL
    safe = np.where(regular, determinant, 1.0)
    mu1 = np.where(regular, (-p22 * b[:, 0] + p12 * b[:, 1]) / safe, -1.0)
    mu2 = np.where(regular, (p12 * b[:, 0] - p11 * b[:, 1]) / safe, -1.0)
    both = ~done & (mu1 >= -FEASIBILITY_TOL) & (mu2 >= -FEASIBILITY_TOL)
    solution[both] = (lam_star + mu1[:, None] * P_cols[:, :, 0] + mu2[:, None] * P_cols[:, :, 1])[both]
    done |= both
    if not np.all(done):
        first = int(np.argmin(done))
        raise ValueError(f'QP (3.15) has no solution with both normals >= 0 at sample {first} '
                         f'(lambda*={lam_star[first].tolist()}); is G rank-deficient?')
    solution[:, rows] = np.maximum(solution[:, rows], 0.0)
    return solution


def exact_contact_wrenches(G, wrench):
    """Solve QP (3.15) exactly for every sample, any grasp matrix G (T, 6, 8); wrench w (T, 6) -> lambda (T, 8)."""
    G = np.asarray(G, dtype=float)
    GGt = G @ np.swapaxes(G, -1, -2)
    rhs = np.concatenate([np.asarray(wrench, dtype=float)[..., None], G[:, :, NORMAL_ROWS]], axis=-1)
    solved = np.linalg.solve(GGt, rhs)
    lam_star = np.einsum('tij,ti->tj', G, solved[..., 0])
    P_cols = -np.einsum('tij,tik->tjk', G, solved[..., 1:])
    P_cols[:, NORMAL_ROWS, [0, 1]] += 1.0
    return smallest_feasible_correction(lam_star, P_cols)


def exact_two_soft_contact_wrenches(contacts, p, force, torque):
    """QP (3.15) exactly for the gripper's two soft contacts, without forming G.

    contacts: Contact pair; p: object CoM; force, torque: the total contact
    wrench w at p; all component vectors (see vectors.py). G e_b for a
    bounded normal is the unit wrench (x_b, r_b x x_b) of that contact's
    normal force; (G G^T)^{-1} comes in closed form. Returns lambda (T, 8).
    """
    gram = GraspGram(contacts, p)
    samples = np.size(force[0])
    lam_star = vec.scalars_to_array(grasp_transpose_apply(contacts, p, *gram.solve(force, torque)), samples)
    P_cols = np.empty((samples, 8, len(NORMAL_ROWS)))
    for k, (row, contact) in enumerate(zip(NORMAL_ROWS, contacts)):
        unit_torque = vec.cross(vec.sub(contact.position, p), contact.x)
        P_cols[:, :, k] = -vec.scalars_to_array(grasp_transpose_apply(contacts, p, *gram.solve(contact.x, unit_torque)),
                                                samples)
        P_cols[:, row, k] += 1.0
    return smallest_feasible_correction(lam_star, P_cols)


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
