r"""The ``slip_monitor_node``: joint states in, slip prediction out, sample by sample.

    slip_monitor_node --ros-args --params-file config/irb140_pg70_ball.yaml \
        -p monitor.finger_gap:=0.0457 -r joint_states:=/robot/joint_states

Subscribes ``joint_states`` (sensor_msgs/JointState). For every sample the
online estimator (3.8.1) and the grasp model run (slip_monitor.model.online);
each output is stamped with the time it describes (newest sample minus
``estimation.delay``). Topics, parameters and QoS: README "ROS interface".
"""

import sys
import time
from dataclasses import replace

import numpy as np
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64
from visualization_msgs.msg import MarkerArray

from msg_bridge.diagnostics import diagnostic_array, diagnostic_status
from msg_bridge.grasp_outputs import CONTACT_FRAMES, friction_markers, grasp_messages, grip_advice_message
from msg_bridge.parameters import declare_section, declare_tree
from msg_bridge.robot_description import params_with_robot_description
from slip_monitor.joints import JointNameMap, JointStateError, read_joint_state, stamp_to_ns
from slip_monitor.live.input_stats import ContactReport, InputStats, SampleThrottle
from slip_monitor.model import params_from_dict, robot_model
from slip_monitor.model.advice import grip_advice
from slip_monitor.model.online import OnlineGrasp
from slip_monitor.model.params import default_params_path, ros_parameters
from slip_monitor.nodes.run import run_node
from slip_monitor.settings import MonitorSettings, node_defaults

NODE_NAME = 'slip_monitor'
RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE, 'best_effort': ReliabilityPolicy.BEST_EFFORT}
# Outputs are published reliably with room for a short stall of the reader.
OUTPUT_DEPTH = 50


def model_defaults():
    """The model's sections of the package's parameter file, as declaration defaults."""
    path = default_params_path()
    return ros_parameters(yaml.safe_load(path.read_text()), path)


def describe_event(event):
    """One log line for a SlipEvent."""
    if event.kind == 'start':
        what = 'grasp lost (no squeeze)' if event.grasp_lost else f'Q_{event.contact} = {event.quality:.3g}'
        return f'slip START contact {event.contact} at t = {event.t:.3f} s ({what})'
    region = event.region
    return (f'slip END   contact {event.contact}: {region.start:.3f} -> {region.end:.3f} s '
            f'({region.end - region.start:.3f} s, peak Q_{event.contact} = {region.peak_quality:.3g} '
            f'at {region.peak_time:.3f} s)')


