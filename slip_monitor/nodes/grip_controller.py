r"""The ``grip_controller_node``: the monitor's grip advice in, a finger-gap command out.

    grip_controller_node --ros-args -r grip_advice:=/slip_monitor/grip_advice \
        -r gripper/joint_trajectory:=/gripper_controller/joint_trajectory

Subscribes ``grip_advice`` (sensor_msgs/JointState: position = the widest
safe gap [m] of joint ``grip_controller.gripper_joint``) and publishes
``gripper/joint_trajectory`` (trajectory_msgs/JointTrajectory, one point:
the gap [m] and the force limit [N] as effort, time_from_start 0) on every
advice and every ``grip_controller.period``, so a gripper that starts late
still gets it. The logic, its limits, hysteresis and hold time are
slip_monitor.control.grip; this node only wires it to ROS. Times are the
node's clock at arrival (sim time with use_sim_time), so stale advice is
judged on the same clock as the timer.
"""

import sys

from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
import yaml

from msg_bridge.parameters import declare_section, declare_tree
from msg_bridge.trajectory import gripper_command_message
from slip_monitor.control.grip import GripController, GripSettings
from slip_monitor.joints import JointNameMap, JointStateError, read_joint_state
from slip_monitor.model.friction import object_force
from slip_monitor.model.params import default_params_path, ObjectParams, ros_parameters
from slip_monitor.nodes.run import run_node
from slip_monitor.settings import node_defaults

NODE_NAME = 'grip_controller'
DEPTH = 10


def object_defaults():
    """The ``object`` section of the package's parameter file: the held object's F_ob (4.3)."""
    path = default_params_path()
    return {'object': ros_parameters(yaml.safe_load(path.read_text()), path)['object']}


class GripControllerNode(Node):
    """Runs GripController on ~/grip_advice; ValueError for a bad parameter."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        tree = declare_tree(self, object_defaults(), 'held object, for the force limit (see the parameter file)')
        raw = declare_section(self, 'grip_controller', GripSettings, node_defaults('grip_controller'))
        try:
            held = ObjectParams(**tree['object'])
            self._settings = GripSettings(**raw)
            self._controller = GripController(
                self._settings, lambda gap: float(object_force(gap, held.diameter, held.force_poly)))
        except ValueError as err:
            raise ValueError(f'parameter {err}') from None
        self._joint = JointNameMap([self._settings.gripper_joint])
        self._command = self.create_publisher(JointTrajectory, 'gripper/joint_trajectory', DEPTH)
        # Only the newest advice counts: none waits behind older ones.
        self.create_subscription(JointState, 'grip_advice', self._on_advice, 1)
        self.create_timer(self._settings.period, self._update)
        self.get_logger().info(f'nominal gap {self._settings.nominal_gap:g} m, narrowest '
                               f'{self._controller.floor:g} m (min_gap or F_ob <= {self._settings.max_force:g} N)')

    def _now(self):
        return self.get_clock().now().nanoseconds

    def _on_advice(self, msg):
        try:
            gap = read_joint_state(msg, self._joint)[1][0]
        except JointStateError as err:
            self.get_logger().warning(f'advice ignored: {err}', throttle_duration_sec=5.0)
            return
        self._controller.advise(self._now() * 1e-9, gap)
        self._update()

    def _update(self):
        now = self._now()
        command = self._controller.update(now * 1e-9)
        self._command.publish(gripper_command_message(now, self._settings.gripper_joint, command,
                                                      self._settings.max_force))


def main(args=None):
    """Console script ``grip_controller_node``; 2 if a parameter is refused."""
    return run_node('grip_controller_node', __doc__.split('\n\n')[0],
                    'Everything else is a ROS parameter (doc/cell.md).',
                    GripControllerNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
