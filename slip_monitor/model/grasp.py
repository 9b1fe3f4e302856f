"""Grasp quantities (thesis 3.3, 3.4, 3.8.2).

Contact frames, the contact Jacobian J (3.9), the grasp matrix G (3.6), and
their time derivatives.

Two contacts, one per finger of a parallel gripper whose last joint is the
finger gap. Contact frame i: x = contact normal into the object, z = the
approach direction. Each contact keeps the soft-finger selection S_i: three
forces and the torsion about the normal, so lambda_i = (f_x, f_y, f_z, tau_x)
in contact frame i and J, G^T have 4 rows per contact.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from slip_monitor.model import vectors as vec
from slip_monitor.model.kinematics import point_jacobian, point_jacobian_dot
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


class Contact(NamedTuple):
    """One contact as the arm moves it, world frame, as component vectors (see vectors.py).

    position c_i; frame axes x (the normal into the object), y, z (approach);
    velocity c_dot_i of the contact point.
    """

    position: tuple
    x: tuple
    y: tuple
    z: tuple
    velocity: tuple


@dataclass(frozen=True)
class FingerContacts:
    """The two contacts and the arm's contact twists, components (floats or (T,) arrays).

    contacts: (Contact, Contact); arm_twist = J qd and arm_accel =
    J qdd + J_dot qd as 8 components, per contact (v, omega_x) in frame c_i
    (3.7-3.9).
    """

    contacts: tuple
    arm_twist: list
    arm_accel: list


def finger_contacts(chain, motion, gap, gap_rate, gap_accel, robot, contact_offset):
    """Contact frames (3.8.2) and the arm's contact twists J qd and d/dt (J qd), without forming J.

    Finger i rides the last (prismatic) joint with sign +1 / -1 (3.4):
    c_i = O_{n-1} + rho_i, rho_i turning with the finger and sliding along
    z_{n-1} at +-1/2 q_7 rate. In contact frame i, J qd = (R_c^T v_c,
    x_c . omega_f) and d/dt (J qd) = (R_c^T (a_c - omega_f x v_c),
    x_c . omega_dot_f), as (omega_f x x_c) . omega_f = 0.
    chain: Chain; motion: chain_motion's (omega, omega_dot, v, a); gap,
    gap_rate, gap_accel: q_7 and its derivatives as components (floats or
    (T,) arrays); contact_offset: d_c [m].
    """
    omega, omega_dot, v, a = motion
    x7, y7, z7, o7 = chain.x[-1], chain.y[-1], chain.z[-1], chain.origin[-1]
    w, w_dot = omega[-1], omega_dot[-1]
    slide_axis = chain.z[-2]
    first = vec.sub(o7, vec.scale(contact_offset, y7))
    positions = (first, vec.sub(first, vec.scale(gap, z7)))
    contacts, twist, accel = [], [], []
    for i, (sign, c) in enumerate(zip(FINGER_SIGN, positions)):
        x, y, z = (vec.combine(R_FINGER_CONTACT[i][:, j].tolist(), (x7, y7, z7)) for j in range(3))
        rho = vec.sub(c, chain.origin[-2])
        slide = vec.scale(sign * robot.joint_scale[-1] * gap_rate, slide_axis)
        slide_rate = vec.scale(sign * robot.joint_scale[-1] * gap_accel, slide_axis)
        w_rho = vec.cross(w, rho)
        v_c = vec.add(vec.add(v[-2], w_rho), slide)
        a_c = vec.add(vec.add(vec.add(a[-2], vec.cross(w_dot, rho)), vec.cross(w, w_rho)),
                      vec.add(vec.scale(2.0, vec.cross(w, slide)), slide_rate))
        contact = Contact(c, x, y, z, v_c)
        contacts.append(contact)
        twist += in_contact_frame(contact, v_c, w)
        accel += in_contact_frame(contact, vec.sub(a_c, vec.cross(w, v_c)), w_dot)
    return FingerContacts(contacts=tuple(contacts), arm_twist=twist, arm_accel=accel)


def in_contact_frame(contact, linear, angular):
    """S_i of 3.2.2 applied to a world twist (or wrench) at the contact: (R_c^T linear, x_c . angular)."""
    return [vec.dot(contact.x, linear), vec.dot(contact.y, linear), vec.dot(contact.z, linear),
            vec.dot(contact.x, angular)]


def contact_frame_array(contacts, samples):
    """T_wc (T, 2, 4, 4) from component contacts."""
    T_wc = np.zeros((samples, N_CONTACTS, 4, 4))
    for i, contact in enumerate(contacts):
        T_wc[:, i, :3, :3] = vec.rotation_to_array((contact.x, contact.y, contact.z), samples)
    T_wc[:, :, :3, 3] = vec.to_array([contact.position for contact in contacts], samples)
    T_wc[:, :, 3, 3] = 1.0
    return T_wc


def contacts_from_arrays(T_wc, v_wc):
    """Component contacts from arrays T_wc (T, 2, 4, 4) and v_wc (T, 2, 3)."""
    return tuple(Contact(*(vec.from_array(T_wc[:, i, :3, k]) for k in (3, 0, 1, 2)), vec.from_array(v_wc[:, i]))
                 for i in range(N_CONTACTS))


def grasp_transpose_apply(contacts, p, v, w):
    """G^T nu (3.4) without forming G: per contact (R_c^T (v + omega x r_i), x_c . omega), r_i = c_i - p.

    contacts: Contact pair; p, v, w (object CoM, its velocity and angular
    velocity): vectors. Returns 8 components.
    """
    rows = []
    for contact in contacts:
        rows += in_contact_frame(contact, vec.add(v, vec.cross(w, vec.sub(contact.position, p))), w)
    return rows


def grasp_transpose_dot_apply(contacts, omega_f, p, v, w):
    """G_dot^T nu without forming G_dot: R_c^T (omega x (c_dot - v) - omega_f x (v + omega x r)).

    The torsion row is (omega_f x x_c) . omega = x_c . (omega x omega_f); omega_f
    is the finger's angular velocity. Arguments as grasp_transpose_apply.
    Returns 8 components.
    """
    rows = []
    spin = vec.cross(w, omega_f)
    for contact in contacts:
        u = vec.add(v, vec.cross(w, vec.sub(contact.position, p)))
        shift = vec.sub(vec.cross(w, vec.sub(contact.velocity, v)), vec.cross(omega_f, u))
        rows += in_contact_frame(contact, shift, spin)
    return rows


def grasp_apply(contacts, p, lam):
    """G lambda (3.13) without forming G: sum of (R_c f_c, r_i x R_c f_c + x_c tau_c); lam: 8 components.

    Returns (force, torque) vectors at the CoM p.
    """
    force, torque = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    for i, contact in enumerate(contacts):
        f_x, f_y, f_z, tau = lam[4 * i:4 * i + 4]
        f = vec.add(vec.add(vec.scale(f_x, contact.x), vec.scale(f_y, contact.y)), vec.scale(f_z, contact.z))
        force = vec.add(force, f)
        torque = vec.add(torque, vec.add(vec.cross(vec.sub(contact.position, p), f), vec.scale(tau, contact.x)))
    return force, torque


class GraspGram:
    """G G^T of two soft contacts, factored once to solve (G G^T)^{-1} y for many y.

    G G^T = [[2 I, -[s]], [[s], D]] with s = r_1 + r_2 and
    D = sum (|r_i|^2 I - r_i r_i^T + x_i x_i^T); eliminating the force block
    leaves M omega = tau - s x f / 2 with M = D + [s]^2 / 2, a symmetric 3 x 3
    inverted by its adjugate, and then v = (f + s x omega) / 2.
    contacts: Contact pair; p: the object CoM (vector).
    """

    def __init__(self, contacts, p):
        (x1, x2), (r1, r2) = ((c.x for c in contacts), (vec.sub(c.position, p) for c in contacts))
        s = vec.add(r1, r2)
        trace = vec.dot(r1, r1) + vec.dot(r2, r2) - 0.5 * vec.dot(s, s)

        def entry(i, j):
            value = x1[i] * x1[j] + x2[i] * x2[j] - r1[i] * r1[j] - r2[i] * r2[j] + 0.5 * s[i] * s[j]
            return value + trace if i == j else value

        a, b, c, d, e, f = entry(0, 0), entry(0, 1), entry(0, 2), entry(1, 1), entry(1, 2), entry(2, 2)
        A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
        D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
        inv_det = 1.0 / (a * A + b * B + c * C)
        self._inverse = ((A * inv_det, B * inv_det, C * inv_det), (B * inv_det, D * inv_det, E * inv_det),
                         (C * inv_det, E * inv_det, F * inv_det))
        self._s = s

    def solve(self, force, torque):
        """(G G^T)^{-1} (force, torque) as (v, omega) vectors."""
        rhs = vec.sub(torque, vec.scale(0.5, vec.cross(self._s, force)))
        omega = tuple(vec.dot(row, rhs) for row in self._inverse)
        return vec.scale(0.5, vec.add(force, vec.cross(self._s, omega))), omega


def left_pseudo_inverse(G_T):
    """G^{+L} = (G G^T)^{-1} G of (3.12); G_T (T, 8, 6) -> (T, 6, 8)."""
    G = np.swapaxes(G_T, -1, -2)
    return np.linalg.solve(G @ G_T, G)
