"""A motion log as the model needs it: read (CSV or bag, in SI), fitted with the offline splines (3.8.1), gridded."""

import math
from pathlib import Path

import numpy as np

from slip_monitor.logs.joint_log import LENGTH_UNITS, JointLog, read_joint_log
from slip_monitor.model.smoothing import fit_joint_splines

# Spline tolerance in % of each joint's range, by the log's ``motion``
# metadata: 0.002 for the linear motions (6.1), 5e-4 for the throws (6.2).
# Other logs get the parameter file's estimation.tolerance_pct.
THESIS_TOLERANCE_PCT = {'linear': 0.002, 'throw': 5e-4}
# ROS names of the thesis's joints in a bag, as the nodes' defaults (config/nodes.yaml).
BAG_JOINT_NAMES = tuple(f'joint_{i}' for i in range(1, 7))
BAG_GRIPPER_JOINT = 'gripper_finger_gap'
BAG_TOPIC = '/joint_states'
# Float rounding of (t_end - t_start) / step [steps]: a grid point this close to t_end is kept.
GRID_SLACK = 1e-9


def read_motion_log(path, angle_unit=None, length_unit=None, topic=BAG_TOPIC, joint_names=BAG_JOINT_NAMES,
                    gripper_joint=BAG_GRIPPER_JOINT, finger_gap_mm=None, max_samples=None, custom_data=None):
    """A CSV joint log or a rosbag2 bag as a JointLog in SI.

    max_samples: a bag with more messages on the topic, or a CSV file of
    more lines, is refused (ValueError) before its samples are held in
    memory; None reads any.

    CSV: units from the column suffixes, else angle_unit / length_unit.
    Bag (a folder with metadata.yaml, or a .mcap / .db3 file): JointState on
    ``topic``, arm joints by name, the gap from ``gripper_joint`` [m] when the
    messages carry it, else ``finger_gap_mm``; times from the header stamps,
    relative to the first; metadata from the bag's rosbag2 ``custom_data``
    (custom_data: that, when the caller has read it already).
    """
    path = Path(path)
    if path.is_dir() or path.suffix in ('.mcap', '.db3'):
        return _read_bag_log(path, topic, joint_names, gripper_joint, finger_gap_mm, max_samples, custom_data)
    if max_samples is not None:
        _check_line_count(path, max_samples)
    log = read_joint_log(path, angle_unit=angle_unit, length_unit=length_unit)
    if finger_gap_mm is not None:
        q = log.q.copy()
        q[:, -1] = finger_gap_mm * LENGTH_UNITS['mm']
        log = JointLog(t=log.t, q=q, meta=log.meta, path=log.path)
    return log


def parse_joint_names(text, key):
    """The comma-separated arm joint names in text, distinct: (n,) str; ValueError naming key otherwise.

    Their count is the robot model's to check (Robot.arm_joint_names).
    """
    names = tuple(n.strip() for n in text.split(','))
    if not all(names) or len(set(names)) != len(names):
        raise ValueError(f'{key}={text!r}; expected distinct comma-separated names, one per arm joint')
    return names


def _check_line_count(path, max_lines):
    """ValueError when the file at path has more than max_lines lines; read a block at a time."""
    lines = 0
    with open(path, 'rb') as file:
        for block in iter(lambda: file.read(1 << 20), b''):
            lines += block.count(b'\n')
            if lines > max_lines:
                raise ValueError(f'{path}: more than {max_lines} lines; more samples than the limit of {max_lines}')


def _read_bag_log(path, topic, joint_names, gripper_joint, finger_gap_mm, max_samples=None, custom_data=None):
    # rosbags is only needed for bags.
    from slip_monitor.logs.bag import read_joint_bag
    bag = read_joint_bag(path, joint_names, topic=topic, optional=(gripper_joint,), max_messages=max_samples,
                         custom_data=custom_data)
    q = np.empty((bag.positions.shape[0], len(joint_names) + 1))
    q[:, :len(joint_names)] = bag.positions[:, :len(joint_names)]
    if gripper_joint in bag.names and finger_gap_mm is None:
        q[:, -1] = bag.positions[:, bag.names.index(gripper_joint)]
    elif finger_gap_mm is not None:
        q[:, -1] = finger_gap_mm * LENGTH_UNITS['mm']
    else:
        raise ValueError(f'{path}: record 1 on {topic}: no joint {gripper_joint!r} and no --finger-gap-mm')
    steps = np.diff(bag.stamps_ns)
    if np.any(steps < 0):
        record = int(np.flatnonzero(steps < 0)[0]) + 2
        raise ValueError(f'{path}: record {record} on {topic}: time goes backwards')
    t = (bag.stamps_ns - bag.stamps_ns[0]) / 1e9
    # The bag's custom_data (log-to-bag stores the CSV's metadata there) names the experiment, motion and start.
    meta = {'source': f'rosbag2 bag, topic {topic}', **bag.meta, 't0_ns': str(int(bag.stamps_ns[0]))}
    return JointLog(t=t, q=q, meta=meta, path=str(path))


def tolerance_for(motion, params, override=None):
    """Spline tolerance [% of joint range]: override, else by the motion kind, else the parameter file's."""
    if override is not None:
        if not (math.isfinite(override) and override >= 0):
            raise ValueError(f'--tolerance-pct={override!r}; expected a finite value >= 0')
        return float(override)
    return THESIS_TOLERANCE_PCT.get(motion, params.estimation.tolerance_pct)


def fit_motion_log(t, q, motion, params, tolerance_pct=None, path=''):
    """The offline splines (3.8.1) of a log at the tolerance for its motion kind: (JointSplines, tolerance_pct).

    t (T,) [s], q (T, J); motion, tolerance_pct: as :func:`tolerance_for`.
    Raises ValueError naming ``path`` when the samples cannot be fitted.
    """
    tolerance = tolerance_for(motion, params, tolerance_pct)
    try:
        return fit_joint_splines(t, q, tolerance), tolerance
    except ValueError as err:
        raise ValueError(f'{path}: {err}') from None


def uniform_grid_size(t_start, t_end, step):
    """Number N of the times t_start + k step [s] up to t_end (inclusive, to rounding)."""
    return int(math.floor((t_end - t_start) / step + GRID_SLACK)) + 1


def uniform_grid(t_start, t_end, step):
    """Times t_start + k step [s] up to t_end (inclusive, to rounding): (N,)."""
    return t_start + step * np.arange(uniform_grid_size(t_start, t_end, step))
