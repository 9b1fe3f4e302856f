"""The compiled kinematic tree (chain.py) against pinocchio itself, per sample, and against finite differences."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from model_cases import FRANKA, FRANKA_URDF, IRB140_URDF, THESIS, rotation_log

from slip_monitor.model.chain import chain_from_model, chain_motion
from slip_monitor.model.params import RobotParams
from slip_monitor.model.robot import parent_joint, robot_from_params

SAMPLES = 200


def odd_franka():
    """The Franka-like arm on a moved base, with unaligned axes and a side branch the contacts do not hang on."""
    text = FRANKA_URDF.read_text()
    text = text.replace('<origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>',
                        '<origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/><axis xyz="0.6 0 0.8"/>')
    text = text.replace('<origin xyz="0 0 0.0584" rpy="0 0 0"/><axis xyz="0 -1 0"/>',
                        '<origin xyz="0.01 0 0.0584" rpy="0.1 0 0"/><axis xyz="0 -0.8 0.6"/>')
    text = text.replace('</robot>', '<link name="camera"/><joint name="camera_pan" type="revolute">'
                        '<parent link="panda_link3"/><child link="camera"/><origin xyz="0.1 0 0" rpy="0 0.3 0"/>'
                        '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="0" velocity="1"/></joint></robot>')
    robot = RobotParams(source='urdf', urdf=text, base_xyz=(0.1, -0.2, 0.3), base_rpy=(0.2, -0.1, 0.7))
    return dataclasses.replace(FRANKA, robot=robot)


ROBOTS = {'irb140_dh': THESIS, 'irb140_urdf': dataclasses.replace(
    THESIS, robot=RobotParams(source='urdf_file', urdf_file=str(IRB140_URDF))), 'franka': FRANKA,
    'odd_franka': odd_franka()}


@pytest.fixture(params=list(ROBOTS), scope='module')
def robot(request):
    params = ROBOTS[request.param]
    return robot_from_params(params.robot, params.gripper)


def pinocchio_motion(model, frames, q, v, a):
    """The oracle: pinocchio per sample, frame placements and LOCAL frame velocities and accelerations."""
    data = model.createData()
    poses = np.empty((len(q), len(frames), 4, 4))
    velocities, accelerations = np.empty((len(q), len(frames), 6)), np.empty((len(q), len(frames), 6))
    for k in range(len(q)):
        pin.forwardKinematics(model, data, q[k], v[k], a[k])
        for i, frame in enumerate(frames):
            poses[k, i] = pin.updateFramePlacement(model, data, frame).homogeneous
            velocities[k, i] = pin.getFrameVelocity(model, data, frame, pin.LOCAL).vector
            accelerations[k, i] = pin.getFrameAcceleration(model, data, frame, pin.LOCAL).vector
    return poses, velocities, accelerations


def assert_same_motion(ours, oracle):
    for got, want in zip(ours, oracle, strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * max(1.0, np.abs(want).max()))


def test_the_chain_is_pinocchio_on_random_states(robot):
    # Any pinocchio q, v, a (every joint on its own, the mimic ignored), and frames on every finger's joint.
    model = robot.model
    frames = [model.getFrameId(name) for name in robot.finger_links] + list(robot.contact_frames)
    on_joints = [(parent_joint(model.frames[f]), model.frames[f].placement) for f in frames]
    rng = np.random.default_rng(20240613)
    q, v, a = (rng.uniform(-3.0, 3.0, (SAMPLES, model.nq)) for _ in range(3))
    assert_same_motion(chain_motion(chain_from_model(model, on_joints), q, v, a),
                       pinocchio_motion(model, frames, q, v, a))


def test_a_joint_of_more_than_one_coordinate_is_refused():
    model = pin.Model()
    wheel = model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), 'wheel')
    with pytest.raises(ValueError, match=r"joint 'wheel' is JointModelRUBZ; expected one revolute or prismatic"):
        chain_from_model(model, [(wheel, pin.SE3.Identity())])


def test_contact_motion_is_pinocchio_for_the_joint_vector(robot):
    # The model's joint vector (arm joints, finger gap) as the robot maps it to pinocchio's, the mimic included:
    # configuration(x) = S x + s0, so S x = configuration(x) - configuration(0) for the rates.
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.uniform(-2.0, 2.0, (SAMPLES, robot.n_joints)) for _ in range(3))
    rest = robot.configuration(np.zeros(robot.n_joints))
    pinocchio_q, v, a = (np.array([robot.configuration(x) for x in samples]) for samples in (q, qd, qdd))
    ours = robot.contact_motion(q, qd, qdd)
    assert_same_motion(ours, pinocchio_motion(robot.model, robot.contact_frames, pinocchio_q, v - rest, a - rest))
    # One sample runs the same code as a batch.
    for one, batch in zip(robot.contact_motion(q[3:4], qd[3:4], qdd[3:4]), ours, strict=True):
        np.testing.assert_array_equal(one[0], batch[3])


def test_the_odd_arm_has_unaligned_axes_and_a_branch_left_out():
    params = ROBOTS['odd_franka']
    robot = robot_from_params(params.robot, params.gripper)
    model = robot.model
    kinds = {model.joints[j].shortname() for j in range(1, model.njoints)}
    assert {'JointModelRevoluteUnaligned', 'JointModelPrismaticUnaligned'} <= kinds
    assert 'camera_pan' in robot.joint_names
    chain = chain_from_model(model, [(parent_joint(model.frames[f]), model.frames[f].placement)
                                     for f in robot.contact_frames])
    # The world, seven arm joints and the two fingers; not the camera.
    assert len(chain.parent) == 10
    assert model.joints[model.getJointId('camera_pan')].idx_q not in chain.idx_q[1:]


def test_twist_and_rate_are_the_derivatives_of_the_contact_frames():
    params = ROBOTS['odd_franka']
    robot = robot_from_params(params.robot, params.gripper)
    dt = 1e-4
    t = np.arange(0.0, 0.05, dt)
    rng = np.random.default_rng(3)
    q0, amplitude = rng.uniform(-1.0, 1.0, robot.n_joints), rng.uniform(-0.5, 0.5, robot.n_joints)
    omega = 2 * np.pi * rng.uniform(0.5, 2.0, robot.n_joints)
    q = q0 + amplitude * np.sin(omega * t[:, None])
    qd = amplitude * omega * np.cos(omega * t[:, None])
    qdd = -amplitude * omega**2 * np.sin(omega * t[:, None])
    T_wc, twist, rate = robot.contact_motion(q, qd, qdd)
    R, p = T_wc[..., :3, :3], T_wc[..., :3, 3]
    inner = slice(1, -1)
    v_fd = (p[2:] - p[:-2]) / (2 * dt)
    omega_fd = rotation_log(R[2:] @ np.swapaxes(R[:-2], -1, -2)) / (2 * dt)
    # LOCAL: (R^T p_dot, R^T omega) in the contact frame, and pinocchio's spatial acceleration is the rate
    # of that twist, d/dt (J qd). Central differences and the log above (sin(angle) axis) are off by O(dt^2).
    for got, want in ((twist[inner, :, :3], np.einsum('tcji,tcj->tci', R[inner], v_fd)),
                      (twist[inner, :, 3:], np.einsum('tcji,tcj->tci', R[inner], omega_fd)),
                      (rate[inner], (twist[2:] - twist[:-2]) / (2 * dt))):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-5 * np.abs(want).max())
