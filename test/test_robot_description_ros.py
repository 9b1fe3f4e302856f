"""/robot_description over real DDS: a late subscriber gets the URDF (transient local); none arriving is one line."""

import dataclasses
import threading

import numpy as np
import pytest
import rclpy
from model_cases import IRB140_URDF, THESIS
from rclpy.node import Node
from std_msgs.msg import String

from msg_bridge.robot_description import (
    ROBOT_DESCRIPTION_QOS,
    params_with_robot_description,
    wait_for_robot_description,
)
from slip_monitor.model import analyze, robot_model
from slip_monitor.model.params import RobotParams

pytestmark = pytest.mark.ros


@pytest.fixture
def ros():
    rclpy.init()
    publisher_node, monitor_node = Node('description_publisher'), Node('description_reader')
    try:
        yield publisher_node, monitor_node
    finally:
        publisher_node.destroy_node()
        monitor_node.destroy_node()
        rclpy.try_shutdown()


def test_late_subscriber_gets_the_urdf_and_the_model_matches_the_dh_table(ros):
    publisher_node, monitor_node = ros
    text = IRB140_URDF.read_text()
    publisher = publisher_node.create_publisher(String, '/robot_description', ROBOT_DESCRIPTION_QOS)
    publisher.publish(String(data=text))  # before anyone subscribes, as robot_state_publisher does at start-up
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(publisher_node)
    params = dataclasses.replace(THESIS, robot=RobotParams(source='robot_description', description_timeout=10.0))
    stop = threading.Event()

    def spin_publisher():  # the reader spins itself while it waits; the publisher's node needs its own spinning
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin_publisher)
    spinner.start()
    try:
        got = params_with_robot_description(monitor_node, params)
    finally:
        stop.set()
        spinner.join()
    assert got.robot.urdf == text
    assert robot_model(got.robot, got.gripper).joint_names[:2] == ('joint_1', 'joint_2')
    q = np.array([[0.1, 0.2, -0.3, 0.4, 0.5, 0.6, 0.0457]] * 3)
    t = np.array([0.0, 0.01, 0.02])
    zero = np.zeros_like(q)
    np.testing.assert_allclose(analyze(t, q, zero, zero, got).T_wc, analyze(t, q, zero, zero, THESIS).T_wc,
                               atol=1e-12)


def test_no_robot_description_is_one_line_naming_topic_and_timeout(ros):
    _, monitor_node = ros
    with pytest.raises(ValueError, match=r'^/robot_description: no robot description within '
                                         r'robot\.description_timeout=0\.3 s') as err:
        wait_for_robot_description(monitor_node, 0.3)
    assert '\n' not in str(err.value)
