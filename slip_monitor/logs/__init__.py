"""Motion data files: the CSV format, joint logs, rosbag2 bags, resampling and the replay schedule; free of ROS."""
