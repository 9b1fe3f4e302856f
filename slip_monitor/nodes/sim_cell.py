r"""The ``sim_cell_node``: the MuJoCo cell as a robot with a gripper and the object it holds, in time.

    sim_cell_node --ros-args -p sim_cell.rate:=1.0 -p sim_cell.initial_gap:=0.04765

Takes plans as a joint_trajectory_controller does (``joint_trajectory``,
trajectory_msgs/JointTrajectory, and the action ``follow_joint_trajectory``,
control_msgs/action/FollowJointTrajectory; header stamp 0 starts on
arrival; a newer plan or goal preempts the running goal, a cancel holds the
arm where it is; the result comes when the plan's last point is reached) and
gripper commands on ``gripper/joint_trajectory`` (a JointTrajectory for the
finger joint; the last point's position is the gap the gripper moves to at
``cell.gripper_speed``, its effort, when given, the force limit [N] under
``cell.gripper_force``; a force-controlled gripper, gripper.grip_force.source
constant or measured, pushes with that effort instead, whatever the gap).
Publishes ``joint_states`` (the arm joints and the finger gap, whose effort
is the pads' force [N]) and ``~/object`` (sensor_msgs/JointState, names
slip_monitor.sim.player.OBJECT_FIELDS in ``position``: the object's slip
against the fingers; first_slide in ROS time [s], -1 before it) every 1 / ``sim_cell.publish_rate`` of simulated time,
and ``/clock`` when ``sim_cell.publish_clock``. The physics (slip_monitor.sim)
steps on a wall timer up to ``sim_cell.rate`` times the wall time elapsed; a machine too
loaded for that rate slows the simulated time down instead of stepping in ever longer batches.
"""

import sys
import time

from control_msgs.action import FollowJointTrajectory
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
import yaml

from msg_bridge.clock import clock_message
from msg_bridge.follow_joint_trajectory import feedback_message, plan_from_goal
from msg_bridge.joint_state import joint_state_from_arrays
from msg_bridge.parameters import declare_section, declare_tree
from msg_bridge.trajectory import plan_from_trajectory, read_gripper_command
from slip_monitor.model import params_from_dict
from slip_monitor.model.params import default_params_path, ros_parameters, with_defaults
from slip_monitor.nodes.run import run_node
from slip_monitor.nodes.waiting import sleep
from slip_monitor.settings import node_defaults
from slip_monitor.sim.player import CellPlayer, OBJECT_FIELDS
from slip_monitor.sim.settings import CellSettings, initial_joints, SimCellSettings
from slip_monitor.sim.trajectory import trajectory_points
from slip_monitor.units import NS_PER_S

NODE_NAME = 'sim_cell'
DEPTH = 50
MODEL_SECTIONS = ('robot', 'gripper', 'object', 'friction')
# [s] wall time between feedback messages of a running goal (joint_trajectory_controller's
# action_monitor_rate is 20 Hz).
FEEDBACK_PERIOD = 0.05
# [s] of simulated time one tick steps at most.
MAX_TICK_STEP = 0.02
# What Jazzy's joint_trajectory_controller answers (ABORTED, INVALID_GOAL) a goal that a newer one preempts;
# Humble's ended it CANCELED with 'Current goal cancelled due to new incoming action.'.
PREEMPTED = 'Current goal preempted by new incoming action.'


