"""Grasp quantities (thesis 3.3, 3.4, 3.8.2).

Contact frames, the contact Jacobian J (3.9), the grasp matrix G (3.6), and
their time derivatives.

Two contacts, one per finger of a parallel gripper whose last joint is the
finger gap. Contact frame i: x = contact normal into the object, z = the
approach direction. Each contact keeps the soft-finger selection S_i: three
forces and the torsion about the normal, so lambda_i = (f_x, f_y, f_z, tau_x)
in contact frame i and J, G^T have 4 rows per contact.
"""

import numpy as np

from slip_monitor.model.kinematics import point_jacobian, point_jacobian_dot
from slip_monitor.model.rotations import skew

N_CONTACTS = 2
SOFT_CONTACT_ROWS = (0, 1, 2, 3)   # S_i of 3.2.2 picks (v_x, v_y, v_z, omega_x) / (f, tau_x)
FINGER_SIGN = (1.0, -1.0)          # contact 2 moves against z_6 as the gap opens (3.4)


def finger_to_contact(gap, contact_offset):
    """H_c1^7 and H_c2^7 of 3.8.2; gap (T,) = q_7 [m], contact_offset = d_c [m]. Returns (T, 2, 4, 4)."""
    gap = np.asarray(gap, dtype=float)
    H = np.zeros(gap.shape + (N_CONTACTS, 4, 4))
    H[..., 0, :3, :3] = [[0, 1, 0], [0, 0, -1], [-1, 0, 0]]
    H[..., 1, :3, :3] = [[0, -1, 0], [0, 0, -1], [1, 0, 0]]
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
