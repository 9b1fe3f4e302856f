"""The arm and its gripper as a pinocchio model (thesis 2.2, Table 3.2, 3.8.2).

A robot comes from a URDF (a file, or the text ``robot_state_publisher``
publishes on ``/robot_description``) or from the DH table of the parameter
file, built as a pinocchio model. The gripper is named in parameters: its
two finger links, the finger joint(s) whose values add up to the finger gap
q_7 (a joint that mimics another one follows it), the contact offset d_c and
the squeeze and approach axes in the finger frames. From these come the
contact frames H_c1, H_c2 of 3.8.2, added to the model as frames.

The model's joint vector is the arm joints (in :attr:`Robot.joint_names`
order) followed by the finger gap q_7 [m]. Per contact the kinematics give
the frame pose, its twist J q_dot (3.9) and the rate of that twist
d/dt (J q_dot) = J q_ddot + J_dot q_dot, both in the contact frame: for a
batch of samples chain.py evaluates the pinocchio model's tree in one
compiled loop; pinocchio itself serves the other frames' poses and Jacobians.
"""

import math
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from slip_monitor.model.chain import chain_from_model, chain_motion
from slip_monitor.model.vectors import compiled

N_CONTACTS = 2
GAP_NAME = 'finger_gap'
# Joint types a joint vector of positions and rates describes one to one
# (pinocchio's continuous joints store cos/sin and are refused).
SCALAR_JOINTS = ('JointModelRX', 'JointModelRY', 'JointModelRZ', 'JointModelPX', 'JointModelPY', 'JointModelPZ',
                 'JointModelRevoluteUnaligned', 'JointModelPrismaticUnaligned')
AXIS_TOLERANCE = 1e-9  # |squeeze . approach| above this is not a right angle


@dataclass(frozen=True)
class Mimic:
    """q_follower = multiplier q_leader + offset, as URDF's <mimic>."""

    leader: str
    multiplier: float = 1.0
    offset: float = 0.0


def parent_joint(frame):
    """The joint a pinocchio frame hangs on (pinocchio 2, the last with numpy 1.26 wheels, calls it parent)."""
    return frame.parentJoint if hasattr(frame, 'parentJoint') else frame.parent


def dh_placement(theta, d, a, alpha):
    """Fixed part of the DH transform A_k (2.20): Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha), as a pin.SE3."""
    c, s, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    rotation = np.array([[c, -s * ca, s * sa], [s, c * ca, -c * sa], [0.0, sa, ca]])
    return pin.SE3(rotation, np.array([a * c, a * s, d]))


def model_from_dh(robot):
    """A pinocchio model of the DH chain (2.20, Table 3.2) with the thesis's two-finger gripper.

    Joint k turns about (or slides along) z_{k-1}; the fixed part of A_k
    places frame k (named ``link_k``) on it. The last DH row is finger 1
    (``finger_joint_1``, frame ``finger_1`` = frame n); finger 2
    (``finger_joint_2``, frame ``finger_2``) mirrors it along -z_{n-1} and
    mimics it, so the contacts open symmetrically (3.4).
    robot: RobotParams. Returns (pin.Model, {joint: Mimic}, arm joint names).
    """
    model = pin.Model()
    parent, placement = 0, pin.SE3.Identity()
    names = []
    n = robot.n_joints
    for k in range(n):
        last = k == n - 1
        name = 'finger_joint_1' if last else f'joint_{k + 1}'
        joint = pin.JointModelPZ() if robot.joint_type[k] == 'prismatic' else pin.JointModelRZ()
        parent_joint = parent
        parent = model.addJoint(parent_joint, joint, placement, name)
        body = dh_placement(robot.theta_offset[k], robot.d[k], robot.a[k], robot.alpha[k])
        model.addFrame(pin.Frame('finger_1' if last else f'link_{k + 1}', parent, 0, body, pin.FrameType.BODY))
        if last:
            mirror = model.addJoint(parent_joint, pin.JointModelPrismaticUnaligned(np.array([0.0, 0.0, -1.0])),
                                    placement, 'finger_joint_2')
            model.addFrame(pin.Frame('finger_2', mirror, 0, body, pin.FrameType.BODY))
        else:
            names.append(name)
        placement = body
    return model, {'finger_joint_2': Mimic('finger_joint_1')}, tuple(names)


def read_urdf(robot):
    """The URDF text of robot.urdf (inline) or robot.urdf_file; ValueError naming what is wrong."""
    if robot.urdf:
        return robot.urdf
    try:
        return Path(robot.urdf_file).read_text()
    except OSError as err:
        raise ValueError(f'robot.urdf_file={robot.urdf_file!r}: cannot read it ({err.strerror})') from None


