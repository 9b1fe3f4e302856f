"""Benchmark of the planning tools: check_plan, grip needed, toppra retiming; retimed vs uniformly scaled durations.

    .venv/bin/python bench/bench_plan.py [--write-pick-and-place data/plans/pick_and_place_SYNTHETIC.yaml]

Timings on a 10 s plan (the pick-and-place below, there and back twice):
check_plan (adaptive, and on the full 1 ms grid), the grip needed (bisection on the full model),
toppra on 500 grid points (both passes, constraint set-up included) and the
whole retiming with its verification on the written plan. Then, for three
plans, the duration of the plan, of its uniform scaling (smallest k with
every Q_i <= target within the joint limits) and of its time-optimal
retiming, with the retiming's max Q_i as the controller interpolates it.
"""

import argparse
import math
from pathlib import Path
import statistics
import subprocess
import time

import numpy as np

from slip_monitor.logs.plan_file import read_plan, write_plan
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path
from slip_monitor.planning.assess import joint_map, retime_with_settings
from slip_monitor.planning.check import check_motion, check_plan, grip_needed, plan_motion
from slip_monitor.planning.plan import evaluate_plan, make_plan
from slip_monitor.planning.retime import JointLimits, RetimingProblem, time_law, uniform_scaling
from slip_monitor.settings import GuardSettings, node_defaults

ROOT = Path(__file__).resolve().parents[1]
LEVEL_Q6 = math.radians(-26.0)
NAMES = [f'joint_{i}' for i in range(1, 7)]
# Pick (gripper low over the table), lift, transfer, approach, place; 6 joints, q6 turning the object.
PICK_AND_PLACE = np.array([
    [-0.60, 0.30, 0.25, 0.00, -0.55, LEVEL_Q6],
    [-0.55, 0.10, 0.20, 0.05, -0.30, LEVEL_Q6 + 0.1],
    [0.00, -0.05, 0.10, 0.30, -0.05, LEVEL_Q6 + 0.6],
    [0.55, 0.10, 0.20, 0.05, -0.30, LEVEL_Q6 + 1.1],
    [0.60, 0.30, 0.25, 0.00, -0.55, LEVEL_Q6 + 1.2],
])
# Fractions of one leg's duration at which the arm passes them.
PICK_AND_PLACE_PHASE = np.array([0.0, 0.18, 0.5, 0.82, 1.0])


# The compared pick-and-place is fast enough to need more grip than the target allows.
FAST_LEG = 0.9


def pick_and_place(legs=1, leg=2.5):
    """A rest-to-rest pick-and-place (there, back, there, ...), leg [s] each, with positions, velocities, accelerations.

    Via points get central-difference velocities and accelerations (what a
    spline planner would write); the controller interpolates quintics.
    """
    times, points = [leg * PICK_AND_PLACE_PHASE], [PICK_AND_PLACE]
    for k in range(1, legs):
        times.append(times[-1][-1] + leg * PICK_AND_PLACE_PHASE[1:])
        points.append((PICK_AND_PLACE if k % 2 == 0 else PICK_AND_PLACE[::-1])[1:])
    t, q = np.concatenate(times), np.concatenate(points)
    qd = np.gradient(q, t, axis=0)
    qdd = np.gradient(qd, t, axis=0)
    rest = np.arange(legs + 1) * (len(PICK_AND_PLACE) - 1)
    qd[rest] = 0.0
    qdd[rest] = 0.0
    return make_plan(NAMES, t, q, qd, qdd)


def stroke(plan, start, end, step=0.01, search=0.1):
    """A stretch of a (positions-only) plan as a quintic plan every step [s], from rest to rest.

    Cut at the slowest instants within `search` of start and end [s]; the
    plan's smoothed positions, velocities and accelerations are written (what
    a spline planner sends), with the creep of a stopped robot's spline set
    to rest at the two ends.
    """
    t = np.arange(start - search, end + search, 1e-3)
    _, qd, _ = evaluate_plan(plan, t)
    speed = np.max(np.abs(qd), axis=1)
    near_start, near_end = t < start + search, t > end - search
    t0 = t[near_start][np.argmin(speed[near_start])]
    t1 = t[near_end][np.argmin(speed[near_end])]
    times = np.linspace(t0, t1, int(round((t1 - t0) / step)) + 1)
    q, qd, qdd = evaluate_plan(plan, times)
    qd[[0, -1]] = qdd[[0, -1]] = 0.0
    return make_plan(plan.joint_names, times - t0, q, qd, qdd)


