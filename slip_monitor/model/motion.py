"""Object motion from the arm's motion (thesis 3.5, 3.8.3), two modes that must agree.

- direct: the object rigidly follows the fingers. Its pose is the grasp
  pose (CoM at the midpoint of the contacts, body y along the closing axis),
  nu = G^{+L} J qd and nu_dot from (3.12), all samples at once.
- reference: the thesis's simulation. RK4 (Table 3.3) of
  y = (p, eps, nu) with y_dot = (v, 1/2 [0; omega] (x) eps,
  G^{+L}(J qdd + J_dot qd - G_dot^T nu + alpha (J qd - G^T nu))),
  Baumgarte-stabilised, from the grasp pose with zero twist.
"""

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.interpolate import BPoly

from slip_monitor.model import vectors as vec
from slip_monitor.model.grasp import (
    GraspGram,
    contact_frame_array,
    finger_contacts,
    grasp_apply,
    grasp_transpose_apply,
    grasp_transpose_dot_apply,
)
from slip_monitor.model.kinematics import chain_motion, link_chain
from slip_monitor.model.rotations import quat_to_rot, rot_to_quat, rotation_angle

# Body axes of the object in the finger frame 7: x_o = x_7, y_o = z_7 (the
# closing axis, along which (3.25) squeezes the ball), z_o = -y_7.
R_FINGER_OBJECT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class ArmMotion:
    """Arm-side quantities at T sample times, world frame unless named.

    Kept as component vectors (floats for one sample, (T,) arrays for many;
    see vectors.py): contacts, the Contact pair; finger_axes, the finger
    frame's (x, y, z); omega_f, its angular velocity; twist = J qd and
    accel = J qdd + J_dot qd, 8 components, per contact (v, omega_x) in
    frame c_i (3.7-3.9). The (T, ...) arrays below are built on first use.
    """

    contacts: tuple
    finger_axes: tuple
    omega_f: tuple
    twist: list
    accel: list
    samples: int

    @cached_property
    def T_wc(self):
        """Contact frames (T, 2, 4, 4)."""
        return contact_frame_array(self.contacts, self.samples)

    @property
    def p_wc(self):
        return self.T_wc[:, :, :3, 3]

    @property
    def R_wc(self):
        return self.T_wc[:, :, :3, :3]

    @cached_property
    def v_wc(self):
        """Contact point velocities (T, 2, 3)."""
        return vec.to_array([contact.velocity for contact in self.contacts], self.samples)

    @cached_property
    def R_wf(self):
        """Finger frame orientation (T, 3, 3)."""
        return vec.rotation_to_array(self.finger_axes, self.samples)

    @cached_property
    def arrays(self):
        """(omega_f (T, 3), arm_twist (T, 8), arm_accel (T, 8))."""
        return (vec.vector_to_array(self.omega_f, self.samples), vec.scalars_to_array(self.twist, self.samples),
                vec.scalars_to_array(self.accel, self.samples))


@dataclass(frozen=True)
class ObjectMotion:
    """Object pose and twist in B_N: p_wo (T, 3), R_wo (T, 3, 3), nu, nu_dot (T, 6) as (v, omega).

    pose_drift (T,) [m]: how far the object has left the grasp pose,
    |p - p_grasp| + x_e * angle(R_grasp^T R); zero in direct mode by
    construction, a measure of constraint drift in reference mode.
    """

    p_wo: np.ndarray
    R_wo: np.ndarray
    nu: np.ndarray
    nu_dot: np.ndarray
    pose_drift: np.ndarray


def arm_motion(q, qd, qdd, robot, gripper):
    """Contact frames and the arm's contact twists J qd, J qdd + J_dot qd for (T, n) joint samples.

    The twists come from the outward velocity and acceleration recursion,
    which gives J qd and d/dt (J qd) of (3.9) without forming J (the tests
    check them against contact_jacobian and contact_jacobian_dot).
    """
    chain = link_chain(q, robot)
    motion = chain_motion(chain, qd, qdd, robot)
    gap, gap_rate, gap_accel = (vec.columns(x[:, -1:])[0] for x in (q, qd, qdd))
    found = finger_contacts(chain, motion, gap, gap_rate, gap_accel, robot, gripper.contact_offset)
    return ArmMotion(contacts=found.contacts, finger_axes=(chain.x[-1], chain.y[-1], chain.z[-1]),
                     omega_f=motion[0][-1], twist=found.arm_twist, accel=found.arm_accel, samples=chain.samples)


