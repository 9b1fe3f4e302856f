"""A horizontal shake of the grasp frame for any arm the model takes, by inverse kinematics; free of ROS.

The motions of slip_monitor.sim.score and slip-monitor closed-loop were
written for the IRB 140's DH table. A preset's arm (a URDF) gets this one:
from a home pose, the grasp frame (the contacts' midpoint, y the closing
axis) moves back and forth along the horizontal across the closing axis,
its orientation held, with a sine whose amplitude ramps in, holds and
ramps out. Across the closing axis and horizontal is where an acceleration
a of an object hanging d below the grasp centre loads the pads in torsion,
m a d in all, and nothing else of the motion does. The joints come from
damped Newton steps on the grasp frame's pose (the contact frames'
Jacobians), all samples at once, each from the home pose.
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from slip_monitor.model.robot import robot_model
from slip_monitor.sim.motion import palm_poses

# Newton on the grasp frame's pose: stop when every sample is within these [m], [rad], or after MAX_STEPS.
POSITION_TOLERANCE = 1e-10
ANGLE_TOLERANCE = 1e-10
MAX_STEPS = 20
# Damping of the least-squares step [m^2]: well below the squared Jacobian entries of a 0.5 m reach.
DAMPING = 1e-10
UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Shake:
    """The shake: frequency [Hz], amplitude [m] (half the stroke) at full strength, its parts [s].

    ramp: the amplitude's smooth rise and fall; hold: at full amplitude;
    rest: still before and after; gap: the finger gap q7 [m] in the joint vector.
    """

    frequency: float
    amplitude: float
    gap: float
    ramp: float = 1.5
    hold: float = 2.0
    rest: float = 0.5


def _smoothstep(s):
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def shake_direction(pose):
    """Unit horizontal direction across the closing axis (the grasp frame's y) of pose (4, 4); world frame."""
    across = np.cross(pose[:3, 1], UP)
    norm = np.linalg.norm(across)
    if norm < 1e-6:
        raise ValueError('the closing axis is vertical at the home pose: no horizontal direction loads torsion')
    return across / norm


def grasp_frame_ik(params, q_home, targets):
    """Arm joints (T, n) [rad] putting the grasp frame on target poses (T, 4, 4), each from q_home (n,).

    n: the arm's joints (the model's joint vector less the gap, which
    stays q_home's last entry given as targets' gap). Raises ValueError
    when Newton has not converged within MAX_STEPS (a target out of reach).
    """
    robot = robot_model(params.robot, params.gripper)
    q = np.repeat(np.asarray(q_home, dtype=float)[None], len(targets), axis=0)
    for _ in range(MAX_STEPS):
        poses = palm_poses(q, params)
        dp = targets[:, :3, 3] - poses[:, :3, 3]
        dr = Rotation.from_matrix(targets[:, :3, :3] @ np.swapaxes(poses[:, :3, :3], 1, 2)).as_rotvec()
        if np.abs(dp).max() < POSITION_TOLERANCE and np.abs(dr).max() < ANGLE_TOLERANCE:
            return q
        J1, J2 = robot.frame_jacobian(q, 'contact_1'), robot.frame_jacobian(q, 'contact_2')
        # The grasp frame's origin is the contacts' midpoint; its axes turn with contact 1's.
        J = np.concatenate([0.5 * (J1[:, :3] + J2[:, :3]), J1[:, 3:]], axis=1)[:, :, :-1]
        error = np.concatenate([dp, dr], axis=1)
        JJt = J @ np.swapaxes(J, 1, 2) + DAMPING * np.eye(6)
        q[:, :-1] += np.einsum('tji,tj->ti', J, np.linalg.solve(JJt, error[:, :, None])[:, :, 0])
    raise ValueError(f'the grasp frame did not reach its targets within {MAX_STEPS} Newton steps (out of reach?)')


def grasp_shake(params, q_home, shake, h):
    """(t (T,), q (T, n)) of the shake on a grid of step h [s]; q_home (n - 1,) arm joints [rad], then the gap."""
    duration = shake.ramp + shake.hold + shake.ramp
    t = np.arange(0.0, 2.0 * shake.rest + duration + 0.5 * h, h)
    s = np.clip(t - shake.rest, 0.0, duration)
    envelope = _smoothstep(s / shake.ramp) * _smoothstep((duration - s) / shake.ramp)
    offset = shake.amplitude * envelope * np.sin(2.0 * np.pi * shake.frequency * s)
    home = np.append(np.asarray(q_home, dtype=float), shake.gap)
    pose = palm_poses(home[None], params)[0]
    targets = np.repeat(pose[None], len(t), axis=0)
    targets[:, :3, 3] += offset[:, None] * shake_direction(pose)[None]
    return t, grasp_frame_ik(params, home, targets)
