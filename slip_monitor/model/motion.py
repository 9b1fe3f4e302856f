"""Object motion from the arm's motion (thesis 3.5, 3.8.3), two modes that must agree.

- direct: the object rigidly follows the fingers. Its pose is the grasp
  pose (CoM at the midpoint of the contacts, body y along the closing axis),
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
    N_CONTACTS,
    Contact,
    GraspGram,
    contact_frame_array,
    contacts_from_arrays,
    grasp_apply,
    grasp_transpose_apply,
    grasp_transpose_dot_apply,
)
from slip_monitor.model.robot import robot_model
from slip_monitor.model.rotations import quat_derivative, quat_to_rot, rot_to_quat, rotation_angle, rotation_error

CONTACT_ROWS = 4  # (v_x, v_y, v_z, omega_x) of each contact: the soft-finger selection S_i of 3.2.2


@dataclass(frozen=True)
class ArmMotion:
    """Arm-side quantities at T sample times, world frame unless named.

    Kept as component vectors (floats for one sample, (T,) arrays for many;
    see vectors.py): contacts, the Contact pair; omega_f, the fingers'
    angular velocity (a parallel gripper's fingers turn with the hand);
    omega_f_dot, its rate; twist = J qd and accel = J qdd + J_dot qd,
    8 components, per contact (v, omega_x) in frame c_i (3.7-3.9). The
    (T, ...) arrays below are built on first use.
    """

    contacts: tuple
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
    def arrays(self):
        """(omega_f (T, 3), arm_twist (T, 8), arm_accel (T, 8))."""
        return (vec.vector_to_array(self.omega_f, self.samples), vec.scalars_to_array(self.twist, self.samples),
                vec.scalars_to_array(self.accel, self.samples))

    def split(self):
        """Each sample alone, its components floats (what one RK4 stage needs): a list of T ArmMotions."""
        vectors = [getattr(c, name) for c in self.contacts for name in Contact._fields] + [self.omega_f]
        flat = [x for vector in vectors for x in vector] + list(self.twist) + list(self.accel)
        rows = vec.scalars_to_array(flat, self.samples).tolist()
        width = 3 * len(Contact._fields)
        twist_at = width * N_CONTACTS + 3
        accel_at = twist_at + CONTACT_ROWS * N_CONTACTS
        out = []
        for row in rows:
            contacts = tuple(Contact(*(tuple(row[i * width + 3 * j:i * width + 3 * j + 3])
                                       for j in range(len(Contact._fields)))) for i in range(N_CONTACTS))
            out.append(ArmMotion(contacts=contacts, omega_f=tuple(row[twist_at - 3:twist_at]),
                                 twist=row[twist_at:accel_at], accel=row[accel_at:], samples=1))
        return out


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


def arm_from_contact_motion(T_wc, twist, rate):
    """ArmMotion from contact frames T_wc (T, 2, 4, 4) and their twists and twist rates (T, 2, 6), local (v, omega)."""
    R = T_wc[:, :, :3, :3]
    v_wc = np.einsum('tcij,tcj->tci', R, twist[:, :, :3])
    omega_f = np.einsum('tij,tj->ti', R[:, 0], twist[:, 0, 3:])
    rows = slice(0, CONTACT_ROWS)
    return ArmMotion(contacts=contacts_from_arrays(T_wc, v_wc), omega_f=vec.from_array(omega_f),
                     twist=vec.columns(twist[:, :, rows].reshape(-1, N_CONTACTS * CONTACT_ROWS)),
                     accel=vec.columns(rate[:, :, rows].reshape(-1, N_CONTACTS * CONTACT_ROWS)), samples=len(T_wc))


def arm_motion(q, qd, qdd, robot, gripper):
    """Contact frames and the arm's contact twists J qd, J qdd + J_dot qd for (T, n) joint samples.

    Pinocchio's frame velocity and acceleration of each contact frame, in
    that frame, are J~ qd and d/dt (J~ qd) of (3.9); S keeps their first four
    rows. robot, gripper: RobotParams, GripperParams (see robot.py).
    """
    model = robot_model(robot, gripper)
    q, qd, qdd = (np.asarray(x, dtype=float) for x in (q, qd, qdd))
    samples = q.shape[0]
    T_wc = np.empty((samples, N_CONTACTS, 4, 4))
    twist, rate = np.empty((samples, N_CONTACTS, 6)), np.empty((samples, N_CONTACTS, 6))
    for k in range(samples):
        T_wc[k], twist[k], rate[k] = model.contact_motion(q[k], qd[k], qdd[k])
    return arm_from_contact_motion(T_wc, twist, rate)


def grasp_pose(arm):
    """Where the fingers hold the object: midpoint of the contacts and body axes (vectors).

    Body y is the closing axis (against contact 1's normal), along which
    (3.25) squeezes the ball; body z is the approach axis.
    Returns p_wo and the body axes (x_o, y_o, z_o) as component vectors.
    """
    first, second = arm.contacts
    y_o, z_o = vec.scale(-1.0, first.x), first.z
    return vec.scale(0.5, vec.add(first.position, second.position)), (vec.cross(y_o, z_o), y_o, z_o)


def grasp_attitude(arm):
    """The grasp pose as p_wo (vector) and the body orientation's unit quaternion (4 components)."""
    p, axes = grasp_pose(arm)
    return p, vec.from_array(rot_to_quat(vec.rotation_to_array(axes, arm.samples)))


def _pose_drift(p_wo, R_wo, arm, radius):
    p_grasp, axes_grasp = grasp_pose(arm)
    R_grasp = vec.rotation_to_array(axes_grasp, arm.samples)
    angle = rotation_angle(np.swapaxes(R_grasp, -1, -2) @ R_wo)
    return np.linalg.norm(p_wo - vec.vector_to_array(p_grasp, arm.samples), axis=-1) + radius * angle


def object_acceleration(arm, p, v, omega, alpha=0.0, gram=None, beta=0.0, pose_error=None):
    """nu_dot = G^{+L}(J qdd + J_dot qd - G_dot^T nu + alpha (J qd - G^T nu)) + beta e, (3.12) and 3.8.3.

    arm: ArmMotion; p, v, omega: object CoM, velocity and angular velocity
    (vectors); gram: their GraspGram when the caller has it; pose_error e:
    (position, rotation) vectors from the object's pose to the grasp pose
    (G^{+L} G^T = I, so beta G^T e enters as beta e).
    Returns (v_dot, omega_dot) vectors.
    """
    gram = GraspGram(arm.contacts, p) if gram is None else gram
    rhs = [a - b for a, b in zip(arm.accel, grasp_transpose_dot_apply(arm.contacts, arm.omega_f, p, v, omega))]
    if alpha:
        rhs = [r + alpha * (t - g) for r, t, g in zip(rhs, arm.twist, grasp_transpose_apply(arm.contacts, p, v, omega))]
    v_dot, omega_dot = gram.solve(*grasp_apply(arm.contacts, p, rhs))
    if beta and pose_error is not None:
        v_dot, omega_dot = (vec.add(rate, vec.scale(beta, error))
                            for rate, error in zip((v_dot, omega_dot), pose_error))
    return v_dot, omega_dot


def pose_error(p_grasp, eps_grasp, p, eps):
    """Pose error e = (p_grasp - p, rotation vector from eps to eps_grasp) that full Baumgarte (3.8.3) removes."""
    return vec.sub(p_grasp, p), rotation_error(eps_grasp, eps)


def grasp_twist(arm, p, gram):
    """The object's twist when it follows the fingers, nu = G^{+L} J qd (3.12); (v, omega) vectors."""
    return gram.solve(*grasp_apply(arm.contacts, p, arm.twist))


def direct_motion(arm):
    """Object rigidly following the fingers: nu = G^{+L} J qd, nu_dot from (3.12)."""
    p, axes = grasp_pose(arm)
    gram = GraspGram(arm.contacts, p)
    v, omega = grasp_twist(arm, p, gram)
    v_dot, omega_dot = object_acceleration(arm, p, v, omega, gram=gram)
    n = arm.samples
    return ObjectMotion(p_wo=vec.vector_to_array(p, n), R_wo=vec.rotation_to_array(axes, n),
                        nu=vec.to_array([v, omega], n).reshape(n, 6),
                        nu_dot=vec.to_array([v_dot, omega_dot], n).reshape(n, 6),
                        pose_drift=np.zeros(n))


# --- reference mode -------------------------------------------------------

@dataclass(frozen=True)
class Stage:
    """The arm at one RK4 stage time, floats: arm (ArmMotion), the grasp's position and quaternion."""

    arm: ArmMotion
    p_grasp: tuple
    eps_grasp: tuple


def stages(arm):
    """One :class:`Stage` per sample of an ArmMotion."""
    p, eps = grasp_attitude(arm)
    p_rows = vec.vector_to_array(p, arm.samples).tolist()
    eps_rows = vec.scalars_to_array(eps, arm.samples).tolist()
    return [Stage(a, tuple(p_k), tuple(e_k)) for a, p_k, e_k in zip(arm.split(), p_rows, eps_rows)]


def state_rates(y, stage, alpha, beta):
    """y_dot of 3.8.3 for the state y = (p, eps, v, omega), 13 floats, at one stage."""
    p, eps, v, omega = tuple(y[0:3]), tuple(y[3:7]), tuple(y[7:10]), tuple(y[10:13])
    error = pose_error(stage.p_grasp, stage.eps_grasp, p, eps)
    v_dot, omega_dot = object_acceleration(stage.arm, p, v, omega, alpha, beta=beta, pose_error=error)
    return [*v, *quat_derivative(eps, omega), *v_dot, *omega_dot]


def rk4_step(y, h, stage_start, stage_mid, stage_end, alpha, beta):
    """One step of the classical RK4 of Table 3.3 from state y (13 floats)."""
    half, sixth = 0.5 * h, h / 6.0
    k1 = state_rates(y, stage_start, alpha, beta)
    k2 = state_rates([a + half * b for a, b in zip(y, k1)], stage_mid, alpha, beta)
    k3 = state_rates([a + half * b for a, b in zip(y, k2)], stage_mid, alpha, beta)
    k4 = state_rates([a + h * b for a, b in zip(y, k3)], stage_end, alpha, beta)
    y_next = [a + sixth * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]
    norm = vec.dot(y_next[3:6], y_next[3:6]) + y_next[6] * y_next[6]
    y_next[3:7] = (e / norm ** 0.5 for e in y_next[3:7])  # keep eps a unit quaternion (2.1.2)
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
    :func:`joint_trajectory`. The first sample sets the initial state: the
    grasp pose and the grasp's twist nu_0 = G^{+L} J qd_0.
    """

    def __init__(self, params):
        self._robot, self._gripper = params.robot, params.gripper
        self._alpha, self._h = params.simulation.baumgarte_alpha, params.simulation.step
        self._beta = params.simulation.baumgarte_beta
        self._radius = 0.5 * params.object.diameter
        self._last = None        # (t, q, qd, qdd) of the previous sample
        self._last_stage = None  # its Stage
        self._y = None           # state (p, eps, nu) at the previous sample

    def _arm(self, q, qd, qdd):
        return arm_motion(q, qd, qdd, self._robot, self._gripper)

    def run(self, t, q, qd, qdd, arm=None):
        """Advance over samples t (T,) with q, qd, qdd (T, n); returns ObjectMotion at those samples.

        arm: their ArmMotion, when the caller has it already.
        """
        arm = self._arm(q, qd, qdd) if arm is None else arm
        at_samples = stages(arm)
        states = []
        if self._y is None:
            first = at_samples[0]
            v0, omega0 = grasp_twist(first.arm, first.p_grasp, GraspGram(first.arm.contacts, first.p_grasp))
            self._y = [*first.p_grasp, *first.eps_grasp, *v0, *omega0]
            states.append(list(self._y))
            knot_t, knots, node_stages = t, (q, qd, qdd), at_samples
        else:
            knot_t = np.r_[self._last[0], t]
            knots = tuple(np.vstack([last, now]) for last, now in zip(self._last[1:], (q, qd, qdd)))
            node_stages = [self._last_stage] + at_samples
        dt = np.diff(knot_t)
        n_steps = np.maximum(1, np.ceil(dt / self._h - 1e-9).astype(int))
        h = dt / n_steps
        inner = []
        if dt.size:
            # Per interval h/2, h, 3h/2, ...: RK4 midpoints at even offsets, inner step nodes at odd ones.
            times = np.concatenate([t0 + hk * np.arange(1, 2 * n) / 2.0 for t0, hk, n in zip(knot_t, h, n_steps)])
            trajectory = joint_trajectory(knot_t, *knots)
            inner = stages(self._arm(trajectory(times), trajectory(times, 1), trajectory(times, 2)))
        offset = 0
        for k, (hk, n) in enumerate(zip(h.tolist(), n_steps.tolist())):
            segment = inner[offset:offset + 2 * n - 1]
            offset += 2 * n - 1
            nodes = [node_stages[k]] + segment[1::2] + [node_stages[k + 1]]
            for step in range(n):
                self._y = rk4_step(self._y, hk, nodes[step], segment[2 * step], nodes[step + 1], self._alpha,
                                   self._beta)
            states.append(list(self._y))
        self._last, self._last_stage = (t[-1], q[-1], qd[-1], qdd[-1]), at_samples[-1]
        y = np.array(states)
        p_wo, R_wo, nu = y[:, :3], quat_to_rot(y[:, 3:7]), y[:, 7:]
        p, eps, v, omega = (vec.from_array(y[:, cols])
                            for cols in (slice(0, 3), slice(3, 7), slice(7, 10), slice(10, 13)))
        p_grasp, eps_grasp = grasp_attitude(arm)
        v_dot, omega_dot = object_acceleration(arm, p, v, omega, self._alpha, beta=self._beta,
                                           pose_error=pose_error(p_grasp, eps_grasp, p, eps))
        nu_dot = vec.to_array([v_dot, omega_dot], len(t)).reshape(len(t), 6)
        return ObjectMotion(p_wo=p_wo, R_wo=R_wo, nu=nu, nu_dot=nu_dot,
                            pose_drift=_pose_drift(p_wo, R_wo, arm, self._radius))
