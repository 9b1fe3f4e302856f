# Copyright 2025 ros2_control Development Team. BSD-3-Clause: see LICENSE beside this folder.
# Reproduces control_msgs' released interface (Jazzy, 5.x) field for field, so that the type and its
# hash (RIHS01) are identical to the distribution's and MoveIt and ros2_control talk to it.

# JointTolerance for one component of a multi-DOF joint: an axis, the translation's Euclidean
# norm [m, m/s, m/s^2], or the rotation [rad, rad/s, rad/s^2]. Z_AXIS only for floating joints.

uint16 X_AXIS=1
uint16 Y_AXIS=2
uint16 Z_AXIS=3
uint16 TRANSLATION=4
uint16 ROTATION=5

string joint_name
uint16 component
float64 position
float64 velocity
float64 acceleration
