"""Direct and reference object motion must agree; the pieces they share must match their definitions."""

import numpy as np
from model_cases import GAP, THESIS, smooth_motion, with_section

from slip_monitor.model import analyze
from slip_monitor.model import vectors as vec
from slip_monitor.model.grasp import (
    GraspGram,
    contact_frames,
    contact_jacobian,
    contact_jacobian_dot,
    grasp_apply,
    grasp_matrix_transpose,
    grasp_matrix_transpose_dot,
    grasp_transpose_apply,
    grasp_transpose_dot_apply,
    left_pseudo_inverse,
)
from slip_monitor.model.kinematics import forward_kinematics, frame_velocities
from slip_monitor.model.motion import _stage_rates, _stages, arm_motion, object_acceleration
from slip_monitor.model.rotations import quat_derivative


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
    # One sample takes the float path of the same code.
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
    p, v, w = vec.from_array(p_wo), vec.from_array(nu[:, :3]), vec.from_array(nu[:, 3:])
    omega_f = arm.arrays[0]
    G_T = grasp_matrix_transpose(arm.R_wc, arm.p_wc, p_wo)
    G_T_dot = grasp_matrix_transpose_dot(arm.R_wc, omega_f, arm.p_wc, arm.v_wc, p_wo, nu[:, :3])
    n = len(t)
    np.testing.assert_allclose(vec.scalars_to_array(grasp_transpose_apply(arm.contacts, p, v, w), n),
                               np.einsum('tij,tj->ti', G_T, nu), atol=1e-12)
    np.testing.assert_allclose(vec.scalars_to_array(grasp_transpose_dot_apply(arm.contacts, arm.omega_f, p, v, w), n),
                               np.einsum('tij,tj->ti', G_T_dot, nu), atol=1e-12)
    wrench = grasp_apply(arm.contacts, p, list(lam.T))
    np.testing.assert_allclose(vec.to_array(wrench, n).reshape(n, 6), np.einsum('tji,tj->ti', G_T, lam), atol=1e-12)
    gram_inverse_G = np.einsum('tij,tjk->tik', np.linalg.inv(np.swapaxes(G_T, 1, 2) @ G_T), np.swapaxes(G_T, 1, 2))
    np.testing.assert_allclose(left_pseudo_inverse(G_T), gram_inverse_G, atol=1e-9)
    solved = GraspGram(arm.contacts, p).solve(*wrench)
    np.testing.assert_allclose(vec.to_array(solved, n).reshape(n, 6),
                               np.einsum('tij,tj->ti', left_pseudo_inverse(G_T), lam), atol=1e-9)


def test_scalar_stage_rates_equal_the_batched_equations():
    t, q, qd, qdd = moving_gap(*smooth_motion(duration=2.0, rate=20.0))
    arm = arm_motion(q, qd, qdd, THESIS.robot, THESIS.gripper)
    p_wo, nu, rng = _random_object(arm, 11)
    eps = rng.normal(size=(len(t), 4))
    eps /= np.linalg.norm(eps, axis=1, keepdims=True)
    alpha = THESIS.simulation.baumgarte_alpha
    expected = vec.to_array(object_acceleration(arm, vec.from_array(p_wo), vec.from_array(nu[:, :3]),
                                                vec.from_array(nu[:, 3:]), alpha), len(t)).reshape(len(t), 6)
    for k, stage in enumerate(_stages(arm, alpha)):
        rates = _stage_rates(np.r_[p_wo[k], eps[k], nu[k]].tolist(), stage, alpha)
        np.testing.assert_allclose(rates[:3], nu[k, :3], atol=1e-15)
        np.testing.assert_allclose(rates[7:], expected[k], rtol=0, atol=1e-10 * np.max(np.abs(expected[k])))
        np.testing.assert_allclose(rates[3:7], quat_derivative(eps[k], nu[k, 3:]), atol=1e-15)  # (2.4)


def test_reference_and_direct_agree_on_a_multi_joint_motion():
    t, q, qd, qdd = moving_gap(*smooth_motion(duration=10.0, rate=100.0))
    direct = analyze(t, q, qd, qdd, THESIS, mode='direct')
    reference = analyze(t, q, qd, qdd, THESIS, mode='reference')
    scale = np.max(np.abs(direct.lam))
    assert np.max(np.abs(reference.lam - direct.lam)) <= 1e-3 * scale
    np.testing.assert_allclose(reference.quality_contacts, direct.quality_contacts, rtol=1e-3, atol=1e-6)
    assert np.max(reference.motion.pose_drift) < 1e-6  # metres, over 10 s


def test_baumgarte_term_stops_the_drift():
    # A log that starts mid-motion: the thesis starts the object at rest, so
    # its twist is wrong at first. Without the Baumgarte term that error is
    # never corrected and the object drifts out of the grasp; with it, the
    # twist error dies out within a few 1/alpha and the drift stops growing.
    t, q, qd, qdd = smooth_motion(duration=6.0, rate=100.0)
    start = slice(150, None)
    stiff = analyze(t[start], q[start], qd[start], qdd[start], THESIS, mode='reference')
    loose = analyze(t[start], q[start], qd[start], qdd[start],
                    with_section(THESIS, 'simulation', baumgarte_alpha=0.0), mode='reference')
    drift_free = loose.motion.pose_drift
    assert drift_free[-1] > 0.1 and np.all(np.diff(drift_free[10:]) > 0)  # grows to > 10 cm
    settled = stiff.t > stiff.t[0] + 10.0 / THESIS.simulation.baumgarte_alpha
    drift = stiff.motion.pose_drift[settled]
    # What is left is the offset gathered while the twist caught up, about
    # |v_0| / alpha; velocity-level Baumgarte cannot undo a position error.
    assert drift.max() - drift.min() < 1e-6 and drift.max() < 1e-2
