"""A logged experiment (CSV joint log or rosbag2 bag) replayed through the slip monitor.

    ros2 launch slip_monitor replay.launch.py
    ros2 launch slip_monitor replay.launch.py log:=/path/run.mcap rate:=2.0 loop:=true

log: default the reconstructed experiment UD-7 (data/experiments/UD-7.csv, SYNTHETIC). With
sim_time:=true (the default) the replay publishes /clock with the log's times (its first sample
at replay.clock_start, 1 s) and the monitor runs on it. The monitor reads the replay reliably, so no sample is lost.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description():
    share = get_package_share_directory('slip_monitor')
    sim_time = ParameterValue(LaunchConfiguration('sim_time'), value_type=bool)
    return LaunchDescription([
        DeclareLaunchArgument('log', default_value=os.path.join(share, 'data', 'experiments', 'UD-7.csv'),
                              description='CSV joint log, or a rosbag2 bag (.mcap, .db3 or its folder)'),
        DeclareLaunchArgument('params_file', default_value=os.path.join(share, 'config', 'irb140_pg70_ball.yaml'),
                              description="the model's parameter file (and optionally monitor: settings)"),
        DeclareLaunchArgument('rate', default_value='1.0',
                              description='1 real time, 2 twice as fast, 0 as fast as the monitor keeps up'),
        DeclareLaunchArgument('loop', default_value='false', description='start again at the end'),
        DeclareLaunchArgument('sim_time', default_value='true', description="publish /clock and run the monitor on it"),
        Node(package='slip_monitor', executable='slip_monitor_node', name='slip_monitor', output='screen',
             parameters=[LaunchConfiguration('params_file'),
                         {'use_sim_time': sim_time, 'monitor.qos_reliability': 'reliable'}]),
        Node(package='slip_monitor', executable='slip_replay_node', name='slip_replay', output='screen',
             parameters=[{
                 'replay.log': ParameterValue(LaunchConfiguration('log'), value_type=str),
                 'replay.rate': ParameterValue(LaunchConfiguration('rate'), value_type=float),
                 'replay.loop': ParameterValue(LaunchConfiguration('loop'), value_type=bool),
                 'replay.publish_clock': sim_time,
                 'replay.wait_for_subscribers': 1,
             }]),
    ])
