"""Test oracles written from the thesis as matrices: the DH chain (2.20), the point
Jacobian (2.24), contact frames H_ci (3.8.2), J (3.9), G (3.6), M_b and C_b (2.18).

The model computes these with pinocchio and operator forms; the tests check
it against these definitions, which read like the thesis's equations.
"""

import numpy as np



def _check_joints(q, robot):
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != robot.n_joints:
        raise ValueError(f'q.shape={q.shape}; expected (T, {robot.n_joints})')
    return q


def forward_kinematics(q, robot):
    """Frames of every link, T_0k = A_1 ... A_k (2.20, Table 3.2); q (T, n) -> (T, n + 1, 4, 4)."""
    q = _check_joints(q, robot)
    frames = np.zeros((q.shape[0], robot.n_joints + 1, 4, 4))
    frames[:, 0] = np.eye(4)
    for k in range(robot.n_joints):
        variable = robot.joint_scale[k] * q[:, k]
        theta = robot.theta_offset[k] + (0.0 if robot.prismatic[k] else variable)
        d = robot.d[k] + (variable if robot.prismatic[k] else 0.0)
        c, s = np.cos(theta), np.sin(theta)
        ca, sa = np.cos(robot.alpha[k]), np.sin(robot.alpha[k])
        A = np.zeros((q.shape[0], 4, 4))
        A[:, 0] = np.stack([c, -s * ca, s * sa, robot.a[k] * c], axis=-1)
        A[:, 1] = np.stack([s, c * ca, -c * sa, robot.a[k] * s], axis=-1)
        A[:, 2, 1], A[:, 2, 2], A[:, 2, 3], A[:, 3, 3] = sa, ca, d, 1.0
        frames[:, k + 1] = frames[:, k] @ A
    return frames


def frame_velocities(frames, qd, robot):
    """Angular and origin velocities of every link frame, world frame: (T, n + 1, 3) each."""
    z, origin = frames[:, :, :3, 2], frames[:, :, :3, 3]
    omega, v = np.zeros(origin.shape), np.zeros(origin.shape)
    for k in range(1, robot.n_joints + 1):
        rate = robot.joint_scale[k - 1] * qd[:, k - 1, None]
        lever = origin[:, k] - origin[:, k - 1]
        if robot.prismatic[k - 1]:
            omega[:, k] = omega[:, k - 1]
            v[:, k] = v[:, k - 1] + np.cross(omega[:, k], lever) + rate * z[:, k - 1]
        else:
            omega[:, k] = omega[:, k - 1] + rate * z[:, k - 1]
            v[:, k] = v[:, k - 1] + np.cross(omega[:, k], lever)
    return omega, v


def point_jacobian(frames, r, robot):
    """Jacobian of a point r attached to the last link, eq. (2.24), world frame.

    frames: (T, n + 1, 4, 4); r: (T, 3) [m].
    Returns (T, 6, n): rows (v, omega), columns scaled by joint_scale so that
    twist = J qd for the joint variables q.
    """
    z, origin = frames[:, :-1, :3, 2], frames[:, :-1, :3, 3]
    prismatic = robot.prismatic[None, :, None]
    linear = np.where(prismatic, z, np.cross(z, r[:, None, :] - origin))
    angular = np.where(prismatic, 0.0, z)
    scale = np.asarray(robot.joint_scale)[None, :, None]
    return np.concatenate([linear * scale, angular * scale], axis=-1).transpose(0, 2, 1)


def point_jacobian_dot(frames, omega, v, r, r_dot, robot):
    """Time derivative of point_jacobian, analytic; world frame.

    Differentiates (2.24) column by column: z_{k-1} turns with omega_{k-1},
    so d/dt z = omega x z, and d/dt (r - O) = r_dot - v_{k-1}.
    frames: (T, n + 1, 4, 4); omega, v: (T, n + 1, 3) from frame_velocities;
    r, r_dot: (T, 3) point position and velocity. Returns (T, 6, n).
    """
    z, origin = frames[:, :-1, :3, 2], frames[:, :-1, :3, 3]
    z_dot = np.cross(omega[:, :-1], z)
    lever, lever_dot = r[:, None, :] - origin, r_dot[:, None, :] - v[:, :-1]
    prismatic = robot.prismatic[None, :, None]
    linear = np.where(prismatic, z_dot, np.cross(z_dot, lever) + np.cross(z, lever_dot))
    angular = np.where(prismatic, 0.0, z_dot)
    scale = np.asarray(robot.joint_scale)[None, :, None]
    return np.concatenate([linear * scale, angular * scale], axis=-1).transpose(0, 2, 1)


