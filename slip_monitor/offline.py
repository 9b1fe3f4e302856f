"""Offline analysis of a joint log (thesis Ch. 6): splines, the grasp model, slip regions, plots.

A log (CSV, or a rosbag2 bag of ``sensor_msgs/JointState``) gives joint
positions only. Each joint is fitted with the offline smoothing spline
(3.8.1) at the thesis's tolerance for the log's kind of motion, evaluated on
a uniform grid of the simulation step, and the model runs over that grid.
"""

from dataclasses import dataclass, fields, is_dataclass
import math
from pathlib import Path

import numpy as np

from slip_monitor.joint_log import JointLog, LENGTH_UNITS, read_joint_log
from slip_monitor.model import analyze
from slip_monitor.model.smoothing import fit_joint_splines
from slip_monitor.observations import compare, merge_intervals

# Spline tolerance in % of each joint's range, by the log's ``motion``
# metadata: 0.002 for the linear motions (6.1), 5e-4 for the throws (6.2).
# Other logs get the parameter file's estimation.tolerance_pct.
THESIS_TOLERANCE_PCT = {'linear': 0.002, 'throw': 5e-4}
# ROS names of the thesis's joints in a bag, as the nodes' defaults (config/nodes.yaml).
BAG_JOINT_NAMES = tuple(f'joint_{i}' for i in range(1, 7))
BAG_GRIPPER_JOINT = 'gripper_finger_gap'
BAG_TOPIC = '/joint_states'
# Plot size, like the thesis's Figures 6.1 and 6.2 on a page.
PLOT_SIZE_PX = (1200, 500)
# A slip of a few milliseconds is narrower than a pixel over a whole log: draw
# every predicted span at least this wide.
MIN_SPAN_PX = 3
PLOT_DPI = 100
# Float rounding of (t_end - t_start) / step [steps]: a grid point this close to t_end is kept.
GRID_SLACK = 1e-9


def read_motion_log(path, angle_unit=None, length_unit=None, topic=BAG_TOPIC, joint_names=BAG_JOINT_NAMES,
                    gripper_joint=BAG_GRIPPER_JOINT, finger_gap_mm=None):
    """A CSV joint log or a rosbag2 bag as a JointLog in SI.

    CSV: units from the column suffixes, else angle_unit / length_unit.
    Bag (a folder with metadata.yaml, or a .mcap / .db3 file): JointState on
    ``topic``, arm joints by name, the gap from ``gripper_joint`` [m] when the
    messages carry it, else ``finger_gap_mm``; times from the header stamps,
    relative to the first; metadata from the bag's rosbag2 ``custom_data``.
    """
    path = Path(path)
    if path.is_dir() or path.suffix in ('.mcap', '.db3'):
        return _read_bag_log(path, topic, joint_names, gripper_joint, finger_gap_mm)
    log = read_joint_log(path, angle_unit=angle_unit, length_unit=length_unit)
    if finger_gap_mm is not None:
        q = log.q.copy()
        q[:, -1] = finger_gap_mm * LENGTH_UNITS['mm']
        log = JointLog(t=log.t, q=q, meta=log.meta, path=log.path)
    return log


def _read_bag_log(path, topic, joint_names, gripper_joint, finger_gap_mm):
    # msg_bridge pulls in the ROS message wheels, which a CSV analysis never needs.
    from msg_bridge.bag import read_joint_bag
    bag = read_joint_bag(path, joint_names, topic=topic, optional=(gripper_joint,))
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


def uniform_grid(t_start, t_end, step):
    """Times t_start + k step [s] up to t_end (inclusive, to rounding): (N,)."""
    n = int(math.floor((t_end - t_start) / step + GRID_SLACK)) + 1
    return t_start + step * np.arange(n)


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
        'joints': _jsonable(dict(zip(('q', 'qd', 'qdd'), fit(analysis.result.t)), spline_lam=fit.lam,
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