def urdf_mimics(text, where):
    """{follower joint: Mimic} of a URDF's <mimic> tags."""
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as err:
        raise ValueError(f'{where}: not a readable URDF ({err})') from None
    mimics = {}
    for joint in root.iter('joint'):
        tag = joint.find('mimic')
        if tag is not None:
            mimics[joint.get('name')] = Mimic(tag.get('joint'), float(tag.get('multiplier', 1.0)),
                                              float(tag.get('offset', 0.0)))
    return mimics


def model_from_urdf(robot):
    """(pin.Model, mimics) of a URDF; ValueError naming the source when it does not parse."""
    where = 'robot.urdf' if robot.urdf else f'robot.urdf_file={robot.urdf_file!r}'
    text = read_urdf(robot)
    mimics = urdf_mimics(text, where)
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as err:
        detail = ' '.join(str(err).split())
        raise ValueError(f'{where}: not a readable URDF ({detail})') from None
    return model, mimics


def _unit(key, vector):
    vector = np.asarray(vector, dtype=float)
    norm = np.linalg.norm(vector)
    if norm == 0.0:
        raise ValueError(f'{key}={vector.tolist()}; expected a non-zero axis')
    return vector / norm


def contact_placement(squeeze, approach, contact_offset):
    """H_ci (3.8.2) in its finger frame: x = squeeze (the normal into the object), z = approach, at d_c along z."""
    x, z = _unit('gripper.squeeze_axis', squeeze), _unit('gripper.approach_axis', approach)
    if abs(x @ z) > AXIS_TOLERANCE:
        raise ValueError(f'gripper.squeeze_axis={list(squeeze)} and gripper.approach_axis={list(approach)} '
                         'are not at right angles')
    return pin.SE3(np.column_stack([x, np.cross(z, x), z]), contact_offset * z)


def _find(model, kind, key, name):
    names = [f.name for f in model.frames] if kind == 'link' else list(model.names)
    if name not in names:
        listed = [f.name for f in model.frames if f.type == pin.FrameType.BODY] if kind == 'link' else names[1:]
        raise ValueError(f'{key}={name!r} is not a {kind} of the robot model; it has {", ".join(listed)}')
    return names.index(name)


def gap_shares(finger_joints, mimics, scale=None):
    """Each finger joint's value per metre of gap and offset: q_j = share_j q_7 + offset_j.

    The gap is the sum of the finger joints; a joint that mimics another one
    follows it (Franka's finger_joint2 mimics finger_joint1: q_7 = 2 q_1).
    scale: the DH table's joint scale of the finger row, which fixes the leader's share.

    >>> gap_shares(['finger_joint1', 'finger_joint2'], {'finger_joint2': Mimic('finger_joint1')})[0]
    {'finger_joint1': 0.5, 'finger_joint2': 0.5}
    """
    followers = {j: mimics[j] for j in finger_joints if j in mimics and mimics[j].leader in finger_joints}
    leaders = [j for j in finger_joints if j not in followers]
    # q_7 = sum over leaders of q_l (1 + sum of its followers' multipliers) + their offsets.
    weight = {j: 1.0 + sum(m.multiplier for m in followers.values() if m.leader == j) for j in leaders}
    fixed = sum(m.offset for m in followers.values())
    share = {j: (1.0 / (len(leaders) * weight[j]) if scale is None else scale) for j in leaders}
    offset = {j: -fixed / (len(leaders) * weight[j]) for j in leaders}
    for j, m in followers.items():
        share[j], offset[j] = m.multiplier * share[m.leader], m.multiplier * offset[m.leader] + m.offset
    return share, offset


