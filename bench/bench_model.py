"""Benchmark of the grasp model, on one core, this tree against an earlier commit in the same run.

    taskset -c 0 .venv/bin/python bench/bench_model.py [--before REV] [--objects]

Targets for a 20 s, 1 kHz multi-joint motion: direct mode >= 500x real time
(<= 40 ms), reference mode at h = 1 ms >= 10x real time (<= 2 s); one sample
(analyze with T = 1, what the online monitor pays) p99 <= 100 us; the exact
wrench solver >= 20x faster per solve than OSQP. "before" runs the same
public calls (load_params, analyze) on REV's slip_monitor (git archive into a
temporary directory, a subprocess with that on PYTHONPATH), so both columns
see the same machine load. --objects: only the thesis's ball against a rigid box held off
its CoM (full tensor, set force, exact limit), measured in turn; the box must stay within 10 %.
"""

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

import numpy as np

DURATION, RATE = 20.0, 1000.0
SINGLE_SAMPLES, SINGLE_WARMUP = 2000, 100
ROOT = Path(__file__).resolve().parents[1]
BEFORE_REV = '3081b5a'  # the model before issue 13 (DH chain, scalar RK4 stages)


def motion(n_arm=6, level_q6=True, rest=None):
    """Arm joints swinging at 0.2-0.4 Hz from rest about `rest`, finger gap 45.7 mm; t (T,), q, qd, qdd (T, n + 1)."""
    t = np.arange(0.0, DURATION, 1.0 / RATE)
    amplitude = np.resize([0.3, 0.25, -0.3, 0.4, 0.35, 0.5], n_arm)
    omega = 2 * np.pi * np.resize([0.2, 0.3, 0.25, 0.35, 0.4, 0.3], n_arm)
    q, qd, qdd = (np.zeros((t.size, n_arm + 1)) for _ in range(3))
    q[:, :n_arm] = 0.5 * amplitude * (1 - np.cos(omega * t[:, None]))
    qd[:, :n_arm] = 0.5 * amplitude * omega * np.sin(omega * t[:, None])
    qdd[:, :n_arm] = 0.5 * amplitude * omega**2 * np.cos(omega * t[:, None])
    if rest is not None:
        q[:, :n_arm] += rest
    if level_q6:
        q[:, 5] += np.deg2rad(-26.0)
    q[:, -1] = 45.7e-3
    return t, q, qd, qdd


def best_of(repeats, fn):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def measure(params, t, q, qd, qdd, single):
    """Direct and reference mode over the whole motion [s], and one-sample latencies [s] with `single`."""
    from slip_monitor.model import analyze
    direct = best_of(5, lambda: analyze(t, q, qd, qdd, params, mode='direct'))
    reference = best_of(1, lambda: analyze(t, q, qd, qdd, params, mode='reference'))
    latencies = []
    for k in range(SINGLE_SAMPLES):
        start = time.perf_counter()
        single(k)
        latencies.append(time.perf_counter() - start)
    return {'direct': direct, 'reference': reference, 'single': latencies[SINGLE_WARMUP:]}


def measure_thesis_setup():
    """The IRB 140 set-up through the public API that every version has."""
    from slip_monitor.model import analyze, load_params
    from slip_monitor.model.params import default_params_path
    params = load_params(default_params_path())
    t, q, qd, qdd = motion()
    return measure(params, t, q, qd, qdd, lambda k: analyze(t[k:k + 1], q[k:k + 1], qd[k:k + 1], qdd[k:k + 1], params))


def measure_before(rev):
    """measure_thesis_setup() on `rev`'s tree, in a subprocess; None when git cannot give it.

    package.xml comes along: it marks the source tree that share.py finds config/ in.
    """
    with tempfile.TemporaryDirectory(prefix='bench_model_before_') as tree:
        archive = subprocess.run(['git', '-C', str(ROOT), 'archive', rev, 'slip_monitor', 'config', 'package.xml'],
                                 capture_output=True, check=False)
        if archive.returncode != 0:
            print(f'before: git archive {rev} failed: {archive.stderr.decode().strip()}')
            return None
        subprocess.run(['tar', '-x', '-C', tree], input=archive.stdout, check=True)
        env = dict(os.environ, PYTHONPATH=tree)
        out = subprocess.run([sys.executable, __file__, '--measure-only'], env=env, capture_output=True,
                             check=True, cwd=tree)
        return json.loads(out.stdout)


def one_sample(analyze_sample, params, t, q, qd, qdd):
    """analyze_sample on sample k, as a function of k."""
    return lambda k: analyze_sample(q[k], qd[k], qdd[k], params, t[k])


def row(label, numbers):
    single = np.asarray(numbers['single']) * 1e6
    direct, reference = numbers['direct'], numbers['reference']
    return (f'{label:24s} {direct * 1e3:8.1f} ms {DURATION / direct:6.0f}x   {reference * 1e3:8.1f} ms '
            f'{DURATION / reference:6.1f}x   {np.percentile(single, 50):7.1f} {np.percentile(single, 99):7.1f} '
            f'{single.max():8.1f}')


