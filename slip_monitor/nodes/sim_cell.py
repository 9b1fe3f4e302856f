r"""The ``sim_cell_node``: the MuJoCo cell as a robot with a gripper and a ball, in time.

    sim_cell_node --ros-args -p sim_cell.rate:=1.0 -p sim_cell.initial_gap:=0.04765

Takes plans as a joint_trajectory_controller does (``joint_trajectory``,
trajectory_msgs/JointTrajectory; header stamp 0 starts on arrival) and
gripper commands on ``gripper/joint_trajectory`` (a JointTrajectory for the
finger joint; the last point's position is the gap the gripper moves to at
``cell.gripper_speed``, its effort, when given, the force limit [N] under
``cell.gripper_force``). Publishes ``joint_states`` (the six arm joints and
the finger gap) and ``~/object`` (sensor_msgs/JointState, names
slip_monitor.sim.player.OBJECT_FIELDS in ``position``: the ball's slip
against the fingers; first_slide in ROS time [s], -1 before it) every 1 / ``sim_cell.publish_rate`` of simulated time,
and ``/clock`` when ``sim_cell.publish_clock``. The physics (slip_monitor.sim)
steps on a wall timer up to ``sim_cell.rate`` times the wall time elapsed.
"""

import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
import yaml

from msg_bridge.clock import clock_message
from msg_bridge.joint_state import joint_state_from_arrays
from msg_bridge.parameters import declare_section, declare_tree
from msg_bridge.trajectory import plan_from_trajectory, read_gripper_command
from slip_monitor.model import params_from_dict
from slip_monitor.model.params import default_params_path, ros_parameters
from slip_monitor.nodes.run import run_node
from slip_monitor.settings import node_defaults
from slip_monitor.sim.player import CellPlayer, OBJECT_FIELDS
from slip_monitor.sim.settings import CellSettings, initial_joints, SimCellSettings
from slip_monitor.sim.trajectory import trajectory_points
from slip_monitor.units import NS_PER_S

NODE_NAME = 'sim_cell'
DEPTH = 50
MODEL_SECTIONS = ('robot', 'gripper', 'object', 'friction')


def model_sections():
    """The model's sections the cell needs, from the package's parameter file."""
    path = default_params_path()
    raw = ros_parameters(yaml.safe_load(path.read_text()), path)
    return {name: raw[name] for name in MODEL_SECTIONS}


class SimCellNode(Node):
    """Steps the cell in time and publishes it; ValueError for a bad parameter."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        tree = declare_tree(self, model_sections(), 'model parameter, checked at start-up (see config file)')
        defaults = node_defaults('sim_cell')
        start = declare_tree(self, {'sim_cell': {'initial_joints_deg': defaults['initial_joints_deg']}},
                             'arm joints [deg] at the start, held until a trajectory arrives')
        try:
            params = params_from_dict(tree)
            cell = CellSettings(**declare_section(self, 'cell', CellSettings, node_defaults('cell')))
            self._settings = s = SimCellSettings(**declare_section(self, 'sim_cell', SimCellSettings, defaults))
            q0 = initial_joints(start['sim_cell']['initial_joints_deg'], len(s.joint_names))
        except ValueError as err:
            raise ValueError(f'parameter {err}') from None
        self._player = CellPlayer(params, cell, q0, s.initial_gap, 1.0 / s.publish_rate)
        self._names = list(s.joint_names) + [s.gripper_joint]
        self._origin_ns = int(s.clock_start * NS_PER_S) if s.publish_clock else time.time_ns()
        self._joint_states = self.create_publisher(JointState, 'joint_states', DEPTH)
        self._object = self.create_publisher(JointState, '~/object', DEPTH)
        self._clock = self.create_publisher(ClockMsg, '/clock', DEPTH) if s.publish_clock else None
        reliable = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(JointTrajectory, 'joint_trajectory', self._on_plan, reliable)
        # A gripper command is a state, not an event: only the newest counts, and none waits behind others.
        self.create_subscription(JointTrajectory, 'gripper/joint_trajectory', self._on_gripper,
                                 QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        self._wall_start = time.monotonic()
        self.create_timer(s.tick, self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'cell settled: ball held at q7 = {s.initial_gap:g} m, pads at '
                               f'{self._player.cell.pad_gap():.6f} m; {cell.timestep * 1e3:g} ms steps at '
                               f'{s.rate:g}x real time')

    def _cell_time(self, stamp):
        return (stamp.sec * NS_PER_S + stamp.nanosec - self._origin_ns) / NS_PER_S

    def _on_plan(self, msg):
        try:
            plan = plan_from_trajectory(msg)
            # Stamp 0 starts on arrival, as joint_trajectory_controller reads it.
            start = self._cell_time(msg.header.stamp) if plan.stamp_ns > 0 else 0.0
            points = trajectory_points(plan, self._settings.joint_names, start)
        except ValueError as err:
            self.get_logger().error(f'plan refused: {err}')
            return
        self._player.follow(points)

    def _on_gripper(self, msg):
        try:
            gap, force = read_gripper_command(msg, self._settings.gripper_joint)
        except ValueError as err:
            self.get_logger().error(f'gripper command refused: {err}')
            return
        self._player.cell.command_gap(gap, force)

    def _tick(self):
        target = (time.monotonic() - self._wall_start) * self._settings.rate
        for sample in self._player.advance(target):
            stamp_ns = self._origin_ns + int(round(sample.t * NS_PER_S))
            if self._clock is not None:
                self._clock.publish(clock_message(stamp_ns))
            self._joint_states.publish(joint_state_from_arrays(stamp_ns, self._names, [*sample.q, sample.gap]))
            values = sample.values.copy()
            if values[-1] >= 0.0:
                values[-1] += self._origin_ns / NS_PER_S      # first_slide as a ROS time, like the stamps
            self._object.publish(joint_state_from_arrays(stamp_ns, OBJECT_FIELDS, values))


def main(args=None):
    """Console script ``sim_cell_node``; 2 if a parameter is refused."""
    return run_node('sim_cell_node', __doc__.split('\n\n')[0],
                    'Everything else is a ROS parameter (doc/cell.md).',
                    SimCellNode, args=args, compiles_model=True)


if __name__ == '__main__':
    sys.exit(main())
