"""Robots from URDF: the IRB 140 written as URDF equals its DH table; a Franka-like arm against hand cases."""

import dataclasses

import numpy as np
import pytest
from model_cases import FRANKA, FRANKA_READY, FRANKA_URDF, GAP, IRB140_URDF, THESIS, rotation_log, with_section

from slip_monitor.model import analyze, robot_model
from slip_monitor.model.friction import object_force
from slip_monitor.model.motion import arm_motion, direct_motion
from slip_monitor.model.params import RobotParams
from slip_monitor.logs.motion_log import read_motion_log
from slip_monitor.report.log_analysis import analyze_log

M, MU, G = THESIS.object.mass, THESIS.friction.mu, 9.81
F_OB = object_force(GAP, THESIS.object.diameter, THESIS.object.force_poly)
UD_7 = IRB140_URDF.parents[1] / 'data' / 'experiments' / 'UD-7.csv'


def with_urdf(params, path, **robot):
    return dataclasses.replace(params, robot=RobotParams(source='urdf_file', urdf_file=str(path), **robot))


def test_irb140_urdf_equals_the_dh_table_on_ud_7():
    log = read_motion_log(UD_7)
    dh = analyze_log(log, THESIS)
    urdf = analyze_log(log, with_urdf(THESIS, IRB140_URDF))
    np.testing.assert_allclose(urdf.result.T_wc, dh.result.T_wc, rtol=0, atol=1e-9)
    np.testing.assert_allclose(urdf.result.quality_contacts, dh.result.quality_contacts, rtol=1e-9, atol=1e-12)
    assert dh.result.regions  # UD-7 slips, so the regions are a real comparison
    for a, b in zip(urdf.result.regions, dh.result.regions, strict=True):
        assert (a.contact, a.start, a.end) == (b.contact, b.start, b.end)
        assert a.peak_quality == pytest.approx(b.peak_quality, rel=1e-9)


def still(q, gap, samples=5):
    t = np.linspace(0.0, 0.04, samples)
    q = np.tile(np.r_[q, gap], (samples, 1))
    return t, q, np.zeros_like(q), np.zeros_like(q)


def test_franka_static_hold_with_the_fingers_level():
    # Hand pointing down, closing axis horizontal: gravity is along the
    # approach axis, so each contact carries m g / 2 tangentially and the
    # normal force is the grip force alone.
    result = analyze(*still(FRANKA_READY, GAP), FRANKA)
    np.testing.assert_allclose(result.tangential_force, M * G / 2, rtol=1e-12)
    np.testing.assert_allclose(result.normal_force, F_OB, rtol=1e-12)
    np.testing.assert_allclose(result.torsion, 0.0, atol=1e-15)
    np.testing.assert_allclose(result.quality_contacts, (M * G / (2 * MU * F_OB)) ** 2, rtol=1e-12)


def franka_motion(duration=2.0, rate=1000.0):
    """All seven joints and the gap moving smoothly about the ready pose."""
    t = np.arange(0.0, duration, 1.0 / rate)
    amplitude = np.array([0.3, 0.2, -0.25, 0.3, 0.35, -0.3, 0.4, 0.004])
    omega = 2 * np.pi * np.array([0.5, 0.7, 0.6, 0.8, 0.9, 0.65, 0.75, 0.55])
    base = np.r_[FRANKA_READY, GAP]
    q = base + amplitude * np.sin(omega * t[:, None])
    qd = amplitude * omega * np.cos(omega * t[:, None])
    qdd = -amplitude * omega**2 * np.sin(omega * t[:, None])
    return t, q, qd, qdd