def grasp_pose(arm):
    """Where the fingers hold the object: midpoint of the contacts and body axes (vectors).

    Body y is the closing axis, along which (3.25) squeezes the ball.
    Returns p_wo and the body axes (x_o, y_o, z_o) as component vectors.
    """
    first, second = (contact.position for contact in arm.contacts)
    axes = tuple(vec.combine(R_FINGER_OBJECT[:, j].tolist(), arm.finger_axes) for j in range(3))
    return vec.scale(0.5, vec.add(first, second)), axes


def _pose_drift(p_wo, R_wo, arm, radius):
    p_grasp, axes_grasp = grasp_pose(arm)
    R_grasp = vec.rotation_to_array(axes_grasp, arm.samples)
    angle = rotation_angle(np.swapaxes(R_grasp, -1, -2) @ R_wo)
    return np.linalg.norm(p_wo - vec.vector_to_array(p_grasp, arm.samples), axis=-1) + radius * angle


def object_acceleration(arm, p, v, w, alpha=0.0, gram=None):
    """nu_dot = G^{+L}(J qdd + J_dot qd - G_dot^T nu + alpha (J qd - G^T nu)), (3.12) and 3.8.3.

    arm: ArmMotion; p, v, w: object CoM, velocity and angular velocity
    (vectors); gram: their GraspGram when the caller has it.
    Returns (v_dot, omega_dot) vectors.
    """
    gram = GraspGram(arm.contacts, p) if gram is None else gram
    rhs = [a - b for a, b in zip(arm.accel, grasp_transpose_dot_apply(arm.contacts, arm.omega_f, p, v, w))]
    if alpha:
        rhs = [r + alpha * (t - g) for r, t, g in zip(rhs, arm.twist, grasp_transpose_apply(arm.contacts, p, v, w))]
    return gram.solve(*grasp_apply(arm.contacts, p, rhs))


def direct_motion(arm):
    """Object rigidly following the fingers: nu = G^{+L} J qd, nu_dot from (3.12)."""
    p, axes = grasp_pose(arm)
    gram = GraspGram(arm.contacts, p)
    v, w = gram.solve(*grasp_apply(arm.contacts, p, arm.twist))  # G^{+L} J qd
    v_dot, w_dot = object_acceleration(arm, p, v, w, gram=gram)
    n = arm.samples
    return ObjectMotion(p_wo=vec.vector_to_array(p, n), R_wo=vec.rotation_to_array(axes, n),
                        nu=vec.to_array([v, w], n).reshape(n, 6), nu_dot=vec.to_array([v_dot, w_dot], n).reshape(n, 6),
                        pose_drift=np.zeros(n))


# --- reference mode -------------------------------------------------------
# RK4 evaluates the rates at four stages a step, 80,000 times for 20 s at
# h = 1 ms, so the rates of one stage are written for plain floats below.
# They are the same equations as object_acceleration (which the tests check
# them against), with G G^T solved by its 3 x 3 Schur complement. The
# closed forms assume the two soft contacts of this gripper.