def timed(function, repeats):
    durations = []
    for _ in range(repeats):
        began = time.perf_counter()
        answer = function()
        durations.append(time.perf_counter() - began)
    return statistics.median(durations), answer


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--write-pick-and-place', type=Path, metavar='YAML',
                        help='also write the fast one-leg pick-and-place plan here')
    args = parser.parse_args()
    print('uptime before:', subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip())
    params = load_params(default_params_path())
    settings = GuardSettings(**node_defaults('guard'))
    joints = joint_map(settings)
    limits = JointLimits(settings.velocity_limits, settings.acceleration_limits)
    gap, target = settings.finger_gap, settings.target
    if args.write_pick_and_place:
        write_plan(args.write_pick_and_place, pick_and_place(leg=FAST_LEG))
        text = args.write_pick_and_place.read_text()
        args.write_pick_and_place.write_text(
            f'# SYNTHETIC plan made by bench/bench_plan.py: a 6-joint pick-and-place of the IRB 140 in {FAST_LEG:g} s, '
            'rest to rest,\n# central-difference velocities and accelerations at the via points (not a measurement)\n'
            + text)
        print(f'wrote {args.write_pick_and_place}')

    long_plan = pick_and_place(legs=4)
    import toppra  # noqa: F401 (its import, about a second, is not part of the retiming)
    print(f'\n10 s plan: 6-joint pick-and-place there and back twice, {long_plan.duration:.2f} s, '
          f'{long_plan.n_points} points, gap {gap * 1e3:.2f} mm, target Q_i <= {target:g}')
    seconds, check = timed(lambda: check_plan(long_plan, params, gap=gap, target=target, joints=joints), 5)
    print(f'check_plan (adaptive grid, {check.t.size} samples): {seconds * 1e3:.1f} ms (median of 5); '
          f'verdict {check.verdict}, peak Q_{check.peak_contact} = {check.peak_quality:.3f} at {check.peak_time:.3f} s')
    seconds, full = timed(lambda: check_motion(plan_motion(long_plan, joints, gap), params, target), 5)
    print(f'the same on the full 1 ms grid ({full.t.size} samples): {seconds * 1e3:.1f} ms (median of 5); '
          f'peak Q_{full.peak_contact} = {full.peak_quality:.3f} at {full.peak_time:.3f} s')
    motion = full.motion
    seconds, grip = timed(lambda: grip_needed(motion, params, target, settings.min_gap), 3)
    print(f'grip needed on the {motion.t.size} samples of the 1 ms grid: {seconds * 1e3:.1f} ms (median of 3); '
          f'gap {grip.gap * 1e3:.3f} mm, '
          f'F_ob {grip.grip_force:.3f} N, {grip.evaluations} model samples')
    values, rates, _ = evaluate_plan(long_plan, motion.t)
    velocity, acceleration = limits.for_plan(long_plan, joints)
    problem = RetimingProblem(t=motion.t, values=values, rates=rates, plan=long_plan, joints=joints, gap=gap,
                              hold=None, params=params, target=target, velocity=velocity, acceleration=acceleration,
                              grid_points=settings.grid_points, sides=settings.polygon_sides,
                              smoothing=settings.smoothing)
    seconds, _ = timed(lambda: time_law(problem), 3)
    print(f'toppra retiming on {settings.grid_points} grid points (both passes, grasp rows, smoothing): '
          f'{seconds * 1e3:.0f} ms (median of 3)')
    seconds, retimed = timed(lambda: retime_with_settings(long_plan, params, settings, gap, target), 1)
    print(f'whole retiming with the written plan verified as executed: {seconds * 1e3:.0f} ms; '
          f'{retimed.duration:.3f} s, {retimed.points} points, max Q_i {retimed.max_quality:.4f}, '
          f'verified {retimed.verified}')

    ud7 = read_plan(ROOT / 'data' / 'experiments' / 'UD-7.csv', settings.joint_names, settings.gripper_joint)
    t5 = read_plan(ROOT / 'data' / 'experiments' / 'T-5.csv', settings.joint_names, settings.gripper_joint)
    cases = [('UD-7 fastest stroke (12.7-13.4 s of the log)', stroke(ud7, 12.7, 13.4)),
             ('T-5 throw (0.7-2.4 s of the log)', stroke(t5, 0.7, 2.4)),
             (f'6-joint pick-and-place in {FAST_LEG:g} s', pick_and_place(leg=FAST_LEG))]
    print(f'\n{"plan":46s} {"plan s":>7s} {"k":>6s} {"scaled s":>9s} {"retimed s":>9s} {"ratio":>6s} '
          f'{"max Q_i":>8s} verified')
    for name, plan in cases:
        plan_gap = None if joints.has_gap(plan) else gap
        motion = plan_motion(plan, joints, plan_gap)
        scaling = uniform_scaling(motion, params, target, limits)
        retimed = retime_with_settings(plan, params, settings, plan_gap, target)
        print(f'{name:46s} {plan.duration:7.3f} {scaling.k:6.3f} {scaling.duration:9.3f} {retimed.duration:9.3f} '
              f'{retimed.duration / scaling.duration:6.3f} {retimed.max_quality:8.4f} {retimed.verified}')
    print('\nuptime after:', subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip())


if __name__ == '__main__':
    main()
