"""Unit constants shared by the whole package (the model itself works in SI seconds)."""

NS_PER_S = 1_000_000_000   # ROS stamps are integer nanoseconds
