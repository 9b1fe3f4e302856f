"""Joint logs (CSV), rosbag2 bags, resampling and the replay schedule; free of ROS."""
