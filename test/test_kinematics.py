"""Forward kinematics against hand-worked poses; Jacobians against finite differences."""

import numpy as np
import pytest
from model_cases import GAP, LEVEL_Q6, THESIS, rotation_log, smooth_motion
from thesis_oracles import (
    contact_frames,
    contact_jacobian,
    contact_jacobian_dot,
    forward_kinematics,
    frame_velocities,
    grasp_matrix_transpose,
    grasp_matrix_transpose_dot,
    skew,
)

from slip_monitor.model.robot import robot_model
from slip_monitor.model.rotations import quat_derivative, quat_multiply, quat_to_rot, rot_to_quat

ROBOT = THESIS.robot
DEG = np.pi / 180


def finger_frame(*q):
    return forward_kinematics(np.array([q]), ROBOT)[0, -1]


def test_zero_pose_by_hand():
    # Table 3.2 at q = 0: the upper arm is vertical, the forearm horizontal;
    # x = a1 + d4 + d6 = 0.070 + 0.380 + 0.2349, z = d1 + a2 = 0.352 + 0.360.
    # Frame 7 sits q7/2 along z6, which the +26 deg offset tilts to
    # (0, -cos 26, -sin 26); the approach -y6 points along +x.
    T = finger_frame(0, 0, 0, 0, 0, 0, GAP)
    half = GAP / 2
    np.testing.assert_allclose(T[:3, 3], [0.6849, -half * np.cos(26 * DEG), 0.712 - half * np.sin(26 * DEG)],
                               atol=1e-12)
    np.testing.assert_allclose(T[:3, 2], [0, -np.cos(26 * DEG), -np.sin(26 * DEG)], atol=1e-12)
    np.testing.assert_allclose(-T[:3, 1], [1, 0, 0], atol=1e-12)


def test_level_pose_and_shoulder_by_hand():
    # q6 = -26 deg undoes the offset: closing axis along -y, level gripper.
    T = finger_frame(0, 0, 0, 0, 0, LEVEL_Q6, GAP)
    np.testing.assert_allclose(T[:3, 2], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(T[:3, 3], [0.6849, -GAP / 2, 0.712], atol=1e-12)
    # q2 = 30 deg tips the upper arm forward: elbow at (a1 + a2 sin 30, a2 cos 30 + d1);
    # the forearm and tool then point 30 deg below horizontal.
    frames = forward_kinematics(np.array([[0, 30 * DEG, 0, 0, 0, LEVEL_Q6, GAP]]), ROBOT)[0]
    elbow = np.array([0.070 + 0.360 * 0.5, 0, 0.352 + 0.360 * np.cos(30 * DEG)])
    along = np.array([np.cos(30 * DEG), 0, -0.5])
    np.testing.assert_allclose(frames[2, :3, 3], elbow, atol=1e-12)
    np.testing.assert_allclose(frames[-1, :3, 3], elbow + (0.380 + 0.2349) * along + [0, -GAP / 2, 0], atol=1e-12)
    np.testing.assert_allclose(-frames[-1, :3, 1], along, atol=1e-12)


def test_arm_up_by_hand():
    # q3 = -90 deg (the throws' end) points forearm and tool straight up from the elbow.
    T = finger_frame(0, 0, -90 * DEG, 0, 0, LEVEL_Q6, GAP)
    np.testing.assert_allclose(T[:3, 3], [0.070, -GAP / 2, 0.712 + 0.380 + 0.2349], atol=1e-12)
    np.testing.assert_allclose(-T[:3, 1], [0, 0, 1], atol=1e-12)


def test_contact_frames_face_each_other():
    q = np.array([[0.1, 0.2, -0.3, 0.4, 0.5, 0.6, GAP]])
    T_wc = contact_frames(forward_kinematics(q, ROBOT), q[:, -1], 0.0)[0]
    normal_1, normal_2 = T_wc[0, :3, 0], T_wc[1, :3, 0]
    np.testing.assert_allclose(normal_1, -normal_2, atol=1e-12)
    np.testing.assert_allclose(T_wc[1, :3, 3] - T_wc[0, :3, 3], GAP * normal_1, atol=1e-12)
    np.testing.assert_allclose(T_wc[0, :3, 2], T_wc[1, :3, 2], atol=1e-12)  # same approach axis
    for R in T_wc[:, :3, :3]:
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)


