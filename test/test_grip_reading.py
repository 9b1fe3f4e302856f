"""The measured grip force read from a finger joint's effort: scale and offset, held while fresh, stale after."""

import math

import pytest
from sensor_msgs.msg import JointState

from slip_monitor.joints import JointStateError
from slip_monitor.live.samples import GripReading, SampleReader

ARM = [f'joint_{i}' for i in range(1, 7)]
GAP, FINGER = 'gripper_finger_gap', 'finger_joint_1'
MS = 1_000_000


def reader(on_stale='fallback'):
    grip = GripReading(FINGER, scale=2.0, offset=1.0, stale_after=0.05, on_stale=on_stale)
    return SampleReader(ARM, GAP, joint_bound=12.6, gap_min=0.001, gap_bound=0.5, diameter=0.05, grip=grip)


def message(ms, effort=None):
    names = ARM + [GAP, FINGER]
    msg = JointState(name=names, position=[0.1] * 6 + [0.04, 0.02],
                     effort=[] if effort is None else [0.0] * 7 + [float(effort)])
    msg.header.stamp.sec, msg.header.stamp.nanosec = 5, ms * MS
    return msg


def test_effort_is_scaled_and_held_while_fresh_then_stale():
    samples = reader()
    assert samples.read(message(0, effort=7.0), 0.04).grip_force == 15.0   # 2 N/unit * 7 + 1 N
    held = samples.read(message(40), 0.04)          # no effort: the last reading, 40 ms old
    assert (held.grip_force, held.grip_state) == (15.0, '')
    stale = samples.read(message(60), 0.04)         # 60 ms > stale_after: the set force stands in
    assert math.isnan(stale.grip_force) and stale.grip_state == 'grip_stale'
    assert samples.read(message(70, effort=-3.0), 0.04).grip_state == 'grip_stale'   # -5 N is no reading
    assert samples.read(message(80, effort=22.0), 0.04).grip_force == 45.0


def test_stale_skip_refuses_the_sample_and_no_reading_reads_nan():
    with pytest.raises(JointStateError, match='no grip reading') as refused:
        reader('skip').read(message(0), 0.04)
    assert refused.value.reason == 'grip_stale'
    plain = SampleReader(ARM, GAP, joint_bound=12.6, gap_min=0.001, gap_bound=0.5, diameter=0.05)
    sample = plain.read(message(0, effort=7.0), 0.04)
    assert math.isnan(sample.grip_force) and sample.grip_state == ''
