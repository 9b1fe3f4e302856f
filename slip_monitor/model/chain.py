"""The pinocchio model's kinematic tree evaluated for a whole batch, compiled (thesis 2.20-2.24, 3.7-3.9).

Why: pinocchio computes one sample per Python call, and for the few joints
of an arm its per-call overhead (forwardKinematics, updateFramePlacement,
getFrameVelocity, getFrameAcceleration per contact) costs far more than the
arithmetic; over a log of many samples it dominated the direct mode. This
module reads the tree once from a pin.Model (parents, placements, joint
axes, frames) into a frozen :class:`Chain` and runs pinocchio's recursion
over every sample in one compiled loop (see vectors.py). Pinocchio stays
what describes the robot, and the oracle the tests compare with.

The conventions are pinocchio's. A pose M = (R, p) maps the child's
coordinates to the parent's. Joint i sits in its parent at
liMi = placement_i M_J(q_i), and oMi = oMi[parent] liMi is the product of
the A_k of the forward kinematics (2.20). Its velocity v_i and acceleration
a_i are spatial motion vectors (v, omega) in its own frame (pinocchio's
LOCAL frame velocity and spatial acceleration, as getFrameVelocity and
getFrameAcceleration with pin.LOCAL give them):

    v_i = liMi^-1 . v_parent + S_i qd_i
    a_i = liMi^-1 . a_parent + S_i qdd_i + v_i x (S_i qd_i)

with S_i = (0, u) for a revolute joint about u and (u, 0) for a prismatic
one along u, and x the spatial motion cross product. A frame f on joint i
has T = oMi placement_f, v_f = placement_f^-1 . v_i and a_f =
placement_f^-1 . a_i. For a contact frame these are its pose, the contact
twist J q_dot (the Jacobian of 2.24 as J of 3.7-3.9) and its rate
d/dt (J q_dot) = J q_ddot + J_dot q_dot, both in the contact frame.

Poses, motions and rotations are tuples (a rotation: its three rows), so
the per-joint arithmetic stays on the stack.
"""

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from slip_monitor.model import vectors as vec
from slip_monitor.model.vectors import compiled

ZERO = (0.0, 0.0, 0.0)
IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
REST = ((IDENTITY, ZERO), (ZERO, ZERO), (ZERO, ZERO))  # the world: pose, velocity, acceleration


class Chain(NamedTuple):
    """The joints on the way from the world to some frames, read from a pin.Model; index 0 is the world.

    Per joint j >= 1, parents before children: parent (index into these
    joints), its placement in the parent (rotation (3, 3), translation (3)),
    prismatic (else revolute), unit axis (3) in its own frame, and where
    its value and rate sit in pinocchio's q and v (idx_q, idx_v). Per
    frame: the joint it hangs on and its placement on that joint. The
    arrays are read-only: a Chain is built once per model and shared.
    """

    parent: np.ndarray
    rotation: np.ndarray
    translation: np.ndarray
    prismatic: np.ndarray
    axis: np.ndarray
    idx_q: np.ndarray
    idx_v: np.ndarray
    frame_joint: np.ndarray
    frame_rotation: np.ndarray
    frame_translation: np.ndarray


def joint_axis(model, data, j):
    """(prismatic, unit axis in its frame) of 1-dof joint j, read off its motion subspace S (pinocchio's LOCAL J).

    S_j is the joint's own column of its Jacobian in its frame: (u, 0) for a
    prismatic joint, (0, u) for a revolute one, whatever pinocchio type
    (RX..PZ, unaligned) holds the axis.
    """
    joint = model.joints[j]
    if joint.nq != 1 or joint.nv != 1:
        raise ValueError(f'joint {model.names[j]!r} is {joint.shortname()}; expected one revolute or prismatic axis')
    S = pin.computeJointJacobian(model, data, pin.neutral(model), j)[:, joint.idx_v]
    prismatic = not S[3:].any()
    return prismatic, S[:3] if prismatic else S[3:]


