"""A logged experiment replayed as a live stream would deliver it: positions on a uniform grid, free of ROS.

The IRC5 logs joint positions every 0.01-0.16 s only because of its logger;
on line the controller streams them through EGM every 4 ms. Replaying the
logged samples as they are makes the online estimator (3.8.1) evaluate its
spline inside gaps of up to 160 ms, which no live stream has.
:func:`resample_source` fits the log with the offline smoothing spline at the
thesis's tolerance for its kind of motion (the fit ``slip-monitor analyze``
makes, :func:`slip_monitor.logs.motion_log.fit_motion_log`) and samples the spline's
positions on a uniform grid: positions only, as EGM sends them.
:func:`estimation_for_rate` sizes the online estimator for such a grid.
"""

import math
from dataclasses import dataclass, replace

import numpy as np

from slip_monitor.logs.motion_log import fit_motion_log, uniform_grid
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path
from slip_monitor.units import NS_PER_S

# Float rounding of window_span * rate [samples]: 0.3 s at 100 Hz is 30 samples, not 31.
SAMPLES_SLACK = 1e-9


@dataclass(frozen=True)
class ResampledSource:
    """A log resampled by :func:`resample_source`.

    source: the uniform stream (a slip_monitor.logs.replay_schedule.ReplaySource
    with the log's names, path and meta);
    rate [Hz]; tolerance_pct: the offline spline's tolerance [% of each
    joint's range]; motion: the log's kind of motion that chose it, or None;
    logged_samples: samples in the log.
    """

    source: object
    rate: float
    tolerance_pct: float
    motion: str = None
    logged_samples: int = 0

    def describe(self):
        """One line for logs and the demo: the rate, the sample counts and the fit."""
        chosen = (f'the tolerance for {self.motion} motion' if self.motion
                  else "no motion kind in the log: estimation.tolerance_pct")
        return (f'resampled at {self.rate:g} Hz ({self.source.stamps_ns.size} samples from {self.logged_samples} '
                f'logged): positions of the offline smoothing spline at {self.tolerance_pct:g} % of each joint range '
                f'({chosen}, as slip-monitor analyze fits it)')


def resample_source(source, rate, params=None):
    """The positions of the log's offline spline every 1 / rate s from its first sample to its last.

    :param source: the log as a slip_monitor.logs.replay_schedule.ReplaySource
        (stamps_ns (T,), positions (T, n), meta); its ``motion`` metadata picks the
        tolerance (0.002 % linear, 5e-4 % throw; else
        params.estimation.tolerance_pct).
    :param rate: [Hz], > 0.
    :param params: model Params (default: the package's parameter file).
    :return: :class:`ResampledSource`; stamps are the first logged stamp plus
        k / rate, rounded to the nanosecond.

    >>> from slip_monitor.logs.replay_schedule import ReplaySource
    >>> ramp = ReplaySource(np.array([0, 13, 50, 160, 200]) * 1_000_000, ('j',),
    ...                     np.array([[1.0], [1.026], [1.1], [1.32], [1.4]]), 'ramp.csv')
    >>> out = resample_source(ramp, 50.0).source
    >>> (out.stamps_ns[:3] // 1_000_000).tolist(), np.round(out.positions[:3, 0], 9).tolist()
    ([0, 20, 40], [1.0, 1.04, 1.08])
    """
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f'rate={rate!r}; expected a finite resampling rate > 0 [Hz]')
    params = load_params(default_params_path()) if params is None else params
    motion = source.meta.get('motion')
    # Seconds since the first stamp: bag stamps of wall time would cost the spline its precision.
    t = (source.stamps_ns - source.stamps_ns[0]) / NS_PER_S
    fit, tolerance = fit_motion_log(t, source.positions, motion, params, path=source.path)
    grid = uniform_grid(0.0, fit.t_end, 1.0 / rate)
    stamps_ns = int(source.stamps_ns[0]) + np.round(grid * NS_PER_S).astype(np.int64)
    stream = replace(source, stamps_ns=stamps_ns, positions=fit(grid)[0])
    return ResampledSource(source=stream, rate=float(rate), tolerance_pct=tolerance, motion=motion,
                           logged_samples=int(source.stamps_ns.size))


def estimation_for_rate(estimation, rate, delay_intervals, window_span):
    """The online estimator's settings for a stream at ``rate``: the parameter file's, raised where too small.

    delay >= delay_intervals sample intervals, window >= window_span seconds
    of samples (doc/estimation.md); the file's delay also keeps the
    estimator clear of the spline's end effect (0.7 / online_cutoff).

    :param estimation: EstimationParams; :param rate: [Hz], > 0;
    :param delay_intervals: [intervals]; :param window_span: [s].
    :return: EstimationParams.

    >>> from slip_monitor.model.params import EstimationParams
    >>> e = estimation_for_rate(EstimationParams(window=32, delay=0.02), 100.0, 3.0, 0.3)
    >>> round(e.delay, 9), e.window
    (0.03, 32)
    """
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f'rate={rate!r}; expected a finite stream rate > 0 [Hz]')
    delay = max(estimation.delay, delay_intervals / rate)
    window = max(estimation.window, math.ceil(window_span * rate - SAMPLES_SLACK))
    return replace(estimation, delay=delay, window=window)
