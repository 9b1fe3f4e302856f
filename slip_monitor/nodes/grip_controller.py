r"""The ``grip_controller_node``: the monitor's grip advice in, a gripper command out.

    grip_controller_node --ros-args --params-file config/franka_hand_box.yaml \
        -r grip_advice:=/slip_monitor/grip_advice -r gripper/joint_trajectory:=/gripper_controller/joint_trajectory

Subscribes ``grip_advice`` (sensor_msgs/JointState of joint
``grip_controller.gripper_joint``: position = the widest safe gap [m],
effort = the least safe grip force [N]) and publishes
``gripper/joint_trajectory`` (trajectory_msgs/JointTrajectory, one point,
time_from_start 0) on every advice and every ``grip_controller.period``, so
a gripper that starts late still gets it. The mode follows the parameter
file's ``gripper.grip_force.source``: polynomial (a position-controlled
gripper squeezing a soft object) reads the advice's position and commands
the gap [m] with the force limit [N] as effort; constant or measured (a
force-controlled gripper) reads the advice's effort and commands the force
[N] as effort, with position ``grip_controller.min_gap`` (close onto the
object). The logic, its limits, hysteresis and hold time are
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
from slip_monitor.control.grip import ForceGripController, GripController, GripSettings
from slip_monitor.joints import JointNameMap, JointStateError, read_joint_efforts, read_joint_state
from slip_monitor.model.friction import object_force
from slip_monitor.model.params import (default_params_path, GripForceParams, ObjectParams, ros_parameters,
                                       with_defaults)
from slip_monitor.nodes.run import run_node
from slip_monitor.settings import node_defaults

NODE_NAME = 'grip_controller'
DEPTH = 10


def model_defaults():
    """The held object and the gripper's grip force, from the package's parameter file with every key filled in."""
    path = default_params_path()
    tree = with_defaults(ros_parameters(yaml.safe_load(path.read_text()), path))
    return {'object': tree['object'], 'gripper': tree['gripper']}


class GripControllerNode(Node):
    """Runs GripController (gap) or ForceGripController (force) on ~/grip_advice; ValueError for a bad parameter."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        tree = declare_tree(self, model_defaults(), 'held object and grip force source, for the mode and the '
                                                    'force limit (see the parameter file)')
        raw = declare_section(self, 'grip_controller', GripSettings, node_defaults('grip_controller'))
        try:
            held = ObjectParams(**tree['object'])
            grip = GripForceParams(**tree['gripper']['grip_force'])
            self._settings = s = GripSettings(**raw)
            self._force_mode = grip.force_controlled
            if self._force_mode:
                self._controller = ForceGripController(s, grip.force, grip.max_force)
            else:
                self._controller = GripController(
                    s, lambda gap: float(object_force(gap, held.diameter, held.force_poly)))
        except ValueError as err:
            raise ValueError(f'parameter {err}') from None
        self._joint = JointNameMap([s.gripper_joint])
        self._command = self.create_publisher(JointTrajectory, 'gripper/joint_trajectory', DEPTH)
        # Only the newest advice counts: none waits behind older ones.
        self.create_subscription(JointState, 'grip_advice', self._on_advice, 1)
        self.create_timer(s.period, self._update)
        if self._force_mode:
            self.get_logger().info(f'force mode ({grip.source}): nominal force {grip.force:g} N, at most '
                                   f'{self._controller.ceiling:g} N')
        else:
            self.get_logger().info(f'gap mode: nominal gap {s.nominal_gap:g} m, narrowest {self._controller.floor:g} m '
                                   f'(min_gap or F_ob <= {s.max_force:g} N)')

    def _now(self):
        return self.get_clock().now().nanoseconds

    def _on_advice(self, msg):
        try:
            if self._force_mode:
                value = read_joint_efforts(msg, self._joint)[0]
            else:
                value = read_joint_state(msg, self._joint)[1][0]
        except JointStateError as err:
            self.get_logger().warning(f'advice ignored: {err}', throttle_duration_sec=5.0)
            return
        self._controller.advise(self._now() * 1e-9, value)
        self._update()

    def _update(self):
        now = self._now()
        command = self._controller.update(now * 1e-9)
        s = self._settings
        gap, force = (s.min_gap, command) if self._force_mode else (command, s.max_force)
        self._command.publish(gripper_command_message(now, s.gripper_joint, gap, force))


def main(args=None):
    """Console script ``grip_controller_node``; 2 if a parameter is refused."""
    return run_node('grip_controller_node', __doc__.split('\n\n')[0],
                    'Everything else is a ROS parameter (doc/cell.md).',
                    GripControllerNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
