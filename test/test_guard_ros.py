"""slip_guard_node and slip_monitor_node as separate processes over real DDS: plan check, retiming, live forecast."""

import math
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from ros_harness import collect, log_text, PARAMS, PARAMS_FILE, spin_until, STARTUP_S
from test_planning import swing_plan
from trajectory_msgs.msg import JointTrajectory

from msg_bridge.joint_state import joint_state_from_arrays, read_record
from msg_bridge.trajectory import plan_from_trajectory, trajectory_from_plan, VERDICT_CODES
from slip_monitor.joints import stamp_to_ns
from slip_monitor.planning.check import check_plan
from slip_monitor.planning.plan import evaluate_plan

NS = 1_000_000_000
RELIABLE = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
RATE = 100.0          # joint states [Hz]: the monitor keeps up on a shared machine
DELAY = 0.03          # the monitor's estimation.delay at 100 Hz (3 intervals, above its 14 ms end effect)
HORIZON = 0.3
GAP = 0.0475
T0 = 0.45             # the swing slips at this gap (test_planning)
WARM_UP = 0.8         # [s] of rest streamed before the plan starts: the monitor's 32-sample window fills


def stream(node, publisher, plan, start_ns, offset=0.0, after=0.3):
    """Joint states that follow the plan (plus offset [rad] on joint 1) at RATE, paced in real time."""
    times = np.arange(-WARM_UP, plan.duration + after, 1.0 / RATE)
    q = evaluate_plan(plan, np.clip(times, 0.0, plan.duration))[0]
    q[:, 0] += offset
    names = list(plan.joint_names) + ['gripper_finger_gap']
    began = time.monotonic()
    for k, t in enumerate(times):
        while time.monotonic() < began + k / RATE:
            rclpy.spin_once(node, timeout_sec=0.002)
        publisher.publish(joint_state_from_arrays(start_ns + int(round(t * NS)), names, [*q[k], GAP]))
    return times


def guard_reports(diagnostics):
    """The guard's reports, oldest first: {status name: {key: value}}."""
    reports = [{s.name: {kv.key: kv.value for kv in s.values} for s in m.status} for m in diagnostics]
    return [r for r in reports if 'slip_guard: input' in r]


def guard_idle_after(diagnostics, plans):
    """True once a guard report counts `plans` plans and its plan status carries the retiming's numbers."""
    reports = guard_reports(diagnostics)
    return bool(reports) and reports[-1]['slip_guard: input']['plans'] == str(plans) \
        and 'retime_s' in reports[-1].get('slip_guard: plan', {})


def guard_drained(diagnostics, streamed):
    """True once the guard has taken every joint state streamed, or its count held still over two reports.

    Its subscription is best effort: a guard that fell behind on a loaded machine may have lost some, and
    then an unchanged count one report period after the stream ended says its queue is empty.
    """
    counts = [int(r['slip_guard: input']['joint_states']) for r in guard_reports(diagnostics)]
    return bool(counts) and (counts[-1] >= streamed or (len(counts) >= 3 and counts[-1] == counts[-3]))


