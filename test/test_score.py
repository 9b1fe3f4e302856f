"""Scoring the monitor against the cell (slip_monitor.sim.score): the metrics on hand-made flags, one live motion."""

import numpy as np
import pytest

from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path
from slip_monitor.sim.score import intervals, motions, overall, score_flags, score_motion
from slip_monitor.sim.settings import CellSettings

T = np.arange(0.0, 10.0, 0.01)       # 10 s at 100 Hz


def flags(*spans):
    return np.any([(T >= a - 1e-9) & (T <= b + 1e-9) for a, b in spans], axis=0)


def test_intervals_are_the_runs():
    assert intervals(T, flags((1.0, 1.5), (3.0, 3.0))) == [(1.0, 1.5), (3.0, 3.0)]


def test_metrics_by_hand():
    # Slides 2.00-3.00 s and 6.00-6.50 s; predictions 1.95-2.95 s (50 ms early) and a stray 8.00-8.19 s.
    score = score_flags('m', T, flags((2.0, 3.0), (6.0, 6.5)), flags((1.95, 2.95), (8.0, 8.19)), tolerance=0.02)
    assert score.onset_error == pytest.approx(-0.05)
    # Predicted: 101 + 20 samples; within 20 ms of a slide: 2.00-2.95 plus 1.98, 1.99 = 98.
    assert score.precision == pytest.approx(98 / 121)
    # Sliding: 101 + 51 samples; within 20 ms of a prediction: 2.00-2.97 = 98.
    assert score.recall == pytest.approx(98 / 152)
    assert score.false_alarms == 1 and score.slides == 2 and score.predictions == 2
    totals = overall([score, score_flags('quiet', T, flags((0.0, -1.0)), flags((0.0, -1.0)), 0.02)])
    assert totals['false_alarms_per_minute'] == pytest.approx(1 / (2 * 9.99 / 60))


def test_a_slow_six_joint_move_neither_slides_nor_alarms():
    params, settings = load_params(default_params_path()), CellSettings.defaults()
    t, q = motions(settings.timestep)['six-joint move 3 s']
    assert np.ptp(q[:, :6], axis=0).min() > 0.29          # all six joints move
    score = score_motion('move', t, q, params, settings, 0.004, 0.02)
    assert score.slides == 0 and score.predictions == 0 and score.false_alarms == 0
    assert 0.0 < score.peak_quality < 0.5