def skew(v):
    """Skew-symmetric matrix [v] with [v] u = v x u; v (..., 3) -> (..., 3, 3)."""
    v = np.asarray(v, dtype=float)
    zero = np.zeros_like(v[..., 0])
    return np.stack([
        np.stack([zero, -v[..., 2], v[..., 1]], axis=-1),
        np.stack([v[..., 2], zero, -v[..., 0]], axis=-1),
        np.stack([-v[..., 1], v[..., 0], zero], axis=-1),
    ], axis=-2)


N_CONTACTS = 2
SOFT_CONTACT_ROWS = (0, 1, 2, 3)   # S_i of 3.2.2 picks (v_x, v_y, v_z, omega_x) / (f, tau_x)
FINGER_SIGN = (1.0, -1.0)          # contact 2 moves against z_6 as the gap opens (3.4)
# Contact frame axes in the finger frame 7 (H_c1^7, H_c2^7 of 3.8.2): x along
# -z_7 / +z_7 (into the object), z along -y_7 (the approach direction).
R_FINGER_CONTACT = np.array([[[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]],
                             [[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]])


def finger_to_contact(gap, contact_offset):
    """H_c1^7 and H_c2^7 of 3.8.2; gap (T,) = q_7 [m], contact_offset = d_c [m]. Returns (T, 2, 4, 4)."""
    gap = np.asarray(gap, dtype=float)
    H = np.zeros(gap.shape + (N_CONTACTS, 4, 4))
    H[..., :3, :3] = R_FINGER_CONTACT
    H[..., :, 1, 3] = -contact_offset
    H[..., 1, 2, 3] = -gap
    H[..., :, 3, 3] = 1.0
    return H


def contact_frames(frames, gap, contact_offset):
    """Contact frames T_wc = T_w7 H_ci^7 (3.8.2); frames (T, n + 1, 4, 4). Returns (T, 2, 4, 4)."""
    return frames[:, -1, None] @ finger_to_contact(gap, contact_offset)


def _select(twist_rows):
    return twist_rows[..., SOFT_CONTACT_ROWS, :]


def contact_jacobian(frames, T_wc, robot):
    """Contact Jacobian J = S J~ (3.7-3.9): per contact, the arm twist at c_i in frame c_i.

    frames: (T, n + 1, 4, 4); T_wc: (T, 2, 4, 4).
    Returns J (T, 8, n) and the world point Jacobians (T, 2, 6, n), whose
    finger column is +1/2 z_6 for contact 1 and -1/2 z_6 for contact 2.
    """
    jacobians = np.stack([point_jacobian(frames, T_wc[:, i, :3, 3], robot) for i in range(N_CONTACTS)], axis=1)
    jacobians[:, :, :, -1] *= np.asarray(FINGER_SIGN)[None, :, None]
    R_cw = np.swapaxes(T_wc[:, :, :3, :3], -1, -2)
    local = np.concatenate([R_cw @ jacobians[:, :, :3], R_cw @ jacobians[:, :, 3:]], axis=-2)
    return _select(local).reshape(frames.shape[0], 4 * N_CONTACTS, -1), jacobians


def contact_jacobian_dot(frames, omega, v, T_wc, jacobians, qd, robot):
    """Time derivative J_dot of the contact Jacobian (3.9), analytic.

    d/dt (R_c^T Jw) = R_c^T (Jw_dot - [omega_f] Jw), omega_f the finger's
    angular velocity; Jw_dot from point_jacobian_dot.
    frames (T, n + 1, 4, 4); omega, v (T, n + 1, 3) from frame_velocities;
    T_wc (T, 2, 4, 4); jacobians (T, 2, 6, n) from contact_jacobian; qd (T, n).
    Returns J_dot (T, 8, n) and the contact point velocities (T, 2, 3) [m/s].
    """
    c_dot = np.einsum('tirn,tn->tir', jacobians[:, :, :3], qd)
    jac_dots = np.stack([point_jacobian_dot(frames, omega, v, T_wc[:, i, :3, 3], c_dot[:, i], robot)
                         for i in range(N_CONTACTS)], axis=1)
    jac_dots[:, :, :, -1] *= np.asarray(FINGER_SIGN)[None, :, None]
    turn = skew(omega[:, -1])[:, None]
    R_cw = np.swapaxes(T_wc[:, :, :3, :3], -1, -2)
    local = np.concatenate([R_cw @ (jac_dots[:, :, :3] - turn @ jacobians[:, :, :3]),
                            R_cw @ (jac_dots[:, :, 3:] - turn @ jacobians[:, :, 3:])], axis=-2)
    return _select(local).reshape(frames.shape[0], 4 * N_CONTACTS, -1), c_dot


def grasp_matrix_transpose(R_wc, p_wc, p_wo):
    """G^T = S G~^T (3.3-3.6): object twist at the CoM (world-aligned) -> contact twists.

    R_wc (T, 2, 3, 3), p_wc (T, 2, 3) contact frames; p_wo (T, 3) object CoM.
    Returns (T, 8, 6); rows per contact (v_x, v_y, v_z, omega_x) in frame c_i.
    """
    R_cw = np.swapaxes(R_wc, -1, -2)
    lever = skew(p_wc - p_wo[:, None])
    rows = np.zeros(R_wc.shape[:2] + (6, 6))
    rows[..., :3, :3] = R_cw
    rows[..., :3, 3:] = -R_cw @ lever
    rows[..., 3:, 3:] = R_cw
    return _select(rows).reshape(R_wc.shape[0], 4 * N_CONTACTS, 6)


def grasp_matrix_transpose_dot(R_wc, omega_f, p_wc, v_wc, p_wo, v_wo):
    """Time derivative of G^T, analytic: R_c^T turns with the finger, the lever with c_i - p.

    omega_f (T, 3) finger angular velocity; v_wc (T, 2, 3) contact point
    velocities; v_wo (T, 3) object CoM velocity. Returns (T, 8, 6).
    """
    R_cw = np.swapaxes(R_wc, -1, -2)
    R_cw_dot = -R_cw @ skew(omega_f)[:, None]
    lever, lever_dot = skew(p_wc - p_wo[:, None]), skew(v_wc - v_wo[:, None])
    rows = np.zeros(R_wc.shape[:2] + (6, 6))
    rows[..., :3, :3] = R_cw_dot
    rows[..., :3, 3:] = -R_cw_dot @ lever - R_cw @ lever_dot
    rows[..., 3:, 3:] = R_cw_dot
    return _select(rows).reshape(R_wc.shape[0], 4 * N_CONTACTS, 6)


def left_pseudo_inverse(G_T):
    """G^{+L} = (G G^T)^{-1} G of (3.12); G_T (T, 8, 6) -> (T, 6, 8)."""
    G = np.swapaxes(G_T, -1, -2)
    return np.linalg.solve(G @ G_T, G)


def body_inertia(gap, diameter, mass):
    """Body inertia I_b(q_7) of an ellipsoid squeezed along body y, eq. (3.25): semi-axes x_e, q_7 / 2, x_e.

    gap (T,) [m]; diameter d_e = 2 x_e [m]; mass m_b [kg]. Returns (T, 3, 3) [kg m^2].
    """
    gap = np.asarray(gap, dtype=float)
    a, b, c = 0.5 * diameter, 0.5 * gap, 0.5 * diameter
    inertia = np.zeros(gap.shape + (3, 3))
    inertia[..., 0, 0] = mass * (b**2 + c**2) / 5
    inertia[..., 1, 1] = mass * (a**2 + c**2) / 5
    inertia[..., 2, 2] = mass * (a**2 + b**2) / 5
    return inertia


def world_inertia(R_wo, inertia_body):
    """Inertia in B_N, I = R I_b R^T, eq. (2.17); (T, 3, 3) each."""
    return R_wo @ inertia_body @ np.swapaxes(R_wo, -1, -2)


def mass_matrix(mass, inertia_world):
    """M_b of (2.18): blkdiag(m_b I_3, I); (T, 3, 3) -> (T, 6, 6)."""
    M = np.zeros(inertia_world.shape[:-2] + (6, 6))
    M[..., :3, :3] = mass * np.eye(3)
    M[..., 3:, 3:] = inertia_world
    return M


def coriolis_matrix(omega, inertia_world):
    """C_b of (2.18): blkdiag(0, [omega] I); omega (T, 3) -> (T, 6, 6)."""
    C = np.zeros(inertia_world.shape[:-2] + (6, 6))
    C[..., 3:, 3:] = skew(omega) @ inertia_world
    return C


def object_wrench(nu, nu_dot, mass, inertia_world, gravity):
    """Total contact wrench on the object w = M_b nu_dot + C_b nu - w_app, eq. (3.11).

    nu, nu_dot (T, 6) object twist (v, omega) and its rate in B_N;
    inertia_world (T, 3, 3); gravity (3,) [m/s^2]; w_app = (m_b g, 0).
    Returns w (T, 6) = (f [N], tau [N m]) at the CoM, world-aligned.
    """
    M = mass_matrix(mass, inertia_world)
    C = coriolis_matrix(nu[:, 3:], inertia_world)
    w_app = np.concatenate([mass * np.asarray(gravity, dtype=float), np.zeros(3)])
    return np.einsum('tij,tj->ti', M, nu_dot) + np.einsum('tij,tj->ti', C, nu) - w_app
