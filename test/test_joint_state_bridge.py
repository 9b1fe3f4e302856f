"""msg_bridge.joint_state and msg_bridge.diagnostics: message <-> array conversions (no node, no DDS)."""

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from sensor_msgs.msg import JointState

from msg_bridge.diagnostics import diagnostic_array, diagnostic_status
from msg_bridge.joint_state import joint_state_from_arrays, ns_to_stamp
from slip_monitor.joints import JointNameMap, JointStateError, read_joint_state, read_joint_velocities, stamp_to_ns

ARM = [f'joint_{i}' for i in range(1, 7)]


def _msg(names, position, velocity=(), sec=3, nanosec=500_000_000):
    msg = JointState()
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.name = list(names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    return msg


def test_stamp_conversions():
    assert ns_to_stamp(1_500_000_001) == Time(sec=1, nanosec=500_000_001)
    assert stamp_to_ns(Time(sec=1_797_000_000, nanosec=999_999_999)) == 1_797_000_000_999_999_999
    with pytest.raises(ValueError, match='stamp_ns=-1'):
        ns_to_stamp(-1)


def test_build_then_read_is_identity():
    q = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
    qd = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    msg = joint_state_from_arrays(1_797_000_000_123_456_789, ARM, q, qd, frame_id='base')
    assert msg.header.stamp == Time(sec=1_797_000_000, nanosec=123_456_789)
    assert list(msg.name) == ARM and msg.header.frame_id == 'base'
    assert list(msg.effort) == []
    t, q_read = read_joint_state(msg, ARM)
    assert t == pytest.approx(1_797_000_000.123456789, abs=1e-6)
    np.testing.assert_array_equal(q_read, q)
    np.testing.assert_array_equal(read_joint_velocities(msg, ARM), qd)


def test_docstring_example_any_order_extra_joint_with_nan():
    msg = _msg(['j2', 'j1', 'gripper'], [0.2, 0.1, math.nan])
    t, q = read_joint_state(msg, ['j1', 'j2'])
    assert t == 3.5
    np.testing.assert_array_equal(q, [0.1, 0.2])


def test_reordered_message_gives_map_order():
    names = ARM[::-1] + ['extra_a', 'extra_b']
    position = list(range(6, 0, -1)) + [100.0, 200.0]
    joint_map = JointNameMap(ARM)
    _, q = read_joint_state(_msg(names, position), joint_map)
    np.testing.assert_array_equal(q, [1, 2, 3, 4, 5, 6])
    np.testing.assert_array_equal(joint_map.indices(names), [5, 4, 3, 2, 1, 0])


def test_missing_joint_names_it():
    msg = _msg(ARM[:5], [0.0] * 5)
    with pytest.raises(JointStateError, match="lacks joint 'joint_6'") as err:
        read_joint_state(msg, ARM)
    assert err.value.reason == 'missing_joint'
    assert isinstance(err.value, ValueError)


def test_nan_in_mapped_joint_names_joint_and_field():
    position = [0.0, 0.0, math.nan, 0.0, 0.0, 0.0]
    with pytest.raises(JointStateError, match="position of joint 'joint_3' is nan") as err:
        read_joint_state(_msg(ARM, position), ARM)
    assert err.value.reason == 'non_finite'
    velocity = [0.0, math.inf, 0.0, 0.0, 0.0, 0.0]
    with pytest.raises(JointStateError, match="velocity of joint 'joint_2' is inf"):
        read_joint_velocities(_msg(ARM, [0.0] * 6, velocity), ARM)


def test_wrong_lengths_say_which_array():
    with pytest.raises(JointStateError, match='6 names but 5 position values') as err:
        read_joint_state(_msg(ARM, [0.0] * 5), ARM)
    assert err.value.reason == 'length_mismatch'
    with pytest.raises(JointStateError, match='6 names but 0 velocity values'):
        read_joint_velocities(_msg(ARM, [0.0] * 6), ARM)
    with pytest.raises(JointStateError, match=r'velocity shape \(5,\) for 6 names'):
        joint_state_from_arrays(0, ARM, np.zeros(6), np.zeros(5))
    with pytest.raises(JointStateError, match=r'position shape \(2, 3\)'):
        joint_state_from_arrays(0, ARM, np.zeros((2, 3)))


def test_duplicates_refused():
    with pytest.raises(JointStateError, match="'joint_1' twice") as err:
        read_joint_state(_msg(['joint_1', 'joint_1'], [0.0, 1.0]), ['joint_1'])
    assert err.value.reason == 'duplicate_name'
    with pytest.raises(JointStateError, match='twice'):
        JointNameMap(['a', 'a'])
    with pytest.raises(JointStateError, match='twice'):
        joint_state_from_arrays(0, ['a', 'a'], [0.0, 0.0])


def test_build_refuses_nan_and_missing_positions():
    with pytest.raises(JointStateError, match="position of joint 'b' is nan"):
        joint_state_from_arrays(0, ['a', 'b'], [0.0, math.nan])
    with pytest.raises(ValueError, match='positions is None'):
        joint_state_from_arrays(0, ['a'], None)
    with pytest.raises(ValueError, match='no joint names'):
        JointNameMap([])


def test_diagnostic_status_levels_and_values():
    status = diagnostic_status('egm', 'WARN', 'late', {'drops': 3, 'rate_hz': 249.5, 'offset_s': 1.0 / 3.0,
                                                        'armed': True, 'who': 'irc5', 'gap': np.int64(7)},
                               hardware_id='IRC5')
    assert status.level == DiagnosticStatus.WARN
    assert (status.name, status.message, status.hardware_id) == ('egm', 'late', 'IRC5')
    values = {kv.key: kv.value for kv in status.values}
    assert values == {'drops': '3', 'rate_hz': '249.5', 'offset_s': repr(1.0 / 3.0), 'armed': 'True',
                      'who': 'irc5', 'gap': '7'}
    assert float(values['offset_s']) == 1.0 / 3.0
    assert diagnostic_status('x', 'error', '').level == DiagnosticStatus.ERROR
    assert diagnostic_status('x', 0, '').level == DiagnosticStatus.OK
    assert diagnostic_status('x', DiagnosticStatus.STALE, '').level == DiagnosticStatus.STALE
    assert diagnostic_status('x', 'OK', '', {'nan': math.nan}).values[0].value == 'nan'


def test_diagnostic_status_refuses_bad_level_and_value():
    with pytest.raises(ValueError, match="level 'FINE'"):
        diagnostic_status('x', 'FINE', '')
    with pytest.raises(ValueError, match='level 7'):
        diagnostic_status('x', 7, '')
    with pytest.raises(TypeError, match='values=\\[1\\]'):
        diagnostic_status('x', 'OK', '', {'values': [1]})


def test_diagnostic_array_stamp():
    statuses = [diagnostic_status('a', 'OK', ''), diagnostic_status('b', 'ERROR', 'down')]
    array = diagnostic_array(2_000_000_003, statuses)
    assert array.header.stamp == Time(sec=2, nanosec=3)
    assert [s.name for s in array.status] == ['a', 'b']
    assert diagnostic_array(Time(sec=5), []).header.stamp == Time(sec=5)
