"""The URDF on ``/robot_description`` (std_msgs/String), as robot_state_publisher publishes it.

robot_state_publisher publishes the URDF once, reliable and transient local,
so a subscriber with the same QoS gets it however late it starts.
:func:`wait_for_robot_description` waits for it with a timeout;
:func:`params_with_robot_description` puts it into the model's parameters.
"""

import time
from dataclasses import replace

from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

ROBOT_DESCRIPTION_TOPIC = '/robot_description'
ROBOT_DESCRIPTION_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                                   reliability=ReliabilityPolicy.RELIABLE)
SPIN_STEP_S = 0.05


def wait_for_robot_description(node, timeout, topic=ROBOT_DESCRIPTION_TOPIC):
    """Spin `node` until the URDF arrives on `topic`; return its text.

    Logs that it waits. Raises ValueError naming the topic and the timeout
    [s] when nothing arrives in time.
    """
    received = []
    subscription = node.create_subscription(String, topic, lambda msg: received.append(msg.data),
                                            ROBOT_DESCRIPTION_QOS)
    # Made before the wait is announced: a Ctrl-C during the wait then lands in spin_once, not in a constructor.
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    node.get_logger().info(f'robot.source=robot_description: waiting up to {timeout:g} s for the URDF on {topic}')
    deadline = time.monotonic() + timeout
    try:
        while not received and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=SPIN_STEP_S)
    finally:
        executor.remove_node(node)
        executor.shutdown()
        node.destroy_subscription(subscription)
    if not received:
        raise ValueError(f'{topic}: no robot description within robot.description_timeout={timeout:g} s '
                         '(is robot_state_publisher running, on this ROS_DOMAIN_ID?)')
    node.get_logger().info(f'robot description from {topic}: {len(received[0])} characters')
    return received[0]


def params_with_robot_description(node, params):
    """Params whose robot is the URDF on /robot_description when robot.source says so; else params unchanged."""
    if params.robot.source != 'robot_description':
        return params
    text = wait_for_robot_description(node, params.robot.description_timeout)
    return replace(params, robot=replace(params.robot, urdf=text))