def test_contact_jacobian_matches_finite_differences():
    rng = np.random.default_rng(1)
    q = np.r_[rng.uniform(-1, 1, 6), GAP][None]
    frames = forward_kinematics(q, ROBOT)
    T_wc = contact_frames(frames, q[:, -1], 0.01)
    J, world = contact_jacobian(frames, T_wc, ROBOT)
    step = 1e-6
    for j in range(7):
        dq = np.zeros((1, 7))
        dq[0, j] = step
        plus = contact_frames(forward_kinematics(q + dq, ROBOT), (q + dq)[:, -1], 0.01)[0]
        minus = contact_frames(forward_kinematics(q - dq, ROBOT), (q - dq)[:, -1], 0.01)[0]
        for i in range(2):
            v = (plus[i, :3, 3] - minus[i, :3, 3]) / (2 * step)
            omega = rotation_log(plus[i, :3, :3] @ minus[i, :3, :3].T) / (2 * step)
            np.testing.assert_allclose(world[0, i, :3, j], v, atol=1e-8)
            np.testing.assert_allclose(world[0, i, 3:, j], omega, atol=1e-8)
            R = T_wc[0, i, :3, :3]
            np.testing.assert_allclose(J[0, 4 * i:4 * i + 3, j], R.T @ v, atol=1e-8)
            np.testing.assert_allclose(J[0, 4 * i + 3, j], R[:, 0] @ omega, atol=1e-8)
    # The finger joint opens the contacts symmetrically: +-1/2 z6 (3.4).
    z6 = frames[0, 6, :3, 2]
    np.testing.assert_allclose(world[0, 0, :3, 6], 0.5 * z6, atol=1e-12)
    np.testing.assert_allclose(world[0, 1, :3, 6], -0.5 * z6, atol=1e-12)


def _grasp_quantities(t, q, qd):
    frames = forward_kinematics(q, ROBOT)
    T_wc = contact_frames(frames, q[:, -1], 0.0)
    J, world = contact_jacobian(frames, T_wc, ROBOT)
    omega, v = frame_velocities(frames, qd, ROBOT)
    J_dot, v_wc = contact_jacobian_dot(frames, omega, v, T_wc, world, qd, ROBOT)
    return frames, T_wc, J, J_dot, omega, v, v_wc


def test_time_derivatives_match_finite_differences():
    t, q, qd, _ = smooth_motion(duration=4.0, rate=1000.0)
    q[:, 6] = GAP + 0.003 * np.sin(2 * t)   # a moving finger gap too
    qd[:, 6] = 0.006 * np.cos(2 * t)
    frames, T_wc, J, J_dot, omega, v, v_wc = _grasp_quantities(t, q, qd)
    dt = t[1] - t[0]
    inner = slice(1, -1)

    def central(x):
        return (x[2:] - x[:-2]) / (2 * dt)

    np.testing.assert_allclose(J_dot[inner], central(J), atol=2e-5)
    np.testing.assert_allclose(v[inner], central(frames[:, :, :3, 3]), atol=2e-5)
    np.testing.assert_allclose(v_wc[inner], central(T_wc[:, :, :3, 3]), atol=2e-5)
    # An object point moving on its own: p = midpoint + a small wobble.
    p_wo = T_wc[:, :, :3, 3].mean(axis=1) + 0.01 * np.sin(3 * t)[:, None]
    v_wo = v_wc.mean(axis=1) + 0.03 * np.cos(3 * t)[:, None]
    G_T = grasp_matrix_transpose(T_wc[:, :, :3, :3], T_wc[:, :, :3, 3], p_wo)
    G_T_dot = grasp_matrix_transpose_dot(T_wc[:, :, :3, :3], omega[:, -1], T_wc[:, :, :3, 3], v_wc, p_wo, v_wo)
    np.testing.assert_allclose(G_T_dot[inner], central(G_T), atol=2e-5)