def _stage_rates(y, stage, alpha):
    """y_dot of 3.8.3 for one state y (13 floats: p, eps, nu) and one arm stage.

    stage: the 41 floats of one arm stage laid out as _stages makes them:
    per contact i, c_i, its frame axes x_i, y_i, z_i and c_dot_i (15 floats,
    world frame); then omega_f (3) and the arm's drive
    J qdd + J_dot qd + alpha J qd (8). Written out in scalars: it runs four
    times per RK4 step.
    """
    px, py, pz, e0, e1, e2, e3, vx, vy, vz, wx, wy, wz = y
    ox, oy, oz = stage[30:33]
    drive = stage[33:41]
    fx = fy = fz = tx = ty = tz = sx = sy = sz = 0.0
    d00 = d01 = d02 = d11 = d12 = d22 = 0.0
    for i in (0, 1):
        cx, cy, cz, x0, x1, x2, y0, y1, y2, z0, z1, z2, cdx, cdy, cdz = stage[15 * i:15 * i + 15]
        rx, ry, rz = cx - px, cy - py, cz - pz
        # u = v + omega x r: the object's velocity at c_i, so G^T nu = (R_c^T u, x_c . omega).
        ux, uy, uz = vx + wy * rz - wz * ry, vy + wz * rx - wx * rz, vz + wx * ry - wy * rx
        # G_dot^T nu = (R_c^T h, (omega_f x x_c) . omega) with h = omega x (c_dot - v) - omega_f x u;
        # b = drive - (G_dot^T + alpha G^T) nu needs R_c^T (h + alpha u).
        dx, dy, dz = cdx - vx, cdy - vy, cdz - vz
        hx = wy * dz - wz * dy - (oy * uz - oz * uy) + alpha * ux
        hy = wz * dx - wx * dz - (oz * ux - ox * uz) + alpha * uy
        hz = wx * dy - wy * dx - (ox * uy - oy * ux) + alpha * uz
        j = 4 * i
        b0 = drive[j] - (x0 * hx + x1 * hy + x2 * hz)
        b1 = drive[j + 1] - (y0 * hx + y1 * hy + y2 * hz)
        b2 = drive[j + 2] - (z0 * hx + z1 * hy + z2 * hz)
        b3 = drive[j + 3] - ((oy * x2 - oz * x1 + alpha * x0) * wx + (oz * x0 - ox * x2 + alpha * x1) * wy
                             + (ox * x1 - oy * x0 + alpha * x2) * wz)
        # G b: contact i's share of the wrench at the CoM, (R_c b_f, r x R_c b_f + x_c b_tau).
        gx, gy, gz = b0 * x0 + b1 * y0 + b2 * z0, b0 * x1 + b1 * y1 + b2 * z1, b0 * x2 + b1 * y2 + b2 * z2
        fx, fy, fz = fx + gx, fy + gy, fz + gz
        tx, ty, tz = (tx + ry * gz - rz * gy + x0 * b3, ty + rz * gx - rx * gz + x1 * b3,
                      tz + rx * gy - ry * gx + x2 * b3)
        sx, sy, sz = sx + rx, sy + ry, sz + rz
        # D = sum (|r|^2 I - r r^T + x_c x_c^T), the torque block of G G^T.
        d00 += ry * ry + rz * rz + x0 * x0
        d11 += rx * rx + rz * rz + x1 * x1
        d22 += rx * rx + ry * ry + x2 * x2
        d01 += x0 * x1 - rx * ry
        d02 += x0 * x2 - rx * rz
        d12 += x1 * x2 - ry * rz
    # G G^T = [[2 I, -[s]], [[s], D]] with s = sum r_i: solve by the Schur complement
    # M = D + [s]^2 / 2 of the force block, M omega_dot = tau - s x f / 2.
    a, b, c = d00 - 0.5 * (sy * sy + sz * sz), d01 + 0.5 * sx * sy, d02 + 0.5 * sx * sz
    d, e, f = d11 - 0.5 * (sx * sx + sz * sz), d12 + 0.5 * sy * sz, d22 - 0.5 * (sx * sx + sy * sy)
    r0, r1, r2 = tx - 0.5 * (sy * fz - sz * fy), ty - 0.5 * (sz * fx - sx * fz), tz - 0.5 * (sx * fy - sy * fx)
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
    inv_det = 1.0 / (a * A + b * B + c * C)
    ax, ay, az = (A * r0 + B * r1 + C * r2) * inv_det, (B * r0 + D * r1 + E * r2) * inv_det, \
        (C * r0 + E * r1 + F * r2) * inv_det
    # v_dot = (f + s x omega_dot) / 2.
    lx, ly, lz = 0.5 * (fx + sy * az - sz * ay), 0.5 * (fy + sz * ax - sx * az), 0.5 * (fz + sx * ay - sy * ax)
    # eps_dot = 1/2 [0; omega] (x) eps, eq. (2.4).
    return (vx, vy, vz,
            -0.5 * (wx * e1 + wy * e2 + wz * e3),
            0.5 * (e0 * wx + wy * e3 - wz * e2), 0.5 * (e0 * wy + wz * e1 - wx * e3),
            0.5 * (e0 * wz + wx * e2 - wy * e1),
            lx, ly, lz, ax, ay, az)


def _stages(arm, alpha):
    """Per-time stages for _stage_rates from an ArmMotion: lists of 41 floats (see _stage_rates)."""
    per_contact = np.concatenate([arm.p_wc, np.swapaxes(arm.R_wc, -1, -2).reshape(-1, 2, 9), arm.v_wc], axis=-1)
    omega_f, twist, accel = arm.arrays
    return np.concatenate([per_contact.reshape(-1, 30), omega_f, accel + alpha * twist], axis=1).tolist()


def _rk4_step(y, h, stage_start, stage_mid, stage_end, alpha):
    """One step of the classical RK4 of Table 3.3 from state y (13 floats)."""
    half, sixth = 0.5 * h, h / 6.0
    k1 = _stage_rates(y, stage_start, alpha)
    k2 = _stage_rates([a + half * b for a, b in zip(y, k1)], stage_mid, alpha)
    k3 = _stage_rates([a + half * b for a, b in zip(y, k2)], stage_mid, alpha)
    k4 = _stage_rates([a + h * b for a, b in zip(y, k3)], stage_end, alpha)
    y_next = [a + sixth * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]
    e0, e1, e2, e3 = y_next[3:7]
    norm = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
    y_next[3:7] = e0 / norm, e1 / norm, e2 / norm, e3 / norm  # keep eps a unit quaternion (2.1.2)
    return y_next


