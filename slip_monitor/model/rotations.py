"""Rotations and unit quaternions (thesis 2.1.2).

Quaternions are stored scalar first, eps = (eps0, eps1, eps2, eps3), as the
thesis writes them. The matrix functions take any leading batch shape; the
quaternion algebra is compiled for one sample (4 and 3 floats, see vectors.py).
"""

import numpy as np

from slip_monitor.model.vectors import compiled


@compiled
def quat_multiply(a, b):
    """Quaternion product a (x) b, eq. (2.1); a, b: 4 components each. Returns 4 components."""
    a0, a1, a2, a3 = a[0], a[1], a[2], a[3]
    b0, b1, b2, b3 = b[0], b[1], b[2], b[3]
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3, a0 * b1 + b0 * a1 + a2 * b3 - a3 * b2,
            a0 * b2 + b0 * a2 + a3 * b1 - a1 * b3, a0 * b3 + b0 * a3 + a1 * b2 - a2 * b1)


def quat_to_rot(eps):
    """Rotation matrix of a unit quaternion, eq. (2.2); (..., 4) -> (..., 3, 3)."""
    e0, e1, e2, e3 = np.moveaxis(np.asarray(eps, dtype=float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (e2**2 + e3**2), 2 * (e1 * e2 - e0 * e3), 2 * (e1 * e3 + e0 * e2)], axis=-1),
        np.stack([2 * (e1 * e2 + e0 * e3), 1 - 2 * (e1**2 + e3**2), 2 * (e2 * e3 - e0 * e1)], axis=-1),
        np.stack([2 * (e1 * e3 - e0 * e2), 2 * (e2 * e3 + e0 * e1), 1 - 2 * (e1**2 + e2**2)], axis=-1),
    ], axis=-2)


def rot_to_quat(R):
    """Unit quaternion (eps0 >= 0) of a rotation matrix; (..., 3, 3) -> (..., 4).

    Eq. (2.3) divides by eps0 and fails for rotations near 180 deg; this
    takes, per matrix, whichever of the four components is largest as the
    pivot (Shepperd's method), so it is accurate for every rotation.
    """
    R = np.asarray(R, dtype=float)
    r11, r22, r33 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    squares = np.stack([1 + r11 + r22 + r33, 1 + r11 - r22 - r33,
                        1 - r11 + r22 - r33, 1 - r11 - r22 + r33], axis=-1)
    pivot = np.argmax(squares, axis=-1)
    big = 0.5 * np.sqrt(np.maximum(np.take_along_axis(squares, pivot[..., None], -1)[..., 0], 0.0))
    d32, d13, d21 = R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]
    s32, s13, s21 = R[..., 2, 1] + R[..., 1, 2], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 0] + R[..., 0, 1]
    quarter = 0.25 / big
    candidates = np.stack([
        np.stack([big, d32 * quarter, d13 * quarter, d21 * quarter], axis=-1),
        np.stack([d32 * quarter, big, s21 * quarter, s13 * quarter], axis=-1),
        np.stack([d13 * quarter, s21 * quarter, big, s32 * quarter], axis=-1),
        np.stack([d21 * quarter, s13 * quarter, s32 * quarter, big], axis=-1),
    ], axis=-2)
    eps = np.take_along_axis(candidates, pivot[..., None, None], -2)[..., 0, :]
    return eps * np.where(eps[..., :1] < 0, -1.0, 1.0)


@compiled
def quat_derivative(eps, omega):
    """Quaternion rate 1/2 [0; omega] (x) eps for angular velocity omega (world), eq. (2.4).

    eps: 4 components, omega: 3. Returns 4 components.
    """
    e0, e1, e2, e3 = quat_multiply((0.0, omega[0], omega[1], omega[2]), eps)
    return (0.5 * e0, 0.5 * e1, 0.5 * e2, 0.5 * e3)


@compiled
def rotation_error(eps_target, eps):
    """Small rotation vector [rad] that turns eps into eps_target (world frame), 2 vec(eps_t (x) eps^-1).

    Exact to first order, with the sign that takes the shorter way round; 3 components.
    """
    e0, e1, e2, e3 = quat_multiply(eps_target, (eps[0], -eps[1], -eps[2], -eps[3]))
    sign = -2.0 if e0 < 0.0 else 2.0
    return (sign * e1, sign * e2, sign * e3)


def rotation_angle(R):
    """Angle [rad] of rotation matrices (..., 3, 3), accurate near 0 and pi."""
    R = np.asarray(R, dtype=float)
    sin_angle = 0.5 * np.linalg.norm(np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                                              R[..., 1, 0] - R[..., 0, 1]], axis=-1), axis=-1)
    cos = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(sin_angle, cos)