def test_grasp_matrix_transpose_maps_object_twist_to_contact_velocity():
    # G^T nu must be the velocity of the object's material point at c_i (and
    # its spin about the normal), seen in contact frame i: check against a
    # rigid body moved by a small step of that twist.
    rng = np.random.default_rng(2)
    R_wc = quat_to_rot(rot_to_quat(np.linalg.qr(rng.normal(size=(2, 3, 3)))[0] * [1, 1, -1]))
    p_wc, p_wo = rng.normal(size=(1, 2, 3)), rng.normal(size=(1, 3))
    nu = rng.normal(size=6)
    G_T = grasp_matrix_transpose(R_wc[None], p_wc, p_wo)[0]
    for i in range(2):
        point_velocity = nu[:3] + np.cross(nu[3:], p_wc[0, i] - p_wo[0])
        np.testing.assert_allclose(G_T[4 * i:4 * i + 3] @ nu, R_wc[i].T @ point_velocity, atol=1e-12)
        np.testing.assert_allclose(G_T[4 * i + 3] @ nu, R_wc[i][:, 0] @ nu[3:], atol=1e-12)


def test_quaternions():
    rng = np.random.default_rng(3)
    R = np.linalg.qr(rng.normal(size=(500, 3, 3)))[0]
    R *= np.sign(np.linalg.det(R))[:, None, None]
    # Include rotations by almost exactly 180 deg, where (2.3) divides by ~0.
    flips = np.array([np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])])
    R = np.concatenate([R, flips])
    eps = rot_to_quat(R)
    np.testing.assert_allclose(np.linalg.norm(eps, axis=-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat_to_rot(eps), R, atol=1e-12)
    # (2.1) composes like the matrices do.
    product = np.stack(quat_multiply(tuple(eps[:-1].T), tuple(eps[1:].T)), axis=-1)
    np.testing.assert_allclose(quat_to_rot(product), R[:-1] @ R[1:], atol=1e-12)
    np.testing.assert_allclose(skew([1.0, 2.0, 3.0]) @ [4.0, 5.0, 6.0], np.cross([1, 2, 3], [4, 5, 6]))


def test_quaternion_rate_2_4_matches_finite_differences():
    # A body turning at constant omega: eps(t) = [cos(|w| t / 2), sin(|w| t / 2) w / |w|] (x) eps_0.
    omega = np.array([0.3, -1.2, 0.7])
    speed = np.linalg.norm(omega)
    eps0 = rot_to_quat(quat_to_rot(np.array([0.9, 0.1, -0.3, 0.2]) / np.linalg.norm([0.9, 0.1, -0.3, 0.2])))

    def eps(t):
        turn = np.r_[np.cos(speed * t / 2), np.sin(speed * t / 2) * omega / speed]
        return np.array(quat_multiply(turn, eps0))

    step, t = 1e-6, 0.4
    np.testing.assert_allclose(quat_derivative(eps(t), omega), (eps(t + step) - eps(t - step)) / (2 * step),
                               atol=1e-9)


def test_pinocchio_dh_model_equals_the_dh_chain():
    # The DH table built as a pinocchio model: every link frame and both
    # contact frames as the product A_1 ... A_k (2.20) and H_ci^7 (3.8.2) give them.
    rng = np.random.default_rng(21)
    q = np.column_stack([rng.uniform(-2, 2, (40, 6)), rng.uniform(0.040, 0.052, 40)])
    robot = robot_model(ROBOT, THESIS.gripper)
    frames = forward_kinematics(q, ROBOT)
    for k in range(1, 7):
        np.testing.assert_allclose(robot.frame_poses(q, f'link_{k}'), frames[:, k], atol=1e-12)
    T_wc = contact_frames(frames, q[:, -1], THESIS.gripper.contact_offset)
    for i in range(2):
        np.testing.assert_allclose(robot.frame_poses(q, f'contact_{i + 1}'), T_wc[:, i], atol=1e-12)
    assert robot.n_joints == 7 and robot.joint_names[-1] == 'finger_gap'


def test_frame_jacobian_is_the_point_jacobian_2_24():
    from thesis_oracles import point_jacobian
    q = np.array([[0.1, 0.2, -0.3, 0.4, 0.5, 0.6, GAP]])
    frames = forward_kinematics(q, ROBOT)
    expected = point_jacobian(frames, frames[:, 6, :3, 3], ROBOT)
    np.testing.assert_allclose(robot_model(ROBOT, THESIS.gripper).frame_jacobian(q, 'link_6')[:, :, :6],
                               expected[:, :, :6], atol=1e-12)


def test_bad_joint_shape_is_refused():
    from slip_monitor.model import analyze
    with pytest.raises(ValueError, match=r'q.shape=\(3, 6\); expected \(T, 7\)'):
        analyze(np.arange(3.0), *(np.zeros((3, 6)),) * 3, THESIS)
