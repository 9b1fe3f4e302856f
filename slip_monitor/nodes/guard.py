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

With ``guard.controller_action`` it also serves ``~/follow_joint_trajectory``
(control_msgs/action/FollowJointTrajectory) in front of that controller
action: each goal is checked the same way, then forwarded unchanged,
retimed, refused or forwarded with the alarm (slip_monitor.planning.guard,
``guard.on_unsafe``); feedback, cancel and result pass through.
doc/follow_joint_trajectory.md.
"""

from dataclasses import replace
from functools import partial
import math
import sys
import threading
import time

import yaml
from action_msgs.msg import GoalStatus
from control_msgs.action import FollowJointTrajectory
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.action import ActionClient, ActionServer, CancelResponse
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rcl_interfaces.msg import SetParametersResult
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from msg_bridge.diagnostics import diagnostic_array, diagnostic_status
from msg_bridge.follow_joint_trajectory import plan_from_goal, refusal_result, retimed_goal
from msg_bridge.grasp_outputs import grip_message
from msg_bridge.parameters import declare_section, declare_tree, declare_uncertainty
from msg_bridge.robot_description import params_with_robot_description
from msg_bridge.trajectory import forecast_record, plan_from_trajectory, plan_record, trajectory_from_plan
from slip_monitor.joints import stamp_to_ns
from slip_monitor.model import params_from_dict, robot_model
from slip_monitor.model.params import default_params_path, ros_parameters
from slip_monitor.nodes.latest_worker import LatestWorker
from slip_monitor.nodes.run import run_node
from slip_monitor.nodes.waiting import sleep
from slip_monitor.planning.assess import joint_limits, report_lines, retime_with_settings
from slip_monitor.planning.guard import check_joint_names, check_with_grip, decide_goal, GoalRefused, with_forecast
from slip_monitor.settings import GuardSettings, node_defaults
from slip_monitor.units import NS_PER_S

NODE_NAME = 'slip_guard'
OUTPUT_DEPTH = 50
# Plans are few and must not be lost: reliable, a short queue.
PLAN_DEPTH = 10
DIAGNOSTICS_PERIOD = 1.0  # [s] wall time
LEVELS = {'ok': 'OK', 'over target': 'WARN', 'slip': 'ERROR'}
# [s] wall time between looks at a forwarded goal: a client's cancel, a vanished controller are seen this soon.
FORWARD_POLL = 0.02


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
            if self._settings.retime or self._settings.controller_action:
                joint_limits(self._settings)
        except ValueError as err:
            raise ValueError(f'parameter {err}') from None
        self._uncertainty = declare_uncertainty(self, self._params)
        if self._settings.max_probability > 0.0 and not self._uncertainty.known:
            raise ValueError(f'parameter guard.max_probability={self._settings.max_probability:g}: needs the '
                             'parameter file\'s uncertainty section (slip-monitor calibrate writes it)')
        settings = self._settings
        self._gap = settings.finger_gap
        self._latest = {}
        self._reactive = None
        self._active = None
        self._alarm = False
        self._counts = dict(plans=0, rejected=0, joint_states=0, forecasts=0, off_plan=0, goals=0, goals_refused=0)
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
        if settings.retime or settings.controller_action:
            # toppra (and the matplotlib it imports) takes a second to load: not on the first plan's clock.
            import toppra  # noqa: F401
        if settings.retime:
            self._retimer = LatestWorker('retiming', self.get_logger().error)
        self._controller = None
        if settings.controller_action:
            self._controller = ActionClient(self, FollowJointTrajectory, settings.controller_action)
            ActionServer(self, FollowJointTrajectory, '~/follow_joint_trajectory', self._execute_goal,
                         cancel_callback=lambda request: CancelResponse.ACCEPT)
        action = (f'; goals on ~/follow_joint_trajectory go to {settings.controller_action} '
                  f'(on_unsafe {settings.on_unsafe})' if settings.controller_action else '')
        target = (f'P(slip) <= {settings.max_probability:g} (its Q_i target per plan)' if settings.max_probability
                  else f'target Q_i <= {settings.target:g}')
        self.get_logger().info(f'{target}, horizon {settings.forecast_horizon:g} s, '
                               f'retime {settings.retime}; joints {list(settings.joint_names)}{action}')

    def _on_set_parameters(self, parameters):
        for parameter in parameters:
            section, _, key = parameter.name.partition('.')
            if section == 'guard' and key in ('finger_gap', 'on_unsafe'):
                try:
                    self._settings = replace(self._settings, **{key: parameter.value})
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
        try:
            checked = check_with_grip(plan_from_trajectory(msg), self._params, self._settings, self._gap, self._latest,
                                      self._uncertainty)
            checked = with_forecast(checked, self._params, self._settings)
        except ValueError as err:
            self._counts['rejected'] += 1
            with self._lock:
                self._last_plan = ('ERROR', f'plan rejected: {err}', {})
            self.get_logger().error(f'plan rejected: {err}')
            return
        self._announce(checked, checked.forecaster, time.perf_counter() - began)
        if self._retimer is not None:
            self._retimer.submit(partial(self._retime, checked, token))

    def _announce(self, checked, forecaster, seconds):
        """Publish a checked plan's verdict and grip, and forecast it while it runs (forecaster None: not)."""
        settings, plan, assessment = self._settings, checked.plan, checked.assessment
        start_ns = plan.stamp_ns or self._now_ns()
        self._active = None if forecaster is None else (start_ns, forecaster)
        self._alarm = False
        check, grip = assessment.check, assessment.grip
        self._plan_check.publish(plan_record(start_ns, assessment, seconds))
        if grip.feasible:
            # A force-controlled gripper is told its force alone: the gap is the plan's, not one to command.
            gap = math.nan if assessment.force_controlled else grip.gap
            self._grip_advice.publish(grip_message(start_ns, settings.gripper_joint, gap, grip.grip_force, 'plan'))
        values = {'first_slip_s': check.first_slip if check.first_slip is not None else math.nan,
                  'peak_quality': check.peak_quality, 'peak_time_s': check.peak_time, 'margin': check.margin,
                  'grip_gap_m': grip.gap, 'grip_force_N': grip.grip_force, 'check_s': seconds,
                  'interpolation': check.interpolation}
        with self._lock:
            self._last_plan = (LEVELS[check.verdict], f'plan verdict: {check.verdict}', values)
        self._report()
        for line in report_lines(assessment):
            self.get_logger().info(line)

    async def _execute_goal(self, goal_handle):
        """Check a goal, forward what guard.on_unsafe makes of it, pass feedback, cancel and result through."""
        began = time.perf_counter()
        self._counts['goals'] += 1
        settings = self._settings
        try:
            plan = plan_from_goal(goal_handle.request)
            check_joint_names(plan.joint_names, settings)
            if not await self._controller_ready(settings.controller_wait):
                raise GoalRefused(f'no controller: {settings.controller_action} did not answer within '
                                  f'guard.controller_wait={settings.controller_wait:g} s')
            checked = check_with_grip(plan, self._params, settings, self._gap, self._latest, self._uncertainty)
            decision = decide_goal(checked, self._params, settings)
        except GoalRefused as refused:
            return self._refuse(goal_handle, refused)
        except ValueError as err:
            return self._refuse(goal_handle, GoalRefused(str(err)))
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
            return FollowJointTrajectory.Result()
        goal = goal_handle.request
        if decision.retiming is not None:
            goal = retimed_goal(goal, decision.retiming.plan)
        forwarded = await self._controller.send_goal_async(
            goal, feedback_callback=lambda message: goal_handle.publish_feedback(message.feedback))
        if not forwarded.accepted:
            return self._refuse(goal_handle, GoalRefused(f'{settings.controller_action} rejected the goal'))
        seconds = time.perf_counter() - began
        log = self.get_logger().warning if decision.alarm else self.get_logger().info
        log(f'goal forwarded to {settings.controller_action} after {seconds:.3f} s: {decision.reason}')
        # The verdict, the grip and the forecast follow once the arm can start. The forecast follows the plan
        # that runs; a retiming is verified safe and has none.
        checked = with_forecast(checked, self._params, settings)
        self._announce(checked, checked.forecaster if decision.retiming is None else None, seconds)
        return await self._pass_through(goal_handle, forwarded)

    async def _controller_ready(self, wait):
        """True once the controller's action server is there; False after wait [s] without it."""
        deadline = time.monotonic() + wait
        while not self._controller.server_is_ready():
            if time.monotonic() >= deadline:
                return False
            await sleep(self, FORWARD_POLL)
        return True

    async def _pass_through(self, goal_handle, forwarded):
        """Wait for the controller's result, forwarding a cancel; end the goal as the controller ended it.

        A goal the controller cancels on its own (a newer goal preempts it)
        ends aborted, with the controller's result: rclpy lets only a goal
        whose client asked for the cancel end canceled.
        """
        result, cancel_sent = forwarded.get_result_async(), False
        while not result.done():
            if goal_handle.is_cancel_requested and not cancel_sent:
                forwarded.cancel_goal_async()
                cancel_sent = True
            if not self._controller.server_is_ready():
                return self._refuse(goal_handle, GoalRefused(
                    f'{self._settings.controller_action} went away while the goal ran'))
            await sleep(self, FORWARD_POLL)
        response = result.result()
        if response.status == GoalStatus.STATUS_SUCCEEDED:
            goal_handle.succeed()
        elif response.status == GoalStatus.STATUS_CANCELED and goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:
            goal_handle.abort()
        return response.result

    def _refuse(self, goal_handle, refused):
        """End a goal aborted with the refusal's code and reason; the result to return."""
        self._counts['goals_refused'] += 1
        self.get_logger().warning(f'goal refused: {refused}')
        with self._lock:
            self._last_plan = ('ERROR', f'goal refused: {refused}', {})
        goal_handle.abort()
        return refusal_result(refused)

    def _retime(self, checked, token):
        """Retime a CheckedPlan (on the retiming thread) and publish it if no newer plan came meanwhile."""
        began = time.perf_counter()
        plan = checked.plan
        try:
            retiming = retime_with_settings(plan, self._params, self._settings, checked.gap, checked.target,
                                            checked.hold)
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
        if math.isfinite(forecast.advice_gap) or math.isfinite(forecast.advice_force):
            self._grip_advice.publish(grip_message(stamp_ns, settings.gripper_joint, forecast.advice_gap,
                                                   forecast.advice_force, 'forecast'))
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