def test_franka_contact_twists_and_object_twist_match_finite_differences():
    t, q, qd, qdd = franka_motion()
    robot = robot_model(FRANKA.robot, FRANKA.gripper)
    arm = arm_motion(q, qd, qdd, FRANKA.robot, FRANKA.gripper)
    dt = t[1] - t[0]
    inner = slice(1, -1)
    T_wc = arm.T_wc
    for i in range(2):
        np.testing.assert_allclose(T_wc[:, i], robot.frame_poses(q, f'contact_{i + 1}'), atol=1e-12)
        v_fd = (T_wc[2:, i, :3, 3] - T_wc[:-2, i, :3, 3]) / (2 * dt)
        R = T_wc[:, i, :3, :3]
        omega_fd = rotation_log(R[2:] @ np.swapaxes(R[:-2], -1, -2)) / (2 * dt)
        twist = arm.arrays[1][:, 4 * i:4 * i + 4]
        # J qd in contact frame i: (R^T v, x . omega), from finite differences of the frames.
        np.testing.assert_allclose(twist[inner, :3], np.einsum('tji,tj->ti', R[inner], v_fd), atol=5e-6)
        np.testing.assert_allclose(twist[inner, 3], np.einsum('tj,tj->t', R[inner, :, 0], omega_fd), atol=5e-5)
        # d/dt (J qd) from finite differences of J qd.
        accel = arm.arrays[2][:, 4 * i:4 * i + 4]
        np.testing.assert_allclose(accel[inner], (twist[2:] - twist[:-2]) / (2 * dt), atol=3e-4)
    # The object's twist (direct mode) against finite differences of the grasp pose.
    motion = direct_motion(arm)
    v_fd = (motion.p_wo[2:] - motion.p_wo[:-2]) / (2 * dt)
    omega_fd = rotation_log(motion.R_wo[2:] @ np.swapaxes(motion.R_wo[:-2], -1, -2)) / (2 * dt)
    np.testing.assert_allclose(motion.nu[inner, :3], v_fd, atol=5e-6)
    np.testing.assert_allclose(motion.nu[inner, 3:], omega_fd, atol=5e-5)
    np.testing.assert_allclose(motion.nu_dot[inner], (motion.nu[2:] - motion.nu[:-2]) / (2 * dt), atol=3e-4)


def lifted_franka(tmp_path):
    """The Franka-like arm on a vertical linear axis (a prismatic joint along world z under panda_link0)."""
    text = FRANKA_URDF.read_text().replace(
        '<link name="panda_link0"/>',
        '<link name="world"/><link name="panda_link0"/>'
        '<joint name="lift" type="prismatic"><parent link="world"/><child link="panda_link0"/>'
        '<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="0" velocity="1"/></joint>')
    path = tmp_path / 'lifted.urdf'
    path.write_text(text)
    return with_urdf(FRANKA, path)


@pytest.mark.parametrize('mode', ['direct', 'reference'])
def test_franka_constant_vertical_acceleration(tmp_path, mode):
    params = lifted_franka(tmp_path)
    assert robot_model(params.robot, params.gripper).joint_names[0] == 'lift'
    a = 12.0
    t = np.arange(0.0, 0.2, 1e-3)
    q = np.tile(np.r_[0.0, FRANKA_READY, GAP], (t.size, 1))
    qd, qdd = np.zeros_like(q), np.zeros_like(q)
    q[:, 0], qd[:, 0], qdd[:, 0] = 0.5 * a * t**2, a * t, a
    result = analyze(t, q, qd, qdd, params, mode=mode)
    np.testing.assert_allclose(result.tangential_force, M * (G + a) / 2, rtol=1e-9)
    np.testing.assert_allclose(result.normal_force, F_OB, rtol=1e-9)


def test_base_transform_and_joint_order():
    t, q, qd, qdd = franka_motion(duration=0.2, rate=100.0)
    plain = analyze(t, q, qd, qdd, FRANKA)
    # A base turned 90 deg about world z and raised: the same grasp, moved.
    moved = dataclasses.replace(FRANKA, robot=dataclasses.replace(FRANKA.robot, base_xyz=(0.1, 0.2, 0.3),
                                                                     base_rpy=(0.0, 0.0, np.pi / 2)))
    turned = analyze(t, q, qd, qdd, moved)
    Rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(turned.T_wc[:, :, :3, 3], plain.T_wc[:, :, :3, 3] @ Rz.T + [0.1, 0.2, 0.3],
                               atol=1e-12)
    # The joint vector in another order: the same answer with its columns permuted.
    order = [6, 0, 5, 1, 4, 2, 3]
    names = tuple(f'panda_joint{k + 1}' for k in order)
    permuted = dataclasses.replace(FRANKA, robot=dataclasses.replace(FRANKA.robot, joints=names))
    columns = order + [7]
    other = analyze(t, q[:, columns], qd[:, columns], qdd[:, columns], permuted)
    np.testing.assert_allclose(other.lam, plain.lam, atol=1e-12)
    np.testing.assert_allclose(other.quality_contacts, plain.quality_contacts, rtol=1e-12)


def test_gap_is_the_sum_of_the_mimicking_fingers():
    robot = robot_model(FRANKA.robot, FRANKA.gripper)
    q_pin = robot.configuration(np.r_[FRANKA_READY, 0.05])
    np.testing.assert_allclose(q_pin[-2:], [0.025, 0.025])


def _params_with(robot=None, **gripper):
    params = FRANKA if robot is None else with_urdf(FRANKA, robot)
    return dataclasses.replace(params, gripper=dataclasses.replace(params.gripper, **gripper))


def _build(params):
    from slip_monitor.model.robot import robot_from_params
    return robot_from_params(params.robot, params.gripper)


