"""An empty rclpy node in the monitor's place: bench_monitor.py --floor.

Each /joint_states sample is answered at once on /slip_monitor/state,
stamped as the monitor stamps its answers (the sample's stamp minus
estimation.delay), with no model in between: the latency it shows is what
rclpy, the DDS and this machine cost any Python node, the floor under the
monitor's. It runs as the package's nodes run (slip_monitor.nodes.run).
"""

import sys

from rclpy.node import Node
from sensor_msgs.msg import JointState

from bench_monitor import DELAY_NS, QOS  # also puts the project on sys.path
from msg_bridge.joint_state import ns_to_stamp
from slip_monitor.joints import stamp_to_ns
from slip_monitor.nodes.run import run_node


class RelayNode(Node):
    """Answers every joint sample with an empty ~/state, stamped as the monitor's answer to it."""

    def __init__(self):
        super().__init__('slip_monitor')
        self._state = self.create_publisher(JointState, '~/state', QOS)
        self.create_subscription(JointState, '/joint_states', self._answer, QOS)

    def _answer(self, msg):
        out = JointState()
        out.header.stamp = ns_to_stamp(stamp_to_ns(msg.header.stamp) - DELAY_NS)
        self._state.publish(out)


if __name__ == '__main__':
    sys.exit(run_node('relay_node.py', __doc__.split('\n\n')[0], '', RelayNode))
