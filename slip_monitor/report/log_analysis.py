"""One joint log through the model (thesis Ch. 6): its offline splines, the grasp model on a grid, its slip.

A log (CSV, or a rosbag2 bag of ``sensor_msgs/JointState``) gives joint
positions only. Each joint is fitted with the offline smoothing spline
(3.8.1) at the thesis's tolerance for the log's kind of motion, evaluated on
a uniform grid of the simulation step, and the model runs over that grid.
"""

import math
from dataclasses import dataclass

import numpy as np

from slip_monitor.experiments.observations import compare
from slip_monitor.logs.joint_log import JointLog
from slip_monitor.logs.motion_log import (
    BAG_GRIPPER_JOINT,
    BAG_JOINT_NAMES,
    BAG_TOPIC,
    fit_motion_log,
    read_motion_log,
    uniform_grid,
    uniform_grid_size,
)
from slip_monitor.model import analyze
from slip_monitor.model.probability import slip_probability
from slip_monitor.model.robot import robot_model


@dataclass(frozen=True)
class LogOptions:
    """How one log is read and analysed: ``slip-monitor analyze``'s options (None: the log's or the parameters').

    angle_unit, length_unit: units of CSV columns without a suffix; topic,
    joint_names (one per arm joint; the default, on a URDF arm whose joints
    are named otherwise, its own), gripper_joint: where a bag's JointState
    samples are; finger_gap_mm: a constant gap replacing the log's; tolerance_pct, step
    [s], mode, motion, motion_start [s], experiment: as :func:`analyze_log`;
    max_samples: most log samples and model grid points taken (None: no
    limit), so one enormous log cannot take a worker's memory.
    """

    angle_unit: str = None
    length_unit: str = None
    topic: str = BAG_TOPIC
    joint_names: tuple = BAG_JOINT_NAMES
    gripper_joint: str = BAG_GRIPPER_JOINT
    finger_gap_mm: float = None
    tolerance_pct: float = None
    step: float = None
    mode: str = None
    motion: str = None
    motion_start: float = None
    experiment: str = None
    max_samples: int = None


@dataclass(frozen=True)
class LogAnalysis:
    """One log through the model.

    log: the JointLog; fit: its JointSplines; result: GraspResult on the
    uniform grid; tolerance_pct: the spline tolerance used; motion_start: log time [s] of
    the start of the motion (``motion_start_s`` metadata, else 0);
    experiment: the name matched against the observations, or None;
    motion: the kind of motion ('linear', 'throw') or None.
    """

    log: JointLog
    fit: object
    result: object
    tolerance_pct: float
    motion_start: float
    experiment: str = None
    motion: str = None

    def slip_intervals(self):
        """Predicted slip regions of both contacts as (start, end) [s since motion start]."""
        return [(r.start - self.motion_start, r.end - self.motion_start) for r in self.result.regions]

    @property
    def peak_quality(self):
        return float(np.max(self.result.quality_contacts))


def log_slip_probability(analysis, params, uncertainty):
    """(P, sigma_Q, sigma_h), each (T, 2), of a LogAnalysis under uncertainty (slip_monitor.model.probability)."""
    return slip_probability(analysis.result, params, uncertainty)


def analyze_file(path, params, options=LogOptions(), observations=None, custom_data=None):
    """``slip-monitor analyze`` on one log file or bag: (LogAnalysis, Comparison or None).

    options: LogOptions; observations: {experiment: Observation} (default
    none), which give the motion kind of a log whose metadata and options
    name none, and the comparison; custom_data: a bag's, when the caller
    has read it already.
    """
    observations = observations or {}
    # The nodes' rule: the untouched default names on a URDF arm whose joints are named otherwise are its own.
    joint_names = robot_model(params.robot, params.gripper).arm_joint_names(options.joint_names, BAG_JOINT_NAMES,
                                                                            '--joint-names')
    log = read_motion_log(path, angle_unit=options.angle_unit, length_unit=options.length_unit, topic=options.topic,
                          joint_names=joint_names, gripper_joint=options.gripper_joint,
                          finger_gap_mm=options.finger_gap_mm, max_samples=options.max_samples,
                          custom_data=custom_data)
    experiment = options.experiment or log.meta.get('experiment')
    motion = options.motion or log.meta.get('motion')
    if motion is None and experiment in observations:
        motion = observations[experiment].motion
    analysis = analyze_log(log, params, tolerance_pct=options.tolerance_pct, step=options.step, mode=options.mode,
                           experiment=experiment, motion=motion, motion_start=options.motion_start,
                           max_points=options.max_samples)
    return analysis, comparison_for(analysis, observations)


def analyze_log(log, params, tolerance_pct=None, step=None, mode=None, experiment=None, motion=None,
                motion_start=None, max_points=None):
    """Fit the splines, run the model on a grid of ``step`` [s] (default simulation.step), return LogAnalysis.

    experiment, motion ('linear' / 'throw'), motion_start [s]: override the
    log's ``experiment``, ``motion`` and ``motion_start_s`` metadata;
    max_points: a longer grid is refused (ValueError), None takes any.
    """
    motion = motion or log.meta.get('motion')
    step = params.simulation.step if step is None else float(step)
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f'step={step!r}; expected a finite step > 0 [s]')
    if motion_start is None:
        try:
            motion_start = float(log.meta.get('motion_start_s', 0.0))
        except ValueError:
            raise ValueError(f'{log.path}:1: motion_start_s={log.meta["motion_start_s"]!r} is not a number') from None
    points = uniform_grid_size(log.t[0], log.t[-1], step)
    if max_points is not None and points > max_points:
        raise ValueError(f'{log.path}: {log.t[-1] - log.t[0]:g} s at a step of {step:g} s is {points} model points; '
                         f'more than the limit of {max_points}')
    fit, tolerance = fit_motion_log(log.t, log.q, motion, params, tolerance_pct, log.path)
    t = uniform_grid(fit.t_start, fit.t_end, step)
    q, qd, qdd = fit(t)
    result = analyze(t, q, qd, qdd, params, mode=mode)
    return LogAnalysis(log=log, fit=fit, result=result, tolerance_pct=tolerance, motion_start=float(motion_start),
                       experiment=experiment or log.meta.get('experiment'), motion=motion)


def comparison_for(analysis, observations):
    """Comparison with the log's experiment in observations, or None when it has none."""
    observation = observations.get(analysis.experiment) if analysis.experiment else None
    if observation is None:
        return None
    return compare(observation, analysis.slip_intervals(), analysis.peak_quality)
