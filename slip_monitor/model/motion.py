"""Object motion from the arm's motion (thesis 3.5, 3.8.3), two modes that must agree.

- direct: the object rigidly follows the fingers. Its pose is the grasp
  pose (CoM at object.com_offset from the midpoint of the contacts, body y
  along the closing axis),
  nu = G^{+L} J qd and nu_dot from (3.12), all samples at once.
- reference: the thesis's simulation. RK4 (Table 3.3) of
  y = (p, eps, nu) with y_dot = (v, 1/2 [0; omega] (x) eps,
  G^{+L}(J qdd + J_dot qd - G_dot^T nu + alpha (J qd - G^T nu)) + beta e),
  with full Baumgarte stabilisation: alpha acts on the twist error k of
  3.8.3, beta on the pose error e = (p_grasp - p, rotation from the object's
  orientation to the grasp's), so k_dot + alpha k + beta e = 0 and neither
  twist nor pose drift. It starts from the grasp's pose and motion, nu_0 =
  G^{+L} J qd_0, so a log or stream that starts mid-motion needs no run-in.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.interpolate import BPoly

from slip_monitor.model import vectors as vec
from slip_monitor.model.grasp import (
    ACCEL,
    ARM_WIDTH,
    CONTACT_ROWS,
    CONTACT_WIDTH,
    N_CONTACTS,
    OMEGA_F,
    TWIST,
    contact,
    grasp_apply,
    grasp_gram,
    grasp_transpose_apply,
    grasp_transpose_dot_apply,
    gram_solve,
)
from slip_monitor.model.robot import robot_model
from slip_monitor.model.rotations import quat_derivative, quat_to_rot, rot_to_quat, rotation_angle, rotation_error
from slip_monitor.model.vectors import compiled

STATE_SIZE = 13  # y = (p (3), eps (4), v (3), omega (3))
GRASP_SIZE = 7   # the grasp pose per stage: p_grasp (3), eps_grasp (4)
NO_OFFSET = (0.0, 0.0, 0.0)  # the thesis's ball: CoM at the grasp centre


@dataclass(frozen=True)
class ArmMotion:
    """Arm-side quantities at T sample times: rows (T, ARM_WIDTH), one packed arm row per sample (grasp.py).

    Per contact its point, frame axes and point velocity (world frame), the
    fingers' angular velocity omega_f (a parallel gripper's fingers turn
    with the hand), J qd and J qdd + J_dot qd (per contact (v, omega_x) in
    frame c_i, 3.7-3.9). The (T, ...) views below are built on first use.
    """

    rows: np.ndarray

    @property
    def samples(self):
        return self.rows.shape[0]

    @cached_property
    def T_wc(self):
        """Contact frames (T, 2, 4, 4)."""
        return contact_frames(self.rows)

    @property
    def p_wc(self):
        return self.T_wc[:, :, :3, 3]

    @property
    def R_wc(self):
        return self.T_wc[:, :, :3, :3]

    @property
    def v_wc(self):
        """Contact point velocities (T, 2, 3)."""
        return np.stack([self.rows[:, CONTACT_WIDTH * i + 12:CONTACT_WIDTH * i + 15] for i in range(N_CONTACTS)], 1)

    @property
    def arrays(self):
        """(omega_f (T, 3), arm_twist (T, 8), arm_accel (T, 8))."""
        return self.rows[:, OMEGA_F:TWIST], self.rows[:, TWIST:ACCEL], self.rows[:, ACCEL:ARM_WIDTH]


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


@compiled
def contact_frames(rows):
    """Contact frames T_wc (T, 2, 4, 4) of arm rows (T, ARM_WIDTH)."""
    T_wc = np.zeros((rows.shape[0], N_CONTACTS, 4, 4))
    for k in range(rows.shape[0]):
        for i in range(N_CONTACTS):
            base = CONTACT_WIDTH * i
            for a in range(3):
                T_wc[k, i, a, 3] = rows[k, base + a]
                for axis in range(3):
                    T_wc[k, i, a, axis] = rows[k, base + 3 + 3 * axis + a]
            T_wc[k, i, 3, 3] = 1.0
    return T_wc


@compiled
def pack_arm(T_wc, twist, rate):
    """Arm rows (T, ARM_WIDTH) from contact frames T_wc (T, 2, 4, 4) and their twists and rates (T, 2, 6).

    twist and rate are pinocchio's LOCAL frame velocity and acceleration
    (v, omega) of each contact frame: J~ qd and d/dt (J~ qd) of (3.9) in
    that frame, of which S keeps the first four rows.
    """
    rows = np.empty((T_wc.shape[0], ARM_WIDTH))
    for k in range(T_wc.shape[0]):
        for i in range(N_CONTACTS):
            base = CONTACT_WIDTH * i
            for a in range(3):
                rows[k, base + a] = T_wc[k, i, a, 3]
                for axis in range(3):
                    rows[k, base + 3 + 3 * axis + a] = T_wc[k, i, a, axis]
                # World velocity of the contact point, R v_local; omega_f from contact 1's frame.
                rows[k, base + 12 + a] = (T_wc[k, i, a, 0] * twist[k, i, 0] + T_wc[k, i, a, 1] * twist[k, i, 1]
                                          + T_wc[k, i, a, 2] * twist[k, i, 2])
            for j in range(CONTACT_ROWS):
                rows[k, TWIST + CONTACT_ROWS * i + j] = twist[k, i, j]
                rows[k, ACCEL + CONTACT_ROWS * i + j] = rate[k, i, j]
        for a in range(3):
            rows[k, OMEGA_F + a] = (T_wc[k, 0, a, 0] * twist[k, 0, 3] + T_wc[k, 0, a, 1] * twist[k, 0, 4]
                                    + T_wc[k, 0, a, 2] * twist[k, 0, 5])
    return rows


def arm_motion(q, qd, qdd, robot, gripper):
    """Contact frames and the arm's contact twists J qd, J qdd + J_dot qd for (T, n) joint samples, as ArmMotion.

    Pinocchio's frame velocity and acceleration of each contact frame (see
    robot.py); robot, gripper: RobotParams, GripperParams.
    """
    q, qd, qdd = (np.asarray(x, dtype=float) for x in (q, qd, qdd))
    return ArmMotion(pack_arm(*robot_model(robot, gripper).contact_motion(q, qd, qdd)))


@compiled
def grasp_pose(arm, com_offset):
    """Where the fingers hold the object: its CoM and body axes (x_o, y_o, z_o) (vectors).

    Body y is the closing axis (against contact 1's normal), along which
    (3.25) squeezes the ball; body z is the approach axis; the grasp centre
    is the midpoint of the contacts, and the CoM sits com_offset (grasp
    frame, m) from it: p = (c_1 + c_2) / 2 + R_o com_offset.
    """
    c1, x1, _, z1, _ = contact(arm, 0)
    c2 = vec.at(arm, CONTACT_WIDTH)
    y_o = vec.scale(-1.0, x1)
    x_o = vec.cross(y_o, z1)
    lever = vec.add(vec.add(vec.scale(com_offset[0], x_o), vec.scale(com_offset[1], y_o)),
                    vec.scale(com_offset[2], z1))
    return vec.add(vec.scale(0.5, vec.add(c1, c2)), lever), (x_o, y_o, z1)


@compiled
def grasp_poses(rows, com_offset):
    """grasp_pose of every arm row: p_wo (T, 3) and R_wo (T, 3, 3) (columns the body axes)."""
    p_wo, R_wo = np.empty((rows.shape[0], 3)), np.empty((rows.shape[0], 3, 3))
    for k in range(rows.shape[0]):
        p, axes = grasp_pose(rows[k], com_offset)
        for a in range(3):
            p_wo[k, a] = p[a]
            for axis in range(3):
                R_wo[k, a, axis] = axes[axis][a]
    return p_wo, R_wo


def grasp_attitudes(rows, com_offset=NO_OFFSET):
    """The grasp pose of every arm row as (T, GRASP_SIZE): the CoM p_grasp and the body orientation's unit quaternion.

    com_offset: the CoM from the grasp centre in the grasp frame [m].
    """
    p_wo, R_wo = grasp_poses(rows, tuple(float(v) for v in com_offset))
    return np.concatenate([p_wo, rot_to_quat(R_wo)], axis=1)


def _pose_drift(p_wo, R_wo, arm, radius, com_offset):
    p_grasp, R_grasp = grasp_poses(arm.rows, com_offset)
    angle = rotation_angle(np.swapaxes(R_grasp, -1, -2) @ R_wo)
    return np.linalg.norm(p_wo - p_grasp, axis=-1) + radius * angle


@compiled
def object_acceleration(arm, p, v, omega, alpha, beta, error_p, error_r):
    """nu_dot = G^{+L}(J qdd + J_dot qd - G_dot^T nu + alpha (J qd - G^T nu)) + beta e, (3.12) and 3.8.3.

    arm: one arm row; p, v, omega: object CoM, velocity and angular velocity
    (vectors); error_p, error_r: the pose error e (position, rotation
    vectors) from the object's pose to the grasp pose (G^{+L} G^T = I, so
    beta G^T e enters as beta e). Returns (v_dot, omega_dot) vectors.
    """
    rates = grasp_transpose_dot_apply(arm, p, v, omega)
    contact_twists = grasp_transpose_apply(arm, p, v, omega)
    rhs = np.empty(N_CONTACTS * CONTACT_ROWS)
    for j in range(rhs.size):
        rhs[j] = arm[ACCEL + j] - rates[j] + alpha * (arm[TWIST + j] - contact_twists[j])
    v_dot, omega_dot = gram_solve(grasp_gram(arm, p), *grasp_apply(arm, p, rhs))
    return vec.add(v_dot, vec.scale(beta, error_p)), vec.add(omega_dot, vec.scale(beta, error_r))


@compiled
def grasp_twist(arm, p):
    """The object's twist when it follows the fingers, nu = G^{+L} J qd (3.12); (v, omega) vectors."""
    return gram_solve(grasp_gram(arm, p), *grasp_apply(arm, p, arm[TWIST:ACCEL]))


