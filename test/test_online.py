"""Online pipeline (no ROS): slip edges, agreement with the offline model, bad samples, resets."""

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from region_match import assert_regions_match

from slip_monitor.experiments.synthetic import UpDownMotion, updown_chirp
from slip_monitor.live.samples import Sample
from slip_monitor.logs.replay_schedule import ReplaySchedule
from slip_monitor.model import analyze, load_params
from slip_monitor.model.online import OnlineGrasp, SlipEdgeTracker
from slip_monitor.model.params import default_params_path
from slip_monitor.model.slip import slip_regions
from slip_monitor.model.smoothing import fit_joint_splines

PARAMS = load_params(default_params_path())
NS = 1_000_000_000


def joint_sample(stamp_ns, q):
    """A sample as the monitor's reader makes it: stamp [ns] and joints (n + 1,)."""
    return Sample(stamp_ns=stamp_ns, q=q, grasp='')


def test_tracker_regions_equal_offline_slip_regions():
    rng = np.random.default_rng(3)
    t = np.arange(200) * 0.01
    quality = rng.uniform(0.5, 1.5, size=(200, 2))
    slip = quality >= 1.0
    tracker = SlipEdgeTracker()
    starts = ends = 0
    for k in range(t.size):
        for event in tracker.update(t[k], slip[k], quality[k]):
            starts += event.kind == 'start'
            ends += event.kind == 'end'
    ends += len(tracker.close())
    online = sorted(tracker.regions, key=lambda r: (r.start, r.contact))
    assert online == list(slip_regions(t, slip, quality))
    assert starts == ends == len(online)


def short_chirp():
    return updown_chirp(UpDownMotion(oscillation=6.0, f_start=2.5, f_end=3.8))


def test_online_regions_match_offline_analysis():
    t, q = short_chirp()
    splines = fit_joint_splines(t, q, PARAMS.estimation.tolerance_pct)
    offline = [r for r in analyze(t, *splines(t), PARAMS).regions if r.contact == 1]
    online = OnlineGrasp(PARAMS)
    for k in range(t.size):
        online.push(joint_sample(round(t[k] * NS), q[k]))
    online.finish()
    live = [r for r in online.tracker.regions if r.contact == 1]
    assert len(offline) >= 3
    assert_regions_match(live, offline, (t[1] - t[0]) + PARAMS.estimation.delay)


def test_reference_mode_runs_online_and_agrees_with_direct():
    t, q = short_chirp()
    direct, reference = OnlineGrasp(PARAMS, mode='direct'), OnlineGrasp(PARAMS, mode='reference')
    pairs = []
    for k in range(0, 300):
        sample = joint_sample(round(t[k] * NS), q[k])
        a, b = direct.push(sample), reference.push(sample)
        if a.result is not None:
            pairs.append((a.result.quality_contacts[0], b.result.quality_contacts[0]))
    assert pairs
    assert np.allclose(*np.array(pairs).transpose(1, 0, 2), atol=1e-3)


def test_bad_samples_rejected_and_stamps_reset_cleanly():
    t, q = short_chirp()
    online = OnlineGrasp(PARAMS)
    for k in range(50):
        online.push(joint_sample(round(t[k] * NS), q[k]))
    nan = q[50].copy()
    nan[2] = np.nan
    assert online.push(joint_sample(round(t[50] * NS), nan)).rejected
    assert online.push(joint_sample(round(t[50] * NS), q[50, :6])).rejected
    duplicate = online.push(joint_sample(round(t[49] * NS), q[49]))
    assert 'repeat' in duplicate.rejected and not duplicate.reset
    assert online.window.duplicates == 1
    backwards = online.push(joint_sample(round(t[10] * NS), q[10]))
    assert 'backwards' in backwards.reset and backwards.result is None
    # After a reset the window refills: no stale derivatives come out before it is full.
    outputs = [online.push(joint_sample(round(t[k] * NS), q[k])).result
               for k in range(11, 11 + PARAMS.estimation.window)]
    assert all(r is None for r in outputs[:PARAMS.estimation.window - 2])
    assert outputs[-1] is not None
    assert online.window.resets == 1 and online.window.rejected == 2


def test_gap_at_or_above_diameter_is_grasp_lost_not_a_crash():
    t, q = short_chirp()
    q = q.copy()
    q[:, 6] = PARAMS.object.diameter
    online = OnlineGrasp(PARAMS)
    steps = [online.push(joint_sample(round(t[k] * NS), q[k])) for k in range(60)]
    results = [s.result for s in steps if s.result is not None]
    assert results and all(r.grasp_lost[0] and r.slip[0].all() for r in results)
    starts = [e for s in steps for e in s.events if e.kind == 'start']
    assert len(starts) == 2 and all(e.grasp_lost for e in starts)


