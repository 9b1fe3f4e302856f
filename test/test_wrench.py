"""QP (3.15): the exact solver against OSQP, and the solution's properties."""

import numpy as np
import pytest
from model_cases import THESIS
from thesis_oracles import contact_frames, forward_kinematics, grasp_matrix_transpose

from slip_monitor.model.analysis import contact_wrenches
from slip_monitor.model.motion import ArmMotion, pack_arm
from slip_monitor.model.wrench import OsqpContactWrenches, exact_contact_wrenches, exact_two_soft_contact_wrenches


def random_grasps(n, seed):
    rng = np.random.default_rng(seed)
    q = np.column_stack([rng.uniform(-2, 2, (n, 6)), rng.uniform(0.040, 0.052, n)])
    T_wc = contact_frames(forward_kinematics(q, THESIS.robot), q[:, -1], rng.uniform(-0.01, 0.01))
    p_wo = T_wc[:, :, :3, 3].mean(axis=1) + rng.normal(scale=0.003, size=(n, 3))
    G = np.swapaxes(grasp_matrix_transpose(T_wc[:, :, :3, :3], T_wc[:, :, :3, 3], p_wo), -1, -2)
    # Wrenches of a 0.08 kg ball under up to a few g, and torques to match.
    w = np.column_stack([rng.normal(scale=2.0, size=(n, 3)), rng.normal(scale=0.02, size=(n, 3))])
    return G, w, T_wc, p_wo


def as_arm(T_wc):
    """An ArmMotion holding just these contact frames, at rest (the wrench solvers need no more)."""
    still = np.zeros((len(T_wc), 2, 6))
    return ArmMotion(pack_arm(np.ascontiguousarray(T_wc), still, still))


def test_closed_form_solver_equals_the_matrix_one():
    G, w, T_wc, p_wo = random_grasps(2000, seed=9)
    exact = exact_two_soft_contact_wrenches(as_arm(T_wc).rows, p_wo, w)
    np.testing.assert_allclose(exact, exact_contact_wrenches(G, w), atol=1e-10)


def test_exact_solver_agrees_with_osqp():
    G, w, _, _ = random_grasps(3000, seed=4)
    exact = exact_contact_wrenches(G, w)
    osqp = OsqpContactWrenches().solve_all(G, w)
    assert np.max(np.abs(exact - osqp)) <= 1e-8
    assert np.all(exact[:, [0, 4]] >= 0.0)
    assert np.max(np.linalg.norm(np.einsum('tij,tj->ti', G, exact) - w, axis=-1)) <= 1e-9
    # Both bounds are exercised: the min-norm split pulls on one finger unless
    # the wrench has no normal part, so each finger is the free one somewhere.
    free_finger = np.argmax(exact[:, [0, 4]], axis=1)
    assert 0 < np.sum(free_finger == 0) < len(w)


def test_exact_solver_is_the_constrained_minimum():
    # Any feasible point moved along the null space of G (keeping the bounds)
    # is no smaller: check against random feasible perturbations.
    G, w, _, _ = random_grasps(200, seed=5)
    lam = exact_contact_wrenches(G, w)
    rng = np.random.default_rng(6)
    for G_t, lam_t in zip(G, lam):
        null = np.linalg.svd(G_t)[2][6:].T
        for _ in range(20):
            trial = lam_t + null @ rng.normal(scale=0.5, size=null.shape[1])
            if trial[0] >= 0 and trial[4] >= 0:
                assert trial @ trial >= lam_t @ lam_t - 1e-12


def test_lateral_push_is_taken_by_one_finger():
    # A force along contact 1's normal only: the min-norm split would pull on
    # finger 2; with (3.15c) finger 1 pushes it all.
    G, _, _, _ = random_grasps(1, seed=7)
    lam = exact_contact_wrenches(G, 1.5 * G[:, :, 0])  # G e_1: the wrench of a unit push on finger 1
    assert lam[0, 0] == pytest.approx(1.5, abs=1e-9) and lam[0, 4] == pytest.approx(0.0, abs=1e-12)


def test_solver_choice():
    _, w, T_wc, p_wo = random_grasps(5, seed=8)
    arm = as_arm(T_wc)
    np.testing.assert_allclose(contact_wrenches(arm, p_wo, w, 'osqp'), contact_wrenches(arm, p_wo, w, 'exact'),
                               atol=1e-8)
    with pytest.raises(ValueError, match="solver='qp'"):
        contact_wrenches(arm, p_wo, w, 'qp')
