r"""The ``slip_replay_node``: a logged experiment played as JointState on the ROS graph.

    slip_replay_node --ros-args -p replay.log:=data/synthetic/updown_chirp_SYNTHETIC.csv \
        -p replay.rate:=1.0 -p replay.publish_clock:=true

Plays a CSV joint log (data/README.md) or a rosbag2 bag (.mcap or .db3, via
rosbags) on ``joint_states`` (reliable), optionally with ``/clock``, at a rate
factor: 1 real time, 0 as fast as the monitor keeps up (see
slip_monitor.logs.replay_schedule). With ``replay.resample_rate`` it plays the
log as a live stream would arrive, uniform samples of its offline spline
(slip_monitor.logs.resample). Exits 0 at the end unless looping; 2 for a bad
parameter or an unreadable log.
"""

import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState

from msg_bridge.clock import clock_message
from msg_bridge.joint_state import joint_state_from_arrays
from msg_bridge.parameters import declare_section
from slip_monitor.joints import stamp_to_ns
from slip_monitor.logs.replay_schedule import ReplaySchedule, load_replay_source
from slip_monitor.logs.resample import resample_source
from slip_monitor.nodes.run import run_node
from slip_monitor.settings import ReplaySettings, node_defaults
from slip_monitor.units import NS_PER_S

NODE_NAME = 'slip_replay'
# How long one spin waits for work before the main loop checks whether the replay is over [s].
SPIN_TIMEOUT = 0.1


class ReplayNode(Node):
    """Publishes the samples of a log as they fall due; ``done`` once the last one is out and lingered.

    Raises ValueError naming the parameter (or the file and line) on bad settings or an unreadable log.
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        values = declare_section(self, 'replay', ReplaySettings, node_defaults('replay'))
        try:
            self._settings = settings = ReplaySettings(**values)
        except ValueError as err:
            raise ValueError(f'parameter {err}') from None
        self._source = load_replay_source(settings.log, settings.joint_names, settings.gripper_joint,
                                          settings.bag_topic)
        sampling = 'as logged'
        if settings.resample_rate > 0.0:
            resampled = resample_source(self._source, settings.resample_rate)
            self._source, sampling = resampled.source, resampled.describe()
        clock_start_ns = round(settings.clock_start * NS_PER_S) if settings.publish_clock else None
        self._schedule = ReplaySchedule(self._source.stamps_ns, settings.rate, settings.loop, clock_start_ns,
                                        settings.ack_lag, settings.ack_timeout)
        self._positions = self._source.positions
        self._names = self._source.names
        self._joint_states = self.create_publisher(
            JointState, 'joint_states', QoSProfile(depth=settings.qos_depth, reliability=ReliabilityPolicy.RELIABLE))
        self._clock_pub = (self.create_publisher(ClockMsg, '/clock', settings.qos_depth)
                           if settings.publish_clock else None)
        if settings.rate == 0.0 and settings.ack_topic:
            self.create_subscription(JointState, settings.ack_topic, self._on_ack, settings.qos_depth)
        self._waiting_since = time.monotonic()
        self._done_at = None
        self.done = False
        self.create_timer(settings.tick, self._on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'{self._source.path}: {len(self._source.stamps_ns)} samples of {list(self._names)} '
                               f'({sampling}), rate {settings.rate:g}{", looping" if settings.loop else ""}'
                               f'{", publishing /clock" if settings.publish_clock else ""}')

    def _started(self, now):
        if self._waiting_since is None:
            return True
        settings = self._settings
        if (self._joint_states.get_subscription_count() < settings.wait_for_subscribers
                and now - self._waiting_since < settings.wait_timeout):
            return False
        self._waiting_since = None
        self._schedule.start(now, self.get_clock().now().nanoseconds)
        return True

    def _publish_due(self, now):
        for k in self._schedule.due(now):
            stamp_ns = self._schedule.stamp(k)
            if self._clock_pub is not None:
                self._clock_pub.publish(clock_message(stamp_ns))
            self._joint_states.publish(joint_state_from_arrays(stamp_ns, self._names, self._positions[k]))

    def _on_ack(self, msg):
        if self._schedule.ack(stamp_to_ns(msg.header.stamp)):
            self._publish_due(time.monotonic())

    def _on_tick(self):
        now = time.monotonic()
        if self._done_at is not None:
            self.done = now - self._done_at >= self._settings.linger
            return
        if not self._started(now):
            return
        self._publish_due(now)
        if self._schedule.finished:
            self._done_at = now
            self.get_logger().info(f'end of {self._source.path}: {len(self._source.stamps_ns)} samples published')


def spin_until_done(node):
    """Spin until the replay is over (``node.done``)."""
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while not node.done:
        executor.spin_once(timeout_sec=SPIN_TIMEOUT)


def main(args=None):
    """Console script ``slip_replay_node``: play the log, exit 0 at its end; 2 for bad settings or log."""
    return run_node('slip_replay_node', __doc__.split('\n\n')[0],
                    'Settings are ROS parameters replay.*: --ros-args -p replay.log:=FILE (doc/ros_interface.md).',
                    ReplayNode, spin=spin_until_done, args=args, compiles_model=True)


if __name__ == '__main__':
    sys.exit(main())
