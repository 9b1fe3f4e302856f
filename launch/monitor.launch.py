"""The slip monitor on a robot's joint states, optionally fed by the IRC5 EGM bridge.

    ros2 launch slip_monitor monitor.launch.py params_file:=my_setup.yaml joint_states:=/robot/joint_states
    ros2 launch slip_monitor monitor.launch.py egm:=true controller_address:=192.168.125.1

params_file: the model's parameter file (default the thesis set-up, config/irb140_pg70_ball.yaml),
which may also hold the monitor's settings in a ``monitor:`` section. With egm:=true the bridge
listens on every interface on egm_port and accepts datagrams from controller_address only, and
publishes the joint states the monitor reads.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description():
    share = get_package_share_directory('slip_monitor')
    joint_states = LaunchConfiguration('joint_states')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=os.path.join(share, 'config', 'irb140_pg70_ball.yaml'),
                              description="the model's parameter file (and optionally monitor: settings)"),
        DeclareLaunchArgument('joint_states', default_value='joint_states',
                              description='the JointState topic the monitor reads (and the bridge publishes)'),
        DeclareLaunchArgument('egm', default_value='false', description='also start irc5_egm_bridge'),
        DeclareLaunchArgument('controller_address', default_value='',
                              description="the IRC5's address; the bridge drops datagrams from any other"),
        DeclareLaunchArgument('egm_port', default_value='6510',
                              description="the bridge's UDP port (the controller's Remote Port Number)"),
        Node(package='slip_monitor', executable='slip_monitor_node', name='slip_monitor', output='screen',
             parameters=[LaunchConfiguration('params_file')], remappings=[('joint_states', joint_states)]),
        Node(package='slip_monitor', executable='irc5_egm_bridge', name='irc5_egm_bridge', output='screen',
             condition=IfCondition(LaunchConfiguration('egm')),
             parameters=[{
                 'egm_bridge.bind_address': '0.0.0.0',
                 'egm_bridge.port': ParameterValue(LaunchConfiguration('egm_port'), value_type=int),
                 'egm_bridge.allowed_sender': ParameterValue(LaunchConfiguration('controller_address'), value_type=str),
                 'egm_bridge.topic': ParameterValue(joint_states, value_type=str),
             }]),
    ])