class Robot:
    """A pinocchio model with the gripper's contact frames and the map from the model's joint vector.

    joint_names: the arm joints then GAP_NAME, the columns of q; n_joints
    their count; gravity (3,) in the world frame [m/s^2]. frame_poses and
    frame_jacobian are not thread-safe: one pinocchio Data is reused for
    every sample.
    """

    def __init__(self, model, mimics, arm_joints, gripper, gravity, finger_scale=None):
        self.model = model
        finger_links = list(gripper.finger_links)
        finger_joints = list(gripper.finger_joints)
        if not finger_joints:
            raise ValueError('gripper.finger_joints is empty; expected the joint(s) that open the fingers')
        for i, name in enumerate(finger_joints):
            index = _find(model, 'joint', f'gripper.finger_joints[{i}]', name)
            if model.joints[index].shortname() not in ('JointModelPX', 'JointModelPY', 'JointModelPZ',
                                                       'JointModelPrismaticUnaligned'):
                raise ValueError(f'gripper.finger_joints[{i}]={name!r} is {model.joints[index].shortname()}; '
                                 'expected a prismatic joint')
        share, offset = gap_shares(finger_joints, mimics, finger_scale)
        self._finger_share, self._finger_offset = share, offset
        movable = [name for name in list(model.names)[1:] if name not in share and name not in mimics]
        arm = list(arm_joints) if arm_joints else movable
        for i, name in enumerate(arm):
            _find(model, 'joint', f'robot.joints[{i}]', name)
        for name in list(model.names)[1:]:
            shortname = model.joints[model.getJointId(name)].shortname()
            if shortname not in SCALAR_JOINTS:
                raise ValueError(f'joint {name!r} is {shortname}; expected revolute or prismatic joints only '
                                 '(a continuous joint has no single angle)')
        self.joint_names = tuple(arm) + (GAP_NAME,)
        self.n_joints = len(self.joint_names)
        self.gravity = np.asarray(gravity, dtype=float)
        # q_pin = S q + s0 (a linear map: the same S carries rates and accelerations).
        S = np.zeros((model.nq, self.n_joints))
        s0 = pin.neutral(model)
        for column, name in enumerate(arm):
            S[model.joints[model.getJointId(name)].idx_q, column] = 1.0
        for name in share:
            S[model.joints[model.getJointId(name)].idx_q, -1] = share[name]
            s0[model.joints[model.getJointId(name)].idx_q] = offset[name]
        self._S, self._s0 = S, s0
        squeeze_axes = (gripper.squeeze_axis_1, gripper.squeeze_axis_2)
        self._finger_contact = [contact_placement(squeeze, gripper.approach_axis, gripper.contact_offset)
                                for squeeze in squeeze_axes]
        # (R, skew(p), |R|) of each H_ci, kept as arrays: the monitor moves a wrench into the fingers at 250 Hz.
        self._contact_in_finger = [(H.rotation.copy(), pin.skew(H.translation), np.abs(H.rotation))
                                   for H in self._finger_contact]
        self.contact_frames, on_joints = [], []
        for i, link in enumerate(finger_links):
            finger_id = _find(model, 'link', f'gripper.finger_links[{i}]', link)
            finger = model.frames[finger_id]
            joint, placement = parent_joint(finger), finger.placement * self._finger_contact[i]
            self.contact_frames.append(model.addFrame(pin.Frame(f'contact_{i + 1}', joint, finger_id, placement,
                                                                pin.FrameType.OP_FRAME)))
            on_joints.append((joint, placement))
        self._chain = chain_from_model(model, on_joints)
        self.finger_links = tuple(finger_links)
        self.data = model.createData()

    @property
    def finger_joints(self):
        """The finger joints whose values make up the gap (3.4), in the model."""
        return tuple(self._finger_share)

    def gap_from_joints(self, positions):
        """The finger gap q_7 [m] from finger joint positions {name: value} (a JointState's), or None.

        Any one finger joint gives the gap through its share of it (q_j =
        share_j q_7 + offset_j: a mimicking joint follows its leader); with
        several, their mean estimate is taken. None when none of them is given.
        """
        estimates = [(positions[name] - self._finger_offset[name]) / self._finger_share[name]
                     for name in self._finger_share if name in positions and self._finger_share[name] != 0.0]
        return sum(estimates) / len(estimates) if estimates else None

    def arm_joint_names(self, names, default_names, key='monitor.joint_names'):
        """The JointState names that feed the arm joints, in the joint vector's order.

        names: as configured under `key`; default_names: the configured
        default (the IRB 140's). Names for every arm joint are taken as
        they are; the untouched default on a model whose joints are named
        otherwise (a URDF's) gives the model's own names, as
        robot_state_publisher and the drivers use them. Any other count is
        refused, naming both.
        """
        arm = self.joint_names[:-1]
        names = tuple(names)
        if names == tuple(default_names) and not set(names) <= set(self.model.names):
            return arm
        if len(names) != len(arm):
            raise ValueError(f'{key} has {len(names)} names ({", ".join(names)}); the robot model '
                             f'has {len(arm)} arm joints ({", ".join(arm)})')
        return names

    def tf_frames(self, frame_prefix=''):
        """TF frames of the contact outputs: the finger links, prefixed as robot_state_publisher prefixes them."""
        return tuple(frame_prefix + link for link in self.finger_links)

    def limit_in_finger(self, i, force_axes, torque_axes):
        """Contact i's friction-limit semi-axes (3,) each, along the finger link's axes: |R| a (3.16, 3.20).

        The limits are lengths, not a force at a point, so they are only
        turned: with the contact axes along the finger's (as for parallel
        grippers), each semi-axis lands on the finger axis it lies along.
        """
        turn = self._contact_in_finger[i][2]
        return turn @ np.asarray(force_axes, dtype=float), turn @ np.asarray(torque_axes, dtype=float)

    def wrench_in_finger(self, i, lam):
        """Contact i's local wrench lambda_i = (f_x, f_y, f_z, tau_x) as (force, torque) (3,) each in its finger link.

        The torque is about the link's origin: tau = R tau_c + p x (R f_c) with
        H_ci = (R, p) the contact frame in the finger frame (3.8.2).
        """
        rotation, skew_p, _ = self._contact_in_finger[i]
        lam = np.asarray(lam, dtype=float)
        force = rotation @ lam[:3]
        return force, rotation[:, 0] * lam[3] + skew_p @ force

    def configuration(self, q):
        """Pinocchio's configuration for the model's joint vector q (n,)."""
        return self._S @ q + self._s0

    def contact_motion(self, q, qd, qdd):
        """Contact frames and their motion for joint samples q, qd, qdd (T, n) [rad, m and rates].

        Returns T_wc (T, 2, 4, 4) and per contact its twist and the twist's
        rate (T, 2, 6): J~ q_dot and d/dt of it, both (v, omega) in contact
        frame i (pinocchio's LOCAL frame velocity and acceleration; 3.7-3.9
        before the selection S), evaluated for the whole batch by chain.py.
        """
        return chain_motion(self._chain, *pinocchio_states(self._S, self._s0, q, qd, qdd))

    @property
    def kinematics(self):
        """(Chain, S (nq, n), s0 (nq,)): what the compiled contact kinematics take (q_pin = S q + s0)."""
        return self._chain, self._S, self._s0

    def frame_poses(self, q, name):
        """T_w,name (T, 4, 4) of a model frame (a link, finger or contact) for joint vectors q (T, n)."""
        frame = self.model.getFrameId(name)
        poses = np.empty((len(q), 4, 4))
        for k, q_k in enumerate(np.asarray(q, dtype=float)):
            pin.framesForwardKinematics(self.model, self.data, self.configuration(q_k))
            poses[k] = self.data.oMf[frame].homogeneous
        return poses

    def frame_jacobian(self, q, name):
        """Jacobian (T, 6, n) of a frame's origin, (v, omega) in the world frame, for joint vectors q (T, n) (2.24)."""
        frame = self.model.getFrameId(name)
        jacobians = np.empty((len(q), 6, self.n_joints))
        for k, q_k in enumerate(np.asarray(q, dtype=float)):
            J = pin.computeFrameJacobian(self.model, self.data, self.configuration(q_k), frame,
                                         pin.LOCAL_WORLD_ALIGNED)
            jacobians[k] = J @ self._S
        return jacobians


