"""Running a commanded joint motion through the cell, and what it records."""

from dataclasses import dataclass

import numpy as np

from slip_monitor.model.motion import arm_motion, grasp_poses, NO_OFFSET


def palm_poses(q, params):
    """Grasp frames T_w,grasp (T, 4, 4) for joints q (T, n): the palm's commanded poses.

    The model's grasp pose (slip_monitor.model.motion.grasp_pose): origin at
    the midpoint of the contacts, y the closing axis, z the approach; params:
    the model's Params (robot and gripper), any arm the model takes.
    """
    q = np.asarray(q, dtype=float)
    still = np.zeros_like(q)
    # The grasp centre, not the CoM: the palm carries the pads, and the object's CoM sits off it.
    p_wo, R_wo = grasp_poses(arm_motion(q, still, still, params.robot, params.gripper).rows, NO_OFFSET)
    poses = np.zeros((len(q), 4, 4))
    poses[:, :3, :3], poses[:, :3, 3], poses[:, 3, 3] = R_wo, p_wo, 1.0
    return poses


@dataclass(frozen=True)
class CellRun:
    """What the cell did, one row per physics step after settling (t (T,) [s] from the motion's start).

    slip_distance (T,) [m], rotation (T,) [rad], slip_speed (T, 2) [m/s],
    sliding (T,) bool: the object against the fingers (cell.Truth);
    tracking_error (T,): distance between the palm and its commanded
    position [m]; gap (T,): the gripper's finger gap q7 [m], pad_gap (T,):
    the pad faces' distance [m]; grip_force (T,): the force each pad pushes
    with [N]; first_slide: first t sliding, or None.
    """

    t: np.ndarray
    slip_distance: np.ndarray
    rotation: np.ndarray
    slip_speed: np.ndarray
    sliding: np.ndarray
    tracking_error: np.ndarray
    gap: np.ndarray
    pad_gap: np.ndarray
    grip_force: np.ndarray
    first_slide: object


def simulate(cell, poses, gap_command=None, until=None, before_step=None):
    """Step the cell along commanded palm poses (T, 4, 4), one per physics step from the current one.

    poses[0] is the pose now; each step k drives towards poses[k].
    gap_command: optional (T,) finger gap commands [m]; until: stop after
    this time [s] of the motion; before_step: optional callable(cell, k)
    run before step k (a controller). Returns CellRun.
    """
    rows = []
    for k in range(1, len(poses)):
        if gap_command is not None:
            cell.command_gap(gap_command[k])
        if before_step is not None:
            before_step(cell, k)
        cell.step(poses[k])
        truth = cell.truth()
        rows.append((truth.t, truth.slip_distance, truth.rotation, *truth.slip_speed, truth.sliding,
                     cell.tracking_error(),
                     cell.gap, cell.pad_gap(), cell.pad_force()))
        if until is not None and truth.t >= until:
            break
    table = np.array(rows, dtype=float).reshape(-1, 10)
    return CellRun(t=table[:, 0], slip_distance=table[:, 1], rotation=table[:, 2], slip_speed=table[:, 3:5],
                   sliding=table[:, 5] > 0.5, tracking_error=table[:, 6], gap=table[:, 7], pad_gap=table[:, 8],
                   grip_force=table[:, 9], first_slide=cell.first_slide)
