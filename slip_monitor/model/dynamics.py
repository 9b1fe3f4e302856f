"""Object dynamics (thesis 2.1.5, 3.5, 3.8.3).

Variable inertia of the squeezed ball and the Newton-Euler equations in the
world-aligned body frame B_N at the CoM.
"""

import numpy as np

from slip_monitor.model import vectors as vec
from slip_monitor.model.rotations import skew


def principal_inertia(gap, diameter, mass):
    """Diagonal of the body inertia I_b(q_7), eq. (3.25): (I_xx, I_yy, I_zz) [kg m^2].

    gap: q_7 [m], a float or (T,) array; the squeezed semi-axis q_7 / 2 lies
    along body y, the other two stay x_e = d_e / 2.
    """
    x_e = 0.5 * diameter
    across = 0.2 * mass * (0.25 * gap * gap + x_e**2)
    return across, 0.4 * mass * x_e**2, across


def body_inertia(gap, diameter, mass):
    """Body inertia I_b(q_7) of an ellipsoid squeezed along body y, eq. (3.25).

    gap (T,) finger gap q_7 [m]; diameter d_e [m]; mass m_b [kg].
    The squeezed semi-axis is q_7 / 2; the other two stay x_e = d_e / 2.
    Returns (T, 3, 3) [kg m^2].
    """
    gap = np.asarray(gap, dtype=float)
    inertia = np.zeros(gap.shape + (3, 3))
    for k, value in enumerate(principal_inertia(gap, diameter, mass)):
        inertia[..., k, k] = value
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


def contact_wrench_on_object(w, v_dot, w_dot, body_axes, principal, mass, gravity):
    """Total contact wrench w = M_b nu_dot + C_b nu - w_app (3.11) written out, in component vectors.

    w, v_dot, w_dot: angular velocity, CoM acceleration and angular
    acceleration; body_axes: the object's (x_o, y_o, z_o) in the world;
    principal: (I_xx, I_yy, I_zz) from principal_inertia; gravity (3,).
    With I = R I_b R^T (2.17), I u = sum_k I_k (b_k . u) b_k.
    Returns (force [N], torque [N m]) at the CoM.
    """
    def inertia_times(u):
        total = (0.0, 0.0, 0.0)
        for axis, moment in zip(body_axes, principal):
            total = vec.add(total, vec.scale(moment * vec.dot(axis, u), axis))
        return total

    force = vec.scale(mass, vec.sub(v_dot, tuple(gravity)))
    torque = vec.add(inertia_times(w_dot), vec.cross(w, inertia_times(w)))
    return force, torque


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
