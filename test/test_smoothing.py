"""Joint derivative estimation (thesis 3.8.1, Ch. 6): offline spaps fit and online window.

Truths are analytic (a chirp and a jerk-limited move written out below);
reference fits come from scipy.interpolate.make_smoothing_spline and np.polyfit,
not from the code under test. Sampling is irregular, 0.01-0.16 s as the IRC5
logs (Ch. 6), or 250 Hz as EGM streams. Noise is 1e-5 rad, below the thesis's
tolerance of 0.002 % of a 0.6-1 rad range (1.2e-5 to 2e-5 rad RMS).
"""

import math

import numpy as np
import pytest
from scipy.interpolate import make_smoothing_spline

from slip_monitor.model import smoothing
from slip_monitor.model.params import EstimationParams, default_params_path, load_params

NOISE = 1e-5  # rad


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def chirp(t, amplitude=0.3, f0=0.5, f1=3.0, duration=10.0):
    """q = A sin(phi), phi = 2 pi (f0 t + (f1 - f0) t^2 / (2 T)): frequency rising f0 -> f1."""
    phase = 2 * np.pi * (f0 * t + (f1 - f0) * t**2 / (2 * duration))
    omega = 2 * np.pi * (f0 + (f1 - f0) * t / duration)
    omega_d = 2 * np.pi * (f1 - f0) / duration
    q = amplitude * np.sin(phase)
    q_d = amplitude * np.cos(phase) * omega
    q_dd = -amplitude * np.sin(phase) * omega**2 + amplitude * np.cos(phase) * omega_d
    return q, q_d, q_dd


def jerk_limited_move(t, jerk=20.0, start=0.5):
    """Seven-phase point-to-point move from 0 to 1 rad with |jerk| <= 20 rad/s^3.

    Phases of constant jerk (+j, 0, -j, 0, -j, 0, +j): 0.2 s ramps to 4 rad/s^2,
    0.1 s at constant acceleration, cruise at 1.2 rad/s for 1/3 s. Each phase
    is the exact cubic from the state at its start.
    """
    phases = [(jerk, 0.2), (0.0, 0.1), (-jerk, 0.2), (0.0, 1 / 3), (-jerk, 0.2), (0.0, 0.1), (jerk, 0.2)]
    q, q_d, q_dd = np.zeros_like(t), np.zeros_like(t), np.zeros_like(t)
    p = v = a = 0.0
    for j, length in phases:
        tau = t[t >= start] - start
        q[t >= start] = p + v * tau + a * tau**2 / 2 + j * tau**3 / 6
        q_d[t >= start] = v + a * tau + j * tau**2 / 2
        q_dd[t >= start] = a + j * tau
        p, v, a = p + v * length + a * length**2 / 2 + j * length**3 / 6, v + a * length + j * length**2 / 2, \
            a + j * length
        start += length
    q[t >= start], q_d[t >= start], q_dd[t >= start] = p, v, a
    return q, q_d, q_dd


def irc5_times(duration, seed):
    """Sample times with intervals drawn uniformly from 0.01-0.16 s (Ch. 6)."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(np.r_[0.0, rng.uniform(0.01, 0.16, int(duration / 0.01))])
    return t[t <= duration]


def trapezoid(t):
    """Trapezoidal rule weights, written independently of the module's."""
    w = np.zeros_like(t)
    for i in range(len(t) - 1):
        w[i] += (t[i + 1] - t[i]) / 2
        w[i + 1] += (t[i + 1] - t[i]) / 2
    return w


