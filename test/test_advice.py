"""Grip advice against hand-worked cases (level static hold of the thesis's ball)."""

import math

import numpy as np
import pytest

from slip_monitor.model import load_params
from slip_monitor.model.advice import grip_advice, quality_at_gaps
from slip_monitor.model.params import default_params_path

PARAMS = load_params(default_params_path())
MASS, MU, G = 0.0802, 0.373, 9.81
P_OB = (8.8273544e+7, -2.8474703e+6, 6.6616791e+4, 1.5130557e+2)
D_E = 0.0527


def level_hold(load=MASS * G):
    """Both contacts carry half the weight tangentially, nothing along the normal, no torsion."""
    return np.array([[0.0, load / 2, 0.0, 0.0], [0.0, load / 2, 0.0, 0.0]])


def squeeze_for(force):
    """Hand inversion of F_ob(dd) = force: the real root of the quartic in (0, d_e)."""
    roots = np.roots(list(P_OB) + [-force])
    real = [r.real for r in roots if abs(r.imag) < 1e-12 and 0 < r.real < D_E]
    assert len(real) == 1
    return real[0]


@pytest.mark.parametrize('target', [0.25, 0.5, 0.9])
def test_level_hold_gap_where_quality_meets_target(target):
    # (m g / (2 mu F_ob))^2 = target  =>  F_ob = m g / (2 mu sqrt(target)).
    force = MASS * G / (2 * MU * math.sqrt(target))
    advice = grip_advice(level_hold(), PARAMS, target)
    assert advice.feasible
    assert advice.gap == pytest.approx(D_E - squeeze_for(force), abs=2e-7)
    assert advice.grip_force == pytest.approx(force, rel=1e-4)
    # One step of the search (d_e / 65 / 64^2 = 0.2 um) moves F_ob by about 650 N/m * 0.2 um near a 5 mm
    # squeeze: 6e-5 of 2.1 N, so 1.2e-4 of Q_i ~ 1 / F_ob^2.
    assert advice.quality_contacts == pytest.approx((target, target), rel=2.5e-4)


def test_docstring_numbers():
    advice = grip_advice(level_hold(), PARAMS, 0.25)
    assert advice.grip_force == pytest.approx(2.109, abs=1e-3)
    assert advice.gap == pytest.approx(0.04772, abs=1e-5)


def test_no_gap_suffices_says_so():
    advice = grip_advice(level_hold(load=1e4), PARAMS, 0.5)
    assert not advice.feasible
    assert math.isnan(advice.gap)
    assert 'no gap' in advice.reason and '0.5' in advice.reason


def test_no_tangential_load_gets_the_lightest_touch_never_d_e():
    # At gap = d_e the monitor reports the grasp lost (no squeeze); the advice stays below it, within the
    # search's resolution d_e / 65 / 64^2.
    advice = grip_advice(np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]]), PARAMS, 0.5)
    assert advice.feasible and advice.gap < D_E
    assert D_E - advice.gap <= D_E / 65 / 64**2 * (1 + 1e-9)
    assert advice.grip_force > 0.0 and advice.quality_contacts == (0.0, 0.0)
    assert 'lightest touch' in advice.reason


def test_quality_at_gaps_matches_hand_formula():
    gaps = np.array([0.040, 0.045])
    quality = quality_at_gaps(gaps, level_hold(), PARAMS)
    force = np.polyval(list(P_OB) + [0.0], D_E - gaps)
    expected = (MASS * G / (2 * MU * force)) ** 2
    assert quality == pytest.approx(np.column_stack([expected, expected]), rel=1e-9)


@pytest.mark.parametrize('target', [0.0, 1.0, -0.1, float('nan')])
def test_target_out_of_range_refused(target):
    with pytest.raises(ValueError, match='target'):
        grip_advice(level_hold(), PARAMS, target)


def test_bad_wrench_shape_refused():
    with pytest.raises(ValueError, match='lam.shape'):
        grip_advice(np.zeros((2, 3)), PARAMS, 0.5)
