"""Online joint-derivative estimator: accuracy versus delay and window, and cost per sample.

Run: .venv/bin/python bench/bench_smoothing.py

A 0.3 rad sinusoid whose frequency rises 0.5 -> 3 Hz over 10 s, sampled at
250 Hz (EGM) with 1e-5 rad noise, fed sample by sample to JointStateWindow
(smoothing from the parameter file's online_cutoff unless --cutoff). Errors
are RMS against the analytic q_d, q_dd at each estimate's time; the offline
spaps fit (tolerance_pct from the parameter file) and np.gradient are the
yardsticks. Cost: 7 joints, 32-sample window, time.perf_counter per push.
"""

import argparse
import time

import numpy as np

from slip_monitor.model import smoothing
from slip_monitor.model.params import default_params_path, load_params

RATE = 250.0      # Hz
DURATION = 10.0   # s
NOISE = 1e-5      # rad


def chirp(t, amplitude=0.3, f0=0.5, f1=3.0):
    phase = 2 * np.pi * (f0 * t + (f1 - f0) * t**2 / (2 * DURATION))
    omega = 2 * np.pi * (f0 + (f1 - f0) * t / DURATION)
    omega_d = 2 * np.pi * (f1 - f0) / DURATION
    return (amplitude * np.sin(phase), amplitude * np.cos(phase) * omega,
            -amplitude * np.sin(phase) * omega**2 + amplitude * np.cos(phase) * omega_d)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def online_errors(t, q, window, delay, cutoff):
    estimator = smoothing.JointStateWindow(window=window, delay=delay, cutoff=cutoff, n_joints=1)
    estimates = [e for e in (estimator.push(tk, qk) for tk, qk in zip(t, q)) if e is not None]
    t_e = np.array([e.t for e in estimates])
    _, q_d, q_dd = chirp(t_e)
    return (rms(np.array([e.q_d[0] for e in estimates]) - q_d),
            rms(np.array([e.q_dd[0] for e in estimates]) - q_dd))


def push_cost(window, cutoff, n_samples=20000):
    """Per-push wall time [us] for 7 joints, after the window has filled."""
    t = np.arange(n_samples) / RATE
    q = np.column_stack([chirp(t)[0] * (1 + 0.1 * j) for j in range(7)])
    estimator = smoothing.JointStateWindow(window=window, delay=0.02, cutoff=cutoff, n_joints=7)
    cost = np.empty(n_samples)
    for k in range(n_samples):
        start = time.perf_counter()
        estimator.push(t[k], q[k])
        cost[k] = time.perf_counter() - start
    return cost[window:] * 1e6


def main():
    estimation = load_params(default_params_path()).estimation
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--cutoff', type=float, default=estimation.online_cutoff, help='online cutoff [Hz]')
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    t = np.arange(0.0, DURATION, 1 / RATE)
    q_true, q_d, q_dd = chirp(t)
    q = (q_true + NOISE * rng.standard_normal(t.size))[:, None]
    print(f'chirp 0.5-3 Hz, 0.3 rad, {RATE:g} Hz, noise {NOISE:g} rad; '
          f'RMS of truth: q_d {rms(q_d):.3f} rad/s, q_dd {rms(q_dd):.2f} rad/s^2')

    fit = smoothing.fit_joint_splines(t, q, estimation.tolerance_pct)
    _, s_d, s_dd = fit(t)
    fd_d = np.gradient(q[:, 0], t)
    print(f'offline spaps {estimation.tolerance_pct:g} %: q_d {rms(s_d[:, 0] - q_d):.4f}, '
          f'q_dd {rms(s_dd[:, 0] - q_dd):.3f}  (lam {fit.smoothing_lam[0]:.3g} s^4, '
          f'like cutoff {fit.smoothing_lam[0]**-0.25 / (2 * np.pi):.0f} Hz)')
    print(f'np.gradient (non-causal):  q_d {rms(fd_d - q_d):.4f}, q_dd {rms(np.gradient(fd_d, t) - q_dd):.3f}')

    delays = (0.0, 0.01, 0.02, 0.04)
    print(f'\nonline, cutoff {args.cutoff:g} Hz: RMS error q_d [rad/s] / q_dd [rad/s^2]')
    print('window  ' + ''.join(f'{f"delay {d * 1e3:g} ms":>22}' for d in delays))
    for window in (16, 32, 64):
        cells = [online_errors(t, q, window, delay, args.cutoff) for delay in delays]
        print(f'{window:>6}  ' + ''.join(f'{f"{e_d:.4f} / {e_dd:.3f}":>22}' for e_d, e_dd in cells))

    print('\nonline, window 32, delay 20 ms: RMS error q_d / q_dd versus cutoff')
    for cutoff in (10.0, 20.0, 30.0, 50.0, 80.0):
        e_d, e_dd = online_errors(t, q, 32, 0.02, cutoff)
        print(f'{cutoff:>6g} Hz  {e_d:.4f} / {e_dd:.3f}')

    cost = push_cost(32, args.cutoff)
    print(f'\ncost per push, 7 joints, window 32: mean {cost.mean():.0f} us, p99 {np.percentile(cost, 99):.0f} us, '
          f'max {cost.max():.0f} us over {cost.size} pushes (target <= 300 us)')


if __name__ == '__main__':
    main()
