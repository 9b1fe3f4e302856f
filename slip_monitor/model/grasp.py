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

from slip_monitor.model.kinematics import cross, dot, point_jacobian, point_jacobian_dot
from slip_monitor.model.rotations import skew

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
    return finger_contact_frames(frames[:, -1, :3, :3], frames[:, -1, :3, 3], gap, contact_offset)


def finger_contact_frames(R_w7, p_w7, gap, contact_offset):
    """T_wc = T_w7 H_ci^7 (3.8.2) from the finger frame R_w7 (T, 3, 3), p_w7 (T, 3). Returns (T, 2, 4, 4).

    Multiplied out: the rotations are constant in frame 7 and the offsets
    (0, -d_c, 0), (0, -d_c, -q_7) are its axes scaled.
    """
    T_wc = np.zeros((len(R_w7), N_CONTACTS, 4, 4))
    T_wc[:, :, :3, :3] = np.moveaxis(np.tensordot(R_w7, R_FINGER_CONTACT, axes=([2], [1])), 2, 1)
    shifted = p_w7 - contact_offset * R_w7[:, :, 1]
    T_wc[:, 0, :3, 3] = shifted
    T_wc[:, 1, :3, 3] = shifted - np.asarray(gap, dtype=float)[:, None] * R_w7[:, :, 2]
    T_wc[:, :, 3, 3] = 1.0
    return T_wc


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


def contact_point_motion(chain, omega, omega_dot, v, a, T_wc, qd, qdd, robot):
    """Velocity and acceleration of each contact point, moving with its finger, world frame.

    Finger i rides the last (prismatic) joint with sign +1 / -1 (3.4):
    c_i = O_{n-1} + rho_i, rho_i turning with the finger and sliding along
    z_{n-1} at +-1/2 q_7 rate. chain: Chain; omega, omega_dot, v, a: lists
    from chain_motion; T_wc (T, 2, 4, 4); qd, qdd (T, n).
    Returns v_wc, a_wc, each (T, 2, 3).
    """
    sign = np.asarray(FINGER_SIGN)[None, :, None]
    scale = robot.joint_scale[-1]
    axis = chain.z[-2][:, None]
    slide, slide_rate = sign * scale * qd[:, -1, None, None] * axis, sign * scale * qdd[:, -1, None, None] * axis
    w, w_dot = omega[-1][:, None], omega_dot[-1][:, None]
    rho = T_wc[:, :, :3, 3] - chain.origin[-2][:, None]
    v_wc = v[-2][:, None] + cross(w, rho) + slide
    a_wc = a[-2][:, None] + cross(w_dot, rho) + cross(w, cross(w, rho)) + 2.0 * cross(w, slide) + slide_rate
    return v_wc, a_wc


def to_contact(R_wc, x):
    """World vectors x (T, 2, 3) seen in their contact frames, R_c^T x."""
    return np.einsum('tcji,tcj->tci', R_wc, x)


def arm_contact_twist(R_wc, v_wc, omega_f):
    """J qd (3.7-3.9) without forming J: per contact (R_c^T v_c, x_c . omega_f), (T, 8)."""
    return np.concatenate([to_contact(R_wc, v_wc), dot(R_wc[..., 0], omega_f[:, None])[..., None]],
                          axis=-1).reshape(len(R_wc), 4 * N_CONTACTS)


def arm_contact_acceleration(R_wc, v_wc, a_wc, omega_f, omega_dot_f):
    """J qdd + J_dot qd = d/dt (J qd) without forming J or J_dot, (T, 8).

    d/dt (R_c^T v_c) = R_c^T (a_c - omega_f x v_c); d/dt (x_c . omega_f) =
    x_c . omega_dot_f, as (omega_f x x_c) . omega_f = 0.
    """
    linear = to_contact(R_wc, a_wc - cross(omega_f[:, None], v_wc))
    torsion = dot(R_wc[..., 0], omega_dot_f[:, None])[..., None]
    return np.concatenate([linear, torsion], axis=-1).reshape(len(R_wc), 4 * N_CONTACTS)


