"""Manipulator kinematics (thesis 2.2).

DH chain, forward kinematics, point Jacobian (2.24) and its time
derivative, batched over samples.

Frames are numbered as the thesis's: frame 0 is the base (the N-frame),
frame k sits on link k, and joint k moves frame k about/along z_{k-1}.
"""

import math
from dataclasses import dataclass

import numpy as np

from slip_monitor.model import vectors as vec

TRIG_ZERO = 1e-15  # |cos|, |sin| of a DH twist below this is a right angle's rounding error


def _check_joints(q, robot):
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != robot.n_joints:
        raise ValueError(f'q.shape={q.shape}; expected (T, {robot.n_joints})')
    return q


@dataclass(frozen=True)
class Chain:
    """Link frames 0..n: axes x, y, z and origins, world frame, as lists of component vectors.

    Each entry is a 3-tuple of floats (one sample) or of (T,) arrays (see
    slip_monitor.model.vectors); samples is T.
    """

    x: list
    y: list
    z: list
    origin: list
    samples: int

    def rotation(self, k):
        """R_0k (T, 3, 3) of link k."""
        return vec.rotation_to_array((self.x[k], self.y[k], self.z[k]), self.samples)


def link_chain(q, robot):
    """The DH chain (2.20, Table 3.2) for (T, n) joint positions q [rad or m], as a :class:`Chain`.

    Each A_k is applied as what it is, a turn theta about z_{k-1}, a shift d
    along it, a shift a along the new x and a twist alpha about it, on the
    axis vectors of frame k-1: the same product as (2.20).
    """
    q = _check_joints(q, robot)
    joints = vec.columns(q)
    x, y, z, origin = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), vec.ZERO
    chain = Chain([x], [y], [z], [origin], q.shape[0])
    for k, value in enumerate(joints):
        variable = robot.joint_scale[k] * value
        if robot.prismatic[k]:
            theta, d = robot.theta_offset[k], robot.d[k] + variable
        else:
            theta, d = robot.theta_offset[k] + variable, robot.d[k]
        c, s = vec.cos_sin(theta)
        # Exact zeros for alpha = 0, +-90 deg, so combine() skips those products.
        ca, sa = (0.0 if abs(v) < TRIG_ZERO else v for v in (math.cos(robot.alpha[k]), math.sin(robot.alpha[k])))
        x_turned = vec.add(vec.scale(c, x), vec.scale(s, y))
        y_turned = vec.sub(vec.scale(c, y), vec.scale(s, x))
        origin = vec.combine([1.0, d, robot.a[k]], (origin, z, x_turned))
        x, y, z = x_turned, vec.combine([ca, sa], (y_turned, z)), vec.combine([ca, -sa], (z, y_turned))
        for column, value_k in zip((chain.x, chain.y, chain.z, chain.origin), (x, y, z, origin)):
            column.append(value_k)
    return chain


def forward_kinematics(q, robot):
    """Frames of every link, T_0k = A_1 ... A_k (2.20, Table 3.2).

    q: (T, n) joint positions [rad or m]; robot: RobotParams.
    Returns T_0k (T, n + 1, 4, 4), T_00 = identity.
    """
    chain = link_chain(q, robot)
    frames = np.zeros((chain.samples, len(chain.origin), 4, 4))
    for k, axis in enumerate((chain.x, chain.y, chain.z, chain.origin)):
        frames[:, :, :3, k] = vec.to_array(axis, chain.samples)
    frames[:, :, 3, 3] = 1.0
    return frames


def chain_motion(chain, qd, qdd, robot):
    """Velocities and accelerations of every link frame, world frame, as lists over links 0..n.

    The outward recursion of rigid-body kinematics: joint k adds its rate
    about (revolute) or along (prismatic) z_{k-1} to link k-1's motion.
    chain: Chain; qd, qdd: (T, n). Returns lists omega, omega_dot
    [rad/s, rad/s^2], v, a [m/s, m/s^2] of the frame origins, each of
    component vectors.
    """
    qd, qdd = _check_joints(qd, robot), _check_joints(qdd, robot)
    rates, accels = vec.columns(qd), vec.columns(qdd)
    z, origin = chain.z, chain.origin
    zero = vec.ZERO
    omega, omega_dot, v, a = [zero], [zero], [zero], [zero]
    for k in range(1, robot.n_joints + 1):
        lever = vec.sub(origin[k], origin[k - 1])
        spin = vec.scale(robot.joint_scale[k - 1] * rates[k - 1], z[k - 1])
        spin_rate = vec.scale(robot.joint_scale[k - 1] * accels[k - 1], z[k - 1])
        w_prev = omega[-1]
        if robot.prismatic[k - 1]:
            w, w_dot = w_prev, omega_dot[-1]
            v.append(vec.add(vec.add(v[-1], vec.cross(w, lever)), spin))
            slide = vec.add(vec.scale(2.0, vec.cross(w, spin)), spin_rate)
        else:
            w, w_dot = vec.add(w_prev, spin), vec.add(vec.add(omega_dot[-1], spin_rate), vec.cross(w_prev, spin))
            v.append(vec.add(v[-1], vec.cross(w, lever)))
            slide = zero
        a.append(vec.add(vec.add(vec.add(a[-1], vec.cross(w_dot, lever)), vec.cross(w, vec.cross(w, lever))),
                         slide))
        omega.append(w)
        omega_dot.append(w_dot)
    return omega, omega_dot, v, a


def frame_motion(frames, qd, qdd, robot):
    """Velocities and accelerations of every link frame (chain_motion), each (T, n + 1, 3).

    frames: (T, n + 1, 4, 4) from forward_kinematics; qd, qdd: (T, n).
    """
    samples = frames.shape[0]
    chain = Chain(*([vec.from_array(frames[:, k, :3, column]) for k in range(frames.shape[1])]
                    for column in range(4)), samples)
    return tuple(vec.to_array(x, samples) for x in chain_motion(chain, qd, qdd, robot))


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
