"""Controllers that act on the monitor's outputs, free of ROS (slip_monitor.control.grip)."""
