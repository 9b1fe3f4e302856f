"""``rosgraph_msgs/Clock`` for nodes that drive sim time (use_sim_time)."""

from rosgraph_msgs.msg import Clock

from msg_bridge.joint_state import ns_to_stamp


def clock_message(stamp_ns):
    """Clock at ``stamp_ns`` [ns of ROS time]; ValueError if negative."""
    return Clock(clock=ns_to_stamp(stamp_ns))
