"""The MuJoCo cell with rigid objects between force-controlled pads, against hand-worked statics (slip_monitor.sim).

SYNTHETIC objects built here from the thesis's arm: a 0.5 kg box and a 1 kg
cylinder, held off their centres of mass at a constant grip force, on the
level gripper (the closing axis horizontal).
"""

from dataclasses import replace
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.integrate import quad

from slip_monitor.control.grip import GripSettings
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path, GripForceParams, ObjectParams
from slip_monitor.model.robot import robot_model
from slip_monitor.settings import node_defaults
from slip_monitor.sim.cell import Cell
from slip_monitor.sim.loop import closed_loop
from slip_monitor.sim.motion import palm_poses, simulate
from slip_monitor.sim.settings import CellSettings, home_joints
from slip_monitor.sim.shake import grasp_shake, Shake

THESIS = load_params(default_params_path())
SETTINGS = CellSettings.defaults()
LEVEL = np.radians([0.0, 0.0, 0.0, 0.0, 0.0, -26.0])   # q6 reads -26 deg with the gripper level (3.8.2)
G = 9.81
MU, PAD_RADIUS = 0.5, 0.01
# A box 60 x 50 x 120 mm (x across, y along the closing axis, z along the approach), its CoM 30 mm across
# and 40 mm along the approach from the grasp centre.
BOX = ObjectParams(mass=0.5, inertia='box', size=(0.06, 0.05, 0.12), com_offset=(0.03, 0.0, 0.04))
# A bottle, radius 30 mm and 200 mm long along the approach axis, gripped 60 mm from its CoM along it.
BOTTLE = ObjectParams(mass=1.0, inertia='cylinder', radius=0.03, length=0.2, axis='x', com_offset=(-0.06, 0.0, 0.0))


def held(obj, force, patch='fixed'):
    """Params holding obj at a constant grip force [N]: a rigid pad of PAD_RADIUS, or the thesis's power law."""
    friction = replace(THESIS.friction, mu=MU, patch=patch, pad_radius=PAD_RADIUS if patch == 'fixed' else 0.0)
    gripper = replace(THESIS.gripper, grip_force=GripForceParams(source='constant', force=force))
    return replace(THESIS, object=obj, gripper=gripper, friction=friction)


def kappa(k):
    """m_n,max / (mu a N) by quadrature of the pressure p(r) ~ (1 - (r/a)^k)^(1/k) over the unit disc (3.19, 3.20)."""
    pressure = lambda r: (1.0 - r**k) ** (1.0 / k)                          # noqa: E731
    load = quad(lambda r: pressure(r) * 2.0 * math.pi * r, 0.0, 1.0)[0]
    moment = quad(lambda r: pressure(r) * r * 2.0 * math.pi * r, 0.0, 1.0)[0]
    return moment / load


def level(params, seconds):
    """The cell holding params' object on the level gripper for seconds; (cell, run, grasp frame)."""
    pose = palm_poses(np.append(LEVEL, 0.05)[None], params)[0]
    cell = Cell(params, SETTINGS, pose, 0.05)
    run = simulate(cell, np.repeat(pose[None], int(round(seconds / SETTINGS.timestep)) + 1, axis=0))
    return cell, run, pose


def lever(obj, pose):
    """Horizontal lever [m] of the weight about the closing axis: the CoM offset across both it and gravity."""
    closing, down = pose[:3, 1], np.array([0.0, 0.0, -1.0])
    return abs((pose[:3, :3] @ np.array(obj.com_offset)) @ np.cross(closing, down))


def torsion_load_force(obj, a=PAD_RADIUS, k=4.0):
    """The grip force [N] at which Q_i of (3.22) reaches 1 on the level gripper, by hand:

    per pad f_t = m g / 2 and m_n = m g d / 2, so Q_i = ((m g / 2) / (mu N))^2 + ((m g d / 2) / (kappa mu a N))^2.
    """
    pose = palm_poses(np.append(LEVEL, 0.05)[None], held(obj, 1.0))[0]
    weight = obj.mass * G
    return math.hypot(0.5 * weight / MU, 0.5 * weight * lever(obj, pose) / (kappa(k) * MU * a))


