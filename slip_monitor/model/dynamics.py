"""Object dynamics (thesis 2.1.5, 3.5, 3.8.3).

The object's inertia about its CoM (the squeezed ball's variable one, 3.25,
or a rigid object's constant tensor) and the Newton-Euler equations in the
world-aligned body frame B_N at the CoM.
"""

import numpy as np

from slip_monitor.model import vectors as vec
from slip_monitor.model.params import inertia_matrix
from slip_monitor.model.vectors import compiled

_AXES = {'x': 0, 'y': 1, 'z': 2}


def object_inertia(obj, gap):
    """The object's inertia about its CoM in the grasp frame at finger gap q_7 [m]: (3, 3) [kg m^2].

    obj: ObjectParams. soft_sphere: (3.25), squeezed along y by the gap;
    sphere: 2/5 m r^2; box: m (b^2 + c^2) / 12 per axis; cylinder: m r^2 / 2
    about its axis, m (3 r^2 + L^2) / 12 across; tensor: as given. Only the
    soft sphere depends on the gap.
    """
    m = obj.mass
    if obj.inertia == 'soft_sphere':
        return np.diag(principal_inertia(float(gap), obj.diameter, m))
    if obj.inertia == 'sphere':
        return np.eye(3) * 0.4 * m * obj.radius**2
    if obj.inertia == 'box':
        x, y, z = np.square(obj.size)
        return np.diag([y + z, x + z, x + y]) * m / 12.0
    if obj.inertia == 'cylinder':
        moments = np.full(3, m * (3.0 * obj.radius**2 + obj.length**2) / 12.0)
        moments[_AXES[obj.axis]] = 0.5 * m * obj.radius**2
        return np.diag(moments)
    return inertia_matrix(obj.tensor)


@compiled
def principal_inertia(gap, diameter, mass):
    """Diagonal of the body inertia I_b(q_7), eq. (3.25): (I_xx, I_yy, I_zz) [kg m^2].

    gap: q_7 [m]; the squeezed semi-axis q_7 / 2 lies along body y, the
    other two stay x_e = d_e / 2.
    """
    x_e = 0.5 * diameter
    across = 0.2 * mass * (0.25 * gap * gap + x_e**2)
    return across, 0.4 * mass * x_e**2, across


def inertia_constants(obj):
    """(soft, d_e, body tensor) of ObjectParams: what the compiled inertia takes.

    soft: the thesis's squeezed ball, whose inertia (3.25) follows the gap;
    otherwise the tensor (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) [kg m^2] about the CoM
    in the grasp frame is constant.
    """
    soft = obj.inertia == 'soft_sphere'
    matrix = np.zeros((3, 3)) if soft else object_inertia(obj, 0.0)
    tensor = (matrix[0, 0], matrix[1, 1], matrix[2, 2], matrix[0, 1], matrix[0, 2], matrix[1, 2])
    return soft, float(obj.diameter), tuple(float(v) for v in tensor)


@compiled
def body_inertia(gap, inertia, mass):
    """I_b about the CoM in the body (grasp) frame at gap q_7 [m]: (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) [kg m^2].

    inertia: inertia_constants; the soft sphere's from (3.25), else the constant tensor.
    """
    soft, diameter, tensor = inertia
    if soft:
        xx, yy, zz = principal_inertia(gap, diameter, mass)
        return (xx, yy, zz, 0.0, 0.0, 0.0)
    return tensor


@compiled
def _inertia_times(body_axes, inertia, u):
    """I u with I = R I_b R^T (2.17): R (I_b (R^T u)), R's columns the body axes; inertia from body_inertia."""
    xx, yy, zz, xy, xz, yz = inertia
    b = (vec.dot(body_axes[0], u), vec.dot(body_axes[1], u), vec.dot(body_axes[2], u))
    moment = (xx * b[0] + xy * b[1] + xz * b[2], xy * b[0] + yy * b[1] + yz * b[2], xz * b[0] + yz * b[1] + zz * b[2])
    total = (0.0, 0.0, 0.0)
    for k in range(3):
        total = vec.add(total, vec.scale(moment[k], body_axes[k]))
    return total


@compiled
def contact_wrench_on_object(omega, v_dot, omega_dot, body_axes, inertia, mass, gravity):
    """Total contact wrench w = M_b nu_dot + C_b nu - w_app (3.11) written out, for one sample.

    omega, v_dot, omega_dot: angular velocity, CoM acceleration and angular
    acceleration; body_axes: the object's (x_o, y_o, z_o) in the world;
    inertia: I_b from body_inertia; gravity: vector. Newton at the CoM and
    Euler with the full tensor, I omega_dot + omega x I omega. Returns
    (force [N], torque [N m]) at the CoM.
    """
    force = vec.scale(mass, vec.sub(v_dot, gravity))
    torque = vec.add(_inertia_times(body_axes, inertia, omega_dot),
                     vec.cross(omega, _inertia_times(body_axes, inertia, omega)))
    return force, torque


@compiled
def object_wrenches(R_wo, nu, nu_dot, gap, inertia, mass, gravity):
    """contact_wrench_on_object for every sample: R_wo (T, 3, 3), nu, nu_dot (T, 6), gap (T,) -> (T, 6).

    inertia: inertia_constants of the object.
    """
    out = np.empty((nu.shape[0], 6))
    g = (gravity[0], gravity[1], gravity[2])
    for k in range(nu.shape[0]):
        axes = ((R_wo[k, 0, 0], R_wo[k, 1, 0], R_wo[k, 2, 0]), (R_wo[k, 0, 1], R_wo[k, 1, 1], R_wo[k, 2, 1]),
                (R_wo[k, 0, 2], R_wo[k, 1, 2], R_wo[k, 2, 2]))
        force, torque = contact_wrench_on_object(vec.at(nu[k], 3), vec.at(nu_dot[k], 0), vec.at(nu_dot[k], 3), axes,
                                                 body_inertia(gap[k], inertia, mass), mass, g)
        for j in range(3):
            out[k, j], out[k, 3 + j] = force[j], torque[j]
    return out
