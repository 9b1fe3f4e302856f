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
from slip_monitor.logs.motion_log import fit_motion_log, uniform_grid
from slip_monitor.model import analyze
from slip_monitor.model.probability import slip_probability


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


def analyze_log(log, params, tolerance_pct=None, step=None, mode=None, experiment=None, motion=None,
                motion_start=None):
    """Fit the splines, run the model on a grid of ``step`` [s] (default simulation.step), return LogAnalysis.

    experiment, motion ('linear' / 'throw'), motion_start [s]: override the
    log's ``experiment``, ``motion`` and ``motion_start_s`` metadata.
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
