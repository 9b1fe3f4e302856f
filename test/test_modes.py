"""Direct and reference object motion must agree; the pieces they share must match their definitions."""

import numpy as np
from model_cases import GAP, THESIS, smooth_motion, with_section
from thesis_oracles import (
    contact_frames,
    contact_jacobian,
    contact_jacobian_dot,
    forward_kinematics,
    frame_velocities,
    grasp_matrix_transpose,
    grasp_matrix_transpose_dot,
    left_pseudo_inverse,
)

from slip_monitor.model import analyze
from slip_monitor.model.grasp import (
    grasp_apply,
    grasp_gram,
    grasp_matrix_transpose as grasp_matrix_transpose_from_operator,
    grasp_transpose_apply,
    grasp_transpose_dot_apply,
    gram_solve,
)
from slip_monitor.model.motion import arm_motion, grasp_attitudes, object_acceleration, state_rates
from slip_monitor.model.rotations import quat_derivative

ZERO = (0.0, 0.0, 0.0)


def moving_gap(t, q, qd, qdd):
    q[:, 6] = GAP + 0.002 * np.sin(1.5 * t)
    qd[:, 6] = 0.003 * np.cos(1.5 * t)
    qdd[:, 6] = -0.0045 * np.sin(1.5 * t)
    return t, q, qd, qdd


def test_arm_twists_equal_the_contact_jacobian_products():
    t, q, qd, qdd = moving_gap(*smooth_motion(duration=3.0, rate=50.0))
    arm = arm_motion(q, qd, qdd, THESIS.robot, THESIS.gripper)
    frames = forward_kinematics(q, THESIS.robot)
    T_wc = contact_frames(frames, q[:, -1], THESIS.gripper.contact_offset)
    J, world = contact_jacobian(frames, T_wc, THESIS.robot)
    omega, v = frame_velocities(frames, qd, THESIS.robot)
    J_dot, v_wc = contact_jacobian_dot(frames, omega, v, T_wc, world, qd, THESIS.robot)
    omega_f, twist, accel = arm.arrays
    np.testing.assert_allclose(arm.T_wc, T_wc, atol=1e-12)
    np.testing.assert_allclose(arm.v_wc, v_wc, atol=1e-12)
    np.testing.assert_allclose(omega_f, omega[:, -1], atol=1e-12)
    np.testing.assert_allclose(twist, np.einsum('tij,tj->ti', J, qd), atol=1e-12)
    np.testing.assert_allclose(accel, np.einsum('tij,tj->ti', J, qdd) + np.einsum('tij,tj->ti', J_dot, qd), atol=1e-11)
    # One sample runs the same compiled code.
    single = arm_motion(q[7:8], qd[7:8], qdd[7:8], THESIS.robot, THESIS.gripper)
    np.testing.assert_allclose(single.arrays[2], accel[7:8], atol=1e-12)
    np.testing.assert_allclose(single.T_wc, T_wc[7:8], atol=1e-12)


def _random_object(arm, seed):
    rng = np.random.default_rng(seed)
    p_wo = arm.p_wc.mean(axis=1) + rng.normal(scale=0.002, size=(arm.samples, 3))
    return p_wo, rng.normal(size=(arm.samples, 6)), rng


def test_operator_forms_equal_the_matrices():
    t, q, qd, qdd = moving_gap(*smooth_motion(duration=2.0, rate=20.0))
    arm = arm_motion(q, qd, qdd, THESIS.robot, THESIS.gripper)
    p_wo, nu, rng = _random_object(arm, 10)
    lam = rng.normal(size=(len(t), 8))
    omega_f = arm.arrays[0]
    G_T = grasp_matrix_transpose(arm.R_wc, arm.p_wc, p_wo)
    G_T_dot = grasp_matrix_transpose_dot(arm.R_wc, omega_f, arm.p_wc, arm.v_wc, p_wo, nu[:, :3])
    np.testing.assert_allclose(grasp_matrix_transpose_from_operator(arm.rows, p_wo), G_T, atol=1e-12)
    gram_inverse_G = np.einsum('tij,tjk->tik', np.linalg.inv(np.swapaxes(G_T, 1, 2) @ G_T), np.swapaxes(G_T, 1, 2))
    np.testing.assert_allclose(left_pseudo_inverse(G_T), gram_inverse_G, atol=1e-9)
    for k, row in enumerate(arm.rows):
        p, v, omega = tuple(p_wo[k]), tuple(nu[k, :3]), tuple(nu[k, 3:])
        np.testing.assert_allclose(grasp_transpose_apply(row, p, v, omega), G_T[k] @ nu[k], atol=1e-12)
        np.testing.assert_allclose(grasp_transpose_dot_apply(row, p, v, omega), G_T_dot[k] @ nu[k], atol=1e-12)
        wrench = grasp_apply(row, p, lam[k])
        np.testing.assert_allclose(np.concatenate(wrench), G_T[k].T @ lam[k], atol=1e-12)
        solved = gram_solve(grasp_gram(row, p), *wrench)
        np.testing.assert_allclose(np.concatenate(solved), left_pseudo_inverse(G_T)[k] @ lam[k], atol=1e-9)