def test_replay_schedule_real_time_and_rate_zero():
    stamps = np.array([0, 10, 30, 60]) * 1_000_000
    schedule = ReplaySchedule(stamps, rate=1.0, loop=False, clock_start_ns=NS, ack_lag=0.02, ack_timeout=0.5)
    schedule.start(100.0, 0)
    assert schedule.due(100.0) == [0]
    assert schedule.due(100.025) == [1]
    assert schedule.due(100.2) == [2, 3] and schedule.finished
    assert [schedule.stamp(k) for k in range(4)] == [1_000_000_000, 1_010_000_000, 1_030_000_000, 1_060_000_000]
    fast = ReplaySchedule(stamps, rate=0.0, loop=True, clock_start_ns=None, ack_lag=0.02, ack_timeout=0.5)
    fast.start(0.0, 5 * NS)
    assert fast.due(0.0) == [0] and fast.due(0.1) == []
    assert fast.stamp(0) == 5 * NS
    assert not fast.ack(fast.stamp(0) - 30_000_000)      # an older answer does not release
    assert fast.ack(fast.stamp(0) - 20_000_000)
    assert fast.due(0.1) == [1]
    assert fast.due(0.7) == [2]                            # no answer: the timeout releases
    fast.ack(fast.stamp(2))
    assert fast.due(0.7) == [3] and fast.passes == 1 and fast.next_index == 0
    with pytest.raises(ValueError, match='clock_start_ns=0; expected > 0'):
        ReplaySchedule(stamps, rate=1.0, loop=False, clock_start_ns=0, ack_lag=0.02, ack_timeout=0.5)


def test_settings_refuse_out_of_range_naming_key():
    from slip_monitor.settings import MonitorSettings, node_defaults
    defaults = node_defaults('monitor')
    MonitorSettings(**defaults)
    with pytest.raises(ValueError, match=r'monitor\.advice_target=1\.0; expected 0 < advice_target < 1'):
        MonitorSettings(**dict(defaults, advice_target=1.0))
    with pytest.raises(ValueError, match=r'monitor\.qos_reliability'):
        MonitorSettings(**dict(defaults, qos_reliability='sometimes'))
    settings = MonitorSettings(**defaults)
    with pytest.raises(ValueError, match='finger_gap'):
        dataclasses.replace(settings, finger_gap=0.0)


def level_stream(n, gap, step_ns=10_000_000):
    q = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, np.radians(-26.0), gap]
    return [(10 * NS + k * step_ns, q.copy()) for k in range(n)]


@pytest.mark.parametrize('gap', [0.0, -0.0, 1e-12, 1e-300, PARAMS.object.diameter * 0.01])
def test_closed_gripper_is_a_no_object_state(gap):
    online = OnlineGrasp(PARAMS, gap_min=PARAMS.object.diameter * 0.02)
    steps = [online.push(joint_sample(*sample)) for sample in level_stream(60, gap)]
    answered = [s for s in steps if s.result is not None]
    assert answered and not any(s.error for s in steps)
    for step in answered:
        result = step.result
        assert step.no_object and result.grasp_lost[0] and result.slip[0].all()
        assert np.all(np.isinf(result.quality_contacts[0])) and result.grip_force[0] == 0.0
        assert result.quality[0] == 0.0


def test_a_model_failure_is_one_lost_answer_and_the_stream_goes_on():
    # 1e155 rad: the wrench QP finds no answer with both normals >= 0 (the crash of the issue).
    online = OnlineGrasp(PARAMS)
    samples = level_stream(120, 0.0457)
    samples[40][1][1] = 1e155
    steps = [online.push(joint_sample(*sample)) for sample in samples]
    errors = [k for k, s in enumerate(steps) if s.error]
    assert errors and errors[0] == 40 and all(s.result is None for s in steps if s.error)
    # Answers resume once the spike has left the window (32 samples), and are those of a clean stream.
    assert steps[-1].result is not None and not steps[-1].error
    clean = OnlineGrasp(PARAMS)
    for sample in level_stream(120, 0.0457)[80:]:
        reference = clean.push(joint_sample(*sample))
    np.testing.assert_allclose(steps[-1].result.quality_contacts, reference.result.quality_contacts, rtol=1e-9)


def test_time_window_answers_at_5_khz():
    # 32 samples at 5 kHz span 6 ms, less than the 20 ms delay: only a window covering time answers.
    counted = OnlineGrasp(PARAMS)
    timed = OnlineGrasp(PARAMS, span=0.128, capacity=2000)
    samples = level_stream(1000, 0.0457, step_ns=200_000)
    assert all(counted.push(joint_sample(*s)).result is None for s in samples)
    answers = [timed.push(joint_sample(*s)).result for s in samples]
    assert sum(r is not None for r in answers) == 1000 - 640


VALUES = st.floats(allow_nan=True, allow_infinity=True) | st.floats(-4.0, 4.0) | st.sampled_from([0.0, -0.0, 1e155])


SAMPLES = st.lists(st.tuples(st.integers(-10**8, 10**8) | st.sampled_from([0, 1, 4_000_000]),
                             st.lists(VALUES, min_size=7, max_size=7) | st.lists(VALUES, max_size=9)),
                   min_size=1, max_size=80)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(-2**62, 2**62), SAMPLES)
