"""The physics cell's real-time factor, and the closed loop's latency from a joint sample to the gripper command.

    .venv/bin/python bench/bench_cell.py                 # both parts
    .venv/bin/python bench/bench_cell.py --no-loop       # the real-time factor only

Real-time factor: simulated / wall seconds of the cell at its 0.5 ms step
with the arm, the pads and the ball in contact, over the 14 s vertical sine
of test/test_cell.py (0.1 m, 0.5 -> 3 Hz, q7 = 45.70 mm: held until 10.6 s,
then sliding): once the bare Cell.step on precomputed palm poses, once
CellPlayer as sim_cell_node runs it (plan interpolation and batched forward
kinematics included).

Loop latency: sim_cell_node (real time, /clock), slip_monitor_node and
grip_controller_node as separate processes over DDS, the closed-loop motion
of slip-monitor closed-loop. This process records the wall arrival of each
joint_states sample, of each ~/grip_advice (stamped with its sample's time
minus estimation.delay) and of each gripper command. Leg 1: joint sample ->
the advice it caused; leg 2: that advice -> the next gripper command (the
controller answers each advice at once); end to end = leg 1 + leg 2, all
measured on this reader's side (two or three DDS hops each), over the advice
that arrives after the motion was sent.
"""

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from slip_monitor.experiments.synthetic import UpDownMotion, updown_chirp  # noqa: E402
from slip_monitor.model import load_params  # noqa: E402
from slip_monitor.model.params import default_params_path  # noqa: E402
from slip_monitor.sim.cell import Cell  # noqa: E402
from slip_monitor.sim.motion import palm_poses, simulate  # noqa: E402
from slip_monitor.sim.player import CellPlayer  # noqa: E402
from slip_monitor.sim.settings import CellSettings  # noqa: E402
from slip_monitor.sim.trajectory import TrajectoryPoints  # noqa: E402

PARAMS = load_params(default_params_path())
SETTINGS = CellSettings.defaults()
GAP = 0.0457


def sine_motion():
    motion = UpDownMotion(amplitude=0.2, f_start=0.5, f_end=3.0, oscillation=12.0,
                          sample_period=SETTINGS.timestep, finger_gap=GAP)
    return updown_chirp(motion, PARAMS.robot)


def real_time_factor():
    t, q = sine_motion()
    poses = palm_poses(q, PARAMS.robot)
    cell = Cell(PARAMS, SETTINGS, poses[0], GAP)
    start = time.perf_counter()
    run = simulate(cell, poses)
    wall = time.perf_counter() - start
    print(f'Cell.step on precomputed poses: {run.t[-1]:.2f} s simulated in {wall:.2f} s wall: '
          f'real-time factor {run.t[-1] / wall:.2f} ({wall / run.t.size * 1e6:.0f} us a step); '
          f'first slide {run.first_slide:.4f} s, palm tracking error max {run.tracking_error.max() * 1e6:.0f} um')
    player = CellPlayer(PARAMS, SETTINGS, q[0, :6], GAP, 0.004)
    plan_step = 40            # points every 20 ms, with velocities and accelerations: quintic between
    h = SETTINGS.timestep
    qd = np.gradient(q[:, :6], h, axis=0)
    points = TrajectoryPoints(start=0.0, times=t[plan_step::plan_step], positions=q[plan_step::plan_step, :6],
                              velocities=qd[plan_step::plan_step],
                              accelerations=np.gradient(qd, h, axis=0)[plan_step::plan_step])
    player.follow(points)
    start = time.perf_counter()
    samples = 0
    for tick_end in np.arange(0.002, t[-1], 0.002):   # sim_cell_node's 2 ms ticks
        samples += len(player.advance(tick_end))
    wall = time.perf_counter() - start
    print(f'CellPlayer (sim_cell_node\'s loop, 250 Hz samples): {player.cell.t:.2f} s simulated in {wall:.2f} s '
          f'wall: real-time factor {player.cell.t / wall:.2f}; {samples} samples; first slide '
          f'{player.cell.first_slide:.4f} s')


def loop_latency():
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    from msg_bridge.trajectory import joint_trajectory_message
    from slip_monitor.commands.closed_loop import motion, SCENARIOS
    from slip_monitor.commands.ros_session import READY_CAP, RosSession
    from slip_monitor.joints import stamp_to_ns

    namespace = f'/bench_cell_{os.getpid()}'
    ros = ['--ros-args', '-r', f'__ns:={namespace}']
    delay_ns = round(PARAMS.estimation.delay * 1e9)
    gap = 0.04765
    samples, advice, commands = {}, [], []
    with RosSession('bench_cell', namespace=namespace, step=0.01) as session:
        for command in (['sim_cell_node', *ros, '-p', f'sim_cell.initial_gap:={gap!r}'],
                        ['slip_monitor_node', *ros, '-p', 'use_sim_time:=true'],
                        ['grip_controller_node', *ros, '-r', 'grip_advice:=slip_monitor/grip_advice',
                         '-p', 'use_sim_time:=true']):
            session.start(command)
        node = session.node
        node.create_subscription(JointState, 'joint_states',
                                 lambda m: samples.setdefault(stamp_to_ns(m.header.stamp), time.perf_counter()), 5000)
        node.create_subscription(JointState, 'slip_monitor/grip_advice',
                                 lambda m: advice.append((stamp_to_ns(m.header.stamp), time.perf_counter())), 5000)
        node.create_subscription(JointTrajectory, 'gripper/joint_trajectory',
                                 lambda m: commands.append(time.perf_counter()), 5000)
        plan = node.create_publisher(JointTrajectory, 'joint_trajectory', 10)
        session.wait_ready(lambda: samples and advice and commands and plan.get_subscription_count(), 'the nodes')
        t_plan, q_plan, qd_plan, qdd_plan = motion(gap, 2.5, 0.1)
        # closed-loop's run (b) lead: the same three nodes, no guard to check the plan first.
        start = max(samples) + round(SCENARIOS['b'].plan_lead * 1e9)
        sent = time.perf_counter()
        plan.publish(joint_trajectory_message(start, [f'joint_{i}' for i in range(1, 7)], t_plan[1:], q_plan[1:],
                                              qd_plan[1:], qdd_plan[1:]))
        end = start + round((t_plan[-1] + 0.5) * 1e9)
        session.spin_until(lambda: max(samples) >= end, READY_CAP, 'the motion to end')
    commands = np.array(commands)
    leg1, leg2 = [], []
    for stamp_ns, arrival in advice:
        sample = samples.get(stamp_ns + delay_ns)
        if arrival < sent:      # start-up: the controller may not have been listening yet
            continue
        later = commands[commands >= arrival]
        if sample is None or not later.size:
            continue
        leg1.append(arrival - sample)
        leg2.append(later[0] - arrival)
    leg1, leg2 = np.array(leg1) * 1e3, np.array(leg2) * 1e3
    total = leg1 + leg2
    print(f'loop latency over {total.size} advice messages ({len(samples)} joint samples):')
    for name, values in (('joint sample -> advice', leg1), ('advice -> gripper command', leg2),
                         ('joint sample -> gripper command', total)):
        print(f'  {name:32s} p50 {np.percentile(values, 50):6.1f} ms  p99 {np.percentile(values, 99):6.1f} ms  '
              f'max {values.max():6.1f} ms')


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--no-loop', action='store_true', help='skip the loop latency (ROS)')
    args = parser.parse_args()
    real_time_factor()
    if not args.no_loop:
        loop_latency()
    return 0


if __name__ == '__main__':
    sys.exit(main())
