"""``slip-monitor closed-loop``: one motion that loses the ball at the nominal grip, open loop and closed loop.

Each run starts its own processes over DDS, in namespace
/closed_loop_<run>: ``sim_cell_node`` (the physics, driving /clock),
``slip_monitor_node`` (on sim time, reading the finger gap from
joint_states) and, in run (b), ``grip_controller_node`` on the monitor's
``~/grip_advice``. This process sends the motion to the cell as a
JointTrajectory and records the cell's joint_states and ground truth, the
monitor's ``~/state`` and the gripper commands.

The motion: the level gripper moved up and down at ``--frequency`` with an
amplitude that ramps up, holds and ramps down (slip_monitor.experiments.
synthetic's up-down motion). At the nominal gap its upward accelerations
exceed what friction holds, so in run (a) the ball slides and drops. In run
(b) the advice narrows the gap while the amplitude is still growing, long
before the peaks that would make the ball slip.

Run (c) adds ``slip_guard_node`` tapping the plan, and the grip controller
acts on the guard's early ``~/grip_advice`` (from its forecast) instead of
the monitor's; in run (d) the plan goes to the guard with ``guard.retime``
and the cell runs its ``~/plan_safe`` (remapped onto the cell's
``joint_trajectory``, as onto a controller), at the nominal grip.
"""

from dataclasses import dataclass
import json
import math
import os
from pathlib import Path

import numpy as np
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from msg_bridge.grasp_outputs import read_state
from msg_bridge.trajectory import joint_trajectory_message
from slip_monitor.commands.ros_session import RosSession
from slip_monitor.control.grip import GripSettings
from slip_monitor.experiments.synthetic import UpDownMotion, updown_chirp
from slip_monitor.joints import stamp_to_ns
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path
from slip_monitor.report.plots import plot_closed_loop
from slip_monitor.settings import node_defaults
from slip_monitor.sim.settings import CellSettings, SimCellSettings
from slip_monitor.units import NS_PER_S
from slip_monitor.warm_up import say_if_cold


@dataclass(frozen=True)
class Scenario:
    """One run of closed-loop: the nodes it starts besides the cell and the monitor, and where the plan goes.

    A new run is one more record in SCENARIOS (its letter is its name in --runs).
    advice: the grip controller's advice topic in the run's namespace ('' for no grip controller);
    guard: slip_guard_node taps the plan (its forecast, its early ~/grip_advice); retime: the plan goes to
    the guard alone with guard.retime, and the cell runs its ~/plan_safe (remapped onto the cell's
    joint_trajectory, as onto a controller); plan_lead: the plan starts this long after it is sent
    [s, sim time], longer than its delivery takes, and, with the guard, than its check (and retiming) take
    at the default rate.
    """

    name: str
    description: str
    plan_lead: float
    advice: str = ''
    guard: bool = False
    retime: bool = False

    def plan_publishers(self, recorder):
        """Where this run's plan is published: the cell's joint_trajectory, the guard's ~/plan, or both."""
        to_cell, to_guard = [recorder.plan], [recorder.guard_plan]
        if self.retime:
            return to_guard
        return to_cell + to_guard if self.guard else to_cell


SCENARIOS = {s.name: s for s in (
    Scenario('a', 'open loop: the nominal grip throughout', plan_lead=0.5),
    Scenario('b', 'closed loop: slip_monitor_node + grip_controller_node on ~/grip_advice', plan_lead=0.5,
             advice='slip_monitor/grip_advice'),
    Scenario('c', "plan forecast: grip_controller_node on slip_guard_node's early ~/grip_advice", plan_lead=2.0,
             advice='slip_guard/grip_advice', guard=True),
    Scenario('d', "slip-safe retimed plan: the cell runs slip_guard_node's ~/plan_safe at the nominal grip",
             plan_lead=5.0, guard=True, retime=True),
)}
# Slip bound of the closed loop [m]: a held ball moves < 1e-6 m against the pads (the cell's creep is
# ~1e-9 m/s); any real slide under a Q_i > 1 peak of this motion moves it by millimetres within one peak.
SLIP_BOUND = 1e-4
# Spacing of the plan's points [s]: quintic between them, with the motion's own derivatives.
PLAN_STEP = 0.01
# Wall-time limit [s] beyond the motion's own duration (the nodes' start-up waits for their readiness, READY_CAP).
RUN_MARGIN = 60.0
SPIN_STEP = 0.01
DEPTH = 5000
# Sim time recorded after the motion's end [s].
AFTER = 0.5


