"""Resampled replay (no ROS): a log as a live stream, from its offline spline; the estimator sized for it."""

import dataclasses

import numpy as np
import pytest

from slip_monitor.logs.replay_schedule import ReplaySource
from slip_monitor.logs.resample import estimation_for_rate, resample_source
from slip_monitor.model import load_params
from slip_monitor.model.params import EstimationParams, default_params_path

PARAMS = load_params(default_params_path())
NS = 1_000_000_000


def irregular_source(meta, t0_ns=0):
    """An IRC5-style log: intervals 0.01-0.16 s, two moving joints and a constant gap."""
    rng = np.random.default_rng(5)
    t = np.concatenate([[0.0], np.cumsum(np.exp(rng.uniform(np.log(0.01), np.log(0.16), 40)))])
    q = np.column_stack([np.sin(2 * t), 0.3 * t**2, np.full(t.size, 0.0457)])
    return ReplaySource(stamps_ns=t0_ns + np.round(t * NS).astype(np.int64), names=('a', 'b', 'gap'), positions=q,
                        path='irregular.csv', meta=meta)


def test_a_line_comes_back_exactly_on_the_grid():
    # Every smoothing spline reproduces a straight line, whatever its tolerance: golden values by hand.
    stamps_ns = np.array([0, 13, 50, 160, 200]) * 1_000_000
    source = ReplaySource(stamps_ns, ('j',), 1.0 + 2.0 * stamps_ns[:, None] / NS, 'ramp.csv')
    out = resample_source(source, 50.0, PARAMS).source
    assert out.stamps_ns.tolist() == [0, 20_000_000, 40_000_000, 60_000_000, 80_000_000, 100_000_000,
                                      120_000_000, 140_000_000, 160_000_000, 180_000_000, 200_000_000]
    assert np.allclose(out.positions[:, 0], [1.0, 1.04, 1.08, 1.12, 1.16, 1.2, 1.24, 1.28, 1.32, 1.36, 1.4],
                       atol=1e-12)


def on_grid_source(meta):
    """A log whose irregular stamps (10-160 ms) all fall on the 100 Hz grid, so the stream passes every sample."""
    steps_ms = np.random.default_rng(5).integers(1, 17, 40) * 10
    t_ms = np.concatenate([[0], np.cumsum(steps_ms)])
    t = t_ms / 1e3
    q = np.column_stack([np.sin(2 * t), 0.3 * t**2, np.full(t.size, 0.0457)])
    return ReplaySource(stamps_ns=START_NS + t_ms * 1_000_000, names=('a', 'b', 'gap'), positions=q,
                        path='on_grid.csv', meta=meta), t, t_ms // 10


# The package file's estimation.tolerance_pct for logs without a motion kind, made unlike both thesis values.
OTHER_PARAMS = dataclasses.replace(PARAMS, estimation=dataclasses.replace(PARAMS.estimation, tolerance_pct=0.01))
START_NS = 1_700_000_000 * NS


@pytest.mark.parametrize('motion, tolerance', [('linear', 0.002), ('throw', 5e-4), (None, 0.01)])
def test_positions_are_a_smoothing_spline_on_the_error_bound_of_the_motions_tolerance(motion, tolerance):
    source, t, on_grid = on_grid_source({'motion': motion} if motion else {})
    resampled = resample_source(source, 100.0, OTHER_PARAMS)
    out = resampled.source
    assert (resampled.tolerance_pct, resampled.motion, resampled.logged_samples) == (tolerance, motion, 41)
    assert (out.names, out.path, out.meta) == (source.names, source.path, source.meta)
    assert out.stamps_ns[0] == START_NS and out.stamps_ns[-1] == source.stamps_ns[-1]
    assert np.all(np.diff(out.stamps_ns) == NS // 100)
    # The README's reading of the thesis's tolerance (3.8.1), worked here from the logged samples:
    # E = sum w_j (q_j - f(t_j))^2 with trapezoidal weights w reaches (tolerance / 100 * range)^2 * duration.
    fitted = out.positions[on_grid]
    weights = np.zeros(t.size)
    weights[:-1] += np.diff(t) / 2
    weights[1:] += np.diff(t) / 2
    error = np.sum(weights[:, None] * (source.positions - fitted) ** 2, axis=0)
    bound = (tolerance / 100 * np.ptp(source.positions, axis=0)) ** 2 * (t[-1] - t[0])
    assert error[:2] == pytest.approx(bound[:2], rel=1e-4)
    assert np.all(out.positions[:, 2] == 0.0457)
    # Between the samples the stream follows the motion that was logged: an RMS deviation of
    # tolerance / 100 * range from the samples, several times that at the spline's free ends, plus a
    # cubic's interpolation error over gaps up to 0.16 s (5/384 h^4 max |d^4q/dt^4| = 1.4e-4 rad for
    # sin 2t) and the natural end's q'' = 0 where 0.3 t^2 has 0.6 rad/s^2 (3.5e-4 rad seen at any tolerance).
    grid = (out.stamps_ns - START_NS) / NS
    allowed = 10 * tolerance / 100 * np.ptp(source.positions, axis=0)[:2] + 5e-4
    assert np.max(np.abs(out.positions[:, 0] - np.sin(2 * grid))) < allowed[0]
    assert np.max(np.abs(out.positions[:, 1] - 0.3 * grid**2)) < allowed[1]
    assert f'{tolerance:g} %' in resampled.describe() and '100 Hz' in resampled.describe()


def test_bad_rate_and_too_short_log_are_refused():
    source = irregular_source({})
    with pytest.raises(ValueError, match='rate=0.0; expected a finite resampling rate > 0'):
        resample_source(source, 0.0, PARAMS)
    short = dataclasses.replace(source, stamps_ns=source.stamps_ns[:2], positions=source.positions[:2])
    with pytest.raises(ValueError, match='^irregular.csv: '):
        resample_source(short, 100.0, PARAMS)


def test_estimator_sized_for_the_rate():
    file = EstimationParams(window=32, delay=0.02)
    at_100 = estimation_for_rate(file, 100.0, 3.0, 0.3)
    assert (at_100.delay, at_100.window) == (pytest.approx(0.03), 32)
    at_50 = estimation_for_rate(file, 50.0, 3.0, 0.3)
    assert (at_50.delay, at_50.window) == (pytest.approx(0.06), 32)
    at_250 = estimation_for_rate(file, 250.0, 3.0, 0.3)
    assert (at_250.delay, at_250.window) == (0.02, 75)
    assert estimation_for_rate(file, 100.0, 3.0, 0.3).online_cutoff == file.online_cutoff
    with pytest.raises(ValueError, match='estimation.window=1000000'):
        estimation_for_rate(file, 1e6, 3.0, 1.0)
