"""Manipulator kinematics (thesis 2.2).

DH chain, forward kinematics, point Jacobian (2.24) and its time
derivative, batched over samples.

Frames are numbered as the thesis's: frame 0 is the base (the N-frame),
frame k sits on link k, and joint k moves frame k about/along z_{k-1}.
"""

import numpy as np


def cross(a, b):
    """Cross product a x b over the last axis (3,), for any broadcastable batch shapes.

    numpy.cross checks and moves axes on every call; this is the bare formula.
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _check_joints(q, robot):
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != robot.n_joints:
        raise ValueError(f'q.shape={q.shape}; expected (T, {robot.n_joints})')
    return q


def forward_kinematics(q, robot):
    """Frames of every link, T_0k = A_1 ... A_k (2.20, Table 3.2).

    q: (T, n) joint positions [rad or m]; robot: RobotParams.
    Returns T_0k (T, n + 1, 4, 4), T_00 = identity.

    Each A_k is applied as what it is, a turn theta about z_{k-1}, a shift d
    along it, a shift a along the new x and a twist alpha about it, on the
    axis vectors of frame k-1: the same product as (2.20), without
    4 x 4 matrix products per sample (slow in numpy for small stacks).
    """
    q = _check_joints(q, robot)
    scale, prismatic = np.asarray(robot.joint_scale), robot.prismatic
    variable = scale * q
    theta = np.asarray(robot.theta_offset) + np.where(prismatic, 0.0, variable)
    d = np.asarray(robot.d) + np.where(prismatic, variable, 0.0)
    cos_t, sin_t = np.cos(theta)[..., None], np.sin(theta)[..., None]
    frames = np.zeros((q.shape[0], robot.n_joints + 1, 4, 4))
    frames[:, :, 3, 3] = 1.0
    frames[:, 0, :3, :3] = np.eye(3)
    x, y, z = (frames[:, 0, :3, k] for k in range(3))
    origin = frames[:, 0, :3, 3]
    for k in range(robot.n_joints):
        ca, sa = np.cos(robot.alpha[k]), np.sin(robot.alpha[k])
        x_turned = cos_t[:, k] * x + sin_t[:, k] * y
        y_turned = cos_t[:, k] * y - sin_t[:, k] * x
        origin = origin + d[:, k, None] * z + robot.a[k] * x_turned
        x, y, z = x_turned, ca * y_turned + sa * z, ca * z - sa * y_turned
        frames[:, k + 1, :3, 0], frames[:, k + 1, :3, 1], frames[:, k + 1, :3, 2] = x, y, z
        frames[:, k + 1, :3, 3] = origin
    return frames


def frame_motion(frames, qd, qdd, robot):
    """Velocities and accelerations of every link frame, world frame.

    The outward recursion of rigid-body kinematics: joint k adds its rate
    about (revolute) or along (prismatic) z_{k-1} to link k-1's motion.
    frames: (T, n + 1, 4, 4) from forward_kinematics; qd, qdd: (T, n).
    Returns omega, omega_dot [rad/s, rad/s^2] and v, a [m/s, m/s^2] of the
    frame origins, each (T, n + 1, 3); index 0 is the base.
    """
    qd, qdd = _check_joints(qd, robot), _check_joints(qdd, robot)
    scale = np.asarray(robot.joint_scale)
    rate, accel = scale * qd, scale * qdd
    z, origin = frames[:, :, :3, 2], frames[:, :, :3, 3]
    shape = origin.shape
    omega, omega_dot, v, a = (np.zeros(shape) for _ in range(4))
    for k in range(1, robot.n_joints + 1):
        axis = z[:, k - 1]
        lever = origin[:, k] - origin[:, k - 1]
        spin, spin_rate = axis * rate[:, k - 1, None], axis * accel[:, k - 1, None]
        if robot.prismatic[k - 1]:
            omega[:, k], omega_dot[:, k] = omega[:, k - 1], omega_dot[:, k - 1]
            w = omega[:, k]
            v[:, k] = v[:, k - 1] + cross(w, lever) + spin
            a[:, k] = (a[:, k - 1] + cross(omega_dot[:, k], lever) + cross(w, cross(w, lever))
                       + 2.0 * cross(w, spin) + spin_rate)
        else:
            omega[:, k] = omega[:, k - 1] + spin
            omega_dot[:, k] = omega_dot[:, k - 1] + spin_rate + cross(omega[:, k - 1], spin)
            w = omega[:, k]
            v[:, k] = v[:, k - 1] + cross(w, lever)
            a[:, k] = a[:, k - 1] + cross(omega_dot[:, k], lever) + cross(w, cross(w, lever))
    return omega, omega_dot, v, a


def frame_velocities(frames, qd, robot):
    """Angular velocity omega_k and origin velocity v_k of every link frame, world frame.

    frames: (T, n + 1, 4, 4) from forward_kinematics; qd: (T, n).
    Returns omega (T, n + 1, 3) [rad/s], v (T, n + 1, 3) [m/s]; index 0 is the base.
    """
    omega, _, v, _ = frame_motion(frames, qd, np.zeros_like(qd), robot)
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