class SlipMonitorNode(Node):
    """Runs the online grasp model on joint_states and publishes its prediction.

    Raises ValueError naming the parameter and its allowed values when a
    parameter is missing, of the wrong type or out of range.
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        tree = declare_tree(self, model_defaults(), 'model parameter, checked at start-up (see config file)')
        tree['monitor'] = declare_section(self, 'monitor', MonitorSettings, node_defaults('monitor'))
        try:
            self._params = params_from_dict(tree)
            self._settings = MonitorSettings(**tree['monitor'])
        except ValueError as err:
            raise ValueError(f'parameter {err}') from None
        # The robot model (a URDF from /robot_description, when robot.source says so) names and counts the joints.
        self._params = params_with_robot_description(self, self._params)
        self._robot = robot_model(self._params.robot, self._params.gripper)
        self._settings = replace(self._settings, joint_names=self._robot.arm_joint_names(
            self._settings.joint_names, node_defaults('monitor')['joint_names']))
        settings = self._settings
        self._online = OnlineGrasp(self._params)
        self._arm_map = JointNameMap(settings.joint_names)
        self._finger_joints = set(self._robot.finger_joints)
        self._gap_map = JointNameMap([settings.gripper_joint]) if settings.gripper_joint else None
        self._gap = settings.finger_gap
        self._stats = InputStats(time.monotonic())
        self._contacts = [ContactReport(i + 1, settings.warn_quality) for i in range(2)]
        self._markers_due = SampleThrottle(settings.markers_period)
        self._advice_due = SampleThrottle(settings.advice_period)
        self._advice = None
        self._latest_ns = None

        pub = self.create_publisher
        self._wrench = [pub(WrenchStamped, f'~/{frame}/wrench', OUTPUT_DEPTH) for frame in CONTACT_FRAMES]
        self._limit = [pub(WrenchStamped, f'~/{frame}/friction_limit', OUTPUT_DEPTH) for frame in CONTACT_FRAMES]
        self._quality_i = [pub(Float64, f'~/{frame}/quality', OUTPUT_DEPTH) for frame in CONTACT_FRAMES]
        self._slip_i = [pub(Bool, f'~/{frame}/slip', OUTPUT_DEPTH) for frame in CONTACT_FRAMES]
        self._quality = pub(Float64, '~/quality', OUTPUT_DEPTH)
        self._slip = pub(Bool, '~/slip', OUTPUT_DEPTH)
        self._state = pub(JointState, '~/state', OUTPUT_DEPTH)
        self._markers = pub(MarkerArray, '~/markers', OUTPUT_DEPTH)
        self._grip_advice = pub(JointState, '~/grip_advice', OUTPUT_DEPTH)
        self._diagnostics = pub(DiagnosticArray, '/diagnostics', OUTPUT_DEPTH)
        qos = QoSProfile(depth=settings.qos_depth, reliability=RELIABILITY[settings.qos_reliability])
        self.create_subscription(JointState, 'joint_states', self._on_joint_state, qos)
        # Steady time: reports keep coming with use_sim_time and no /clock yet.
        self.create_timer(settings.diagnostics_period, self._report, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.get_logger().info(f'{self._online.mode} mode, window {self._params.estimation.window} samples, '
                               f'delay {self._params.estimation.delay:g} s; robot from {self._params.robot.source}, '
                               f'joints {list(settings.joint_names)}, finger gap from {settings.gripper_joint!r} '
                               f'or {list(self._robot.finger_joints)} else {self._gap:g} m')

    def _on_set_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name == 'monitor.finger_gap':
                try:
                    self._settings = replace(self._settings, finger_gap=parameter.value)
                except ValueError as err:
                    return SetParametersResult(successful=False, reason=str(err))
                self._gap = self._settings.finger_gap
                self.get_logger().info(f'finger gap set to {self._gap:g} m')
        return SetParametersResult(successful=True)

    def _skip(self, reason, detail):
        self._stats.skip(reason, detail)
        self.get_logger().warning(f'sample skipped ({reason}): {detail} [{self._stats.skipped_total} skipped so far]',
                                  throttle_duration_sec=self._settings.log_throttle)

    def _on_joint_state(self, msg):
        arrival = time.perf_counter()
        self._stats.receive()
        try:
            _, q_arm = read_joint_state(msg, self._arm_map)
            if self._gap_map is not None and self._settings.gripper_joint in msg.name:
                gap = read_joint_state(msg, self._gap_map)[1]
            else:
                # The fingers' own joints when the message has them (a URDF gripper), else the parameter.
                fingers = {name: value for name, value in zip(msg.name, msg.position) if name in self._finger_joints}
                finger_gap = self._robot.gap_from_joints(fingers)
                gap = (self._gap if finger_gap is None else finger_gap,)
        except JointStateError as err:
            self._skip(err.reason, str(err))
            return
        step = self._online.push(stamp_to_ns(msg.header.stamp), np.concatenate([q_arm, gap]))
        if step.rejected:
            self._skip('estimator', step.rejected)
            return
        if step.reset:
            self._stats.reset(step.reset)
            self.get_logger().info(f'estimator reset: {step.reset}')
        for event in step.events:
            self.get_logger().info(describe_event(event))
        if step.result is not None:
            self._publish(step.stamp_ns, step.result)
            self._stats.done(time.perf_counter() - arrival)

    def _publish(self, stamp_ns, result):
        messages = grasp_messages(stamp_ns, result, robot=self._robot, frame_prefix=self._params.robot.frame_prefix)
        for i in range(2):
            self._wrench[i].publish(messages.wrenches[i])
            self._limit[i].publish(messages.limits[i])
            self._quality_i[i].publish(messages.qualities[i])
            self._slip_i[i].publish(messages.slips[i])
            self._contacts[i].update(result)
        self._quality.publish(messages.quality)
        self._slip.publish(messages.slip)
        self._state.publish(messages.state)
        self._latest_ns = stamp_ns
        settings = self._settings
        if self._markers_due.due(stamp_ns):
            self._markers.publish(friction_markers(stamp_ns, result, settings.marker_frame,
                                                   settings.marker_force_scale, settings.marker_torque_scale,
                                                   settings.warn_quality))
        if self._advice_due.due(stamp_ns):
            self._advice = grip_advice(result.lam[0], self._params, settings.advice_target)
            advice = grip_advice_message(stamp_ns, settings.advice_joint, self._advice)
            if advice is not None:
                self._grip_advice.publish(advice)

    def _report(self):
        stamp_ns = self._latest_ns if self._latest_ns is not None else self.get_clock().now().nanoseconds
        statuses = []
        for report in self._contacts:
            level, message, values = report.report()
            statuses.append(diagnostic_status(f'{NODE_NAME}: contact {report.contact}', level, message, values,
                                              hardware_id=CONTACT_FRAMES[report.contact - 1]))
        values = self._stats.report(time.monotonic())
        skipped = values['skipped']
        level = 'WARN' if skipped else 'OK'
        message = (f'{skipped} samples skipped (last: {values["last_skip"]})' if skipped
                   else f'{values["processed"]} samples processed')
        statuses.append(diagnostic_status(f'{NODE_NAME}: input', level, message,
                                          dict(values, mode=self._online.mode, finger_gap_m=self._gap)))
        if self._advice is not None:
            advice = self._advice
            statuses.append(diagnostic_status(
                f'{NODE_NAME}: grip advice', 'OK' if advice.feasible else 'WARN', advice.reason,
                {'gap_m': advice.gap, 'grip_force_N': advice.grip_force, 'target': self._settings.advice_target}))
        self._diagnostics.publish(diagnostic_array(stamp_ns, statuses))

    def destroy_node(self):
        """Log the slip regions still open when the node stops, then destroy it."""
        for event in self._online.finish():
            self.get_logger().info(describe_event(event) + ' (closed at shutdown)')
        return super().destroy_node()


def main(args=None):
    """Console script ``slip_monitor_node``: run until Ctrl-C or shutdown; 2 if a parameter is refused."""
    return run_node('slip_monitor_node', __doc__.split('\n\n')[0],
                    'Everything else is a ROS parameter: --ros-args -p NAME:=VALUE or --params-file FILE '
                    '(README "ROS interface").', SlipMonitorNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