@compiled
def direct_run(rows, com_offset):
    """The object rigidly following the fingers for arm rows (T, ARM_WIDTH), compiled: p_wo, R_wo, nu, nu_dot.

    com_offset: the CoM from the grasp centre in the grasp frame [m]. The
    grasp matrix takes p = the CoM, so nu is the CoM's twist and (3.12)'s
    nu_dot its acceleration, lever arm included
    (a_c + alpha x r + omega x (omega x r)).
    """
    n = rows.shape[0]
    p_wo, R_wo = grasp_poses(rows, com_offset)
    nu, nu_dot = np.empty((n, 6)), np.empty((n, 6))
    zero = (0.0, 0.0, 0.0)
    for k in range(n):
        p = vec.at(p_wo[k], 0)
        v, omega = grasp_twist(rows[k], p)
        v_dot, omega_dot = object_acceleration(rows[k], p, v, omega, 0.0, 0.0, zero, zero)
        for a in range(3):
            nu[k, a], nu[k, 3 + a], nu_dot[k, a], nu_dot[k, 3 + a] = v[a], omega[a], v_dot[a], omega_dot[a]
    return p_wo, R_wo, nu, nu_dot


def direct_motion(arm, com_offset=NO_OFFSET):
    """Object rigidly following the fingers: the grasp pose, nu = G^{+L} J qd, nu_dot from (3.12)."""
    p_wo, R_wo, nu, nu_dot = direct_run(arm.rows, tuple(float(v) for v in com_offset))
    return ObjectMotion(p_wo=p_wo, R_wo=R_wo, nu=nu, nu_dot=nu_dot, pose_drift=np.zeros(arm.samples))


