r"""The ``slip_monitor_node``: joint states in, slip prediction out, sample by sample.

    slip_monitor_node --ros-args --params-file config/irb140_pg70_ball.yaml \
        -p monitor.finger_gap:=0.0457 -r joint_states:=/robot/joint_states

Subscribes ``joint_states`` (sensor_msgs/JointState). Every sample passes
one guarded path: read and bounded (slip_monitor.live.samples), then
admitted, batched and held to its deadline by slip_monitor.live.pipeline
(the online estimator of 3.8.1 and the grasp model of
slip_monitor.model.online): when samples queue up, all of them enter the
estimator and the newest ``monitor.max_batch`` are answered in one run of
the model, the rest counted as decimated, and no answer goes out later than
``monitor.max_latency`` after its sample's stamp. Each output is stamped
with the time it describes (its sample minus ``estimation.delay``).
Topics, parameters and QoS: doc/ros_interface.md.
"""

import sys
import time
from dataclasses import replace

import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64
from visualization_msgs.msg import MarkerArray

from msg_bridge.diagnostics import diagnostic_array, diagnostic_status
from msg_bridge.grasp_outputs import (CONTACT_FRAMES, contact_messages, friction_markers, grip_advice_message,
                                      sample_messages)
from msg_bridge.parameters import declare_section, declare_tree, declare_uncertainty
from msg_bridge.robot_description import params_with_robot_description
from slip_monitor.joints import JointStateError
from slip_monitor.live.input_stats import ContactReport, InputStats, SampleThrottle
from slip_monitor.live.pipeline import Arrival, describe_event, SamplePipeline
from slip_monitor.live.probability_report import ProbabilityReport
from slip_monitor.live.samples import GripReading, SampleReader
from slip_monitor.model import params_from_dict, robot_model
from slip_monitor.model.advice import grip_advice, probability_advice
from slip_monitor.model.online import OnlineGrasp
from slip_monitor.model.params import default_params_path, ros_parameters, with_defaults, with_grip_force
from slip_monitor.model.probability import SlipProbability
from slip_monitor.nodes.run import run_node
from slip_monitor.settings import MonitorSettings, node_defaults

NODE_NAME = 'slip_monitor'
RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE, 'best_effort': ReliabilityPolicy.BEST_EFFORT}
# Outputs are published reliably with room for a short stall of the reader.
OUTPUT_DEPTH = 50
# No QoS event handlers on the outputs: the executor visits every handler on every wake-up, which at 1 kHz
# costs more than the model; a reader asking for incompatible QoS is still warned on its own side.
QUIET_EVENTS = PublisherEventCallbacks(use_default_callbacks=False)
# Slip regions are logged as they close; the node keeps only the newest few, so memory stays flat.
REGIONS_KEPT = 100


# Model parameters a running monitor takes changes of: a force-controlled gripper's set force.
DYNAMIC_MODEL_PARAMETERS = ('gripper.grip_force.force',)


def model_defaults():
    """The model's sections of the package's parameter file, every other model key at its default."""
    path = default_params_path()
    return with_defaults(ros_parameters(yaml.safe_load(path.read_text()), path))


