"""Grasp quantities (thesis 3.3, 3.4, 3.8.2).

The grasp matrix G (3.6) and its time derivative as operators, and the Gram
matrix G G^T that (3.12) and QP (3.15) invert, for one sample (compiled, see
vectors.py). The contact frames and J qd come from the robot model
(robot.py), packed per sample into one row of ARM_WIDTH floats.

Two contacts, one per finger of a parallel gripper. Contact frame i: x =
contact normal into the object, z = the approach direction. Each contact
keeps the soft-finger selection S_i: three forces and the torsion about the
normal, so lambda_i = (f_x, f_y, f_z, tau_x) in contact frame i and J, G^T
have 4 rows per contact.
"""

import numpy as np

from slip_monitor.model import vectors as vec
from slip_monitor.model.vectors import compiled

N_CONTACTS = 2
CONTACT_ROWS = 4      # (v_x, v_y, v_z, omega_x) of each contact: the soft-finger selection S_i of 3.2.2
# One sample of the arm, packed: per contact i at CONTACT_WIDTH * i its point c_i, frame axes x_i
# (the normal into the object), y_i, z_i (approach) and point velocity c_dot_i, world frame; then
# the fingers' angular velocity omega_f, J qd and J qdd + J_dot qd (8 each, per contact in its frame).
CONTACT_WIDTH = 15
OMEGA_F = N_CONTACTS * CONTACT_WIDTH
TWIST = OMEGA_F + 3
ACCEL = TWIST + N_CONTACTS * CONTACT_ROWS
ARM_WIDTH = ACCEL + N_CONTACTS * CONTACT_ROWS


@compiled
def contact(arm, i):
    """Contact i of an arm row: (c_i, x_i, y_i, z_i, c_dot_i) vectors."""
    base = CONTACT_WIDTH * i
    return (vec.at(arm, base), vec.at(arm, base + 3), vec.at(arm, base + 6), vec.at(arm, base + 9),
            vec.at(arm, base + 12))


@compiled
def in_contact_frame(x, y, z, linear, angular):
    """S_i of 3.2.2 applied to a world twist (or wrench) at the contact: (R_c^T linear, x_c . angular)."""
    return (vec.dot(x, linear), vec.dot(y, linear), vec.dot(z, linear), vec.dot(x, angular))


@compiled
def _contact_twist(arm, i, p, v, omega):
    c, x, y, z, _ = contact(arm, i)
    return in_contact_frame(x, y, z, vec.add(v, vec.cross(omega, vec.sub(c, p))), omega)


@compiled
def grasp_transpose_apply(arm, p, v, omega):
    """G^T nu (3.4) without forming G: per contact (R_c^T (v + omega x r_i), x_c . omega), r_i = c_i - p.

    arm: one arm row; p, v, omega: object CoM, its velocity and angular
    velocity (vectors). Returns 8 floats, per contact (v, omega_x) in frame c_i.
    """
    return _contact_twist(arm, 0, p, v, omega) + _contact_twist(arm, 1, p, v, omega)


@compiled
def _contact_twist_rate(arm, i, p, v, omega):
    c, x, y, z, c_dot = contact(arm, i)
    omega_f = vec.at(arm, OMEGA_F)
    u = vec.add(v, vec.cross(omega, vec.sub(c, p)))
    shift = vec.sub(vec.cross(omega, vec.sub(c_dot, v)), vec.cross(omega_f, u))
    return in_contact_frame(x, y, z, shift, vec.cross(omega, omega_f))


@compiled
def grasp_transpose_dot_apply(arm, p, v, omega):
    """G_dot^T nu without forming G_dot: R_c^T (omega x (c_dot - v) - omega_f x (v + omega x r)).

    The torsion row is (omega_f x x_c) . omega = x_c . (omega x omega_f);
    omega_f is the fingers' angular velocity. Arguments as
    grasp_transpose_apply; returns 8 floats.
    """
    return _contact_twist_rate(arm, 0, p, v, omega) + _contact_twist_rate(arm, 1, p, v, omega)