def register(subparsers):
    parser = subparsers.add_parser('closed-loop', help='a ball-dropping motion in the physics cell, open and '
                                   'closed loop (ROS)', description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', default=''.join(SCENARIOS),
                        help='which runs: ' + '; '.join(f'{s.name} ({s.description})' for s in SCENARIOS.values())
                             + f'; default {"".join(SCENARIOS)}')
    parser.add_argument('--gap', type=float, default=None, help='nominal finger gap [m] (default '
                                                                 'grip_controller.nominal_gap)')
    parser.add_argument('--frequency', type=float, default=2.5, help='up-down frequency [Hz] (default 2.5)')
    parser.add_argument('--amplitude', type=float, default=0.1,
                        help='peak-to-peak height [m] at full amplitude (default 0.1: 12 m/s^2 peaks at 2.5 Hz)')
    parser.add_argument('--rate', type=float, default=0.5,
                        help='cell speed: 1 real time; default 0.5, so that the monitor answers most samples at '
                             '250 Hz on a shared 2-core machine (doc/cell.md)')
    parser.add_argument('--json', type=Path, help='write every run (motion, gaps, slip, predictions) here')
    parser.add_argument('--plot', type=Path, help='PNG to write (default ./out/closed_loop.png)')
    parser.set_defaults(func=run)


def motion(gap, frequency, amplitude):
    """(t (T,), q (T, 6), qd, qdd) of the run's motion on a PLAN_STEP grid.

    The derivatives are central differences on a 20 times finer grid.
    """
    spec = UpDownMotion(amplitude=amplitude, f_start=frequency, f_end=frequency, oscillation=4.0, ramp=1.5,
                        rest_before=0.5, rest_after=0.5, sample_period=PLAN_STEP / 20, finger_gap=gap)
    t, q = updown_chirp(spec)
    h = spec.sample_period
    qd = np.gradient(q[:, :6], h, axis=0)
    qdd = np.gradient(qd, h, axis=0)
    return t[::20], q[::20, :6], qd[::20], qdd[::20]


class NoRetimedPlan(RuntimeError):
    """Run (d) cannot run: the guard published no slip-safe retiming (its message is the reason)."""


class _Recorder:
    """The closed-loop run's rclpy side on the session's node: sends the plan, records what comes back."""

    def __init__(self, node, joint_names, gap_joint):
        self.node, self.joint_names, self.gap_joint = node, joint_names, gap_joint
        self.states, self.truth, self.monitor, self.commands = [], [], [], []
        sub = self.node.create_subscription
        sub(JointState, 'joint_states', self.states.append, DEPTH)
        sub(JointState, 'sim_cell/object', self.truth.append, DEPTH)
        sub(JointState, 'slip_monitor/state', self._on_state, DEPTH)
        sub(JointTrajectory, 'gripper/joint_trajectory', self.commands.append, DEPTH)
        self.forecast, self.plan_safe = [], []
        sub(JointState, 'slip_guard/forecast', self._on_forecast, DEPTH)
        # What the cell is sent: in (d) only the guard's ~/plan_safe, remapped onto it as onto a controller.
        sub(JointTrajectory, 'joint_trajectory', self.plan_safe.append, 10)
        self.plan = self.node.create_publisher(JointTrajectory, 'joint_trajectory', 10)
        self.guard_plan = self.node.create_publisher(JointTrajectory, 'slip_guard/plan', 10)
        self.monitor_first_arrival = None

    def _on_forecast(self, msg):
        values = dict(zip(msg.name, msg.position))
        self.forecast.append((stamp_to_ns(msg.header.stamp) / NS_PER_S, values.get('alarm', 0.0) > 0.5,
                              values.get('max_quality', math.nan)))

    def _on_state(self, msg):
        stamp_ns, values = read_state(msg)
        self.monitor.append((stamp_ns / NS_PER_S, values['slip'], values['friction_use_1'], values['friction_use_2'],
                             values['normal_1'], values['tangential_1']))
        if values['slip'] and self.monitor_first_arrival is None and self.states:
            # When the prediction was there to act on: the cell's sim time at its arrival.
            self.monitor_first_arrival = self.now()

    def now(self):
        """The cell's sim time [s]: the newest joint state's stamp."""
        return stamp_to_ns(self.states[-1].header.stamp) / NS_PER_S