def grasp_transpose_apply(R_wc, lever, nu):
    """G^T nu (3.4) without forming G: per contact (R_c^T (v + omega x r_i), x_c . omega).

    lever (T, 2, 3): r_i = c_i - p; nu (T, 6). Returns (T, 8).
    """
    omega = nu[:, None, 3:]
    linear = to_contact(R_wc, nu[:, None, :3] + cross(omega, lever))
    torsion = dot(R_wc[..., 0], omega)[..., None]
    return np.concatenate([linear, torsion], axis=-1).reshape(len(R_wc), 4 * N_CONTACTS)


def grasp_transpose_dot_apply(R_wc, omega_f, lever, v_wc, nu):
    """G_dot^T nu without forming G_dot: R_c^T (omega x (c_dot - v) - omega_f x (v + omega x r)), (T, 8).

    The torsion row is (omega_f x x_c) . omega. Arguments as grasp_transpose_apply,
    with omega_f (T, 3) the finger's angular velocity and v_wc (T, 2, 3) c_dot.
    """
    v, omega = nu[:, None, :3], nu[:, None, 3:]
    turn = omega_f[:, None]
    shift = cross(omega, v_wc - v) - cross(turn, v + cross(omega, lever))
    torsion = dot(cross(turn, R_wc[..., 0]), omega)[..., None]
    return np.concatenate([to_contact(R_wc, shift), torsion], axis=-1).reshape(len(R_wc), 4 * N_CONTACTS)


def grasp_apply(R_wc, lever, lam):
    """G lambda (3.13) without forming G: sum over contacts of (R_c f_c, r_i x R_c f_c + x_c tau_c), (T, 6)."""
    lam = lam.reshape(len(R_wc), N_CONTACTS, 4)
    force = np.einsum('tcij,tcj->tci', R_wc, lam[..., :3])
    torque = cross(lever, force) + R_wc[..., 0] * lam[..., 3:]
    return np.concatenate([force[:, 0] + force[:, 1], torque[:, 0] + torque[:, 1]], axis=-1)


class GraspGram:
    """G G^T of two soft contacts, factored once to solve (G G^T)^{-1} y for many y.

    G G^T = [[2 I, -[s]], [[s], D]] with s = r_1 + r_2 and
    D = sum (|r_i|^2 I - r_i r_i^T + x_i x_i^T); eliminating the force block
    leaves M omega = tau - s x f / 2 with M = D + [s]^2 / 2, a symmetric 3 x 3
    inverted by its adjugate, and then v = (f + s x omega) / 2.
    R_wc (T, 2, 3, 3) contact frames; lever (T, 2, 3) r_i = c_i - p.
    The six entries of M are kept as (T,) arrays: 3 x 3 stacks are slow in numpy.
    """

    def __init__(self, R_wc, lever):
        x = R_wc[..., 0]
        x1, x2, r1, r2 = x[:, 0], x[:, 1], lever[:, 0], lever[:, 1]
        s = r1 + r2
        trace = dot(r1, r1) + dot(r2, r2) - 0.5 * dot(s, s)

        def entry(i, j):
            value = (x1[:, i] * x1[:, j] + x2[:, i] * x2[:, j] - r1[:, i] * r1[:, j] - r2[:, i] * r2[:, j]
                     + 0.5 * s[:, i] * s[:, j])
            return value + trace if i == j else value

        a, b, c, d, e, f = entry(0, 0), entry(0, 1), entry(0, 2), entry(1, 1), entry(1, 2), entry(2, 2)
        A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
        D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
        inv_det = 1.0 / (a * A + b * B + c * C)
        self._inverse = [[A * inv_det, B * inv_det, C * inv_det], [B * inv_det, D * inv_det, E * inv_det],
                         [C * inv_det, E * inv_det, F * inv_det]]
        self._s = s

    def solve(self, y):
        """(G G^T)^{-1} y for y (T, 6)."""
        f = y[:, :3]
        rhs = y[:, 3:] - 0.5 * cross(self._s, f)
        omega = np.stack([row[0] * rhs[:, 0] + row[1] * rhs[:, 1] + row[2] * rhs[:, 2] for row in self._inverse],
                         axis=-1)
        return np.concatenate([0.5 * (f + cross(self._s, omega)), omega], axis=1)


def left_pseudo_inverse(G_T):
    """G^{+L} = (G G^T)^{-1} G of (3.12); G_T (T, 8, 6) -> (T, 6, 8)."""
    G = np.swapaxes(G_T, -1, -2)
    return np.linalg.solve(G @ G_T, G)