def test_the_off_centre_box_loads_each_pad_with_half_the_weight_and_half_its_moment():
    force = 1.25 * torsion_load_force(BOX)          # Q_i = 0.64
    cell, run, pose = level(held(BOX, force), 1.0)
    closing = pose[:3, 1]
    assert abs(closing[2]) < 1e-12                  # the closing axis is horizontal
    d = lever(BOX, pose)
    assert d == pytest.approx(0.04)                 # the approach axis is horizontal: the 40 mm along it is the lever
    wrench = cell.contact_wrenches()
    # Static equilibrium of each pad along its slide: the contact's normal force is the actuator's. The solver
    # converges to about 1e-9 of the force; 1e-6 leaves room for the no-slip pass.
    np.testing.assert_allclose(wrench[:, 0], force, rtol=1e-6)
    np.testing.assert_allclose(wrench[:, 1], 0.5 * BOX.mass * G, rtol=1e-4)
    # The weight's moment about the closing axis is the two torsions' sum. Its split is statically
    # indeterminate (two torques about one axis); the model's QP takes half each, MuJoCo's no-slip pass
    # (Gauss-Seidel over the contacts in turn) leaves a few per cent more on one pad.
    assert wrench[:, 2].sum() == pytest.approx(BOX.mass * G * d, rel=1e-4)
    np.testing.assert_allclose(wrench[:, 2], 0.5 * BOX.mass * G * d, rtol=0.05)
    assert not run.sliding.any() and run.first_slide is None
    assert run.slip_distance.max() < 1e-6 and run.rotation.max() < 1e-4
    # The pads' torsional coefficient is the pad model's: kappa_4 mu a with a the fixed pad radius.
    np.testing.assert_allclose(cell.model.pair_friction[:, 2], kappa(4.0) * MU * PAD_RADIUS, rtol=1e-9)


@pytest.mark.parametrize('force, width', [(40.0, 0.05), (60.0, 0.03)])
def test_a_constant_grip_presses_with_the_command_whatever_the_width(force, width):
    obj = replace(BOX, size=(0.06, width, 0.12))
    assert force > torsion_load_force(obj)           # held: nothing turns the box while the pads settle
    cell, run, _ = level(held(obj, force), 1.0)
    np.testing.assert_allclose(cell.contact_wrenches()[:, 0], force, rtol=1e-6)
    # The pads' faces give cell.pad_compliance per newton each: the gap sits just inside the width.
    assert run.pad_gap[-1] == pytest.approx(width - 2.0 * SETTINGS.pad_compliance * force, abs=1e-6)
    assert cell.gap == run.pad_gap[-1]


def test_a_grip_too_weak_for_the_torsion_lets_the_box_turn():
    force = 0.8 * torsion_load_force(BOX)           # Q_i = 1.56, most of it torsion
    assert 0.5 * BOX.mass * G / (MU * force) < 0.3  # translation alone would hold (Q_i < 0.1)
    cell, run, pose = level(held(BOX, force), 0.5)
    assert run.first_slide is not None and run.first_slide < 0.05
    assert run.rotation[-1] > math.radians(5.0)
    # It turns about the closing axis, swinging its CoM down.
    turn = cell.palm_pose()[:3, :3].T @ cell.data.xmat[cell._object].reshape(3, 3)
    axis = np.array([turn[2, 1] - turn[1, 2], turn[0, 2] - turn[2, 0], turn[1, 0] - turn[0, 1]])
    assert abs(axis[1]) > 0.99 * np.linalg.norm(axis)


def test_the_bottle_at_the_commanded_force_with_the_power_law_patch():
    """The power-law patch at the commanded force, the bottle's inertia and CoM where the parameters put them."""
    force = 60.0
    cell, run, pose = level(held(BOTTLE, force, patch='power_law'), 0.3)
    c, gamma = THESIS.friction.contact_radius_c, THESIS.friction.contact_radius_gamma
    np.testing.assert_allclose(cell.model.pair_friction[:, 2], kappa(4.0) * MU * c * force**gamma, rtol=1e-9)
    body = cell.model.body('object')
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, body.iquat)
    rotation = rotation.reshape(3, 3)
    tensor = rotation @ np.diag(body.inertia) @ rotation.T
    # Solid cylinder along x: m r^2 / 2 about its axis, m (3 r^2 + L^2) / 12 across.
    across = BOTTLE.mass * (3 * 0.03**2 + 0.2**2) / 12.0
    np.testing.assert_allclose(tensor, np.diag([0.5 * BOTTLE.mass * 0.03**2, across, across]), atol=1e-12)
    np.testing.assert_allclose(body.ipos, BOTTLE.com_offset, atol=1e-12)
    # Upright (its axis, grasp x, points up on the level gripper), gripped above its CoM: it hangs straight,
    # half its weight on each pad and no torsion.
    assert pose[2, 0] == pytest.approx(1.0) and lever(BOTTLE, pose) < 1e-12
    wrench = cell.contact_wrenches()
    np.testing.assert_allclose(wrench[:, 1], 0.5 * BOTTLE.mass * G, rtol=1e-4)
    assert wrench[:, 2].max() < 1e-9
    assert run.first_slide is None