@dataclass
class RunResult:
    """One run's record; times are motion time [s] (0 = the plan's start in the cell).

    t (T,), q (T, 6) [rad], gap_actual (T,) [m]: the cell's joint_states;
    gap_command: (t, gap) of each gripper command; slip_distance: the
    ball against the fingers [m] at each ground-truth sample, at slip_t; monitor:
    (t, slip, Q_1, Q_2, N_1, f_t,1) of each ~/state, at its sample time.
    first_slide: the cell's; monitor_first_slip: the monitor's first
    predicted slip (its sample time) and monitor_first_arrival when it was
    there (the cell's time at arrival); lead_time = first_slide -
    monitor_first_arrival; lost: the ball left the pads; forecast_first_alarm:
    the guard's first forecast alarm (its joint sample's time), runs c and d.
    """

    name: str
    t: list
    q: list
    gap_actual: list
    gap_command: list
    slip_t: list
    slip_distance: list
    max_slip: float
    first_slide: object
    monitor_first_slip: object
    monitor_first_arrival: object
    lead_time: object
    motion_time: float
    lost: bool
    monitor: list
    forecast_first_alarm: object = None

    def summary(self):
        def fmt(value, unit='s'):
            return 'none' if value is None else f'{value:.3f} {unit}'
        return (f'  ({self.name}) max slip {self.max_slip * 1e3:.4g} mm{" (ball lost)" if self.lost else ""}; '
                f'cell first slide {fmt(self.first_slide)}; monitor first predicted slip '
                f'{fmt(self.monitor_first_slip)} (available at {fmt(self.monitor_first_arrival)}); lead time '
                f'{fmt(self.lead_time)}; forecast first alarm {fmt(self.forecast_first_alarm)}; '
                f'motion took {self.motion_time:.3f} s; gap '
                f'{min(self.gap_actual) * 1e3:.3f}-{max(self.gap_actual) * 1e3:.3f} mm')


def _run_one(scenario, gap, plan_motion, rate, params_path, pad_half_size):
    name = scenario.name
    namespace = f'/closed_loop_{name}_{os.getpid()}'
    ros = ['--ros-args', '-r', f'__ns:={namespace}']
    cell_defaults = SimCellSettings(**{k: v for k, v in node_defaults('sim_cell').items()
                                       if k != 'initial_joints_deg'})
    with RosSession('closed_loop_recorder', namespace=namespace, step=SPIN_STEP) as session:
        try:
            recorder = _Recorder(session.node, cell_defaults.joint_names, cell_defaults.gripper_joint)
            start, duration = _drive(scenario, session, recorder, ros, gap, plan_motion, rate, params_path,
                                     cell_defaults.joint_names)
            end = start + duration + AFTER
            session.spin_until(lambda: recorder.now() >= end, RUN_MARGIN + duration / rate, 'the motion to end')
        except NoRetimedPlan:
            raise
        except RuntimeError as err:
            logs = '\n'.join(f'--- {process.args[0]}\n{session.stop(process)}' for process in session.processes)
            raise RuntimeError(f'run ({name}): {err}; the nodes said:\n{logs}') from None
    return _result(name, recorder, start, plan_motion[1][0], pad_half_size)


def _drive(scenario, session, recorder, ros, gap, plan_motion, rate, params_path, joint_names):
    """Start the scenario's nodes, wait for them, send the plan: (its start [s, sim time], its duration [s])."""
    session.start(['sim_cell_node', *ros, '-p', f'sim_cell.initial_gap:={gap!r}',
                   '-p', f'sim_cell.rate:={float(rate)!r}'])
    session.start(['slip_monitor_node', *ros, '--params-file', str(params_path), '-p', 'use_sim_time:=true',
                   '-p', f'monitor.finger_gap:={gap!r}'])
    guard = None
    if scenario.guard:
        guard = session.start(['slip_guard_node', *ros, '--params-file', str(params_path),
                               '-p', 'use_sim_time:=true', '-p', f'guard.finger_gap:={gap!r}',
                               '-p', f'guard.retime:={"true" if scenario.retime else "false"}',
                               *(['-r', '~/plan_safe:=joint_trajectory'] if scenario.retime else []),
                               '-p', f'guard.reactive_topic:={session.namespace}/slip_monitor/state'])
    if scenario.advice:
        session.start(['grip_controller_node', *ros, '-r', f'grip_advice:={scenario.advice}',
                       '-p', 'use_sim_time:=true', '-p', f'grip_controller.nominal_gap:={gap!r}'])
    plans = scenario.plan_publishers(recorder)
    session.wait_ready(lambda: recorder.states and recorder.monitor and all(p.get_subscription_count() for p in plans)
                       and (not scenario.advice or recorder.commands), 'the nodes')
    # Stamped ahead, as joint_trajectory_controller takes it: the cell starts it at exactly that sim time.
    t_plan, q_plan, qd_plan, qdd_plan = plan_motion
    start = recorder.now() + scenario.plan_lead
    message = joint_trajectory_message(int(round(start * NS_PER_S)), joint_names, t_plan[1:], q_plan[1:],
                                       qd_plan[1:], qdd_plan[1:])
    for publisher in plans:
        publisher.publish(message)
    if not scenario.retime:
        return start, t_plan[-1]
    try:
        session.spin_until(lambda: recorder.plan_safe, RUN_MARGIN, 'the retimed plan')
    except RuntimeError:
        said = [line for line in session.stop(guard).splitlines() if 'retiming' in line]
        raise NoRetimedPlan(said[-1] if said else f'none within {RUN_MARGIN:g} s') from None
    safe = recorder.plan_safe[0].points[-1].time_from_start
    if recorder.now() > start:
        raise RuntimeError(f'the retimed plan came {recorder.now() - start:.2f} s after its start')
    return start, safe.sec + safe.nanosec / NS_PER_S