# --- reference mode -------------------------------------------------------

@compiled
def state_rates(y, arm, grasp, alpha, beta):
    """y_dot of 3.8.3 for the state y = (p, eps, v, omega) (13,) at one stage: arm row, grasp (p, eps) (7,)."""
    p, eps, v, omega = vec.at(y, 0), (y[3], y[4], y[5], y[6]), vec.at(y, 7), vec.at(y, 10)
    error_p = vec.sub(vec.at(grasp, 0), p)
    error_r = rotation_error((grasp[3], grasp[4], grasp[5], grasp[6]), eps)
    v_dot, omega_dot = object_acceleration(arm, p, v, omega, alpha, beta, error_p, error_r)
    eps_dot = quat_derivative(eps, omega)
    out = np.empty(STATE_SIZE)
    for a in range(3):
        out[a], out[7 + a], out[10 + a] = v[a], v_dot[a], omega_dot[a]
    for a in range(4):
        out[3 + a] = eps_dot[a]
    return out


@compiled
def rk4_step(y, h, arm_start, grasp_start, arm_mid, grasp_mid, arm_end, grasp_end, alpha, beta):
    """One step of the classical RK4 of Table 3.3 from state y (13,); eps stays a unit quaternion (2.1.2)."""
    k1 = state_rates(y, arm_start, grasp_start, alpha, beta)
    k2 = state_rates(y + 0.5 * h * k1, arm_mid, grasp_mid, alpha, beta)
    k3 = state_rates(y + 0.5 * h * k2, arm_mid, grasp_mid, alpha, beta)
    k4 = state_rates(y + h * k3, arm_end, grasp_end, alpha, beta)
    y_next = y + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
    y_next[3:7] /= np.sqrt(np.sum(y_next[3:7] ** 2))
    return y_next


