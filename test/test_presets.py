"""The preset parameter files: they load, and the Franka box's still hold matches the hand-worked statics."""

import numpy as np
import pytest
from model_cases import FRANKA_READY

from slip_monitor.model import analyze, load_params, robot_model
from slip_monitor.share import share_path

G = 9.81


def still(q, samples=3):
    q = np.tile(np.asarray(q, dtype=float), (samples, 1))
    return np.linspace(0.0, 0.02, samples), q, np.zeros_like(q), np.zeros_like(q)


def world_forces(result):
    """Contact forces of lambda plus the grip along each normal, in the world frame: (T, 2, 3)."""
    local = result.lam[:, :, :3].copy()
    local[:, :, 0] = result.normal_force
    return np.einsum('tcij,tcj->tci', result.T_wc[:, :, :3, :3], local)


def test_franka_box_held_still_by_hand():
    params = load_params(share_path('config', 'franka_hand_box.yaml'))
    box = params.object
    assert robot_model(params.robot, params.gripper).n_joints == 8
    result = analyze(*still([*FRANKA_READY, 0.045]), params)
    # The hand points down: the 40 mm along the approach is vertical and twists nothing; the 30 mm
    # across (grasp x, level) is the lever, m_n = m g d / 2 per contact, and f_t = m g / 2.
    np.testing.assert_allclose(result.tangential_force, box.mass * G / 2, rtol=1e-9)
    np.testing.assert_allclose(np.abs(result.torsion), box.mass * G * box.com_offset[0] / 2, rtol=1e-9)
    np.testing.assert_allclose(result.grip_force, params.gripper.grip_force.force)
    assert not result.slip.any()
    # Open to the box's 50 mm width: nothing squeezed.
    assert analyze(*still([*FRANKA_READY, 0.05]), params).grasp_lost.all()


@pytest.mark.parametrize('mode', ['direct', 'reference'])
def test_ur_bottle_with_a_measured_grip(mode):
    params = load_params(share_path('config', 'ur_bottle.yaml'))
    assert robot_model(params.robot, params.gripper).n_joints == 7
    pose = [0.3, -1.2, 1.4, -1.8, -1.57, 0.2, 0.068]
    t, q, qd, qdd = still(pose)
    result = analyze(t, q, qd, qdd, params, mode=mode, measured_grip=np.array([80.0, np.nan, 90.0]))
    np.testing.assert_array_equal(result.grip_force, [80.0, params.gripper.grip_force.force, 90.0])
    # Held still, the contacts carry the weight and nothing else, whatever the pose.
    np.testing.assert_allclose(world_forces(result).sum(axis=1), np.broadcast_to([0, 0, G * 1.0], (3, 3)),
                               atol=1e-9)