def _result(name, recorder, start, q0, pad_half_size):
    states = [(stamp_to_ns(m.header.stamp) / NS_PER_S - start, dict(zip(m.name, m.position)))
              for m in recorder.states]
    states = [(t, values) for t, values in states if t >= 0.0]
    t = [s[0] for s in states]
    q = [[s[1][j] for j in recorder.joint_names] for s in states]
    gaps = [s[1][recorder.gap_joint] for s in states]
    truth = [(stamp_to_ns(m.header.stamp) / NS_PER_S - start, dict(zip(m.name, m.position)))
             for m in recorder.truth]
    truth = [(tt, values) for tt, values in truth if tt >= 0.0]
    slip = [values['slip_distance'] for _, values in truth]
    first = [values['first_slide'] for _, values in truth if values['first_slide'] >= 0.0]
    first_slide = None if not first else first[0] - start
    commands = [(stamp_to_ns(c.header.stamp) / NS_PER_S - start, c.points[-1].positions[0])
                for c in recorder.commands]
    predicted = [s[0] - start for s in recorder.monitor if s[1] and s[0] >= start]
    monitor_first = predicted[0] if predicted else None
    arrival = None if recorder.monitor_first_arrival is None else recorder.monitor_first_arrival - start
    moving = [tt for tt, qq in zip(t, q) if np.max(np.abs(np.subtract(qq, q0))) > 1e-9]
    motion_time = (moving[-1] - moving[0]) if moving else 0.0
    lead = None if first_slide is None or arrival is None else first_slide - arrival
    alarms = [row[0] - start for row in recorder.forecast if row[1] and row[0] >= start]
    max_slip = max(slip) if slip else math.nan
    return RunResult(name=name, t=t, q=q, gap_actual=gaps, gap_command=commands, slip_t=[tt for tt, _ in truth],
                     slip_distance=slip,
                     max_slip=max_slip, first_slide=first_slide, monitor_first_slip=monitor_first,
                     monitor_first_arrival=arrival, lead_time=lead, motion_time=motion_time,
                     lost=bool(max_slip > pad_half_size),
                     monitor=[[row[0] - start, *row[1:]] for row in recorder.monitor if row[0] >= start],
                     forecast_first_alarm=alarms[0] if alarms else None)


def run(args):
    runs = [SCENARIOS[name] for name in args.runs if name in SCENARIOS]
    if not runs or len(runs) != len(args.runs):
        raise ValueError(f'--runs={args.runs!r}; expected letters of {"".join(SCENARIOS)}')
    gap = GripSettings.defaults().nominal_gap if args.gap is None else args.gap
    params_path = default_params_path()
    diameter = load_params(params_path).object.diameter
    if not 0.0 < gap < diameter:
        raise ValueError(f'--gap={gap!r}; expected 0 < gap < d_e = {diameter:g} m')
    plan = motion(gap, args.frequency, args.amplitude)
    pad_half_size = CellSettings.defaults().pad_half_size
    print(f'slip-monitor closed-loop: up-down {args.frequency:g} Hz, {args.amplitude:g} m peak to peak, '
          f'{plan[0][-1]:.1f} s, nominal gap {gap * 1e3:.2f} mm; slip bound {SLIP_BOUND * 1e3:g} mm')
    say_if_cold('slip-monitor closed-loop', '; each run waits for its nodes to be ready')
    results, not_run = [], {}
    for scenario in runs:
        name = scenario.name
        print(f'run ({name}): {scenario.description} ...', flush=True)
        try:
            results.append(_run_one(scenario, gap, plan, args.rate, params_path, pad_half_size))
        except NoRetimedPlan as err:
            not_run[name] = f'slip_guard_node published no retimed plan: {err}'
            print(f'  ({name}) not run: {not_run[name]}', flush=True)
            continue
        print(results[-1].summary(), flush=True)
    if not results:
        return 1
    plot_path = args.plot or Path.cwd() / 'out' / 'closed_loop.png'
    plot_path.parent.mkdir(parents=True, exist_ok=True)
    plot_closed_loop(plot_path, results, SLIP_BOUND)
    print(f'  plot {plot_path}')
    if args.json:
        args.json.write_text(json.dumps({'slip_bound': SLIP_BOUND, 'nominal_gap': gap,
                                         'runs': {r.name: vars(r) for r in results}, 'not_run': not_run}))
        print(f'  json {args.json}')
    return 0