class SlipMonitorNode(Node):
    """Runs the online grasp model on joint_states and publishes its prediction.

    Raises ValueError naming the parameter and its allowed values when a
    parameter is missing, of the wrong type or out of range.
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        tree = declare_tree(self, model_defaults(), 'model parameter, checked at start-up (see config file)',
                            dynamic=DYNAMIC_MODEL_PARAMETERS)
        tree['monitor'] = declare_section(self, 'monitor', MonitorSettings, node_defaults('monitor'))
        try:
            self._params = params_from_dict(tree)
            self._settings = MonitorSettings(**tree['monitor'])
            self._check_against_model(self._settings)
        except ValueError as err:
            raise ValueError(f'parameter {err}') from None
        # The robot model (a URDF from /robot_description, when robot.source says so) names and counts the joints.
        self._params = params_with_robot_description(self, self._params)
        self._robot = robot_model(self._params.robot, self._params.gripper)
        self._uncertainty = declare_uncertainty(self, self._params)
        self._probability = SlipProbability(self._params, self._uncertainty)
        self._probability.warm_up()
        self._chance = (None, None)   # (result, its P(slip)): a batch's steps share one result
        self._chance_report = ProbabilityReport(self._settings.warn_probability)
        self._settings = replace(self._settings, joint_names=self._robot.arm_joint_names(
            self._settings.joint_names, node_defaults('monitor')['joint_names']))
        settings = self._settings
        self._online = OnlineGrasp(self._params, span=settings.window_span, capacity=settings.window_capacity,
                                   gap_min=settings.gap_min, regions_kept=REGIONS_KEPT)
        self._reader = SampleReader(settings.joint_names, settings.gripper_joint, settings.joint_bound,
                                    settings.gap_min, settings.gap_bound, self._params.object.width_m,
                                    robot=self._robot, grip=GripReading.from_params(self._params))
        self._gap = settings.finger_gap
        expected = 1.0 / settings.expected_rate if settings.expected_rate > 0 else 0.0
        self._stats = InputStats(time.monotonic(), expected_period=expected)
        logger = self.get_logger()
        self._pipeline = SamplePipeline(
            self._online, self._stats, self._now_ns, self._publish, max_batch=settings.max_batch,
            max_latency=settings.max_latency, backlog_age=settings.backlog_age, info=logger.info,
            warn=lambda text: logger.warning(text, throttle_duration_sec=settings.log_throttle))
        self._contacts = [ContactReport(i + 1, settings.warn_quality) for i in range(2)]
        self._contacts_due = SampleThrottle(settings.output_period)
        self._markers_due = SampleThrottle(settings.markers_period)
        self._advice_due = SampleThrottle(settings.advice_period)
        self._advice = None
        self._prefix = self.get_fully_qualified_name()
        self._marker_frame = self._params.robot.frame_prefix + settings.marker_frame

        def pub(msg_type, topic, depth):
            return self.create_publisher(msg_type, topic, depth, event_callbacks=QUIET_EVENTS)
        self._wrench = [pub(WrenchStamped, f'~/{frame}/wrench', OUTPUT_DEPTH) for frame in CONTACT_FRAMES]
        self._limit = [pub(WrenchStamped, f'~/{frame}/friction_limit', OUTPUT_DEPTH) for frame in CONTACT_FRAMES]
        self._friction_use = [pub(Float64, f'~/{frame}/friction_use', OUTPUT_DEPTH) for frame in CONTACT_FRAMES]
        self._slip_i = [pub(Bool, f'~/{frame}/slip', OUTPUT_DEPTH) for frame in CONTACT_FRAMES]
        self._slip_probability = [pub(Float64, f'~/{frame}/slip_probability', OUTPUT_DEPTH) for frame in CONTACT_FRAMES]
        self._grasp_margin = pub(Float64, '~/grasp_margin', OUTPUT_DEPTH)
        self._slip = pub(Bool, '~/slip', OUTPUT_DEPTH)
        self._state = pub(JointState, '~/state', OUTPUT_DEPTH)
        self._markers = pub(MarkerArray, '~/markers', OUTPUT_DEPTH)
        self._grip_advice = pub(JointState, '~/grip_advice', OUTPUT_DEPTH)
        self._diagnostics = pub(DiagnosticArray, '/diagnostics', OUTPUT_DEPTH)
        qos = QoSProfile(depth=settings.qos_depth, reliability=RELIABILITY[settings.qos_reliability])
        self._subscription = self.create_subscription(JointState, 'joint_states', self._on_joint_state, qos)
        # Steady time: reports keep coming with use_sim_time and no /clock yet.
        self.create_timer(settings.diagnostics_period, self._report, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        estimation = self._params.estimation
        self.get_logger().info(f'{self._online.mode} mode, window {settings.window_span:g} s and at least '
                               f'{estimation.window} samples, delay {estimation.delay:g} s, answers within '
                               f'{settings.max_latency:g} s; robot from {self._params.robot.source}, joints '
                               f'{list(settings.joint_names)}, finger gap from {settings.gripper_joint!r} or '
                               f'{list(self._robot.finger_joints)} else {self._gap:g} m')

    def _check_against_model(self, settings):
        """The settings that depend on the model's parameters; ValueError naming key, value and range."""
        diameter, delay = self._params.object.width_m, self._params.estimation.delay
        if not settings.gap_min < settings.finger_gap < diameter:
            raise ValueError(f'monitor.finger_gap={settings.finger_gap!r}; expected monitor.gap_min='
                             f'{settings.gap_min:g} < finger_gap < the object\'s width={diameter:g}')
        if not settings.gap_min < diameter:
            raise ValueError(f'monitor.gap_min={settings.gap_min!r}; expected gap_min < the object\'s width '
                             f'{diameter:g}')
        if not settings.window_span > delay:
            raise ValueError(f'monitor.window_span={settings.window_span!r}; expected window_span > '
                             f'estimation.delay={delay:g} (the estimate is taken that far back in the window)')
        if settings.window_capacity < self._params.estimation.window:
            raise ValueError(f'monitor.window_capacity={settings.window_capacity!r}; expected window_capacity >= '
                             f'estimation.window={self._params.estimation.window}')

    def _set_grip_force(self, force):
        """A new set grip force [N] (a grasp action changed it): the model's params everywhere; the refusal's reason."""
        try:
            self._params = with_grip_force(self._params, force=force)
        except (ValueError, TypeError) as err:
            return str(err)
        self._online.params = self._params
        self.get_logger().info(f'grip force set to {self._params.gripper.grip_force.force:g} N')
        return ''

    def _on_set_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name == 'gripper.grip_force.force':
                refused = self._set_grip_force(parameter.value)
                if refused:
                    return SetParametersResult(successful=False, reason=refused)
            if parameter.name == 'monitor.finger_gap':
                try:
                    settings = replace(self._settings, finger_gap=parameter.value)
                    self._check_against_model(settings)
                except ValueError as err:
                    return SetParametersResult(successful=False, reason=str(err))
                self._settings = settings
                self._gap = settings.finger_gap
                self.get_logger().info(f'finger gap set to {self._gap:g} m')
        return SetParametersResult(successful=True)

    def _pending(self):
        """Messages already queued behind the one the executor handed over, oldest first."""
        pending = []
        with self._subscription.handle:
            while len(pending) < self._settings.qos_depth:
                taken = self._subscription.handle.take_message(JointState, self._subscription.raw)
                if taken is None:
                    break
                pending.append(taken)
        return pending

    def _on_joint_state(self, msg, info):
        messages = [(msg, info)] + (self._pending() if self._settings.decimate else [])
        self._pipeline.run([self._arrival(message, message_info) for message, message_info in messages])

    def _arrival(self, msg, info):
        sequence = info.get('publication_sequence_number')
        try:
            sample = self._reader.read(msg, self._gap)
            if sample.grip_state:
                self._stats.state(sample.grip_state)
            return Arrival(sequence, sample=sample)
        except JointStateError as err:
            return Arrival(sequence, refused=err)

    def _now_ns(self):
        return self.get_clock().now().nanoseconds

    def _slip_chance(self, result, k):
        """(2,) P(slip) of row k of result; one compiled call per result."""
        if self._chance[0] is not result:
            self._chance = (result, self._probability(result)[0])
        return self._chance[1][k]

    def _publish(self, step):
        stamp_ns, result, k = step.stamp_ns, step.result, step.index
        chance = self._slip_chance(result, k)
        self._chance_report.update(chance)
        state, slip = sample_messages(stamp_ns, result, k, chance)
        self._state.publish(state)
        self._slip.publish(slip)
        for report in self._contacts:
            report.update(result, k)
        settings = self._settings
        if self._contacts_due.due(stamp_ns):
            messages = contact_messages(stamp_ns, result, k, robot=self._robot,
                                        frame_prefix=self._params.robot.frame_prefix)
            for i in range(2):
                self._wrench[i].publish(messages.wrenches[i])
                self._limit[i].publish(messages.limits[i])
                self._friction_use[i].publish(messages.friction_use[i])
                self._slip_i[i].publish(messages.slips[i])
                self._slip_probability[i].publish(Float64(data=float(chance[i])))
            self._grasp_margin.publish(messages.grasp_margin)
        # An empty gripper has no contacts to draw and no wrench to advise on.
        if step.no_object:
            return
        if self._markers_due.due(stamp_ns):
            self._markers.publish(friction_markers(stamp_ns, result, self._marker_frame,
                                                   settings.marker_force_scale, settings.marker_torque_scale,
                                                   settings.warn_quality, k))
        if self._advice_due.due(stamp_ns):
            self._advice = (probability_advice(result.lam[k], self._params, self._uncertainty,
                                               settings.advice_probability)
                            if settings.advice_probability > 0.0 and self._uncertainty.known else
                            grip_advice(result.lam[k], self._params, settings.advice_target))
            advice = grip_advice_message(stamp_ns, settings.advice_joint, self._advice)
            if advice is not None:
                self._grip_advice.publish(advice)

    def _report(self):
        statuses = []
        for report in self._contacts:
            level, message, values = report.report()
            statuses.append(diagnostic_status(f'{self._prefix}: contact {report.contact}', level, message, values,
                                              hardware_id=CONTACT_FRAMES[report.contact - 1]))
        level, message, values = self._chance_report.report(self._uncertainty)
        statuses.append(diagnostic_status(f'{self._prefix}: slip probability', level, message, values))
        level, message, values = self._stats.report(time.monotonic())
        statuses.append(diagnostic_status(f'{self._prefix}: input', level, message,
                                          dict(values, mode=self._online.mode, finger_gap_m=self._gap,
                                               window_span_s=self._online.window.covered_span)))
        if self._advice is not None:
            advice = self._advice
            statuses.append(diagnostic_status(
                f'{self._prefix}: grip advice', 'OK' if advice.feasible else 'WARN', advice.reason,
                {'gap_m': advice.gap, 'grip_force_N': advice.grip_force, 'target': self._settings.advice_target,
                 'max_probability': self._settings.advice_probability}))
        self._diagnostics.publish(diagnostic_array(self._now_ns(), statuses))

    def destroy_node(self):
        """Log the slip regions still open when the node stops, then destroy it."""
        for event in self._online.finish():
            self.get_logger().info(describe_event(event) + ' (closed at shutdown)')
        return super().destroy_node()


def main(args=None):
    """Console script ``slip_monitor_node``: run until Ctrl-C or shutdown; 2 if a parameter is refused."""
    return run_node('slip_monitor_node', __doc__.split('\n\n')[0],
                    'Everything else is a ROS parameter: --ros-args -p NAME:=VALUE or --params-file FILE '
                    '(doc/ros_interface.md).', SlipMonitorNode, args=args, compiles_model=True)


if __name__ == '__main__':
    sys.exit(main())
