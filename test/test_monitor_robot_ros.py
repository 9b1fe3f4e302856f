"""slip_monitor_node and slip_guard_node with their robot from /robot_description, over real DDS.

Joints, finger gap and plans of the Franka-like URDF, not the IRB 140's DH table.
"""

import numpy as np
import pytest
import yaml
from model_cases import FRANKA_GRIPPER, FRANKA_READY, FRANKA_URDF, THESIS
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray
from ros_harness import RELAXED_LATENCY, RELIABLE, STARTUP_S, collect, log_text, spin_until

from msg_bridge.grasp_outputs import read_state
from msg_bridge.joint_state import joint_state_from_arrays, read_record
from msg_bridge.robot_description import ROBOT_DESCRIPTION_QOS
from msg_bridge.trajectory import trajectory_from_plan, VERDICT_CODES
from slip_monitor.model.friction import object_force
from slip_monitor.planning.plan import make_plan

pytestmark = pytest.mark.ros
M, G = THESIS.object.mass, 9.81
FINGER = 0.02  # each Franka finger's joint [m]: the gap is 40 mm


def franka_params_file(tmp_path, timeout, guard=None):
    gripper = {key: list(value) if isinstance(value, tuple) else value
               for key, value in vars(FRANKA_GRIPPER).items() if key != 'grip_force'}   # the default grip
    document = {'/**': {'ros__parameters': {
        'robot': {'source': 'robot_description', 'description_timeout': timeout, 'frame_prefix': 'arm/'},
        'gripper': gripper,
        # The samples go out in a burst: answer each (no decimation), however late a loaded machine makes it.
        'monitor': {'qos_reliability': 'reliable', 'gripper_joint': '', 'max_latency': RELAXED_LATENCY,
                    'decimate': False, 'marker_frame': 'panda_link0'},
        **({'guard': guard} if guard else {}),
    }}}
    path = tmp_path / 'franka.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


def publish_franka_description(ros):
    """The Franka-like URDF on /robot_description, transient local as robot_state_publisher sends it."""
    ros.create_publisher(String, '/robot_description', ROBOT_DESCRIPTION_QOS).publish(
        String(data=FRANKA_URDF.read_text()))


def test_franka_from_robot_description_holds_its_ball_with_the_gap_of_its_fingers(ros, processes, tmp_path):
    publish_franka_description(ros)
    states = collect(ros, JointState, '/slip_monitor/state')
    wrenches = collect(ros, WrenchStamped, '/slip_monitor/contact_1/wrench')
    markers = collect(ros, MarkerArray, '/slip_monitor/markers')
    processes('slip_monitor_node', '--params-file', str(franka_params_file(tmp_path, 20.0)))
    publisher = ros.create_publisher(JointState, '/joint_states', RELIABLE)
    spin_until(ros, lambda: publisher.get_subscription_count() > 0, STARTUP_S, 'the monitor to subscribe')
    names = [f'panda_joint{k}' for k in range(1, 8)] + ['panda_finger_joint1', 'panda_finger_joint2']
    # Stamped on the node's clock: the monitor drops answers later than max_latency after their stamp.
    start_ns = ros.get_clock().now().nanoseconds
    for k in range(60):
        msg = joint_state_from_arrays(start_ns + k * 10_000_000, names, np.r_[FRANKA_READY, FINGER, FINGER])
        publisher.publish(msg)
        spin_until(ros, lambda: True, 0.0, '')
    spin_until(ros, lambda: len(states) >= 10, 20.0, f'the monitor\'s answers\n{log_text(tmp_path)}')
    values = read_state(states[-1])[1]
    # The hand points down: each contact carries m g / 2 along the approach axis; the grip is F_ob at 40 mm.
    grip = float(object_force(2 * FINGER, THESIS.object.diameter, THESIS.object.force_poly))
    assert values['grip_force'] == pytest.approx(grip, rel=1e-9)
    assert values['tangential_1'] == pytest.approx(M * G / 2, rel=1e-6)
    assert values['normal_2'] == pytest.approx(grip, rel=1e-6)
    assert 'robot from robot_description' in log_text(tmp_path)
    # Contact 1's wrench in its finger link of the TF tree: the normal along -y (the squeeze axis), the
    # tangential load across it; the torque about the link origin 45 mm behind the contact.
    spin_until(ros, lambda: len(wrenches) >= 10, 5.0, 'contact wrenches')
    wrench = wrenches[-1]
    assert wrench.header.frame_id == 'arm/panda_leftfinger'
    assert wrench.wrench.force.y == pytest.approx(-values['normal_1'], rel=1e-9)
    assert np.hypot(wrench.wrench.force.x, wrench.wrench.force.z) == pytest.approx(values['tangential_1'], rel=1e-9)
    # RViz draws the friction ellipsoids on the same prefixed TF tree.
    spin_until(ros, lambda: markers, 5.0, 'markers')
    assert {m.header.frame_id for m in markers[-1].markers} == {'arm/panda_link0'}


def test_no_robot_description_stops_the_monitor_with_one_line(processes, tmp_path):
    monitor = processes('slip_monitor_node', '--params-file', str(franka_params_file(tmp_path, 1.0)))
    assert monitor.wait(STARTUP_S) == 2
    text = log_text(tmp_path)
    assert 'waiting up to 1 s for the URDF on /robot_description' in text
    assert ('slip_monitor_node: /robot_description: no robot description within robot.description_timeout=1 s'
            in text)


def test_the_guard_checks_a_plan_of_the_franka_from_robot_description(ros, processes, tmp_path):
    publish_franka_description(ros)
    checks = collect(ros, JointState, '/slip_guard/plan_check')
    # The guard's default joint names are the IRB 140's: on this robot they stand for its own seven.
    processes('slip_guard_node', '--params-file', str(franka_params_file(tmp_path, 20.0, {'finger_gap': 2 * FINGER})))
    plans = ros.create_publisher(JointTrajectory, '/slip_guard/plan', 10)
    spin_until(ros, lambda: plans.get_subscription_count() > 0, STARTUP_S, f'the guard\n{log_text(tmp_path)}')
    names = [f'panda_joint{k}' for k in range(1, 8)]
    still = np.tile(FRANKA_READY, (2, 1))
    plan = make_plan(names, [0.0, 1.0], still, np.zeros_like(still), np.zeros_like(still))
    plans.publish(trajectory_from_plan(plan, 0))
    spin_until(ros, lambda: checks, 20.0, f'the plan check\n{log_text(tmp_path)}')
    values = read_record(checks[-1])[1]
    # Held still, hand down: each contact carries m g / 2 tangentially, no torsion, N = F_ob (3.22).
    grip = float(object_force(2 * FINGER, THESIS.object.diameter, THESIS.object.force_poly))
    assert values['verdict'] == VERDICT_CODES['ok']
    assert values['peak_quality'] == pytest.approx((M * G / 2 / (THESIS.friction.mu * grip)) ** 2, rel=1e-6)


def test_the_guard_refuses_limits_that_do_not_fit_the_robot(ros, processes, tmp_path):
    publish_franka_description(ros)
    guard = processes('slip_guard_node', '--params-file', str(franka_params_file(tmp_path, 20.0, {'retime': True})))
    spin_until(ros, lambda: guard.poll() is not None, STARTUP_S, f'the guard to stop\n{log_text(tmp_path)}')
    assert guard.returncode == 2
    assert ('guard.velocity_limits has 7 values; expected 8: one per arm joint (panda_joint1, '
            in log_text(tmp_path))
