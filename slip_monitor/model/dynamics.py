"""Object dynamics (thesis 2.1.5, 3.5, 3.8.3).

Variable inertia of the squeezed ball and the Newton-Euler equations in the
world-aligned body frame B_N at the CoM.
"""

from slip_monitor.model import vectors as vec


def principal_inertia(gap, diameter, mass):
    """Diagonal of the body inertia I_b(q_7), eq. (3.25): (I_xx, I_yy, I_zz) [kg m^2].

    gap: q_7 [m], a float or (T,) array; the squeezed semi-axis q_7 / 2 lies
    along body y, the other two stay x_e = d_e / 2.
    """
    x_e = 0.5 * diameter
    across = 0.2 * mass * (0.25 * gap * gap + x_e**2)
    return across, 0.4 * mass * x_e**2, across


def contact_wrench_on_object(omega, v_dot, omega_dot, body_axes, principal, mass, gravity):
    """Total contact wrench w = M_b nu_dot + C_b nu - w_app (3.11) written out, in component vectors.

    omega, v_dot, omega_dot: angular velocity, CoM acceleration and angular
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
    torque = vec.add(inertia_times(omega_dot), vec.cross(omega, inertia_times(omega)))
    return force, torque