def solver_lines():
    from slip_monitor.model import analyze, load_params
    from slip_monitor.model.analysis import contact_wrenches
    from slip_monitor.model.motion import arm_motion, direct_motion
    from slip_monitor.model.params import default_params_path
    params = load_params(default_params_path())
    t, q, qd, qdd = motion()
    n = t.size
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


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--before', default=BEFORE_REV, help=f'commit to compare with (default {BEFORE_REV})')
    parser.add_argument('--measure-only', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--objects', action='store_true',
                        help='only the ball against the off-centre box, interleaved (target: within 10 %%)')
    args = parser.parse_args()
    if args.measure_only:
        print(json.dumps(measure_thesis_setup()))
        return
    import dataclasses

    from slip_monitor.model import analyze_sample, load_params, robot_model
    from slip_monitor.model.analysis import warm_up
    from slip_monitor.model.params import default_params_path, GripForceParams, GripperParams, ObjectParams, RobotParams

    thesis = load_params(default_params_path())
    franka = dataclasses.replace(
        thesis, robot=RobotParams(source='urdf_file', urdf_file=str(ROOT / 'urdf' / 'franka_like.urdf')),
        gripper=GripperParams(finger_links=('panda_leftfinger', 'panda_rightfinger'),
                              finger_joints=('panda_finger_joint1', 'panda_finger_joint2'),
                              squeeze_axis_1=(0.0, -1.0, 0.0), squeeze_axis_2=(0.0, 1.0, 0.0),
                              approach_axis=(0.0, 0.0, 1.0), contact_offset=0.045))
    urdf = dataclasses.replace(thesis, robot=RobotParams(source='urdf_file',
                                                         urdf_file=str(ROOT / 'urdf' / 'irb140_pg70.urdf')))
    franka_rest = np.array([0.0, 0.0, 0.0, -np.pi / 2, 0.0, np.pi / 2, np.pi / 4])
    # The thesis's arm holding a rigid box off its CoM: full tensor, lever arm, set force, exact limit.
    box = dataclasses.replace(
        thesis, object=ObjectParams(mass=0.5, inertia='tensor', tensor=(4e-3, 3e-3, 2.5e-3, 4e-4, -3e-4, 2e-4),
                                    width=0.05, com_offset=(0.03, 0.0, 0.04)),
        gripper=dataclasses.replace(thesis.gripper, grip_force=GripForceParams(source='constant', force=40.0)),
        friction=dataclasses.replace(thesis.friction, limit='limit_surface'))
    if args.objects:
        object_comparison(thesis, box)
        return
    print(f'motion: {DURATION:g} s at {RATE:g} Hz = {int(DURATION * RATE)} samples; one sample = analyze, T = 1 '
          '(before) or analyze_sample (after), direct mode, exact solver')
    print(f'{"":24s} {"direct mode":>18s}   {"reference mode":>18s}   {"one sample [us]":>24s}')
    print(f'{"":24s} {"(>= 500x)":>18s}   {"(>= 10x, h = 1 ms)":>18s}   {"p50":>7s} {"p99":>7s} {"max":>8s}'
          '  (p99 <= 100)')
    before = measure_before(args.before)
    if before is not None:
        print(row(f'IRB 140 DH, {args.before}', before))
    for label, params, setup in (('IRB 140 DH, this tree', thesis, motion()),
                                 ('IRB 140 DH, box off CoM', box, motion()),
                                 ('IRB 140 URDF', urdf, motion()),
                                 ('Franka-like URDF', franka, motion(7, level_q6=False, rest=franka_rest))):
        t, q, qd, qdd = setup
        robot_model(params.robot, params.gripper)  # built once, as a node does at start-up
        warm_up(params)  # compiled code loaded (or compiled) before the clock starts, as a node does
        print(row(label, measure(params, t, q, qd, qdd, one_sample(analyze_sample, params, t, q, qd, qdd))))
    online_reference_line(thesis)
    solver_lines()


def object_comparison(ball, box, rounds=5):
    """The thesis's ball against the off-centre box on the same motion, the two measured in turn each round.

    Per object the best direct-mode run over the motion and the median one-sample time of each round;
    the best round of each is printed, and the box's ratio to the ball (target <= 1.1).
    """
    from slip_monitor.model import analyze, analyze_sample
    from slip_monitor.model.analysis import warm_up
    t, q, qd, qdd = motion()
    batch, single = {'ball': [], 'box': []}, {'ball': [], 'box': []}
    for params in (ball, box):
        warm_up(params)
    for _ in range(rounds):
        for name, params in (('ball', ball), ('box', box)):
            batch[name].append(best_of(3, lambda params=params: analyze(t, q, qd, qdd, params, mode='direct')))
            sample = one_sample(analyze_sample, params, t, q, qd, qdd)
            latencies = []
            for k in range(SINGLE_SAMPLES // 4):
                start = time.perf_counter()
                sample(k)
                latencies.append(time.perf_counter() - start)
            single[name].append(float(np.median(latencies)))
    for name in ('ball', 'box'):
        print(f'{name:5s} direct mode {min(batch[name]) * 1e3:7.1f} ms   one sample p50 '
              f'{min(single[name]) * 1e6:6.1f} us')
    print(f'box / ball: direct {min(batch["box"]) / min(batch["ball"]):.3f}, one sample '
          f'{min(single["box"]) / min(single["ball"]):.3f} (target <= 1.1)')


def online_reference_line(params):
    """OnlineGrasp in reference mode on the motion at RATE: per-sample add + answer, after the window fills."""
    from slip_monitor.live.samples import Sample
    from slip_monitor.model.online import OnlineGrasp
    t, q, _, _ = motion()
    online = OnlineGrasp(params, mode='reference')
    latencies = []
    for k in range(SINGLE_SAMPLES):
        start = time.perf_counter()
        step = online.push(Sample(stamp_ns=round(t[k] * 1e9), q=q[k], grasp=''))
        if step.result is not None:
            latencies.append(time.perf_counter() - start)
    single = np.asarray(latencies[SINGLE_WARMUP:]) * 1e6
    print(f'online reference mode, one sample (add + estimate + RK4 step): p50 {np.percentile(single, 50):.1f} '
          f'p99 {np.percentile(single, 99):.1f} max {single.max():.1f} us ({single.size} answers)')


if __name__ == '__main__':
    main()