def joint_entry(model, data, index, j):
    """Joint j's (parent, rotation, translation, prismatic, axis, idx_q, idx_v) in a Chain; the world's for j = 0."""
    if j == 0:
        return 0, np.eye(3), np.zeros(3), False, np.zeros(3), 0, 0
    placement, joint = model.jointPlacements[j], model.joints[j]
    prismatic, axis = joint_axis(model, data, j)
    return index[model.parents[j]], placement.rotation, placement.translation, prismatic, axis, joint.idx_q, joint.idx_v


def constant(values):
    """A read-only array of values."""
    array = np.array(values)
    array.flags.writeable = False
    return array


def chain_from_model(model, frames):
    """The :class:`Chain` of a pin.Model up to some frames, each (joint id, pin.SE3 on it); other branches left out."""
    needed = set()
    for joint, _ in frames:
        while joint > 0 and joint not in needed:
            needed.add(joint)
            joint = model.parents[joint]
    kept = [0] + sorted(needed)  # pinocchio numbers parents before children
    index = {joint: k for k, joint in enumerate(kept)}
    data = model.createData()
    joint_columns = zip(*(joint_entry(model, data, index, j) for j in kept), strict=True)
    frame_columns = ([index[joint] for joint, _ in frames], [M.rotation for _, M in frames],
                     [M.translation for _, M in frames])
    return Chain(*(constant(column) for column in (*joint_columns, *frame_columns)))


@compiled
def rotate_back(R, x):
    """R^T x, a vector turned back by a rotation (rows)."""
    return (R[0][0] * x[0] + R[1][0] * x[1] + R[2][0] * x[2], R[0][1] * x[0] + R[1][1] * x[1] + R[2][1] * x[2],
            R[0][2] * x[0] + R[1][2] * x[1] + R[2][2] * x[2])


@compiled
def compose(A, B):
    """The pose A B: (R_A R_B, R_A p_B + p_A); row i of R_A R_B is R_B^T (row i of R_A)."""
    (R_a, p_a), (R_b, p_b) = A, B
    rows = (rotate_back(R_b, R_a[0]), rotate_back(R_b, R_a[1]), rotate_back(R_b, R_a[2]))
    return rows, vec.add((vec.dot(R_a[0], p_b), vec.dot(R_a[1], p_b), vec.dot(R_a[2], p_b)), p_a)


@compiled
def act_inverse(M, m):
    """M^-1 . m: the motion vector m = (v, omega) of M's parent frame in M's frame (R^T (v - p x omega), R^T omega)."""
    (R, p), (v, omega) = M, m
    return rotate_back(R, vec.sub(v, vec.cross(p, omega))), rotate_back(R, omega)


@compiled
def motion_add(m, n):
    """Sum of motion vectors m + n."""
    return vec.add(m[0], n[0]), vec.add(m[1], n[1])


@compiled
def motion_cross(m, n):
    """Spatial motion cross product m x n = (omega_m x v_n + v_m x omega_n, omega_m x omega_n)."""
    (v_m, omega_m), (v_n, omega_n) = m, n
    return vec.add(vec.cross(omega_m, v_n), vec.cross(v_m, omega_n)), vec.cross(omega_m, omega_n)


@compiled
def axis_rotation(u, angle):
    """Rotation by angle about the unit axis u (Rodrigues), as rows."""
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    return ((c + t * u[0] * u[0], t * u[0] * u[1] - s * u[2], t * u[0] * u[2] + s * u[1]),
            (t * u[0] * u[1] + s * u[2], c + t * u[1] * u[1], t * u[1] * u[2] - s * u[0]),
            (t * u[0] * u[2] - s * u[1], t * u[1] * u[2] + s * u[0], c + t * u[2] * u[2]))


