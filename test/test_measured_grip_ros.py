"""The monitor with a force-controlled hand over real DDS: the grip read from the finger's effort, stepped, stale."""

import numpy as np
import pytest
import yaml
from model_cases import FRANKA_READY, FRANKA_URDF
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from ros_harness import RELAXED_LATENCY, RELIABLE, STARTUP_S, collect, log_text, spin_until
from sensor_msgs.msg import JointState

from msg_bridge.diagnostics_reader import read_diagnostic_array
from msg_bridge.grasp_outputs import read_state
from msg_bridge.joint_state import joint_state_from_arrays
from slip_monitor.share import share_path

pytestmark = pytest.mark.ros
FINGER = 0.02                  # each finger's joint [m]: a 40 mm gap on the 50 mm box
SCALE, OFFSET = 2.0, 1.0       # N per unit of effort, N
FALLBACK, RESET = 40.0, 55.0   # N: the preset's set force, and the one set at run time
WINDOW = 32                    # estimation.window
STEP_MS = 4                    # ms between samples: 250 Hz, as the window expects


def measured_params_file(tmp_path):
    """config/franka_hand_box.yaml with the grip measured from panda_finger_joint1's effort."""
    document = yaml.safe_load(share_path('config', 'franka_hand_box.yaml').read_text())
    block = document['/**']['ros__parameters']
    block['robot']['urdf_file'] = str(FRANKA_URDF)
    block['gripper']['grip_force'].update(source='measured', force=FALLBACK, effort_joint='panda_finger_joint1',
                                          effort_scale=SCALE, effort_offset=OFFSET, stale_after=0.05)
    block['monitor'] = {'qos_reliability': 'reliable', 'gripper_joint': '', 'max_latency': RELAXED_LATENCY,
                        'decimate': False, 'diagnostics_period': 0.2, 'log_throttle': 0.0}
    path = tmp_path / 'franka_measured.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


def set_force(node, value):
    client = node.create_client(SetParameters, '/slip_monitor/set_parameters')
    spin_until(node, client.service_is_ready, STARTUP_S, 'the parameter service')
    request = SetParameters.Request(parameters=[Parameter(
        name='gripper.grip_force.force', value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                              double_value=value))])
    future = client.call_async(request)
    spin_until(node, future.done, 10.0, 'set_parameters')
    return future.result().results[0]


def test_effort_measured_grip_with_a_step_and_a_stale_reading(ros, processes, tmp_path):
    states = collect(ros, JointState, '/slip_monitor/state')
    reports = collect(ros, DiagnosticArray, '/diagnostics')
    advice = collect(ros, JointState, '/slip_monitor/grip_advice')
    processes('slip_monitor_node', '--params-file', str(measured_params_file(tmp_path)))
    publisher = ros.create_publisher(JointState, '/joint_states', RELIABLE)
    spin_until(ros, lambda: publisher.get_subscription_count() > 0, 3 * STARTUP_S,
               f'the monitor to subscribe\n{log_text(tmp_path)}')
    names = [f'panda_joint{k}' for k in range(1, 8)] + ['panda_finger_joint1', 'panda_finger_joint2']
    positions = np.r_[FRANKA_READY, FINGER, FINGER]
    start_ns = ros.get_clock().now().nanoseconds

    def send(k, effort):
        """Sample k; once the window is full, paced by the answers so that no message waits in a full queue."""
        efforts = None if effort is None else np.r_[np.zeros(7), effort, effort]
        publisher.publish(joint_state_from_arrays(start_ns + k * STEP_MS * 1_000_000, names, positions,
                                                  efforts=efforts))
        answers = k - WINDOW + 1   # the window answers from its 33rd sample on
        spin_until(ros, lambda: len(states) >= answers, 120.0,
                   f'answer {answers} ({len(states)})\n{log_text(tmp_path)}')

    # 15 N, then a step to 45 N mid-stream, then no effort at all: stale after 50 ms, the set force stands in.
    for k in range(40):
        send(k, (15.0 - OFFSET) / SCALE)
    for k in range(40, 80):
        send(k, (45.0 - OFFSET) / SCALE)
    for k in range(80, 120):
        send(k, None)
    assert len(states) == 120 - WINDOW   # every sample answered once the window is full
    grips = [read_state(msg)[1]['grip_force'] for msg in states]
    # Each answer describes its sample - 20 ms: the grip read then, in order 15, 45, then the fallback.
    changes = [grips[0]] + [b for a, b in zip(grips, grips[1:]) if b != a]
    assert changes == pytest.approx([15.0, 45.0, FALLBACK]), grips
    assert all(value == pytest.approx(FALLBACK) for value in grips[-20:])
    # The advice of a force-controlled hand is a force (effort), with no gap to command (position empty).
    spin_until(ros, lambda: advice, 10.0, 'the grip advice')
    assert list(advice[-1].position) == [] and 0.0 < advice[-1].effort[0] <= 70.0

    def stale_count():
        for msg in reversed(reports):
            status = read_diagnostic_array(msg).get('/slip_monitor: input')
            if status and 'state_grip_stale' in status[2]:
                return int(status[2]['state_grip_stale'])
        return 0
    spin_until(ros, lambda: stale_count() > 0, 10.0, 'the stale readings on /diagnostics')

    # A grasp action changes the set force: the next stale samples use it; a force above max_force is refused.
    assert set_force(ros, RESET).successful
    refused = set_force(ros, 500.0)
    assert not refused.successful and 'max_force=70' in refused.reason
    for k in range(120, 130):
        send(k, None)
    spin_until(ros, lambda: read_state(states[-1])[1]['grip_force'] == pytest.approx(RESET), 20.0,
               f'the new set force\n{log_text(tmp_path)}')
