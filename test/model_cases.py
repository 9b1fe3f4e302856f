"""Shared test fixtures for the model: the thesis parameters and test robots."""

import dataclasses
from pathlib import Path

import numpy as np

from slip_monitor.model import load_params
from slip_monitor.model.params import GripperParams, RobotParams, default_params_path

THESIS = load_params(default_params_path())
LEVEL_Q6 = np.deg2rad(-26.0)  # the IRC5 reads -26 deg on joint 6 at the gripper's true zero
GAP = 45.70e-3                # q7 of UD-2..5 (Table 5.1) [m]


def with_robot(params, **robot):
    """Params with the robot replaced by RobotParams(**robot)."""
    return dataclasses.replace(params, robot=RobotParams(**robot))


def with_section(params, section, **changes):
    """Params with some fields of one section changed."""
    return dataclasses.replace(params, **{section: dataclasses.replace(getattr(params, section), **changes)})


# A lift that moves the gripper straight up (joint 1, prismatic along world z)
# and turns it about its closing axis (joint 2, revolute), with a finger gap
# joint: every motion of the object is then known in closed form.
LIFT = with_robot(
    THESIS,
    joint_type=('prismatic', 'revolute', 'prismatic'),
    a=(0.0, 0.0, 0.0), alpha=(np.pi / 2, 0.0, 0.0), d=(0.5, 0.0, 0.0),
    theta_offset=(0.0, 0.0, 0.0), joint_scale=(1.0, 1.0, 0.5))


def smooth_motion(duration=10.0, rate=1000.0, amplitudes=(0.3, 0.25, -0.3, 0.4, 0.35, 0.5), gap=GAP):
    """A multi-joint motion that starts and ends at rest: q = q0 + A (1 - cos(2 pi f t)) / 2.

    Returns t (T,), q, qd, qdd (T, 7); the finger gap is constant.
    """
    t = np.arange(0.0, duration + 0.5 / rate, 1.0 / rate)
    frequencies = np.array([0.2, 0.3, 0.25, 0.35, 0.4, 0.3])
    omega = 2 * np.pi * frequencies
    A = np.asarray(amplitudes)
    q = np.zeros((t.size, 7))
    qd, qdd = np.zeros_like(q), np.zeros_like(q)
    q[:, :6] = 0.5 * A * (1 - np.cos(omega * t[:, None]))
    qd[:, :6] = 0.5 * A * omega * np.sin(omega * t[:, None])
    qdd[:, :6] = 0.5 * A * omega**2 * np.cos(omega * t[:, None])
    q[:, 5] += LEVEL_Q6
    q[:, 6] = gap
    return t, q, qd, qdd


FRANKA_URDF = Path(__file__).resolve().parents[1] / 'urdf' / 'franka_like.urdf'
# The Franka-like arm's fingers: each contact sits on its finger's origin
# plane, d_c = 45 mm out along the approach axis (the hand's z), and its
# normal points back towards the other finger.
FRANKA_GRIPPER = GripperParams(finger_links=('panda_leftfinger', 'panda_rightfinger'),
                               finger_joints=('panda_finger_joint1', 'panda_finger_joint2'),
                               squeeze_axis_1=(0.0, -1.0, 0.0), squeeze_axis_2=(0.0, 1.0, 0.0),
                               approach_axis=(0.0, 0.0, 1.0), contact_offset=0.045)
FRANKA = dataclasses.replace(THESIS, robot=RobotParams(source='urdf_file', urdf_file=str(FRANKA_URDF)),
                             gripper=FRANKA_GRIPPER)
# Hand pointing straight down, fingers closing along a horizontal axis.
FRANKA_READY = np.array([0.0, 0.0, 0.0, -np.pi / 2, 0.0, np.pi / 2, np.pi / 4])
IRB140_URDF = Path(__file__).resolve().parents[1] / 'urdf' / 'irb140_pg70.urdf'


def rotation_log(R):
    """Rotation vector of small rotations R (..., 3, 3), to first order: enough for finite differences."""
    return 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]],
                          axis=-1)