def test_online_grasp_never_raises(start_ns, samples):
    # Stamps step by random amounts (repeats, backwards, gaps); values anything, of any length.
    online = OnlineGrasp(PARAMS, span=0.05, capacity=200, gap_min=0.001)
    stamp_ns = start_ns
    for step_ns, q in samples:
        stamp_ns += step_ns
        step = online.push(joint_sample(stamp_ns, np.array(q)))
        assert (step.result is None) == (step.stamp_ns is None)
        if step.result is not None:
            assert not np.isnan(step.result.quality_contacts).any()
    online.finish()


def answer_in_batches(online, samples, size):
    """Steps of samples (stamp_ns, q) answered `size` at a time, as the monitor answers a backlog; None if not taken."""
    records = [joint_sample(*sample) for sample in samples]
    position = {id(record): k for k, record in enumerate(records)}
    steps = [None] * len(samples)
    for first in range(0, len(records), size):
        for record in records[first:first + size]:
            if online.add(record).taken:
                online.estimate()
        for step in online.answer():
            steps[position[id(step.sample)]] = step
    return steps


def row(step):
    """The numbers of a step's own row of its result."""
    result, k = step.result, step.index
    return np.r_[result.quality_contacts[k], result.lam[k].ravel(), result.normal_force[k], result.quality[k]]


def assert_same_steps(batched, single):
    for a, b in zip(batched, single):
        assert (a is None or a.result is None) == (b.result is None) and bool(a and a.error) == bool(b.error)
        if b.result is not None:
            assert a.stamp_ns == b.stamp_ns and a.no_object == b.no_object
            np.testing.assert_allclose(row(a), row(b), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize('size', [2, 5, 16])
def test_a_backlog_answered_in_one_model_run_equals_sample_by_sample(size):
    t, q = short_chirp()
    samples = [(round(t[k] * NS), q[k]) for k in range(600)]
    single_online, batch_online = OnlineGrasp(PARAMS), OnlineGrasp(PARAMS)
    single = [single_online.push(joint_sample(*sample)) for sample in samples]
    batched = answer_in_batches(batch_online, samples, size)
    assert sum(s.result is not None for s in single) > 500
    assert any(s is not None and s.index > 0 for s in batched), 'no answer came from a batch'
    assert_same_steps(batched, single)
    events = [(e.kind, e.contact, e.t) for s in batched if s for e in s.events]
    assert events and events == [(e.kind, e.contact, e.t) for s in single for e in s.events]
    single_online.finish(), batch_online.finish()
    assert batch_online.tracker.regions == single_online.tracker.regions


def test_a_backlog_with_a_failure_or_a_closed_gripper_loses_only_those_samples():
    samples = level_stream(160, 0.0457)
    samples[40][1][1] = 1e155
    for k in range(100, 110):
        samples[k][1][-1] = 0.0
    reference = OnlineGrasp(PARAMS, gap_min=0.001)
    single = [reference.push(joint_sample(*sample)) for sample in samples]
    batched = answer_in_batches(OnlineGrasp(PARAMS, gap_min=0.001), samples, 8)
    errors = [k for k, s in enumerate(single) if s.error]
    assert errors and [k for k, s in enumerate(batched) if s and s.error] == errors
    assert any(s.no_object for s in single) and all(b.no_object == s.no_object for b, s in zip(batched, single))
    assert_same_steps(batched, single)



@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(-2**62, 2**62), SAMPLES, st.integers(2, 9))
def test_online_grasp_never_raises_on_a_backlog(start_ns, samples, size):
    online = OnlineGrasp(PARAMS, span=0.05, capacity=200, gap_min=0.001)
    stamps = np.cumsum([start_ns] + [step_ns for step_ns, _ in samples])[1:]
    steps = answer_in_batches(online, [(int(s), np.array(q)) for s, (_, q) in zip(stamps, samples)], size)
    for step in steps:
        if step is not None and step.result is not None:
            assert step.stamp_ns is not None and not np.isnan(step.result.quality_contacts[step.index]).any()
    online.finish()


def test_a_measured_grip_is_the_newest_reading_at_the_estimate_and_a_reset_forgets_the_old_ones():
    from slip_monitor.model.params import GripForceParams
    force = 30.0
    params = dataclasses.replace(PARAMS, gripper=dataclasses.replace(
        PARAMS.gripper, grip_force=GripForceParams(source='measured', force=force)))
    t, q = short_chirp()
    online = OnlineGrasp(params)
    sent, checked = [], 0
    # 200 samples, then the stamps jump back to the start (a reset) and 100 more, each with a reading of its own.
    for k, (j, reading) in enumerate([(j, 10.0 + 0.1 * j) for j in range(200)] +
                                     [(j, 50.0 + 0.1 * j) for j in range(100)]):
        stamp = round(t[j] * NS)
        step = online.push(Sample(stamp_ns=stamp, q=q[j], grasp='', grip_force=reading))
        if step.reset:
            sent = []
        sent.append((stamp, reading))
        if step.result is not None:
            newest = max((s, r) for s, r in sent if s <= step.stamp_ns)
            assert step.result.grip_force[step.index] == pytest.approx(newest[1], rel=1e-12), k
            checked += 1
    assert online.window.resets == 1 and checked > 200
