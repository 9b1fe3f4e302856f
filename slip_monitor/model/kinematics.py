"""Manipulator kinematics (thesis 2.2).

DH chain, forward kinematics, point Jacobian (2.24) and its time
derivative, batched over samples.

Frames are numbered as the thesis's: frame 0 is the base (the N-frame),
frame k sits on link k, and joint k moves frame k about/along z_{k-1}.
"""

import numpy as np


def dh_transform(theta, d, a, alpha):
    """Link transform A_i of the standard DH convention, eq. (2.20).

    theta, d, a, alpha: broadcastable arrays [rad, m, m, rad].
    Returns (..., 4, 4).
    """
    theta, d, a, alpha = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (theta, d, a, alpha)))
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    zero, one = np.zeros_like(ct), np.ones_like(ct)
    return np.stack([
        np.stack([ct, -st * ca, st * sa, a * ct], axis=-1),
        np.stack([st, ct * ca, -ct * sa, a * st], axis=-1),
        np.stack([zero, sa, ca, d], axis=-1),
        np.stack([zero, zero, zero, one], axis=-1),
    ], axis=-2)


def _check_joints(q, robot):
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != robot.n_joints:
        raise ValueError(f'q.shape={q.shape}; expected (T, {robot.n_joints})')
    return q


def forward_kinematics(q, robot):
    """Frames of every link, T_0k = A_1 ... A_k (2.20, Table 3.2).

    q: (T, n) joint positions [rad or m]; robot: RobotParams.
    Returns T_0k (T, n + 1, 4, 4), T_00 = identity.
    """
    q = _check_joints(q, robot)
    scale, prismatic = np.asarray(robot.joint_scale), robot.prismatic
    variable = scale * q
    theta = np.asarray(robot.theta_offset) + np.where(prismatic, 0.0, variable)
    d = np.asarray(robot.d) + np.where(prismatic, variable, 0.0)
    A = dh_transform(theta, d, np.asarray(robot.a), np.asarray(robot.alpha))
    frames = np.empty((q.shape[0], robot.n_joints + 1, 4, 4))
    frames[:, 0] = np.eye(4)
    for k in range(robot.n_joints):
        frames[:, k + 1] = frames[:, k] @ A[:, k]
    return frames


def frame_velocities(frames, qd, robot):
    """Angular velocity omega_k and origin velocity v_k of every link frame, world frame.

    frames: (T, n + 1, 4, 4) from forward_kinematics; qd: (T, n).
    Returns omega (T, n + 1, 3) [rad/s], v (T, n + 1, 3) [m/s]; index 0 is the base.
    """
    qd = _check_joints(qd, robot)
    rate = np.asarray(robot.joint_scale) * qd
    z, origin = frames[:, :, :3, 2], frames[:, :, :3, 3]
    omega = np.zeros(origin.shape)
    v = np.zeros(origin.shape)
    for k in range(1, robot.n_joints + 1):
        axis_rate = z[:, k - 1] * rate[:, k - 1, None]
        if robot.prismatic[k - 1]:
            omega[:, k] = omega[:, k - 1]
            v[:, k] = v[:, k - 1] + np.cross(omega[:, k], origin[:, k] - origin[:, k - 1]) + axis_rate
        else:
            omega[:, k] = omega[:, k - 1] + axis_rate
            v[:, k] = v[:, k - 1] + np.cross(omega[:, k], origin[:, k] - origin[:, k - 1])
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
