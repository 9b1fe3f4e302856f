"""control_msgs/action/FollowJointTrajectory as this environment has it is Jazzy's type, hash for hash.

MoveIt and ros2_control match an action by its type hashes (RIHS01, REP
2011), so a rebuilt control_msgs (tools/build-interfaces.sh) must give the
same. The expected values are not from our build: they are the ones
rosidl_generator_c wrote into a generated header of control_msgs built
against a ROS 2 distribution of the Jazzy line (found in a public colcon
workspace: build/control_msgs/rosidl_generator_c/control_msgs/action/detail/
follow_joint_trajectory__struct.h), whose FollowJointTrajectory.action,
JointTolerance.msg and JointComponentTolerance.msg are unchanged since 2021.
On a Jazzy machine the same test checks the distribution's own package.
"""

import ctypes

import pytest

# type -> RIHS01 hash, as the generated header of the released definitions states them.
JAZZY_HASHES = {
    'FollowJointTrajectory': '738ebcb7a2d7cfa42f9f1001cc99ce3a4383d1cfe508015d9be8485e4b1c66f6',
    'FollowJointTrajectory_Goal': '8a9060704b269608f5a340934cc26e66869dd14bdac29e2e7fd9ec8b9882d205',
    'FollowJointTrajectory_Result': '8002e99ed2c14c6faa522f2a93c26d744c5982f254f9e98ff9c6f19789bdb220',
    'FollowJointTrajectory_Feedback': '3fd0aaecf71725121ae1ff7f01098a5e0da581e672be18a6b2c286cb43d96b49',
    'FollowJointTrajectory_FeedbackMessage': '80398fcb9674a79081a9906e2ccf0c804dd7cb15e22e362e606ee87186beab71',
    'FollowJointTrajectory_SendGoal_Request': '179c93691f1f6d1d115881ff88c3917b7cc6eac2ba4bf56766cc7c4389e19ef1',
}


class _TypeHash(ctypes.Structure):
    """rosidl_runtime_c's rosidl_type_hash_t."""

    _fields_ = [('version', ctypes.c_uint8), ('value', ctypes.c_uint8 * 32)]


def _library_hash(name):
    """The hash the C type support of control_msgs reports for the type name (what rmw announces)."""
    # Found on LD_LIBRARY_PATH, as rmw finds it: the venv's lib/ (the wheels' bootstrap) or /opt/ros/jazzy/lib.
    library = ctypes.CDLL('libcontrol_msgs__rosidl_generator_c.so')
    function = getattr(library, f'control_msgs__action__{name}__get_type_hash')
    function.restype = ctypes.POINTER(_TypeHash)
    function.argtypes = [ctypes.c_void_p]
    found = function(None).contents
    return found.version, bytes(found.value).hex()


@pytest.mark.parametrize('name', sorted(JAZZY_HASHES))
def test_the_type_hash_is_jazzys(name):
    assert _library_hash(name) == (1, JAZZY_HASHES[name])


@pytest.mark.ros
def test_an_action_server_announces_jazzys_feedback_type(ros):
    from control_msgs.action import FollowJointTrajectory
    from rclpy.action import ActionServer

    server = ActionServer(ros, FollowJointTrajectory, 'hash_probe', lambda goal: FollowJointTrajectory.Result())
    try:
        (endpoint,) = ros.get_publishers_info_by_topic('/hash_probe/_action/feedback')
        assert endpoint.topic_type == 'control_msgs/action/FollowJointTrajectory_FeedbackMessage'
        assert str(endpoint.topic_type_hash) == 'RIHS01_' + JAZZY_HASHES['FollowJointTrajectory_FeedbackMessage']
    finally:
        server.destroy()
