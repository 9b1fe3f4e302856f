"""Benchmark of slip_guard_node's FollowJointTrajectory proxy: goal sent -> goal (its first point) at the controller.

    .venv/bin/python bench/bench_guard_action.py [--repeats 10]

The guard runs as its own process (the package's parameter file, its
default guard settings, on_unsafe retime); this process is the client and,
behind the guard, a controller that takes every goal and succeeds at once.
Timed per goal: from send_goal to the controller's goal callback, i.e. what
the guard adds before the arm can start. Two 10 s pick-and-place plans of
bench_plan.py: a safe one (4 legs of 2.5 s: the check only) and an unsafe
one (11 legs of 0.9 s, 9.9 s: check and toppra retiming). The first goal of
each is a warm-up and not counted.
"""

import argparse
import os
import statistics
import subprocess
import time

import numpy as np
from control_msgs.action import FollowJointTrajectory
from rclpy.action import ActionClient, ActionServer, GoalResponse

from bench_plan import FAST_LEG, pick_and_place
from msg_bridge.trajectory import trajectory_from_plan
from slip_monitor.commands.ros_session import RosSession
from slip_monitor.model.params import default_params_path

CONTROLLER = '/bench_guard_controller/follow_joint_trajectory'
GUARD = '/bench_guard/slip_guard/follow_joint_trajectory'
GOAL_S = 120.0


def latencies(session, client, arrivals, plan, repeats):
    """[s] send_goal -> the controller's goal callback, for repeats goals of plan (after one warm-up)."""
    goal = FollowJointTrajectory.Goal(trajectory=trajectory_from_plan(plan, 0))
    found = []
    for k in range(repeats + 1):
        arrivals.clear()
        began = time.perf_counter()
        sent = client.send_goal_async(goal)
        session.spin_until(lambda: arrivals, GOAL_S, 'the goal at the controller')
        if k:
            found.append(arrivals[0] - began)
        session.spin_until(sent.done, GOAL_S, 'the guard accepting')
        result = sent.result().get_result_async()
        session.spin_until(result.done, GOAL_S, 'the result')
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeats', type=int, default=10, help='goals timed per plan (default 10)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    print('uptime before:', subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip())
    arrivals = []

    def arrived(goal):
        arrivals.append(time.perf_counter())
        return GoalResponse.ACCEPT

    def execute(goal_handle):
        goal_handle.succeed()
        return FollowJointTrajectory.Result()

    with RosSession('bench_guard_action') as session:
        session.start(['slip_guard_node', '--ros-args', '-r', '__ns:=/bench_guard', '--params-file',
                       str(default_params_path()), '-p', f'guard.controller_action:={CONTROLLER}',
                       '-p', 'guard.on_unsafe:=retime'], output=subprocess.DEVNULL)
        ActionServer(session.node, FollowJointTrajectory, CONTROLLER, execute, goal_callback=arrived)
        client = ActionClient(session.node, FollowJointTrajectory, GUARD)
        session.wait_ready(client.server_is_ready, 'the guard')
        plans = {'safe, 10 s (check only)': pick_and_place(legs=4, leg=2.5),
                 f'unsafe, {11 * FAST_LEG:g} s (check and retiming)': pick_and_place(legs=11, leg=FAST_LEG)}
        print(f'goal sent -> goal at the controller, {args.repeats} goals each after one warm-up:')
        for name, plan in plans.items():
            found = np.array(latencies(session, client, arrivals, plan, args.repeats)) * 1e3
            print(f'  {name}: p50 {statistics.median(found):.0f} ms, p99 {np.percentile(found, 99):.0f} ms '
                  f'(min {found.min():.0f}, max {found.max():.0f})')
    print('uptime after:', subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip())


if __name__ == '__main__':
    main()
