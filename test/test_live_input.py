"""The monitor's input path without a node: message -> sample, counts, levels, loss, bounded caches."""

import tracemalloc
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import JointState

from slip_monitor.joints import JointNameMap, JointStateError
from slip_monitor.live.input_stats import InputStats, LossCounter
from slip_monitor.live.samples import SampleReader

ARM = [f'joint_{i}' for i in range(1, 7)]
GAP = 'gripper_finger_gap'
D_E = 0.0527
NS = 1_000_000_000


def reader():
    return SampleReader(ARM, GAP, joint_bound=12.6, gap_min=0.001, gap_bound=0.5, diameter=D_E)


def message(names=ARM, position=(0.1,) * 6, velocity=(), effort=(), sec=5, nanosec=0):
    msg = JointState(name=list(names), position=[float(v) for v in position], velocity=[float(v) for v in velocity],
                     effort=[float(v) for v in effort])
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    return msg


@pytest.mark.parametrize('msg, reason', [
    (message(position=(0.1,) * 5), 'length_mismatch'),
    (message(velocity=(0.0,) * 5), 'length_mismatch'),
    (message(effort=(0.0,) * 7), 'length_mismatch'),
    (message(names=ARM[:5], position=(0.1,) * 5), 'missing_joint'),
    (message(position=(0.1, np.nan, 0.1, 0.1, 0.1, 0.1)), 'non_finite'),
    (message(position=(0.1, 1e155, 0.1, 0.1, 0.1, 0.1)), 'out_of_range'),
    (message(position=(0.1, -1e308, 0.1, 0.1, 0.1, 0.1)), 'out_of_range'),
    (message(names=ARM + [GAP], position=(0.1,) * 6 + (1e6,)), 'out_of_range'),
    (message(sec=-3), 'bad_stamp'),
    (message(sec=0), 'bad_stamp'),
    (SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(sec=1, nanosec=0)), name=ARM, position='abcdef',
                     velocity=[], effort=[]), 'non_finite'),
    (SimpleNamespace(header=None, name=ARM, position=[0.0] * 6, velocity=[], effort=[]), 'malformed'),
])
def test_each_unusable_message_has_its_reason(msg, reason):
    with pytest.raises(JointStateError) as err:
        reader().read(msg, 0.04)
    assert err.value.reason == reason


@pytest.mark.parametrize('gap, grasp, q7', [(0.04, '', 0.04), (0.0, 'closed', 0.0), (-0.01, 'closed', 0.0),
                                            (1e-12, 'closed', 1e-12), (D_E, 'open', D_E), (0.2, 'open', 0.2)])
def test_gap_states(gap, grasp, q7):
    sample = reader().read(message(names=ARM + [GAP], position=(0.1,) * 6 + (gap,), sec=2, nanosec=7), 0.04)
    assert sample.grasp == grasp and sample.q[-1] == q7 and sample.stamp_ns == 2 * NS + 7
    assert reader().read(message(), 0.03).q[-1] == 0.03      # no gap joint: the parameter's


names = st.lists(st.sampled_from(ARM + [GAP, 'x', '']) | st.text(max_size=3), max_size=9)
floats = st.floats(allow_nan=True, allow_infinity=True) | st.floats(-20.0, 20.0)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(names, st.lists(floats, max_size=9), st.lists(floats, max_size=9), st.lists(floats, max_size=9),
       st.integers(-2**31, 2**31 - 1), st.integers(0, NS - 1), floats)
def test_message_to_sample_never_raises_anything_else(name, position, velocity, effort, sec, nanosec, gap):
    msg = JointState(name=name, position=position, velocity=velocity, effort=effort)
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    try:
        sample = reader().read(msg, gap)
    except JointStateError as err:
        assert err.reason in ('missing_joint', 'duplicate_name', 'length_mismatch', 'non_finite', 'out_of_range',
                              'bad_stamp', 'malformed')
        return
    assert sample.stamp_ns > 0 and sample.q.shape == (7,) and np.all(np.isfinite(sample.q))
    assert np.all(np.abs(sample.q[:6]) <= 12.6) and 0.0 <= sample.q[6] <= 0.5


def test_every_sample_is_accounted_for_and_levels_clear():
    stats = InputStats(now=0.0)
    for k in range(10):
        stats.receive(sequence=k + 1, stamp_ns=k)
    stats.processed(0.001)
    stats.decimated(6)
    stats.skip('warming_up', 'filling')
    stats.skip('out_of_range', 'joint_2 at 1e155 rad')
    stats.skip('duplicate', 'repeat')
    level, message, values = stats.report(now=1.0)
    assert level == 'WARN' and '1 out_of_range' in message and '6 decimated' in message
    assert values['received'] == values['processed'] + values['decimated'] + values['skipped'] == 10
    assert values['skipped_out_of_range'] == 1 and values['latency_max_ms'] == pytest.approx(1.0)
    # The next period has no fault: OK, while the totals stay.
    for k in range(10, 15):
        stats.receive(sequence=k + 1, stamp_ns=k)
        stats.processed(0.002)
    level, message, values = stats.report(now=2.0)
    assert level == 'OK' and values['received'] == 15 and values['skipped_out_of_range'] == 1
    assert stats.report(now=3.0)[0] == 'WARN' and 'no joint_states sample' in stats.report(now=4.0)[1]
    stats.receive()
    stats.skip('model_error', 'ValueError: no solution')
    level, _, values = stats.report(now=5.0)
    assert level == 'ERROR' and values['last_model_error'] == 'ValueError: no solution'


def test_loss_from_sequence_numbers_and_from_stamp_gaps():
    by_sequence = LossCounter()
    for sequence in (1, 2, 5, 6, 10, 3, 4):             # 3 then 4 lost, back to 3: a new publisher
        by_sequence.observe(sequence, None)
    assert by_sequence.lost == 2 + 3
    by_stamp = LossCounter(expected_period=0.004)
    for stamp_ms in (0, 4, 8, 20, 24, 25, 40):           # 12 ms: 2 lost; 15 ms: 3 lost (3.75 periods -> 4 - 1)
        by_stamp.observe(None, stamp_ms * 1_000_000)
    assert by_stamp.lost == 2 + 3
    assert LossCounter().lost == 0


def test_joint_name_map_memory_stays_flat_with_ever_new_name_orders():
    joint_map = JointNameMap(ARM)

    def feed(start, count):
        for k in range(start, start + count):
            joint_map.indices(ARM + [f'extra_{k}'])

    feed(0, 1000)
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    feed(1000, 3000)
    grown = sum(stat.size_diff for stat in tracemalloc.take_snapshot().compare_to(before, 'filename'))
    tracemalloc.stop()
    assert grown < 50_000, f'{grown} bytes more after 3000 more name orders'
    assert joint_map.indices(list(reversed(ARM))).tolist() == [5, 4, 3, 2, 1, 0]


def test_latencies_of_a_long_period_are_sampled_with_the_exact_maximum():
    stats = InputStats(now=0.0)
    latencies = np.random.default_rng(1).uniform(0.0, 0.01, 100_000)
    latencies[77_777] = 0.0195
    for latency in latencies:
        stats.receive()
        stats.processed(latency)
    assert len(stats._period['latencies']) == 20_000
    _, _, values = stats.report(now=1.0)
    assert values['latency_max_ms'] == pytest.approx(19.5)
    assert values['latency_p50_ms'] == pytest.approx(5.0, abs=0.15)      # uniform on [0, 10] ms
    assert values['latency_p99_ms'] == pytest.approx(9.9, abs=0.05)
