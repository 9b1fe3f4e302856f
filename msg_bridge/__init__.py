"""The ROS layer's conversions: ROS messages to the package's arrays and records, and back.

One module per kind of message: :mod:`~msg_bridge.joint_state`
(``sensor_msgs/JointState``, built here; joint samples are read by the
ROS-free :mod:`slip_monitor.joints`, which the bag reader shares),
:mod:`~msg_bridge.grasp_outputs` (the monitor's outputs),
:mod:`~msg_bridge.trajectory` (plans, the guard's records, gripper
commands), :mod:`~msg_bridge.diagnostics` and
:mod:`~msg_bridge.diagnostics_reader`, :mod:`~msg_bridge.parameters`,
:mod:`~msg_bridge.robot_description`, :mod:`~msg_bridge.clock`. The EGM
protocol needs no ROS and lives in :mod:`slip_monitor.egm`.
"""
