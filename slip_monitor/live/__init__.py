"""The live monitor's ROS-free bookkeeping: input counts, throttles, per-contact reports."""
