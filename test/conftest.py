"""Shared test set-up: isolate every ROS test run on its own DDS domain.

Set at import time, so in-process rclpy and any node started as a
subprocess inherit the same isolated, localhost-only domain.
"""

import os
import tempfile

os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='slip_monitor_roslog_'))
os.environ.setdefault('MPLBACKEND', 'Agg')