def test_state_rates_are_the_object_rates_and_2_4():
    t, q, qd, qdd = moving_gap(*smooth_motion(duration=2.0, rate=20.0))
    arm = arm_motion(q, qd, qdd, THESIS.robot, THESIS.gripper)
    p_wo, nu, rng = _random_object(arm, 11)
    alpha = THESIS.simulation.baumgarte_alpha
    grasp = grasp_attitudes(arm.rows)
    for k, row in enumerate(arm.rows):
        expected = np.concatenate(object_acceleration(row, tuple(p_wo[k]), tuple(nu[k, :3]), tuple(nu[k, 3:]), alpha,
                                                      0.0, ZERO, ZERO))
        # At the grasp pose the pose error vanishes, so the beta term adds nothing.
        rates = state_rates(np.r_[grasp[k], nu[k]], row, grasp[k], alpha, alpha ** 2 / 4)
        np.testing.assert_allclose(rates[:3], nu[k, :3], atol=1e-15)
        np.testing.assert_allclose(rates[3:7], quat_derivative(grasp[k, 3:], nu[k, 3:]), atol=1e-15)
        shifted = state_rates(np.r_[p_wo[k], grasp[k, 3:], nu[k]], row, grasp[k], alpha, 0.0)
        np.testing.assert_allclose(shifted[7:], expected, rtol=0, atol=1e-10 * np.max(np.abs(expected)))


def test_reference_and_direct_agree_on_a_multi_joint_motion():
    t, q, qd, qdd = moving_gap(*smooth_motion(duration=10.0, rate=100.0))
    direct = analyze(t, q, qd, qdd, THESIS, mode='direct')
    reference = analyze(t, q, qd, qdd, THESIS, mode='reference')
    scale = np.max(np.abs(direct.lam))
    assert np.max(np.abs(reference.lam - direct.lam)) <= 1e-3 * scale
    np.testing.assert_allclose(reference.quality_contacts, direct.quality_contacts, rtol=1e-3, atol=1e-6)
    assert np.max(reference.motion.pose_drift) < 1e-6  # metres, over 10 s


def test_reference_from_a_mid_motion_start_agrees_with_direct():
    # A log that starts mid-motion: the object starts with the grasp's twist
    # (nu_0 = G^+L J qd_0) and full Baumgarte holds twist and pose, so
    # reference mode agrees with direct mode from 0.1 s on.
    t, q, qd, qdd = smooth_motion(duration=4.0, rate=100.0)
    start = slice(150, None)
    direct = analyze(t[start], q[start], qd[start], qdd[start], THESIS, mode='direct')
    reference = analyze(t[start], q[start], qd[start], qdd[start], THESIS, mode='reference')
    later = direct.t >= direct.t[0] + 0.1
    for name in ('normal_force', 'tangential_force', 'quality_contacts'):
        expected, got = getattr(direct, name)[later], getattr(reference, name)[later]
        assert np.max(np.abs(got - expected)) <= 1e-3 * np.max(np.abs(expected)), name


def test_beta_removes_a_pose_error():
    # Start the object 2 mm off the grasp pose: alpha alone keeps the offset
    # (it acts on the twist), alpha and beta pull it back.
    t, q, qd, qdd = smooth_motion(duration=1.0, rate=100.0)
    from slip_monitor.model.motion import ReferenceMotion
    drift = {}
    beta_critical = THESIS.simulation.baumgarte_alpha ** 2 / 4
    for beta in (0.0, beta_critical):
        reference = ReferenceMotion(with_section(THESIS, 'simulation', baumgarte_beta=beta))
        reference.run(t[:1], q[:1], qd[:1], qdd[:1])
        reference._y[0] += 2e-3
        drift[beta] = reference.run(t[1:], q[1:], qd[1:], qdd[1:]).pose_drift
    assert drift[0.0][-1] > 1.5e-3
    assert drift[beta_critical][-1] < 1e-6
