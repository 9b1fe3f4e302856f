"""An empty rclpy node in the monitor's place: bench_monitor.py --floor.

Each /joint_states sample is answered at once on /slip_monitor/state,
stamped as the monitor stamps its answers (the sample's stamp minus
estimation.delay), with no model in between: the latency it shows is what
rclpy, the DDS and this machine cost any Python node, the floor under the
monitor's.
"""

import os
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from msg_bridge.joint_state import ns_to_stamp  # noqa: E402
from slip_monitor.joints import stamp_to_ns  # noqa: E402
from slip_monitor.model import load_params  # noqa: E402
from slip_monitor.model.params import default_params_path  # noqa: E402

QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def main():
    delay_ns = round(load_params(default_params_path()).estimation.delay * 1e9)
    rclpy.init()
    node = Node('slip_monitor')
    state = node.create_publisher(JointState, '~/state', QOS)

    def answer(msg):
        out = JointState()
        out.header.stamp = ns_to_stamp(stamp_to_ns(msg.header.stamp) - delay_ns)
        state.publish(out)

    node.create_subscription(JointState, '/joint_states', answer, QOS)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
