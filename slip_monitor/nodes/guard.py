r"""The ``slip_guard_node``: checks every planned trajectory before it runs, and forecasts it while it runs.

    slip_guard_node --ros-args --params-file config/irb140_pg70_ball.yaml \
        -r ~/plan:=/joint_trajectory_controller/joint_trajectory -p guard.retime:=true

Subscribes ``~/plan`` (trajectory_msgs/JointTrajectory; remap it onto the
controller's input to tap what is sent), ``joint_states`` and the monitor's
``~/state``. Per plan: the verdict on ``/diagnostics`` and ``~/plan_check``,
the grip it needs on ``~/grip_advice`` (frame_id ``plan``), and with
``guard.retime`` the slip-safe retiming on ``~/plan_safe``. While the plan
runs (header stamp = start, 0 = on receipt), per joint state: ``~/forecast``
and an early ``~/grip_advice`` (frame_id ``forecast``). doc/guard.md.
"""

from dataclasses import replace
from functools import partial
import math
import sys
import threading
import time

import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rcl_interfaces.msg import SetParametersResult
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from msg_bridge.diagnostics import diagnostic_array, diagnostic_status
from msg_bridge.joint_state import joint_state_from_arrays
from msg_bridge.parameters import declare_section, declare_tree
from msg_bridge.robot_description import params_with_robot_description
from msg_bridge.trajectory import forecast_record, plan_from_trajectory, plan_record, trajectory_from_plan
from slip_monitor.joints import stamp_to_ns
from slip_monitor.model import params_from_dict, robot_model
from slip_monitor.model.params import default_params_path, ros_parameters
from slip_monitor.nodes.latest_worker import LatestWorker
from slip_monitor.nodes.run import run_node
from slip_monitor.planning.assess import assess_plan, joint_limits, joint_map, report_lines, retime_with_settings
from slip_monitor.planning.check import grip_from_gaps
from slip_monitor.planning.forecast import PlanForecaster
from slip_monitor.planning.plan import with_start_state
from slip_monitor.settings import GuardSettings, node_defaults
from slip_monitor.units import NS_PER_S

NODE_NAME = 'slip_guard'
OUTPUT_DEPTH = 50
# Plans are few and must not be lost: reliable, a short queue.
PLAN_DEPTH = 10
DIAGNOSTICS_PERIOD = 1.0  # [s] wall time
LEVELS = {'ok': 'OK', 'over target': 'WARN', 'slip': 'ERROR'}


def _model_defaults():
    path = default_params_path()
    return ros_parameters(yaml.safe_load(path.read_text()), path)