def joint_trajectory(t, q, qd, qdd):
    """Quintic Hermite interpolant through samples of q, qd, qdd; t (T,), others (T, n).

    Gives the RK4 stages between samples joint values whose derivatives agree
    with the samples, exact for motions that are polynomial of degree <= 5
    between samples. The Bernstein coefficients of each interval follow from
    the end values and derivatives (as BPoly.from_derivatives builds them,
    without its per-interval Python loop).
    """
    h = np.diff(t)[:, None]
    q0, q1, qd0, qd1, qdd0, qdd1 = q[:-1], q[1:], qd[:-1], qd[1:], qdd[:-1], qdd[1:]
    coefficients = np.stack([q0, q0 + h * qd0 / 5.0, q0 + 2.0 * h * qd0 / 5.0 + h**2 * qdd0 / 20.0,
                             q1 - 2.0 * h * qd1 / 5.0 + h**2 * qdd1 / 20.0, q1 - h * qd1 / 5.0, q1])
    return BPoly(coefficients, t)


class ReferenceMotion:
    """The thesis's simulation of the object (3.8.3), stepped sample by sample.

    :meth:`run` integrates from the previous sample to each new one with
    ceil(dt / h) equal RK4 steps, the joints between samples taken from
    :func:`joint_trajectory`. The first sample sets the initial state: grasp
    pose, zero twist.
    """

    def __init__(self, params):
        self._robot, self._gripper = params.robot, params.gripper
        self._alpha, self._h = params.simulation.baumgarte_alpha, params.simulation.step
        self._radius = 0.5 * params.object.diameter
        self._last = None        # (t, q, qd, qdd) of the previous sample
        self._last_stage = None  # its stage tuple for _stage_rates
        self._y = None           # state (p, eps, nu) at the previous sample

    def _arm(self, q, qd, qdd):
        return arm_motion(q, qd, qdd, self._robot, self._gripper)

    def run(self, t, q, qd, qdd, arm=None):
        """Advance over samples t (T,) with q, qd, qdd (T, n); returns ObjectMotion at those samples.

        arm: their ArmMotion, when the caller has it already.
        """
        arm = self._arm(q, qd, qdd) if arm is None else arm
        stages = _stages(arm, self._alpha)
        states = []
        if self._y is None:
            p0, axes0 = grasp_pose(arm)
            R0 = vec.rotation_to_array(axes0, arm.samples)[0]
            # floats, not numpy scalars: 10x faster in _stage_rates
            self._y = vec.vector_to_array(p0, arm.samples)[0].tolist() + rot_to_quat(R0).tolist() + [0.0] * 6
            states.append(list(self._y))
            knot_t, knots, node_stages = t, (q, qd, qdd), stages
        else:
            knot_t = np.r_[self._last[0], t]
            knots = tuple(np.vstack([last, now]) for last, now in zip(self._last[1:], (q, qd, qdd)))
            node_stages = [self._last_stage] + stages
        dt = np.diff(knot_t)
        n_steps = np.maximum(1, np.ceil(dt / self._h - 1e-9).astype(int))
        h = dt / n_steps
        inner = []
        if dt.size:
            # Per interval h/2, h, 3h/2, ...: RK4 midpoints at even offsets, inner step nodes at odd ones.
            times = np.concatenate([t0 + hk * np.arange(1, 2 * n) / 2.0 for t0, hk, n in zip(knot_t, h, n_steps)])
            trajectory = joint_trajectory(knot_t, *knots)
            inner = _stages(self._arm(trajectory(times), trajectory(times, 1), trajectory(times, 2)), self._alpha)
        offset = 0
        for k, (hk, n) in enumerate(zip(h.tolist(), n_steps.tolist())):
            segment = inner[offset:offset + 2 * n - 1]
            offset += 2 * n - 1
            nodes = [node_stages[k]] + segment[1::2] + [node_stages[k + 1]]
            for step in range(n):
                self._y = _rk4_step(self._y, hk, nodes[step], segment[2 * step], nodes[step + 1], self._alpha)
            states.append(list(self._y))
        self._last, self._last_stage = (t[-1], q[-1], qd[-1], qdd[-1]), stages[-1]
        y = np.array(states)
        p_wo, R_wo, nu = y[:, :3], quat_to_rot(y[:, 3:7]), y[:, 7:]
        v_dot, w_dot = object_acceleration(arm, vec.from_array(p_wo), vec.from_array(nu[:, :3]),
                                           vec.from_array(nu[:, 3:]), self._alpha)
        nu_dot = vec.to_array([v_dot, w_dot], len(t)).reshape(len(t), 6)
        return ObjectMotion(p_wo=p_wo, R_wo=R_wo, nu=nu, nu_dot=nu_dot,
                            pose_drift=_pose_drift(p_wo, R_wo, arm, self._radius))
