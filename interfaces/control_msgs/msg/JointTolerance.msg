# Copyright 2025 ros2_control Development Team. BSD-3-Clause: see LICENSE beside this folder.
# Reproduces control_msgs' released interface (Jazzy, 5.x) field for field, so that the type and its
# hash (RIHS01) are identical to the distribution's and MoveIt and ros2_control talk to it.

# How far position, velocity and acceleration may stray from the setpoint.
# 0: unspecified (the server's default); -1: no limit.

string name
float64 position  # rad or m
float64 velocity  # rad/s or m/s
float64 acceleration  # rad/s^2 or m/s^2