def model_sections():
    """The model's sections the cell needs, from the package's parameter file."""
    path = default_params_path()
    # Every key of the schema, so that a preset's (an object's shape, a grip force source) is declared too.
    raw = with_defaults(ros_parameters(yaml.safe_load(path.read_text()), path))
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
        self._clock_topic = self.create_publisher(ClockMsg, '/clock', DEPTH) if s.publish_clock else None
        reliable = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(JointTrajectory, 'joint_trajectory', self._on_plan, reliable)
        # A gripper command is a state, not an event: only the newest counts, and none waits behind others.
        self.create_subscription(JointTrajectory, 'gripper/joint_trajectory', self._on_gripper,
                                 QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        # The running goal: (goal handle, cell time its plan ends) or None.
        self._goal = None
        ActionServer(self, FollowJointTrajectory, 'follow_joint_trajectory', self._execute_goal,
                     goal_callback=self._on_goal, cancel_callback=lambda request: CancelResponse.ACCEPT)
        self._wall_start = time.monotonic()
        self.create_timer(s.tick, self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'cell settled: object held at q7 = {self._player.cell.gap:g} m, pads at '
                               f'{self._player.cell.pad_gap():.6f} m; {cell.timestep * 1e3:g} ms steps at '
                               f'{s.rate:g}x real time')

    def _cell_time(self, stamp_ns):
        return (stamp_ns - self._origin_ns) / NS_PER_S

    def _stamp_ns(self, t):
        return self._origin_ns + int(round(t * NS_PER_S))

    def _points(self, plan):
        """TrajectoryPoints of a JointPlan in the cell's time; ValueError for one the cell cannot follow."""
        # Stamp 0 starts on arrival, as joint_trajectory_controller reads it.
        start = self._cell_time(plan.stamp_ns) if plan.stamp_ns > 0 else 0.0
        return trajectory_points(plan, self._settings.joint_names, start)

    def _on_plan(self, msg):
        try:
            points = self._points(plan_from_trajectory(msg))
        except ValueError as err:
            self.get_logger().error(f'plan refused: {err}')
            return
        self._goal = None
        self._player.follow(points)

    def _on_goal(self, goal):
        """Refuse, as joint_trajectory_controller does, a goal the cell cannot follow (it has no reason field)."""
        try:
            self._points(plan_from_goal(goal))
        except ValueError as err:
            self.get_logger().error(f'goal refused: {err}')
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    async def _execute_goal(self, goal_handle):
        """Follow the goal's plan until its end, a cancel (hold there) or a newer plan or goal."""
        end = self._player.follow(self._points(plan_from_goal(goal_handle.request)))
        self._goal = running = (goal_handle, end)
        names = list(self._settings.joint_names)
        while True:
            if self._goal is not running:
                goal_handle.abort()
                return FollowJointTrajectory.Result(error_code=FollowJointTrajectory.Result.INVALID_GOAL,
                                                    error_string=PREEMPTED)
            if goal_handle.is_cancel_requested:
                self._player.stop()
                self._goal = None
                goal_handle.canceled()
                return FollowJointTrajectory.Result()
            if self._player.cell.t >= end:
                self._goal = None
                goal_handle.succeed()
                return FollowJointTrajectory.Result(error_code=FollowJointTrajectory.Result.SUCCESSFUL)
            goal_handle.publish_feedback(feedback_message(self._stamp_ns(self._player.cell.t), names,
                                                          self._player.arm([self._player.cell.t])[0]))
            await sleep(self, FEEDBACK_PERIOD)

    def _on_gripper(self, msg):
        try:
            gap, force = read_gripper_command(msg, self._settings.gripper_joint)
        except ValueError as err:
            self.get_logger().error(f'gripper command refused: {err}')
            return
        self._player.cell.command_gap(gap, force)

    def _tick(self):
        target = (time.monotonic() - self._wall_start) * self._settings.rate
        behind = target - self._player.cell.t - MAX_TICK_STEP
        if behind > 0.0:
            # Slower than the rate asks (a loaded machine): fall behind for good rather than step ever longer
            # batches, which would hold the executor and leave goals, cancels and commands waiting.
            self._wall_start += behind / self._settings.rate
            target -= behind
        for sample in self._player.advance(target):
            stamp_ns = self._stamp_ns(sample.t)
            if self._clock_topic is not None:
                self._clock_topic.publish(clock_message(stamp_ns))
            # The arm's efforts are not simulated (0); the gripper's is the pads' force, as a gripper reports it.
            efforts = [0.0] * len(sample.q) + [sample.grip_force]
            self._joint_states.publish(joint_state_from_arrays(stamp_ns, self._names, [*sample.q, sample.gap],
                                                               efforts=efforts))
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
