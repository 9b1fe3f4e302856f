"""Manipulator kinematics (thesis 2.2).

DH chain, forward kinematics, point Jacobian (2.24) and its time
derivative, batched over samples.

Frames are numbered as the thesis's: frame 0 is the base (the N-frame),
frame k sits on link k, and joint k moves frame k about/along z_{k-1}.
"""

from dataclasses import dataclass

import numpy as np


LEVI_CIVITA = np.zeros((3, 3, 3))
LEVI_CIVITA[[0, 1, 2], [1, 2, 0], [2, 0, 1]] = 1.0
LEVI_CIVITA[[0, 1, 2], [2, 0, 1], [1, 2, 0]] = -1.0
SMALL_BATCH = 64  # rows below which one einsum call beats the six-product formula


def cross(a, b):
    """Cross product a x b over the last axis (3,), for any broadcastable batch shapes.

    numpy.cross checks and moves axes on every call. The online monitor runs
    one sample at a time, where call overhead dominates and a single einsum
    with the Levi-Civita symbol is fastest; long logs are faster with the
    bare six-product formula.
    """
    if a.size < 3 * SMALL_BATCH and b.size < 3 * SMALL_BATCH:
        return np.einsum('ijk,...j,...k->...i', LEVI_CIVITA, a, b)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def dot(a, b):
    """Dot product a . b over the last axis (3,), written out: short-axis reductions are slow in numpy."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _check_joints(q, robot):
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != robot.n_joints:
        raise ValueError(f'q.shape={q.shape}; expected (T, {robot.n_joints})')
    return q


@dataclass(frozen=True)
class Chain:
    """Link frames 0..n as lists of (T, 3) arrays: axes x, y, z and origins, world frame.

    The pipeline works on these; stacking them into (T, n + 1, 4, 4)
    matrices costs more than computing them on this machine's memory.
    """

    x: list
    y: list
    z: list
    origin: list

    def rotation(self, k):
        """R_0k (T, 3, 3) of link k."""
        return np.stack([self.x[k], self.y[k], self.z[k]], axis=-1)


def link_chain(q, robot):
    """The DH chain (2.20, Table 3.2) for (T, n) joint positions q [rad or m], as a :class:`Chain`.

    Each A_k is applied as what it is, a turn theta about z_{k-1}, a shift d
    along it, a shift a along the new x and a twist alpha about it, on the
    axis vectors of frame k-1: the same product as (2.20), without
    4 x 4 matrix products per sample (slow in numpy for small stacks).
    """
    q = _check_joints(q, robot)
    scale, prismatic = np.asarray(robot.joint_scale), robot.prismatic
    variable = (scale * q).T
    theta = np.asarray(robot.theta_offset)[:, None] + np.where(prismatic[:, None], 0.0, variable)
    d = np.asarray(robot.d)[:, None] + np.where(prismatic[:, None], variable, 0.0)
    cos_t, sin_t, d = np.cos(theta)[..., None], np.sin(theta)[..., None], d[..., None]
    x, y, z = (np.broadcast_to(np.eye(3)[k], (q.shape[0], 3)) for k in range(3))
    origin = np.zeros((q.shape[0], 3))
    chain = Chain([x], [y], [z], [origin])
    for k in range(robot.n_joints):
        ca, sa = np.cos(robot.alpha[k]), np.sin(robot.alpha[k])
        x_turned = cos_t[k] * x + sin_t[k] * y
        y_turned = cos_t[k] * y - sin_t[k] * x
        origin = origin + d[k] * z + robot.a[k] * x_turned
        x, y, z = x_turned, ca * y_turned + sa * z, ca * z - sa * y_turned
        for column, value in zip((chain.x, chain.y, chain.z, chain.origin), (x, y, z, origin)):
            column.append(value)
    return chain


def forward_kinematics(q, robot):
    """Frames of every link, T_0k = A_1 ... A_k (2.20, Table 3.2).

    q: (T, n) joint positions [rad or m]; robot: RobotParams.
    Returns T_0k (T, n + 1, 4, 4), T_00 = identity.
    """
    chain = link_chain(q, robot)
    frames = np.zeros((len(chain.origin[0]), len(chain.origin), 4, 4))
    for k, axis in enumerate((chain.x, chain.y, chain.z, chain.origin)):
        frames[:, :, :3, k] = np.stack(axis, axis=1)
    frames[:, :, 3, 3] = 1.0
    return frames


def chain_motion(chain, qd, qdd, robot):
    """Velocities and accelerations of every link frame, world frame, as lists over links 0..n.

    The outward recursion of rigid-body kinematics: joint k adds its rate
    about (revolute) or along (prismatic) z_{k-1} to link k-1's motion.
    chain: Chain; qd, qdd: (T, n). Returns lists omega, omega_dot
    [rad/s, rad/s^2], v, a [m/s, m/s^2] of the frame origins, each of
    (T, 3) arrays.
    """
    qd, qdd = _check_joints(qd, robot), _check_joints(qdd, robot)
    scale = np.asarray(robot.joint_scale)
    rate, accel = (scale * qd).T[..., None], (scale * qdd).T[..., None]
    z, origin = chain.z, chain.origin
    zero = np.zeros(origin[0].shape)
    omega, omega_dot, v, a = [zero], [zero], [zero], [zero]
    for k in range(1, robot.n_joints + 1):
        lever = origin[k] - origin[k - 1]
        spin, spin_rate = z[k - 1] * rate[k - 1], z[k - 1] * accel[k - 1]
        w_prev = omega[-1]
        if robot.prismatic[k - 1]:
            w, w_dot = w_prev, omega_dot[-1]
            v.append(v[-1] + cross(w, lever) + spin)
            a.append(a[-1] + cross(w_dot, lever) + cross(w, cross(w, lever)) + 2.0 * cross(w, spin) + spin_rate)
        else:
            w, w_dot = w_prev + spin, omega_dot[-1] + spin_rate + cross(w_prev, spin)
            v.append(v[-1] + cross(w, lever))
            a.append(a[-1] + cross(w_dot, lever) + cross(w, cross(w, lever)))
        omega.append(w)
        omega_dot.append(w_dot)
    return omega, omega_dot, v, a


def frame_motion(frames, qd, qdd, robot):
    """Velocities and accelerations of every link frame (chain_motion), each (T, n + 1, 3).

    frames: (T, n + 1, 4, 4) from forward_kinematics; qd, qdd: (T, n).
    """
    chain = Chain(*([frames[:, k, :3, column] for k in range(frames.shape[1])] for column in range(4)))
    return tuple(np.stack(x, axis=1) for x in chain_motion(chain, qd, qdd, robot))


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