@compiled
def integrate(y, h, n_steps, node_rows, node_grasp, inner_rows, inner_grasp, alpha, beta):
    """RK4 over K intervals, interval k in n_steps[k] steps of h[k]; returns the states (K, 13) at their ends.

    node_rows (K + 1, ARM_WIDTH), node_grasp (K + 1, 7): the arm and grasp
    at the interval ends; inner_*: at h/2, h, 3h/2, ... inside each interval
    in turn (2 n_steps[k] - 1 of them: midpoints at even offsets, inner step
    nodes at odd ones).
    """
    states = np.empty((h.size, STATE_SIZE))
    offset = 0
    for k in range(h.size):
        n = n_steps[k]
        for step in range(n):
            mid = offset + 2 * step
            if step == 0:
                start_rows, start_grasp = node_rows[k], node_grasp[k]
            else:
                start_rows, start_grasp = inner_rows[mid - 1], inner_grasp[mid - 1]
            if step == n - 1:
                end_rows, end_grasp = node_rows[k + 1], node_grasp[k + 1]
            else:
                end_rows, end_grasp = inner_rows[mid + 1], inner_grasp[mid + 1]
            y = rk4_step(y, h[k], start_rows, start_grasp, inner_rows[mid], inner_grasp[mid], end_rows, end_grasp,
                         alpha, beta)
        offset += 2 * n - 1
        states[k] = y
    return states


@compiled
def _accelerations(rows, states, grasp, alpha, beta):
    out = np.empty((rows.shape[0], 6))
    for k in range(rows.shape[0]):
        rates = state_rates(states[k], rows[k], grasp[k], alpha, beta)
        out[k] = rates[7:]
    return out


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
    :func:`joint_trajectory`. The first sample sets the initial state: the
    grasp pose and the grasp's twist nu_0 = G^{+L} J qd_0.
    """

    def __init__(self, params):
        self._robot, self._gripper = params.robot, params.gripper
        self._alpha, self._h = params.simulation.baumgarte_alpha, params.simulation.step
        self._beta = params.simulation.baumgarte_beta
        self._radius = 0.5 * params.object.width_m
        self._offset = tuple(float(v) for v in params.object.com_offset)
        self._last = None        # (t, q, qd, qdd) of the previous sample
        self._last_stage = None  # its arm row and grasp
        self._y = None           # state (p, eps, nu) (13,) at the previous sample

    def _arm(self, q, qd, qdd):
        return arm_motion(q, qd, qdd, self._robot, self._gripper)

    def run(self, t, q, qd, qdd, arm=None):
        """Advance over samples t (T,) with q, qd, qdd (T, n); returns ObjectMotion at those samples.

        arm: their ArmMotion, when the caller has it already.
        """
        arm = self._arm(q, qd, qdd) if arm is None else arm
        grasp = grasp_attitudes(arm.rows, self._offset)
        if self._y is None:
            v0, omega0 = grasp_twist(arm.rows[0], tuple(grasp[0, :3]))
            self._y = np.concatenate([grasp[0], v0, omega0])
            first = [self._y]
            knot_t, knots, node_rows, node_grasp = t, (q, qd, qdd), arm.rows, grasp
        else:
            first = []
            knot_t = np.r_[self._last[0], t]
            knots = tuple(np.vstack([last, now]) for last, now in zip(self._last[1:], (q, qd, qdd)))
            node_rows, node_grasp = np.vstack([self._last_stage[0], arm.rows]), np.vstack([self._last_stage[1], grasp])
        dt = np.diff(knot_t)
        n_steps = np.maximum(1, np.ceil(dt / self._h - 1e-9).astype(np.int64))
        h = dt / n_steps
        inner_rows, inner_grasp = np.empty((0, ARM_WIDTH)), np.empty((0, GRASP_SIZE))
        if dt.size:
            # Per interval h/2, h, 3h/2, ...: RK4 midpoints at even offsets, inner step nodes at odd ones.
            times = np.concatenate([t0 + hk * np.arange(1, 2 * n) / 2.0 for t0, hk, n in zip(knot_t, h, n_steps)])
            trajectory = joint_trajectory(knot_t, *knots)
            inner_rows = self._arm(trajectory(times), trajectory(times, 1), trajectory(times, 2)).rows
            inner_grasp = grasp_attitudes(inner_rows, self._offset)
        states = integrate(self._y, h, n_steps, node_rows, node_grasp, inner_rows, inner_grasp, self._alpha,
                           self._beta)
        if states.shape[0]:
            self._y = states[-1]
        self._last, self._last_stage = (t[-1], q[-1], qd[-1], qdd[-1]), (arm.rows[-1], grasp[-1])
        y = np.vstack(first + [states])
        p_wo, R_wo, nu = y[:, :3], quat_to_rot(y[:, 3:7]), y[:, 7:]
        nu_dot = _accelerations(arm.rows, y, grasp, self._alpha, self._beta)
        return ObjectMotion(p_wo=p_wo, R_wo=R_wo, nu=nu, nu_dot=nu_dot,
                            pose_drift=_pose_drift(p_wo, R_wo, arm, self._radius, self._offset))