def test_bad_descriptions_get_one_line_naming_what_is_missing(tmp_path):
    with pytest.raises(ValueError, match=r"gripper\.finger_links\[1\]='panda_thumb' is not a link of the robot model"):
        _build(_params_with(finger_links=('panda_leftfinger', 'panda_thumb')))
    # A chain with no finger joint: the named one does not exist.
    with pytest.raises(ValueError, match=r"gripper\.finger_joints\[0\]='panda_finger_joint1' is not a joint"):
        _build(with_section(with_urdf(FRANKA, IRB140_URDF), 'gripper',
                            finger_links=('finger_1', 'finger_2'), finger_joints=('panda_finger_joint1',)))
    with pytest.raises(ValueError, match=r"gripper\.finger_joints\[0\]='panda_joint7' is JointModelRZ; "
                                         'expected a prismatic joint'):
        _build(_params_with(finger_joints=('panda_joint7',)))
    broken = tmp_path / 'broken.urdf'
    broken.write_text('<robot name="x"><link name="a"></robot>')
    with pytest.raises(ValueError, match=r"robot\.urdf_file='.*broken\.urdf': not a readable URDF") as err:
        _build(with_urdf(FRANKA, broken))
    assert '\n' not in str(err.value)
    with pytest.raises(ValueError, match=r"robot\.urdf_file='.*missing\.urdf': cannot read it"):
        _build(with_urdf(FRANKA, tmp_path / 'missing.urdf'))
    with pytest.raises(ValueError, match=r'are not at right angles'):
        _build(_params_with(approach_axis=(0.0, 1.0, 1.0)))


def test_wrench_in_finger_link_is_the_contact_wrench_moved():
    # A pure normal push lambda = (1, 0, 0, 0) at the contact: in the finger
    # link it is the squeeze axis, with the torque of that force about the
    # link origin (the contact sits d_c along the approach axis).
    robot = robot_model(FRANKA.robot, FRANKA.gripper)
    force, torque = robot.wrench_in_finger(0, [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(force, [0.0, -1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(torque, np.cross([0.0, 0.0, 0.045], [0.0, -1.0, 0.0]), atol=1e-15)
    # Torsion about the normal stays a torque about the squeeze axis.
    np.testing.assert_allclose(robot.wrench_in_finger(1, [0.0, 0.0, 0.0, 2.0])[1], [0.0, 2.0, 0.0], atol=1e-15)
    assert robot.tf_frames('left/') == ('left/panda_leftfinger', 'left/panda_rightfinger')


def test_gap_from_the_finger_joints_of_a_joint_state():
    franka = robot_model(FRANKA.robot, FRANKA.gripper)
    assert franka.finger_joints == ('panda_finger_joint1', 'panda_finger_joint2')
    # Franka's fingers each move half the gap; the follower alone says as much as both.
    assert franka.gap_from_joints({'panda_finger_joint1': 0.02, 'panda_finger_joint2': 0.02}) == pytest.approx(0.04)
    assert franka.gap_from_joints({'panda_finger_joint2': 0.015}) == pytest.approx(0.03)
    assert franka.gap_from_joints({'panda_joint1': 0.3}) is None
    # The DH gripper: finger_joint_1 = q7 / 2 (joint_scale 0.5).
    assert robot_model(THESIS.robot, THESIS.gripper).gap_from_joints({'finger_joint_1': 0.02}) == pytest.approx(0.04)


def test_limits_in_finger_link_keep_their_lengths():
    robot = robot_model(FRANKA.robot, FRANKA.gripper)
    # Contact 1: x = -y_finger (the squeeze), z = z_finger (approach), y = z x x = +x_finger.
    force, torque = robot.limit_in_finger(0, [2.0, 0.5, 0.7], [0.01, 0.0, 0.0])
    np.testing.assert_allclose(force, [0.5, 2.0, 0.7], atol=1e-15)
    np.testing.assert_allclose(torque, [0.0, 0.01, 0.0], atol=1e-15)


def test_joint_state_names_from_the_model_unless_configured():
    default = tuple(f'joint_{k}' for k in range(1, 7))
    franka = robot_model(FRANKA.robot, FRANKA.gripper)
    assert franka.arm_joint_names(default, default) == tuple(f'panda_joint{k}' for k in range(1, 8))
    mapped = tuple(f'arm_{k}' for k in range(7))
    assert franka.arm_joint_names(mapped, default) == mapped
    with pytest.raises(ValueError, match=r'monitor\.joint_names has 2 names \(a, b\); the robot model has 7 arm '
                                         r'joints \(panda_joint1, '):
        franka.arm_joint_names(('a', 'b'), default)
    irb = robot_model(THESIS.robot, THESIS.gripper)
    assert irb.arm_joint_names(default, default) == default
