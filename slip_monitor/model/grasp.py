"""Grasp quantities (thesis 3.3, 3.4, 3.8.2).

The grasp matrix G (3.6) and its time derivative as operators on component
vectors, and the Gram matrix G G^T that (3.12) and QP (3.15) invert. The
contact frames and J qd come from the robot model (robot.py).

Two contacts, one per finger of a parallel gripper. Contact frame i: x =
contact normal into the object, z = the approach direction. Each contact
keeps the soft-finger selection S_i: three forces and the torsion about the
normal, so lambda_i = (f_x, f_y, f_z, tau_x) in contact frame i and J, G^T
have 4 rows per contact.
"""

from typing import NamedTuple

import numpy as np

from slip_monitor.model import vectors as vec

N_CONTACTS = 2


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


def grasp_transpose_apply(contacts, p, v, omega):
    """G^T nu (3.4) without forming G: per contact (R_c^T (v + omega x r_i), x_c . omega), r_i = c_i - p.

    contacts: Contact pair; p, v, omega (object CoM, its velocity and angular
    velocity): vectors. Returns 8 components.
    """
    rows = []
    for contact in contacts:
        rows += in_contact_frame(contact, vec.add(v, vec.cross(omega, vec.sub(contact.position, p))), omega)
    return rows


def grasp_transpose_dot_apply(contacts, omega_f, p, v, omega):
    """G_dot^T nu without forming G_dot: R_c^T (omega x (c_dot - v) - omega_f x (v + omega x r)).

    The torsion row is (omega_f x x_c) . omega = x_c . (omega x omega_f); omega_f
    is the finger's angular velocity. Arguments as grasp_transpose_apply.
    Returns 8 components.
    """
    rows = []
    spin = vec.cross(omega, omega_f)
    for contact in contacts:
        u = vec.add(v, vec.cross(omega, vec.sub(contact.position, p)))
        shift = vec.sub(vec.cross(omega, vec.sub(contact.velocity, v)), vec.cross(omega_f, u))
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


def grasp_matrix_transpose(contacts, p, samples):
    """G^T (3.6) as a (T, 8, 6) matrix, column j = grasp_transpose_apply of the unit twist e_j (for OSQP)."""
    columns = []
    for j in range(6):
        unit = [float(j == k) for k in range(6)]
        columns.append(vec.scalars_to_array(grasp_transpose_apply(contacts, p, tuple(unit[:3]), tuple(unit[3:])),
                                            samples))
    return np.stack(columns, axis=-1)