def test_jerk_limited_move_reaches_rest():
    t = np.array([0.0, 0.5, 3.0])
    q, q_d, q_dd = jerk_limited_move(t)
    np.testing.assert_allclose(q, [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(q_d, 0.0, atol=1e-12)
    np.testing.assert_allclose(q_dd, 0.0, atol=1e-12)


# --- offline: spaps over a whole log -------------------------------------------------------------------------


# Measured ratios spline / np.gradient (RMS error), at the samples and on a
# 1 ms grid (where the simulation steps, h; finite differences interpolated):
#   chirp (seed 3, 118 samples): samples q_d 0.42, q_dd 0.78; grid q_d 0.17, q_dd 0.37
#   jerk-limited (seed 5, 37 samples): samples q_d 0.26, q_dd 0.63; grid q_d 0.15, q_dd 0.31
# At 3 Hz and up to 0.16 s between samples (~4 samples a period) both
# estimators miss much of the chirp's q_dd at the samples; between samples the
# spline's advantage is large.
@pytest.mark.parametrize('trajectory, duration, seed, limits', [
    (chirp, 10.0, 3, {'samples q_d': 0.6, 'samples q_dd': 0.9, 'grid q_d': 0.3, 'grid q_dd': 0.5}),
    (jerk_limited_move, 3.0, 5, {'samples q_d': 0.4, 'samples q_dd': 0.8, 'grid q_d': 0.3, 'grid q_dd': 0.5}),
], ids=['chirp', 'jerk_limited'])
def test_offline_beats_finite_differences_on_irregular_samples(trajectory, duration, seed, limits):
    t = irc5_times(duration, seed=seed)
    q, q_d, q_dd = trajectory(t)
    q = q + NOISE * np.random.default_rng(10 * seed).standard_normal(t.size)
    fit = smoothing.fit_joint_splines(t, q[:, None], 0.002)
    fd_d = np.gradient(q, t)
    fd_dd = np.gradient(fd_d, t)
    _, s_d, s_dd = fit(t)
    grid = np.arange(t[0], t[-1], 1e-3)
    _, grid_d, grid_dd = trajectory(grid)
    _, g_d, g_dd = fit(grid)
    errors = {
        'samples q_d': (rms(s_d[:, 0] - q_d), rms(fd_d - q_d)),
        'samples q_dd': (rms(s_dd[:, 0] - q_dd), rms(fd_dd - q_dd)),
        'grid q_d': (rms(g_d[:, 0] - grid_d), rms(np.interp(grid, t, fd_d) - grid_d)),
        'grid q_dd': (rms(g_dd[:, 0] - grid_dd), rms(np.interp(grid, t, fd_dd) - grid_dd)),
    }
    for key, limit in limits.items():
        spline, fd = errors[key]
        assert spline < limit * fd, (f'{key}: spline RMS error {spline:.4g} is {spline / fd:.2f} x np.gradient\'s '
                                     f'{fd:.4g}; expected < {limit}')


def test_offline_error_meets_the_bound_and_is_the_smoothest():
    t = irc5_times(10.0, seed=1)
    q = np.c_[chirp(t)[0], 0.2 * t + 0.01 * np.sin(t)]
    q = q + NOISE * np.random.default_rng(10).standard_normal(q.shape)
    fit = smoothing.fit_joint_splines(t, q, 0.02)
    w = trapezoid(t)
    bound = (0.02 / 100 * (q.max(axis=0) - q.min(axis=0)))**2 * (t[-1] - t[0])
    np.testing.assert_allclose(fit.bound, bound, rtol=1e-12)
    for j in range(2):
        ref = make_smoothing_spline(t, q[:, j], w, lam=fit.smoothing_lam[j])
        error = np.sum(w * (q[:, j] - ref(t))**2)
        assert bound[j] * (1 - 1e-4) <= error <= bound[j], f'joint {j}: E={error:.6g}, bound {bound[j]:.6g}'
        smoother = make_smoothing_spline(t, q[:, j], w, lam=fit.smoothing_lam[j] * 1.01)
        assert np.sum(w * (q[:, j] - smoother(t))**2) > bound[j], f'joint {j}: a smoother spline also fits'
        grid = np.linspace(t[0], t[-1], 2001)
        values = fit(grid)
        for nu in range(3):
            np.testing.assert_allclose(values[nu][:, j], ref(grid, nu), rtol=1e-7,
                                       atol=1e-7 * np.abs(ref(grid, nu)).max())


def test_zero_tolerance_interpolates():
    t = irc5_times(5.0, seed=2)
    q = np.c_[chirp(t)[0], jerk_limited_move(t)[0]]
    fit = smoothing.fit_joint_splines(t, q, 0.0)
    np.testing.assert_allclose(fit(t)[0], q, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(fit.smoothing_lam, 0.0)


def test_large_tolerance_gives_the_least_squares_line():
    t = irc5_times(5.0, seed=4)
    q = chirp(t)[0] + 0.05 * t
    fit = smoothing.fit_joint_splines(t, q[:, None], 100.0)
    slope, offset = np.polyfit(t, q, 1, w=np.sqrt(trapezoid(t)))
    grid = np.linspace(t[0], t[-1], 101)
    q_fit, q_d, q_dd = fit(grid)
    np.testing.assert_allclose(q_fit[:, 0], slope * grid + offset, atol=1e-9)
    np.testing.assert_allclose(q_d[:, 0], slope, atol=1e-9)
    np.testing.assert_allclose(q_dd[:, 0], 0.0, atol=1e-9)
    assert math.isinf(fit.smoothing_lam[0])


@pytest.mark.parametrize('fraction', [0.999, 1 - 1e-13])
def test_tolerance_just_below_the_line_error_is_nearly_straight(fraction):
    t = irc5_times(5.0, seed=4)
    q = chirp(t)[0] + 0.05 * t
    w = trapezoid(t)
    slope, offset = np.polyfit(t, q, 1, w=np.sqrt(w))
    line_error = np.sum(w * (q - slope * t - offset)**2)
    fit = smoothing.spaps(t, q[:, None], fraction * line_error)
    assert fit.error[0] <= fraction * line_error * (1 + 1e-9)
    q_fit = fit(t)[0][:, 0]
    assert rms(q_fit - (slope * t + offset)) < 0.05 * rms(q - (slope * t + offset))


def test_bound_below_round_off_interpolates():
    t = irc5_times(5.0, seed=9)
    q = chirp(t)[0][:, None]
    fit = smoothing.spaps(t, q, 1e-300)
    np.testing.assert_allclose(fit(t)[0], q, rtol=0, atol=1e-12)


def test_joint_that_does_not_move_gives_a_constant_spline():
    t = irc5_times(3.0, seed=6)
    q = np.c_[chirp(t)[0], np.full(t.size, 0.02)]
    with np.errstate(all='raise'):
        fit = smoothing.fit_joint_splines(t, q, 0.002)
        q_fit, q_d, q_dd = fit(np.linspace(t[0], t[-1], 50))
    np.testing.assert_allclose(q_fit[:, 1], 0.02, rtol=1e-12)
    np.testing.assert_allclose(q_d[:, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(q_dd[:, 1], 0.0, atol=1e-12)


def test_repeated_stamps_are_dropped_keeping_the_first():
    t = np.array([0.0, 0.1, 0.1, 0.25, 0.4, 0.4, 0.4, 0.5])
    q = np.c_[[0.0, 1.0, 9.0, 2.0, 3.0, 8.0, 7.0, 4.0]]
    fit = smoothing.fit_joint_splines(t, q, 0.0)
    assert fit.n_dropped == 3
    np.testing.assert_array_equal(fit.spline.x, [0.0, 0.1, 0.25, 0.4, 0.5])
    np.testing.assert_allclose(fit(np.array([0.1, 0.4]))[0][:, 0], [1.0, 3.0], atol=1e-12)


def test_spaps_bound_golden_value():
    # 1 % of a 2 rad range = 0.02 rad RMS over 10 s: E <= 0.02^2 * 10.
    assert smoothing.spaps_bound([0.0, 4.0, 10.0], [[0.0], [2.0], [1.0]], 1.0).tolist() == pytest.approx([0.004])


def test_trapezoid_weights_golden_value():
    np.testing.assert_allclose(smoothing.trapezoid_weights([0.0, 0.1, 0.3, 0.7]), [0.05, 0.15, 0.3, 0.2])


# --- online: sliding window ------------------------------------------------------------------------------------


def _run(estimator, t, q):
    estimates = [estimator.push(tk, qk) for tk, qk in zip(t, q)]
    return [e for e in estimates if e is not None]


def _stack(estimates):
    return (np.array([e.t for e in estimates]), np.array([e.q for e in estimates]),
            np.array([e.q_d for e in estimates]), np.array([e.q_dd for e in estimates]))


def test_online_estimate_is_the_smoothing_spline_of_the_window():
    rng = np.random.default_rng(8)
    t = np.cumsum(rng.uniform(0.002, 0.006, 60))
    q = np.c_[chirp(t)[0], np.cos(3 * t), 0.1 * t] + NOISE * rng.standard_normal((60, 3))
    estimator = smoothing.JointStateWindow(window=20, delay=0.03, cutoff=40.0, n_joints=3)
    estimates = _run(estimator, t, q)
    assert len(estimates) == 60 - 20 + 1
    lam = (2 * np.pi * 40.0)**-4
    for k in (19, 40, 59):
        estimate = estimates[k - 19]
        window_t, window_q = t[k - 19:k + 1], q[k - 19:k + 1]
        # One joint at a time: scipy < 1.12 (Ubuntu 24.04 has 1.11) takes a 1-D y only.
        refs = [make_smoothing_spline(window_t, window_q[:, j], trapezoid(window_t), lam=lam) for j in range(3)]
        assert estimate.t == pytest.approx(t[k] - 0.03, abs=1e-15)
        for nu, value in enumerate(estimate[1:]):
            np.testing.assert_allclose(value, [ref(estimate.t, nu) for ref in refs], rtol=1e-8, atol=1e-10)


def test_online_agrees_with_offline_when_delayed_half_a_window():
    # Measured: delay half a window (62 ms): q_d 0.02 %, q_dd 0.5 % of the
    # offline fit's RMS; causal (delay 0): q_d 5.4 %, and q_dd is 0, since the
    # natural spline has no curvature at its newest end.
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 10.0, 0.004) + rng.uniform(-5e-4, 5e-4, 2500)
    q = (chirp(t)[0] + NOISE * rng.standard_normal(t.size))[:, None]
    offline = smoothing.fit_joint_splines(t, q, 0.002)
    deviation = {}
    for delay in (0.062, 0.0):
        estimator = smoothing.JointStateWindow(window=32, delay=delay, cutoff=50.0, n_joints=1)
        t_e, _, q_d, q_dd = _stack(_run(estimator, t, q))
        _, ref_d, ref_dd = offline(t_e)
        deviation[delay] = (rms(q_d - ref_d) / rms(ref_d), rms(q_dd - ref_dd) / rms(ref_dd))
    assert deviation[0.062][0] < 0.002, f'half-window delay: q_d off by {deviation[0.062][0]:.2%} of RMS'
    assert deviation[0.062][1] < 0.02, f'half-window delay: q_dd off by {deviation[0.062][1]:.2%} of RMS'
    assert deviation[0.0][0] < 0.1, f'causal: q_d off by {deviation[0.0][0]:.2%} of RMS'
    assert deviation[0.0][1] == pytest.approx(1.0, abs=1e-6), f'causal: q_dd off by {deviation[0.0][1]:.2%}'
    assert deviation[0.0][0] > deviation[0.062][0]


def _matches_fresh_estimator(estimator, t, q):
    """The estimator holds only t[0] after a reset: fed t[1:], it must match a new one fed all of t."""
    fresh = smoothing.JointStateWindow(window=estimator.window, delay=estimator.delay, max_gap=estimator.max_gap,
                                       cutoff=estimator.cutoff, n_joints=estimator.n_joints)
    fresh.push(t[0], q[0])
    got = [estimator.push(tk, qk) for tk, qk in zip(t[1:], q[1:])]
    want = [fresh.push(tk, qk) for tk, qk in zip(t[1:], q[1:])]
    assert [g is None for g in got] == [w is None for w in want]
    assert any(g is not None for g in got)
    for g, w in zip(got, want):
        if g is not None:
            np.testing.assert_array_equal(np.r_[g.t, g.q, g.q_d, g.q_dd], np.r_[w.t, w.q, w.q_d, w.q_dd])


def _stream(n=40, t0=0.0):
    t = t0 + 0.004 * np.arange(n)
    return t, np.c_[np.sin(t), np.cos(t), t, t**2, -t, np.sin(2 * t), 0.03 + 0 * t]


@pytest.mark.parametrize('jump, reason', [(-1.0, 'backwards'), (0.5, 'gap')])
def test_online_resets_on_bad_time_and_keeps_working(jump, reason):
    estimator = smoothing.JointStateWindow(window=8, delay=0.008, max_gap=0.25)
    t, q = _stream()
    assert _run(estimator, t, q)
    assert estimator.resets == 0
    t2, q2 = _stream(t0=t[-1] + jump)
    assert estimator.push(t2[0], q2[0]) is None
    assert estimator.resets == 1
    assert reason in estimator.last_reset_reason
    assert len(estimator) == 1
    _matches_fresh_estimator(estimator, t2, q2)


def test_repeated_stamp_is_a_duplicate_or_a_correction_not_a_reset():
    t, q = _stream()
    estimator, reference = smoothing.JointStateWindow(window=8, delay=0.008), smoothing.JointStateWindow(window=8,
                                                                                                          delay=0.008)
    _run(estimator, t[:20], q[:20])
    _run(reference, t[:19], q[:19])
    assert estimator.add(t[19], q[19]) is smoothing.SampleOutcome.DUPLICATE and estimator.duplicates == 1
    corrected = q[19] + 1e-3
    assert estimator.add(t[19], corrected) is smoothing.SampleOutcome.RESTAMPED and estimator.restamped == 1
    reference.add(t[19], corrected)
    assert estimator.resets == 0 and len(estimator) == len(reference) == 8
    # The window now holds the corrected sample in place of the first: the same estimates as a stream that had it.
    got, want = _run(estimator, t[20:], q[20:]), _run(reference, t[20:], q[20:])
    assert len(got) == len(want) == 20
    np.testing.assert_array_equal(np.array([e.q_d for e in got]), np.array([e.q_d for e in want]))


@pytest.mark.parametrize('rate', [100.0, 1000.0, 5000.0])
def test_window_covers_its_span_at_any_rate(rate):
    # 32 samples at 5 kHz are 6 ms, less than the 20 ms delay: a count-only window would never answer.
    span, delay = 0.128, 0.02
    estimator = smoothing.JointStateWindow(window=32, delay=delay, cutoff=50.0, n_joints=1, span=span, capacity=2000)
    t = np.arange(0.0, 0.6, 1 / rate)
    q = chirp(t)[0][:, None]
    estimates = _run(estimator, t, q)
    covered = max(span, 31 / rate)
    first = int(np.flatnonzero(t - t[0] >= covered - 1e-9)[0])
    assert len(estimates) == t.size - first
    assert estimator.covered_span == pytest.approx(covered, abs=1.5 / rate)
    # Evaluated 20 ms back over the same stretch of motion, the velocity agrees with the analytic chirp rate.
    exact = chirp(np.array([estimates[-1].t]))[1][0]
    assert estimates[-1].q_d[0] == pytest.approx(exact, rel=0.02)


def test_full_capacity_answers_with_a_shorter_span():
    estimator = smoothing.JointStateWindow(window=8, delay=0.005, n_joints=1, span=1.0, capacity=50)
    t = np.arange(0.0, 0.2, 0.001)
    estimates = _run(estimator, t, np.sin(t)[:, None])
    assert len(estimates) == t.size - 49 and estimator.covered_span == pytest.approx(0.049)
    assert not estimator.short


def test_a_full_window_shorter_than_the_delay_says_so():
    estimator = smoothing.JointStateWindow(window=8, delay=0.02, n_joints=1, span=0.1, capacity=50)
    t = np.arange(0.0, 0.1, 1e-4)
    assert _run(estimator, t, np.sin(t)[:, None]) == []
    assert estimator.short and estimator.covered_span == pytest.approx(0.0049)


def test_online_gap_at_max_gap_is_accepted():
    estimator = smoothing.JointStateWindow(window=8, delay=0.0, max_gap=0.25)
    _run(estimator, *_stream(n=8))
    estimator.push(0.028 + 0.25, np.zeros(7))
    assert estimator.resets == 0


@pytest.mark.parametrize('bad_q, reason', [
    ([math.nan] + [0.0] * 6, 'non-finite'),
    ([math.inf] + [0.0] * 6, 'non-finite'),
    ([0.0] * 6, 'shape'),
    ([[0.0] * 7], 'shape'),
    (['a'] * 7, 'not numeric'),
])
def test_online_rejects_bad_samples_without_absorbing_them(bad_q, reason):
    estimator = smoothing.JointStateWindow(window=8, delay=0.008)
    t, q = _stream()
    reference = smoothing.JointStateWindow(window=8, delay=0.008)
    _run(estimator, t[:20], q[:20])
    _run(reference, t[:20], q[:20])
    assert estimator.push(t[20] - 0.001, bad_q) is None
    assert estimator.rejected == 1
    assert reason in estimator.last_reject_reason
    assert estimator.resets == 0
    got, want = _run(estimator, t[20:], q[20:]), _run(reference, t[20:], q[20:])
    assert len(got) == len(want) == 20
    np.testing.assert_array_equal(_stack(got)[3], _stack(want)[3])


def test_online_rejects_non_finite_time():
    estimator = smoothing.JointStateWindow()
    assert estimator.push(math.nan, np.zeros(7)) is None
    assert estimator.rejected == 1 and 'non-finite' in estimator.last_reject_reason
    assert len(estimator) == 0


def test_online_waits_for_a_full_window_spanning_the_delay():
    estimator = smoothing.JointStateWindow(window=5, delay=0.1)
    t = np.cumsum(np.r_[0.0, np.full(9, 0.01), np.full(10, 0.05)])
    q = np.c_[[np.sin(t)] * 7].T
    results = [estimator.push(tk, qk) for tk, qk in zip(t, q)]
    # Full from sample 4 on; first t - delay >= oldest at sample 11 (0.19 - 0.1 >= 0.07 s).
    assert [r is not None for r in results] == [k >= 11 for k in range(t.size)]


def test_online_ring_buffer_does_not_grow():
    estimator = smoothing.JointStateWindow(window=6, delay=0.0)
    t, q = _stream(n=100)
    _run(estimator, t, q)
    assert len(estimator) == 6
    assert estimator._t.size == 12 and estimator._q.shape == (12, 7)


def test_online_from_params():
    params = EstimationParams(window=16, delay=0.01, max_gap=0.1, online_cutoff=25.0)
    estimator = smoothing.JointStateWindow.from_params(params, n_joints=7)
    assert (estimator.window, estimator.delay, estimator.max_gap, estimator.cutoff) == (16, 0.01, 0.1, 25.0)
    assert estimator.smoothing_lam == pytest.approx((2 * np.pi * 25.0)**-4)


def test_parameter_file_estimation_block():
    estimation = load_params(default_params_path()).estimation
    assert estimation == EstimationParams(tolerance_pct=0.002, window=32, delay=0.02, max_gap=0.25,
                                          online_cutoff=50.0)


# --- bad arguments ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize('kwargs, name', [
    ({'window': 4}, 'window'),
    ({'window': 8.0}, 'window'),
    ({'window': True}, 'window'),
    ({'delay': -0.01}, 'delay'),
    ({'delay': math.nan}, 'delay'),
    ({'max_gap': 0.0}, 'max_gap'),
    ({'cutoff': 0.0}, 'cutoff'),
    ({'cutoff': math.inf}, 'cutoff'),
    ({'n_joints': 0}, 'n_joints'),
])
def test_online_bad_arguments(kwargs, name):
    with pytest.raises(ValueError, match=rf'^{name}='):
        smoothing.JointStateWindow(**kwargs)


@pytest.mark.parametrize('key, value', [
    ('online_cutoff', 0.0), ('online_cutoff', -5.0), ('online_cutoff', 'fast'),
    ('window', 4), ('window', 1001), ('window', 32.0),
])
def test_params_bad_values(key, value):
    with pytest.raises(ValueError, match=rf'estimation\.{key}='):
        EstimationParams(**{key: value})


T5 = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
Q5 = np.zeros((5, 2))


@pytest.mark.parametrize('call, name', [
    (lambda: smoothing.fit_joint_splines(T5[:, None], Q5, 0.002), 't'),
    (lambda: smoothing.fit_joint_splines(T5, Q5[:4], 0.002), 'q'),
    (lambda: smoothing.fit_joint_splines(T5, Q5[:, 0], 0.002), 'q'),
    (lambda: smoothing.fit_joint_splines(T5, np.where(np.eye(5, 2), np.nan, Q5), 0.002), r'q\[0, 0\]'),
    (lambda: smoothing.fit_joint_splines(np.r_[T5[:4], np.inf], Q5, 0.002), r't\[4\]'),
    (lambda: smoothing.fit_joint_splines(T5[::-1], Q5, 0.002), 't'),
    (lambda: smoothing.fit_joint_splines(T5, Q5, -1.0), 'tolerance_pct'),
    (lambda: smoothing.fit_joint_splines(T5, Q5, math.nan), 'tolerance_pct'),
    (lambda: smoothing.fit_joint_splines([0.0, 0.1, 0.1], Q5[:3], 0.002), 't'),
    (lambda: smoothing.spaps(np.r_[0.0, T5[1:3], T5[2:4]], Q5, 0.0), 't'),
    (lambda: smoothing.spaps(T5, Q5, [1.0, 2.0, 3.0]), 'tol'),
    (lambda: smoothing.spaps(T5, Q5, -1.0), 'tol'),
    (lambda: smoothing.spaps(T5, Q5, 0.0, weights=-np.ones(5)), 'w'),
    (lambda: smoothing.spaps(T5, Q5, 0.0, weights=np.ones(4)), 'w'),
    (lambda: smoothing.fit_joint_splines(T5, Q5, 0.0)(np.array([0.5])), r't\[0\]'),
])
def test_offline_bad_arguments(call, name):
    with pytest.raises(ValueError, match=rf'^{name}'):
        call()


def test_a_system_that_is_not_positive_definite_is_refused():
    # Negative weights with a large lam make the band's first pivot negative: the factorisation must stop there.
    t = np.linspace(0.0, 1.0, 8)
    with pytest.raises(np.linalg.LinAlgError, match='not positive definite'):
        smoothing.smoothing_spline_knots(t, np.zeros((8, 1)), 1.0, -smoothing.trapezoid_weights(t))
