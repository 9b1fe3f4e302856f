"""Offline analysis of a joint log (thesis Ch. 6): splines, the grasp model, slip regions, plots.

A log (CSV, or a rosbag2 bag of ``sensor_msgs/JointState``) gives joint
positions only. Each joint is fitted with the offline smoothing spline
(3.8.1) at the thesis's tolerance for the log's kind of motion, evaluated on
a uniform grid of the simulation step, and the model runs over that grid.
"""

import math
from dataclasses import dataclass, fields, is_dataclass
from pathlib import Path

import numpy as np

from slip_monitor.experiments.observations import compare, merge_intervals
from slip_monitor.logs.joint_log import JointLog
from slip_monitor.logs.motion_log import fit_motion_log, uniform_grid
from slip_monitor.model import analyze

# Plot size, like the thesis's Figures 6.1 and 6.2 on a page.
PLOT_SIZE_PX = (1200, 500)
# A slip of a few milliseconds is narrower than a pixel over a whole log: draw
# every predicted span at least this wide.
MIN_SPAN_PX = 3
PLOT_DPI = 100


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


def report_lines(analysis, comparison=None):
    """Text report: the log, the fit, every slip region and the first slip."""
    log, result, t0 = analysis.log, analysis.result, analysis.motion_start
    lines = [f'{log.path}: {analysis.experiment or "(no experiment name)"}, {log.t.size} samples over '
             f'{log.t[-1] - log.t[0]:.2f} s, motion {analysis.motion or "unknown"}',
             f'splines at {analysis.tolerance_pct:g} % of each joint range; model ({result.mode}) on '
             f'{result.t.size} points; times in log time and since the motion start ({t0:g} s)']
    if not result.regions:
        lines.append('no slip predicted; peak Q_i = '
                     f'{analysis.peak_quality:.3f} at {result.t[np.argmax(np.max(result.quality_contacts, 1))]:.3f} s')
    for region in result.regions:
        lines.append(f'slip contact {region.contact}: {region.start:.3f} - {region.end:.3f} s '
                     f'({region.start - t0:.3f} - {region.end - t0:.3f} s), peak Q_{region.contact} = '
                     f'{region.peak_quality:.3f} at {region.peak_time:.3f} s')
    if result.regions:
        first = min(r.start for r in result.regions)
        lines.append(f'first slip: {first:.3f} s ({first - t0:.3f} s since the motion start)')
    if comparison is not None:
        o = comparison.observation
        seen = []
        if o.first_slide is not None:
            seen.append(f'first slide {o.first_slide[0]:.2f} - {o.first_slide[1]:.2f} s')
        if o.object_lost is not None:
            seen.append(f'object lost {o.object_lost:.2f} s')
        if o.outcome is not None:
            seen.append(o.outcome)
        lines.append(f'observed (thesis Table {"5.1" if o.motion == "linear" else "5.2"}, since the motion start): '
                     + (', '.join(seen) or 'no slip'))
        lines.append(f'comparison: {comparison.comment}')
    return lines


def _jsonable(value):
    if is_dataclass(value):
        return {f.name: _jsonable(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, dict):
        return {key: _jsonable(v) for key, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    return value


def result_json(analysis, comparison=None):
    """Everything of an analysis as JSON-ready dicts; non-finite numbers (a lost grasp's Q_i) become null.

    ``joints``: the splines' q, q_d, q_dd on the model's grid and, per joint,
    their smoothing weight, achieved error and error bound (3.8.1).
    """
    fit = analysis.fit
    document = {
        'log': analysis.log.path,
        'experiment': analysis.experiment,
        'meta': analysis.log.meta,
        'tolerance_pct': analysis.tolerance_pct,
        'motion_start_s': analysis.motion_start,
        'first_slip_s': min((r.start for r in analysis.result.regions), default=None),
        'result': _jsonable(analysis.result),
        'joints': _jsonable(dict(zip(('q', 'qd', 'qdd'), fit(analysis.result.t)), spline_lam=fit.smoothing_lam,
                                     spline_error=fit.error, spline_bound=fit.bound)),
    }
    if comparison is not None:
        document['comparison'] = {
            'first_slip_since_start_s': comparison.first_slip,
            'predicted_since_start_s': _jsonable(comparison.predicted),
            'slip_within_observed': comparison.within_observed,
            'slip_at_object_loss': comparison.at_object_loss,
            'comment': comparison.comment,
            'thesis': comparison.observation.thesis,
        }
    return document


def plot_analysis(analysis, path, comparison=None, size_px=PLOT_SIZE_PX):
    """PNG like Figures 6.1 / 6.2: combined tangential force, friction limit, slip regions.

    Green spans: predicted slip; red spans: the observed first slide and the
    window before the observed loss, when the log's experiment has them.
    Time axis: seconds since the motion start.
    """
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt

    result, t0 = analysis.result, analysis.motion_start
    t = result.t - t0
    fig = plt.figure(figsize=(size_px[0] / PLOT_DPI, size_px[1] / PLOT_DPI), dpi=PLOT_DPI)
    ax = fig.add_subplot()
    ax.plot(t, result.tangential_force.sum(axis=1), color='black', lw=1.0,
            label='combined tangential force $f_{1,t} + f_{2,t}$')
    ax.plot(t, result.f_t_max.sum(axis=1), color='tab:blue', lw=1.2,
            label=r'combined friction limit $\mu (N_1 + N_2)$')
    axes_px = ax.get_position().width * size_px[0]
    min_width = MIN_SPAN_PX * (t[-1] - t[0]) / axes_px
    for k, (start, end) in enumerate(merge_intervals(analysis.slip_intervals())):
        middle, half = (start + end) / 2, max(end - start, min_width) / 2
        ax.axvspan(middle - half, middle + half, color='tab:green', alpha=0.35, lw=0,
                   label='predicted slip' if k == 0 else None)
    if comparison is not None:
        for k, (start, end, _) in enumerate(comparison.observation.observed_intervals()):
            ax.axvspan(start, end, color='tab:red', alpha=0.25, lw=0, label='observed slip' if k == 0 else None)
    name = analysis.experiment or Path(analysis.log.path).name
    title = f'{name}: q7 = {analysis.log.q[0, -1] * 1e3:.2f} mm, splines at {analysis.tolerance_pct:g} % of range'
    if comparison is not None and comparison.observation.outcome:
        title += f'; observed: {comparison.observation.outcome}'
    if 'SYNTHETIC' in analysis.log.meta.get('source', ''):
        title += ' (synthetic log)'
    ax.set_title(title)
    ax.set_xlabel('time since the motion start [s]')
    ax.set_ylabel('force [N]')
    ax.set_xlim(t[0], t[-1])
    ax.grid(True, alpha=0.3)
    ax.legend(loc='upper left', fontsize='small')
    fig.savefig(path, dpi=PLOT_DPI)
    plt.close(fig)
    return Path(path)
