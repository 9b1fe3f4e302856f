"""Planned trajectories as files: a JointTrajectory in YAML, or a CSV joint log; free of ROS.

The YAML layout is what ``ros2 topic echo --once /joint_trajectory`` prints
(and ``ros2 topic pub`` takes), optionally ending with its ``---``::

    header:
      stamp: {sec: 0, nanosec: 0}
      frame_id: ''
    joint_names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]
    points:
    - positions: [0.0, 0.0, 0.0, 0.0, 0.0, -0.4538]
      velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      accelerations: []
      effort: []
      time_from_start: {sec: 0, nanosec: 0}

A CSV joint log (data/README.md) is read as a positions-only plan of the
thesis's joints, times from its first sample, smoothed as ``slip-monitor
analyze`` smooths it (the tolerance for its ``motion`` kind, 3.8.1). Every fault is a one-line
PlanError naming the file, the point and the field.
"""

from pathlib import Path

import yaml

from slip_monitor.logs.motion_log import BAG_GRIPPER_JOINT, BAG_JOINT_NAMES, read_motion_log, THESIS_TOLERANCE_PCT
from slip_monitor.model.params import EstimationParams
from slip_monitor.planning.plan import make_plan, PlanError
from slip_monitor.units import NS_PER_S

POINT_FIELDS = ('positions', 'velocities', 'accelerations')


def _time(value, where):
    if not isinstance(value, dict) or set(value) - {'sec', 'nanosec'}:
        raise PlanError(f'{where}={value!r}; expected {{sec: S, nanosec: NS}}')
    sec, nanosec = value.get('sec', 0), value.get('nanosec', 0)
    for key, number in (('sec', sec), ('nanosec', nanosec)):
        if isinstance(number, bool) or not isinstance(number, int):
            raise PlanError(f'{where}.{key}={number!r}; expected an integer')
    if not 0 <= nanosec < NS_PER_S:
        raise PlanError(f'{where}.nanosec={nanosec!r}; expected 0 <= nanosec < {NS_PER_S}')
    return sec * NS_PER_S + nanosec


def _values(point, key, k):
    values = point.get(key) or []
    if not isinstance(values, list):
        raise PlanError(f'point {k}: {key}={values!r}; expected a list of numbers')
    for j, v in enumerate(values):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise PlanError(f'point {k}: {key}[{j}]={v!r}; expected a number')
    return [float(v) for v in values]


def plan_from_message(document):
    """JointPlan from a JointTrajectory as nested dicts (the YAML layout above)."""
    if not isinstance(document, dict):
        raise PlanError(f'expected a JointTrajectory mapping (header, joint_names, points), got {document!r:.60}')
    unknown = sorted(set(document) - {'header', 'joint_names', 'points'})
    if unknown:
        raise PlanError(f'{unknown[0]} is not a JointTrajectory field; expected header, joint_names, points')
    header = document.get('header') or {}
    stamp_ns = _time(header.get('stamp', {}), 'header.stamp')
    names = document.get('joint_names')
    if not isinstance(names, list):
        raise PlanError(f'joint_names={names!r}; expected a list of names')
    points = document.get('points')
    if not isinstance(points, list) or not points:
        raise PlanError(f'points={points!r}; expected a list of at least one point')
    rows = {key: [] for key in POINT_FIELDS}
    times = []
    for k, point in enumerate(points):
        if not isinstance(point, dict):
            raise PlanError(f'point {k}: {point!r:.60}; expected a mapping')
        if 'time_from_start' not in point:
            raise PlanError(f'point {k}: time_from_start is missing')
        for key in POINT_FIELDS:
            rows[key].append(_values(point, key, k))
        times.append(_time(point['time_from_start'], f'point {k}: time_from_start') / NS_PER_S)
    return make_plan(names, times, rows['positions'], rows['velocities'], rows['accelerations'], stamp_ns=stamp_ns,
                     frame_id=str(header.get('frame_id', '')))


def plan_to_message(plan):
    """The plan as nested dicts in the JointTrajectory layout (absent velocities/accelerations as [])."""
    points = []
    for k in range(plan.n_points):
        ns = int(round(plan.time_from_start[k] * NS_PER_S))
        points.append({
            'positions': [float(v) for v in plan.positions[k]],
            'velocities': [float(v) for v in plan.velocities[k]] if plan.has_velocities[k] else [],
            'accelerations': [float(v) for v in plan.accelerations[k]] if plan.has_accelerations[k] else [],
            'effort': [],
            'time_from_start': {'sec': ns // NS_PER_S, 'nanosec': ns % NS_PER_S},
        })
    sec, nanosec = divmod(int(plan.stamp_ns), NS_PER_S)
    return {'header': {'stamp': {'sec': sec, 'nanosec': nanosec}, 'frame_id': plan.frame_id},
            'joint_names': list(plan.joint_names), 'points': points}


def read_plan(path, joint_names=BAG_JOINT_NAMES, gripper_joint=BAG_GRIPPER_JOINT):
    """A plan file as a JointPlan: YAML JointTrajectory, or a CSV joint log (.csv, positions only).

    joint_names, gripper_joint: the names a CSV log's q1..q6 and q7 get.
    Raises PlanError (or the log reader's LogFormatError), one line starting with the path.
    """
    path = Path(path)
    if path.suffix.lower() == '.csv':
        log = read_motion_log(path)
        tolerance = THESIS_TOLERANCE_PCT.get(log.meta.get('motion'), EstimationParams().tolerance_pct)
        try:
            return make_plan((*joint_names, gripper_joint), log.t - log.t[0], log.q, smoothing_pct=tolerance)
        except PlanError as err:
            raise PlanError(f'{path}: {err}') from None
    try:
        text = path.read_text()
    except OSError as err:
        raise PlanError(f'{path}: cannot read ({err.strerror})') from None
    try:
        documents = [d for d in yaml.safe_load_all(text) if d is not None]
    except yaml.YAMLError as err:
        raise PlanError(f'{path}: not valid YAML ({" ".join(str(err).split())})') from None
    if len(documents) != 1:
        raise PlanError(f'{path}: {len(documents)} YAML documents; expected one JointTrajectory')
    try:
        return plan_from_message(documents[0])
    except PlanError as err:
        raise PlanError(f'{path}: {err}') from None


def write_plan(path, plan):
    """Write the plan in the layout :func:`read_plan` reads (and ``ros2 topic pub`` takes)."""
    Path(path).write_text(yaml.safe_dump(plan_to_message(plan), sort_keys=False, default_flow_style=None))