@pytest.mark.ros
def test_forecast_alarm_leads_the_reactive_slip_by_the_horizon(ros, processes, tmp_path):
    forecasts = collect(ros, JointState, '/slip_guard/forecast')
    checks = collect(ros, JointState, '/slip_guard/plan_check')
    advice = collect(ros, JointState, '/slip_guard/grip_advice')
    safe = collect(ros, JointTrajectory, '/slip_guard/plan_safe')
    states = collect(ros, JointState, '/slip_monitor/state')
    monitor = processes('slip_monitor_node', '--params-file', str(PARAMS_FILE), '-p', f'estimation.delay:={DELAY}',
                        '-p', f'monitor.finger_gap:={GAP}')
    guard = processes('slip_guard_node', '--params-file', str(PARAMS_FILE), '-p', f'guard.finger_gap:={GAP}',
                      '-p', f'guard.forecast_horizon:={HORIZON}', '-p', 'guard.retime:=true')
    plans = ros.create_publisher(JointTrajectory, '/slip_guard/plan', 10)
    joints = ros.create_publisher(JointState, 'joint_states', RELIABLE)
    spin_until(ros, lambda: ros.count_subscribers('/slip_guard/plan') > 0 and ros.count_subscribers('joint_states') >= 2
               and ros.count_publishers('/slip_monitor/state') > 0, STARTUP_S, 'the guard and the monitor')

    # A bad plan is one line naming the point and field, on the log and /diagnostics; the guard goes on.
    diagnostics = collect(ros, DiagnosticArray, '/diagnostics')
    bad = trajectory_from_plan(swing_plan(T0))
    bad.points[2].time_from_start = bad.points[1].time_from_start
    plans.publish(bad)

    def rejected():
        statuses = [s for m in diagnostics for s in m.status if s.name == 'slip_guard: plan']
        return statuses and statuses[-1].message.startswith('plan rejected: point 2: time_from_start=')

    spin_until(ros, rejected, 10.0, 'the bad plan reported on /diagnostics')

    plan = swing_plan(T0)
    start_ns = time.time_ns() + 5 * NS
    plans.publish(trajectory_from_plan(plan, start_ns))
    spin_until(ros, lambda: checks and safe, 30.0, 'the plan check and the retimed plan')
    stamp_ns, verdict = read_record(checks[0])
    expected = check_plan(plan, PARAMS, gap=GAP, target=0.5)
    assert stamp_ns == start_ns and verdict['verdict'] == VERDICT_CODES['slip']
    assert verdict['first_slip'] == pytest.approx(expected.first_slip, abs=1e-3)  # grids differ by < 1 sample
    print(f'plan of {plan.duration:g} s checked in {verdict["check_seconds"]:.3f} s')
    assert advice[0].header.frame_id == 'plan' and advice[0].position[0] == pytest.approx(verdict['grip_gap'])
    retimed = plan_from_trajectory(safe[0])
    assert check_plan(retimed, PARAMS, gap=GAP, target=0.5, step=2.5e-4).peak_quality <= 0.5

    times = stream(ros, joints, plan, start_ns)
    last_ns = start_ns + int(round(times[-1] * NS))
    spin_until(ros, lambda: forecasts and read_record(forecasts[-1])[1]['plan_time'] >= plan.duration - 1.5 / RATE,
               10.0, 'the last forecasts')
    spin_until(ros, lambda: states and stamp_to_ns(states[-1].header.stamp) >= last_ns - round((DELAY + 0.05) * NS),
               10.0, 'the monitor to catch up')
    assert monitor.poll() is None and guard.poll() is None, log_text(tmp_path)

    alarms = [read_record(m)[0] for m in forecasts if read_record(m)[1]['alarm'] == 1.0]
    assert alarms, 'the forecast never raised its alarm'
    assert all(m.header.frame_id == 'plan' for m in forecasts)
    slipping = [stamp_to_ns(m.header.stamp) for m in states if dict(zip(m.name, m.position))['slip'] != 0.0]
    assert slipping, 'the reactive monitor never flagged slip'
    # The monitor answers for t - delay when sample t arrives: its flag rises at stream time stamp + delay.
    reactive_rise = slipping[0] / NS + DELAY
    lead = reactive_rise - alarms[0] / NS
    print(f'forecast alarm at plan time {(alarms[0] - start_ns) / NS:.3f} s, reactive slip described at '
          f'{(slipping[0] - start_ns) / NS:.3f} s, raised at {reactive_rise - start_ns / NS:.3f} s: lead {lead:.3f} s')
    assert lead >= HORIZON - 1.0 / RATE
    assert any(m.header.frame_id == 'forecast' for m in advice)

    # Off the plan: the forecast says so and carries the reactive estimate. The guard takes a plan before the
    # joint states queued ahead of it, and one stamped after the plan's end ends the plan: let it drain first.
    received = len(diagnostics)
    spin_until(ros, lambda: guard_drained(diagnostics[received:], len(times)), 30.0, 'the guard to drain its queue')
    count = len(forecasts)
    start_ns = time.time_ns() + 2 * NS
    plans.publish(trajectory_from_plan(plan, start_ns))
    spin_until(ros, lambda: len(checks) >= 2, 30.0, 'the second plan check')
    # The guard retimes on a thread of its own, so the stream may come while it does.
    stream(ros, joints, plan, start_ns, offset=0.05, after=0.0)
    spin_until(ros, lambda: len(forecasts) > count + 10, 10.0, f'forecasts off the plan\n{log_text(tmp_path)}')
    spin_until(ros, lambda: guard_idle_after(diagnostics, plans=3), 60.0,
               f'the guard to finish retiming the second plan\n{log_text(tmp_path)}')
    off = [read_record(m)[1] for m in forecasts[count:]]
    assert all(v['on_plan'] == 0.0 and v['tracking_error'] == pytest.approx(0.05, abs=1e-6) for v in off)
    assert {m.header.frame_id for m in forecasts[count:]} == {'reactive'}
    assert any(math.isfinite(v['max_quality']) for v in off)


@pytest.mark.ros
@pytest.mark.system
def test_forecasts_go_on_while_the_plan_is_retimed(ros, processes, tmp_path):
    """A retiming that takes seconds (a fine toppra grid) runs beside the forecasts, not before them."""
    forecasts = collect(ros, JointState, '/slip_guard/forecast')
    safe = collect(ros, JointTrajectory, '/slip_guard/plan_safe')
    processes('slip_guard_node', '--params-file', str(PARAMS_FILE), '-p', f'guard.finger_gap:={GAP}',
              '-p', 'guard.retime:=true', '-p', 'guard.grid_points:=20000')
    plans = ros.create_publisher(JointTrajectory, '/slip_guard/plan', 10)
    joints = ros.create_publisher(JointState, 'joint_states', RELIABLE)
    spin_until(ros, lambda: ros.count_subscribers('/slip_guard/plan') > 0 and ros.count_subscribers('joint_states'),
               STARTUP_S, 'the guard')
    plan = swing_plan(T0)
    start_ns = time.time_ns() + NS
    plans.publish(trajectory_from_plan(plan, start_ns))
    stream(ros, joints, plan, start_ns)
    spin_until(ros, lambda: len(forecasts) > 10, 10.0, f'the forecasts\n{log_text(tmp_path)}')
    assert not safe, 'the forecasts waited for the retiming'
    spin_until(ros, lambda: safe, 60.0, f'the retimed plan\n{log_text(tmp_path)}')