@compiled
def joint_pose(prismatic, u, value):
    """M_J of a joint at its value: a slide along u (prismatic) or a turn about u (revolute)."""
    if prismatic:
        return IDENTITY, vec.scale(value, u)
    return axis_rotation(u, value), ZERO


@compiled
def joint_motion(prismatic, u, rate):
    """S rate: the motion vector of a joint rate (a velocity or an acceleration), (u rate, 0) or (0, u rate)."""
    if prismatic:
        return vec.scale(rate, u), ZERO
    return ZERO, vec.scale(rate, u)


@compiled
def row(x, j):
    """The vector x[j] of stacked vectors x (J, 3) (or row j of a matrix)."""
    return x[j, 0], x[j, 1], x[j, 2]


@compiled
def placement(rotation, translation, j):
    """The pose (R, p) of entry j of stacked rotations (J, 3, 3) and translations (J, 3)."""
    R = rotation[j]
    return (row(R, 0), row(R, 1), row(R, 2)), row(translation, j)


@compiled
def joint_state(in_parent, prismatic, u, parent, value, rate, acceleration):
    """A joint's (oMi, v_i, a_i) from its placement in its parent, the parent's (oMi, v, a) and its own q, qd, qdd."""
    pose, v_parent, a_parent = parent
    local = compose(in_parent, joint_pose(prismatic, u, value))
    joint_velocity = joint_motion(prismatic, u, rate)
    v = motion_add(act_inverse(local, v_parent), joint_velocity)
    a = motion_add(motion_add(act_inverse(local, a_parent), joint_motion(prismatic, u, acceleration)),
                   motion_cross(v, joint_velocity))
    return compose(pose, local), v, a


@compiled
def store_pose(T, k, f, pose):
    """Write a pose (R, p) into the homogeneous transform T[k, f] (4, 4)."""
    R, p = pose
    for a in range(3):
        for b in range(3):
            T[k, f, a, b] = R[a][b]
        T[k, f, a, 3] = p[a]
        T[k, f, 3, a] = 0.0
    T[k, f, 3, 3] = 1.0


@compiled
def store_motion(out, k, f, m):
    """Write a motion vector (v, omega) into out[k, f] (6,)."""
    for a in range(3):
        out[k, f, a], out[k, f, 3 + a] = m[0][a], m[1][a]


@compiled
def chain_motion(chain, q, qd, qdd):
    """Frames' poses T (T, F, 4, 4), velocities and accelerations (T, F, 6), LOCAL, for pinocchio q, v, a (T, nq).

    The velocity and acceleration are (v, omega) in each frame, as
    pinocchio's getFrameVelocity and getFrameAcceleration with pin.LOCAL.
    """
    samples, joints, frames = q.shape[0], chain.parent.shape[0], chain.frame_joint.shape[0]
    poses = np.empty((samples, frames, 4, 4))
    velocities, accelerations = np.empty((samples, frames, 6)), np.empty((samples, frames, 6))
    # The constants as plain values, read once: the loop then touches no array of the chain.
    joint_constants = [(chain.parent[j], placement(chain.rotation, chain.translation, j), chain.prismatic[j],
                        row(chain.axis, j), chain.idx_q[j], chain.idx_v[j]) for j in range(joints)]
    on_joints = [placement(chain.frame_rotation, chain.frame_translation, f) for f in range(frames)]
    states = [REST] * joints
    for k in range(samples):
        for j in range(1, joints):
            parent, in_parent, prismatic, u, iq, iv = joint_constants[j]
            states[j] = joint_state(in_parent, prismatic, u, states[parent], q[k, iq], qd[k, iv], qdd[k, iv])
        for f in range(frames):
            pose, velocity, acceleration = states[chain.frame_joint[f]]
            store_pose(poses, k, f, compose(pose, on_joints[f]))
            store_motion(velocities, k, f, act_inverse(on_joints[f], velocity))
            store_motion(accelerations, k, f, act_inverse(on_joints[f], acceleration))
    return poses, velocities, accelerations