@compiled
def pinocchio_states(S, s0, q, qd, qdd):
    """Pinocchio's q, v, a (T, nq) of model joint samples (T, n): q_pin = S q + s0, and S carries the rates."""
    samples, n_pin = q.shape[0], S.shape[0]
    q_pin, v_pin, a_pin = np.empty((samples, n_pin)), np.empty((samples, n_pin)), np.empty((samples, n_pin))
    for k in range(samples):
        for i in range(n_pin):
            q_pin[k, i], v_pin[k, i], a_pin[k, i] = s0[i], 0.0, 0.0
            for j in range(S.shape[1]):
                q_pin[k, i] += S[i, j] * q[k, j]
                v_pin[k, i] += S[i, j] * qd[k, j]
                a_pin[k, i] += S[i, j] * qdd[k, j]
    return q_pin, v_pin, a_pin


def robot_from_params(robot, gripper):
    """The :class:`Robot` that RobotParams and GripperParams describe (DH table or URDF)."""
    if robot.source == 'dh':
        model, mimics, arm = model_from_dh(robot)
        return Robot(model, mimics, robot.joints or arm, gripper, robot.gravity, finger_scale=robot.joint_scale[-1])
    model, mimics = model_from_urdf(robot)
    base = pin.SE3(pin.rpy.rpyToMatrix(*robot.base_rpy), np.asarray(robot.base_xyz, dtype=float))
    if base != pin.SE3.Identity():
        for k in range(1, model.njoints):
            if model.parents[k] == 0:
                model.jointPlacements[k] = base * model.jointPlacements[k]
        for k, frame in enumerate(model.frames):
            if parent_joint(frame) == 0:
                frame.placement = base * frame.placement
                model.frames[k] = frame
    return Robot(model, mimics, robot.joints, gripper, robot.gravity)


@lru_cache(maxsize=16)
def robot_model(robot, gripper):
    """Cached :func:`robot_from_params` (parameters are frozen, so equal ones share one model)."""
    return robot_from_params(robot, gripper)