FRANKA_BOX = Path(__file__).resolve().parents[1] / 'config' / 'franka_hand_box.yaml'


def test_the_shake_moves_the_grasp_frame_along_a_horizontal_sine_and_holds_its_orientation():
    params = load_params(FRANKA_BOX)
    robot = robot_model(params.robot, params.gripper)
    home = home_joints(FRANKA_BOX, robot.n_joints - 1)
    shake = Shake(frequency=2.0, amplitude=0.03, gap=0.049, ramp=0.5, hold=0.5, rest=0.2)
    t, q = grasp_shake(params, home, shake, 0.01)
    # The contacts by pinocchio's frame placements (not the compiled chain the IK iterates on).
    c1, c2 = robot.frame_poses(q, 'contact_1'), robot.frame_poses(q, 'contact_2')
    centre = 0.5 * (c1[:, :3, 3] + c2[:, :3, 3])
    s = np.clip(t - 0.2, 0.0, 1.5)
    ramp = lambda x: np.clip(x, 0, 1) ** 3 * (10 - 15 * np.clip(x, 0, 1) + 6 * np.clip(x, 0, 1) ** 2)  # noqa: E731
    expected = 0.03 * ramp(s / 0.5) * ramp((1.5 - s) / 0.5) * np.sin(2 * np.pi * 2.0 * s)
    moved = centre - centre[0]
    closing = -c1[0, :3, 0]
    across = np.cross(closing, [0.0, 0.0, 1.0])
    across /= np.linalg.norm(across)
    np.testing.assert_allclose(moved @ across, expected, atol=1e-9)
    np.testing.assert_allclose(moved - np.outer(moved @ across, across), 0.0, atol=1e-9)
    np.testing.assert_allclose(c1[:, :3, :3], np.repeat(c1[:1, :3, :3], len(t), axis=0), atol=1e-9)


def test_the_force_mode_controller_holds_the_box_that_the_open_loop_drops():
    """The Franka preset's box at its 40 N, shaken across the closing axis at 2.5 Hz, 16 mm (3.95 m/s^2 peaks)."""
    params, settings = load_params(FRANKA_BOX), CellSettings.for_file(FRANKA_BOX)
    home = home_joints(FRANKA_BOX, robot_model(params.robot, params.gripper).n_joints - 1)
    shake = Shake(frequency=2.5, amplitude=0.016, gap=params.object.width_m, ramp=0.8, hold=1.5, rest=0.2)
    _, q = grasp_shake(params, home, shake, settings.timestep)
    poses = palm_poses(q, params)
    # By hand: the 30 mm across (horizontal, the hand pointing down) and the 40 mm along the approach take
    # m (g 0.03 + a 0.04) about the closing axis, 0.5 (0.294 + 0.158) = 0.226 N m at the peaks; the pads hold
    # 2 kappa_4 mu a N = 2 0.635 0.5 0.008 40 = 0.203 N m: open loop, the box turns.
    open_loop = simulate(Cell(params, settings, poses[0], q[0, -1]), poses)
    assert open_loop.first_slide is not None and open_loop.rotation.max() > math.radians(2.0)
    monitor = node_defaults('monitor')
    run, commands = closed_loop(params, settings, GripSettings.defaults(), q, 0.004, monitor['advice_target'],
                                monitor['advice_period'])
    assert run.first_slide is None and run.rotation.max() < 1e-4 and run.slip_distance.max() < 1e-6
    # The controller raised the force above what the peaks need (0.226 N m over 2 kappa mu a: 44.5 N), to about
    # what the monitor's target asks there (Q_i <= 0.5: 62.9 N, + 1 N margin), within the hand's 70 N. The hold
    # (1.5 s) outlasts hold_time (1 s): the advice at each peak renews the need.
    assert 44.5 < commands[:, 1].max() <= params.gripper.grip_force.max_force
    np.testing.assert_allclose(run.grip_force[-1], commands[-1, 1])
