"""Benchmark of the grasp model (issue 2 targets), on one core.

    taskset -c 0 .venv/bin/python bench/bench_model.py

Targets for a 20 s, 1 kHz multi-joint motion: direct mode >= 500x real time
(<= 40 ms), reference mode at h = 1 ms >= 10x real time (<= 2 s), the exact
wrench solver >= 20x faster per solve than OSQP. Also reports the per-sample
latency of analyze() with T = 1, which is what the online monitor pays.
"""

import time

import numpy as np

from slip_monitor.model import analyze, load_params
from slip_monitor.model.analysis import contact_wrenches
from slip_monitor.model.motion import arm_motion, direct_motion
from slip_monitor.model.params import default_params_path

DURATION, RATE = 20.0, 1000.0


def motion():
    """Six joints swinging at 0.2-0.4 Hz from rest, level gripper, q7 = 45.7 mm."""
    t = np.arange(0.0, DURATION, 1.0 / RATE)
    amplitude = np.array([0.3, 0.25, -0.3, 0.4, 0.35, 0.5])
    omega = 2 * np.pi * np.array([0.2, 0.3, 0.25, 0.35, 0.4, 0.3])
    q, qd, qdd = (np.zeros((t.size, 7)) for _ in range(3))
    q[:, :6] = 0.5 * amplitude * (1 - np.cos(omega * t[:, None]))
    qd[:, :6] = 0.5 * amplitude * omega * np.sin(omega * t[:, None])
    qdd[:, :6] = 0.5 * amplitude * omega**2 * np.cos(omega * t[:, None])
    q[:, 5] += np.deg2rad(-26.0)
    q[:, 6] = 45.7e-3
    return t, q, qd, qdd


def best_of(repeats, fn):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    params = load_params(default_params_path())
    t, q, qd, qdd = motion()
    n = t.size
    print(f'motion: {DURATION:g} s at {RATE:g} Hz = {n} samples, 7 joints')

    direct = best_of(5, lambda: analyze(t, q, qd, qdd, params, mode='direct'))
    print(f'direct mode     {direct * 1e3:8.1f} ms  {DURATION / direct:7.0f}x real time  (target >= 500x, <= 40 ms)')
    reference = best_of(1, lambda: analyze(t, q, qd, qdd, params, mode='reference'))
    print(f'reference mode  {reference * 1e3:8.1f} ms  {DURATION / reference:7.1f}x real time  '
          f'(h = {params.simulation.step * 1e3:g} ms; target >= 10x)')

    arm = arm_motion(q, qd, qdd, params.robot, params.gripper)
    obj = direct_motion(arm)
    result = analyze(t, q, qd, qdd, params)
    exact = best_of(5, lambda: contact_wrenches(arm, obj.p_wo, result.wrench, 'exact')) / n
    count = 2000
    sub = slice(0, count)
    arm_sub = arm_motion(q[sub], qd[sub], qdd[sub], params.robot, params.gripper)
    osqp = best_of(2, lambda: contact_wrenches(arm_sub, obj.p_wo[sub], result.wrench[sub], 'osqp')) / count
    print(f'exact solver    {exact * 1e6:8.2f} us/solve (batched over {n})')
    print(f'OSQP            {osqp * 1e6:8.2f} us/solve (warm-started, {count} samples)  '
          f'-> exact is {osqp / exact:.0f}x faster (target >= 20x)')

    single = []
    for k in range(0, 2000):
        s = slice(k, k + 1)
        start = time.perf_counter()
        analyze(t[s], q[s], qd[s], qdd[s], params)
        single.append(time.perf_counter() - start)
    single = np.array(single[100:]) * 1e3
    print(f'analyze, T = 1  p50 {np.percentile(single, 50):.3f} ms  p99 {np.percentile(single, 99):.3f} ms  '
          f'max {single.max():.3f} ms  (one sample, direct mode, exact solver)')


if __name__ == '__main__':
    main()