@compiled
def grasp_apply(arm, p, lam):
    """G lambda (3.13) without forming G: sum of (R_c f_c, r_i x R_c f_c + x_c tau_c); lam: 8 floats.

    Returns (force, torque) vectors at the CoM p.
    """
    force, torque = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    for i in range(N_CONTACTS):
        c, x, y, z, _ = contact(arm, i)
        k = CONTACT_ROWS * i
        f = vec.add(vec.add(vec.scale(lam[k], x), vec.scale(lam[k + 1], y)), vec.scale(lam[k + 2], z))
        force = vec.add(force, f)
        torque = vec.add(torque, vec.add(vec.cross(vec.sub(c, p), f), vec.scale(lam[k + 3], x)))
    return force, torque


@compiled
def grasp_gram(arm, p):
    """G G^T of the two soft contacts, factored to solve (G G^T)^{-1} y (gram_solve).

    G G^T = [[2 I, -[s]], [[s], D]] with s = r_1 + r_2 and
    D = sum (|r_i|^2 I - r_i r_i^T + x_i x_i^T); eliminating the force block
    leaves M omega = tau - s x f / 2 with M = D + [s]^2 / 2, a symmetric 3 x 3
    inverted by its adjugate. Returns (M^{-1} as its 6 entries, s).
    """
    c1, x1, _, _, _ = contact(arm, 0)
    c2, x2, _, _, _ = contact(arm, 1)
    r1, r2 = vec.sub(c1, p), vec.sub(c2, p)
    s = vec.add(r1, r2)
    trace = vec.dot(r1, r1) + vec.dot(r2, r2) - 0.5 * vec.dot(s, s)
    a = x1[0] * x1[0] + x2[0] * x2[0] - r1[0] * r1[0] - r2[0] * r2[0] + 0.5 * s[0] * s[0] + trace
    b = x1[0] * x1[1] + x2[0] * x2[1] - r1[0] * r1[1] - r2[0] * r2[1] + 0.5 * s[0] * s[1]
    c = x1[0] * x1[2] + x2[0] * x2[2] - r1[0] * r1[2] - r2[0] * r2[2] + 0.5 * s[0] * s[2]
    d = x1[1] * x1[1] + x2[1] * x2[1] - r1[1] * r1[1] - r2[1] * r2[1] + 0.5 * s[1] * s[1] + trace
    e = x1[1] * x1[2] + x2[1] * x2[2] - r1[1] * r1[2] - r2[1] * r2[2] + 0.5 * s[1] * s[2]
    f = x1[2] * x1[2] + x2[2] * x2[2] - r1[2] * r1[2] - r2[2] * r2[2] + 0.5 * s[2] * s[2] + trace
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
    inv_det = 1.0 / (a * A + b * B + c * C)
    return (A * inv_det, B * inv_det, C * inv_det, D * inv_det, E * inv_det, F * inv_det), s


@compiled
def gram_solve(gram, force, torque):
    """(G G^T)^{-1} (force, torque) as (v, omega) vectors; gram from grasp_gram."""
    (A, B, C, D, E, F), s = gram
    rhs = vec.sub(torque, vec.scale(0.5, vec.cross(s, force)))
    omega = (A * rhs[0] + B * rhs[1] + C * rhs[2], B * rhs[0] + D * rhs[1] + E * rhs[2],
             C * rhs[0] + E * rhs[1] + F * rhs[2])
    return vec.scale(0.5, vec.add(force, vec.cross(s, omega))), omega


@compiled
def grasp_matrix_transpose(arms, p_wo):
    """G^T (3.6) as matrices (T, 8, 6), column j = grasp_transpose_apply of the unit twist e_j (for OSQP).

    arms (T, ARM_WIDTH); p_wo (T, 3).
    """
    out = np.empty((arms.shape[0], N_CONTACTS * CONTACT_ROWS, 6))
    zero = (0.0, 0.0, 0.0)
    units = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    for k in range(arms.shape[0]):
        p = vec.at(p_wo[k], 0)
        for j in range(3):
            linear = grasp_transpose_apply(arms[k], p, units[j], zero)
            angular = grasp_transpose_apply(arms[k], p, zero, units[j])
            for row in range(N_CONTACTS * CONTACT_ROWS):
                out[k, row, j] = linear[row]
                out[k, row, 3 + j] = angular[row]
    return out