class SlipGuardNode(Node):
    """Plan checks, retiming and forecasts; ValueError naming the parameter when one is refused."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        tree = declare_tree(self, _model_defaults(), 'model parameter, checked at start-up (see config file)')
        tree['guard'] = declare_section(self, 'guard', GuardSettings, node_defaults('guard'))
        try:
            self._params = params_from_dict(tree)
            self._settings = GuardSettings(**tree['guard'])
        except ValueError as err:
            raise ValueError(f'parameter {err}') from None
        # The robot model (a URDF from /robot_description, when robot.source says so) names and counts the joints.
        self._params = params_with_robot_description(self, self._params)
        robot = robot_model(self._params.robot, self._params.gripper)
        try:
            self._settings = replace(self._settings, joint_names=robot.arm_joint_names(
                self._settings.joint_names, node_defaults('guard')['joint_names'], 'guard.joint_names'))
            if self._settings.retime:
                joint_limits(self._settings)
        except ValueError as err:
            raise ValueError(f'parameter {err}') from None
        settings = self._settings
        self._joints = joint_map(settings)
        self._gap = settings.finger_gap
        self._latest = {}
        self._reactive = None
        self._active = None
        self._alarm = False
        self._counts = dict(plans=0, rejected=0, joint_states=0, forecasts=0, off_plan=0)
        self._last_plan = None

        pub = self.create_publisher
        self._diagnostics = pub(DiagnosticArray, '/diagnostics', OUTPUT_DEPTH)
        self._plan_check = pub(JointState, '~/plan_check', OUTPUT_DEPTH)
        self._grip_advice = pub(JointState, '~/grip_advice', OUTPUT_DEPTH)
        self._forecast = pub(JointState, '~/forecast', OUTPUT_DEPTH)
        self._plan_safe = pub(JointTrajectory, '~/plan_safe', PLAN_DEPTH)
        self.create_subscription(JointTrajectory, '~/plan', self._on_plan, PLAN_DEPTH)
        # Best effort also matches reliable publishers.
        qos = QoSProfile(depth=settings.qos_depth, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.create_subscription(JointState, 'joint_states', self._on_joint_state, qos)
        if settings.reactive_topic:
            self.create_subscription(JointState, settings.reactive_topic, self._on_reactive, qos)
        self.create_timer(DIAGNOSTICS_PERIOD, self._report, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        # The retiming thread publishes a plan's retiming only while that plan is the newest.
        self._lock = threading.Lock()
        self._plan_token = 0
        self._retimer = None
        if settings.retime:
            # toppra (and the matplotlib it imports) takes a second to load: not on the first plan's clock.
            import toppra  # noqa: F401
            self._retimer = LatestWorker('retiming', self.get_logger().error)
        self.get_logger().info(f'target Q_i <= {settings.target:g}, horizon {settings.forecast_horizon:g} s, '
                               f'retime {settings.retime}; joints {list(settings.joint_names)}')

    def _on_set_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name == 'guard.finger_gap':
                try:
                    self._settings = replace(self._settings, finger_gap=parameter.value)
                except ValueError as err:
                    return SetParametersResult(successful=False, reason=str(err))
                self._gap = self._settings.finger_gap
        return SetParametersResult(successful=True)

    def _now_ns(self):
        return self.get_clock().now().nanoseconds

    def _on_plan(self, msg):
        began = time.perf_counter()
        self._counts['plans'] += 1
        with self._lock:
            self._plan_token += 1
            token = self._plan_token
        settings = self._settings
        try:
            plan = plan_from_trajectory(msg)
            hold = {name: value for name, value in self._latest.items() if name in settings.joint_names}
            current = [self._latest.get(name) for name in plan.joint_names]
            if all(value is not None for value in current):
                plan = with_start_state(plan, current)
            assessment = assess_plan(plan, self._params, settings, gap=self._gap, scaling=False, retime=False,
                                     hold=hold, grip=False)
            forecaster = PlanForecaster(plan, self._params, self._joints, self._gap, settings.target,
                                        settings.min_gap, settings.forecast_horizon, settings.gripper_speed,
                                        settings.tracking_tolerance, hold=hold, check=assessment.check)
            # The forecast bisects every sample's widest gap; the plan's grip is the narrowest of them.
            assessment = replace(assessment, grip=grip_from_gaps(forecaster.motion, forecaster.needed, self._params,
                                                                 settings.target, settings.min_gap))
        except ValueError as err:
            self._counts['rejected'] += 1
            with self._lock:
                self._last_plan = ('ERROR', f'plan rejected: {err}', {})
            self.get_logger().error(f'plan rejected: {err}')
            return
        seconds = time.perf_counter() - began
        start_ns = plan.stamp_ns or self._now_ns()
        self._active = (start_ns, forecaster)
        self._alarm = False
        check, grip = assessment.check, assessment.grip
        self._plan_check.publish(plan_record(start_ns, assessment, seconds))
        if grip.feasible:
            self._grip_advice.publish(joint_state_from_arrays(start_ns, [settings.gripper_joint], [grip.gap],
                                                              efforts=[grip.grip_force], frame_id='plan'))
        values = {'first_slip_s': check.first_slip if check.first_slip is not None else math.nan,
                  'peak_quality': check.peak_quality, 'peak_time_s': check.peak_time, 'margin': check.margin,
                  'grip_gap_m': grip.gap, 'grip_force_N': grip.grip_force, 'check_s': seconds,
                  'interpolation': check.interpolation}
        with self._lock:
            self._last_plan = (LEVELS[check.verdict], f'plan verdict: {check.verdict}', values)
        self._report()
        for line in report_lines(assessment):
            self.get_logger().info(line)
        if self._retimer is not None:
            self._retimer.submit(partial(self._retime, plan, hold, self._gap, token))

    def _retime(self, plan, hold, gap, token):
        """Retime a plan (on the retiming thread) and publish it if no newer plan came meanwhile."""
        began = time.perf_counter()
        try:
            retiming = retime_with_settings(plan, self._params, self._settings, gap, self._settings.target, hold)
        except ValueError as err:
            self.get_logger().error(f'plan not retimed: {err}')
            return
        with self._lock:
            if token != self._plan_token:
                self.get_logger().info('retiming dropped: a newer plan came while it ran')
                return
            level, message, values = self._last_plan
            values = dict(values, retime_s=time.perf_counter() - began, retimed_duration_s=retiming.duration,
                          retimed_max_quality=retiming.max_quality, retimed_verified=retiming.verified)
            if retiming.plan is not None and retiming.verified:
                self._plan_safe.publish(trajectory_from_plan(retiming.plan, plan.stamp_ns))
                self.get_logger().info(f'retimed: {retiming.duration:.3f} s on ~/plan_safe; {retiming.reason}')
            else:
                self.get_logger().warning(f'no slip-safe retiming published: {retiming.reason}')
            self._last_plan = (level, message, values)

    def _measured(self, msg):
        values = dict(zip(msg.name, msg.position)) if len(msg.name) == len(msg.position) else {}
        return {name: float(v) for name, v in values.items() if math.isfinite(v)}

    def _on_joint_state(self, msg):
        self._counts['joint_states'] += 1
        measured = self._measured(msg)
        self._latest.update(measured)
        if self._active is None:
            return
        start_ns, forecaster = self._active
        stamp_ns = stamp_to_ns(msg.header.stamp)
        tau = (stamp_ns - start_ns) / NS_PER_S
        if tau > forecaster.duration:
            self._active = None
            return
        settings = self._settings
        forecaster.set_gap(measured.get(settings.gripper_joint, self._gap))
        joints = [measured.get(name, math.nan) for name in forecaster.plan.joint_names]
        forecast = forecaster.at(tau, joints, self._reactive)
        self._counts['forecasts'] += 1
        self._counts['off_plan'] += not forecast.on_plan
        self._forecast.publish(forecast_record(stamp_ns, forecast, settings.forecast_horizon))
        if math.isfinite(forecast.advice_gap):
            self._grip_advice.publish(joint_state_from_arrays(stamp_ns, [settings.gripper_joint], [forecast.advice_gap],
                                                              efforts=[forecast.advice_force], frame_id='forecast'))
        if forecast.alarm and not self._alarm:
            self.get_logger().warning(f'forecast: slip in {forecast.time_to_slip:.3f} s (plan time {tau:.3f} s, '
                                      f'max Q_i {forecast.max_quality:.3g}, source {forecast.source})')
        self._alarm = forecast.alarm

    def _on_reactive(self, msg):
        values = dict(zip(msg.name, msg.position))
        if {'friction_use_1', 'friction_use_2', 'slip'} <= set(values):
            self._reactive = (values['friction_use_1'], values['friction_use_2'], values['slip'] != 0.0)

    def _report(self):
        values = dict(self._counts, finger_gap_m=self._gap, active_plan=self._active is not None)
        statuses = [diagnostic_status(f'{NODE_NAME}: input', 'WARN' if self._counts['rejected'] else 'OK',
                                      f'{self._counts["plans"]} plans, {self._counts["rejected"]} rejected', values)]
        if self._last_plan is not None:
            level, message, plan_values = self._last_plan
            statuses.append(diagnostic_status(f'{NODE_NAME}: plan', level, message, plan_values))
        self._diagnostics.publish(diagnostic_array(self._now_ns(), statuses))

    def destroy_node(self):
        """Stop taking retimings (one still running is dropped when it ends), then destroy the node."""
        if self._retimer is not None:
            self._retimer.close()
        with self._lock:
            self._plan_token += 1
        return super().destroy_node()


def main(args=None):
    """Console script ``slip_guard_node``: run until Ctrl-C or shutdown; 2 if a parameter is refused."""
    return run_node('slip_guard_node', __doc__.split('\n\n')[0],
                    'Everything else is a ROS parameter: --ros-args -p NAME:=VALUE or --params-file FILE '
                    '(doc/guard.md).', SlipGuardNode, args=args, compiles_model=True)


if __name__ == '__main__':
    sys.exit(main())
