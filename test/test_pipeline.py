"""The monitor's sample path without a node: admission, batching, deadline and counting, on a fake clock.

Every count here is worked by hand from the arrivals and the clock: which
samples a call answers, decimates or skips follows from max_batch,
backlog_age and max_latency alone.
"""

import numpy as np
import pytest

from slip_monitor.joints import JointStateError
from slip_monitor.live.input_stats import InputStats
from slip_monitor.live.pipeline import Arrival, SamplePipeline
from slip_monitor.live.samples import Sample
from slip_monitor.model import load_params
from slip_monitor.model.online import OnlineGrasp
from slip_monitor.model.params import default_params_path

PARAMS = load_params(default_params_path())
WINDOW = PARAMS.estimation.window
NS = 1_000_000_000
MS = 1_000_000
STEP_NS = 10 * MS
START_NS = 10 * NS
LEVEL = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, np.radians(-26.0), 0.0457]
MAX_LATENCY = 0.02


class FakeClock:
    """The node's clock, set by the test [ns]; each publication may take ``publish_ns`` of it."""

    def __init__(self):
        self.now_ns = 0
        self.publish_ns = 0

    def __call__(self):
        return self.now_ns


class Monitor:
    """A pipeline on a fake clock that records what it publishes and logs."""

    def __init__(self, max_batch=16, backlog_age=1.0, max_latency=MAX_LATENCY, mode=None, capacity=None, span=0.0):
        self.clock = FakeClock()
        self.stats = InputStats(0.0)
        self.published, self.lines, self.latencies_ns = [], [], []
        online = OnlineGrasp(PARAMS, mode=mode, span=span, capacity=capacity, gap_min=0.001)
        self.pipeline = SamplePipeline(online, self.stats, self.clock, self._publish, max_batch=max_batch,
                                       max_latency=max_latency, backlog_age=backlog_age, warn=self.lines.append,
                                       info=self.lines.append)
        self.next_ns = START_NS

    def _publish(self, step):
        self.latencies_ns.append(self.clock.now_ns - step.sample.stamp_ns)
        self.published.append(step)
        self.clock.now_ns += self.clock.publish_ns

    def samples(self, n, q=LEVEL, step_ns=STEP_NS):
        """n samples following the last, step_ns apart."""
        made = []
        for _ in range(n):
            made.append(Sample(stamp_ns=self.next_ns, q=np.array(q, dtype=float), grasp=''))
            self.next_ns += step_ns
        return made

    def run(self, samples, at_ns=None):
        """One callback with these samples (or Arrivals), the clock at_ns (default 1 ms after the newest stamp)."""
        arrivals = [s if isinstance(s, Arrival) else Arrival(None, sample=s) for s in samples]
        stamps = [a.sample.stamp_ns for a in arrivals if a.sample is not None]
        self.clock.now_ns = at_ns if at_ns is not None else max(stamps) + MS
        self.pipeline.run(arrivals)

    def one_by_one(self, samples):
        for sample in samples:
            self.run([sample])

    def warm(self):
        """Fill the window one sample per callback: WINDOW - 1 warming up, the last answered."""
        self.one_by_one(self.samples(WINDOW))
        assert len(self.published) == 1
        self.published.clear()

    @property
    def answered_stamps(self):
        return [step.sample.stamp_ns for step in self.published]

    def counts(self):
        """(processed, decimated, {reason: skipped}), checked to add up to received."""
        total = self.stats.total
        assert total['received'] == total['processed'] + total['decimated'] + self.stats.skipped_total
        return total['processed'], total['decimated'], dict(self.stats.skipped)


def test_the_window_warms_up_then_every_sample_is_answered():
    monitor = Monitor()
    samples = monitor.samples(WINDOW + 9)
    monitor.one_by_one(samples)
    assert monitor.counts() == (10, 0, {'warming_up': WINDOW - 1})
    # Each answer describes its sample less estimation.delay, and carries the very Sample that arrived (all fields).
    delay_ns = round(PARAMS.estimation.delay * NS)
    assert all(abs(step.stamp_ns - (step.sample.stamp_ns - delay_ns)) <= 1000 for step in monitor.published)
    assert all(step.sample is sample for step, sample in zip(monitor.published, samples[WINDOW - 1:], strict=True))


@pytest.mark.parametrize('max_batch, backlog_age, burst, age_ns, answered', [
    (40, 1.0, 10, MS, 10),      # within backlog_age: every one
    (3, 1.0, 10, MS, 3),        # the newest max_batch
    (40, 0.0, 10, 0, 1),        # backlog_age 0: only the newest
    (40, 0.015, 6, MS, 2),      # 10 ms apart, ages 1, 11, 21, ... ms: two within 15 ms
])
def test_a_backlog_is_answered_at_its_newest_in_one_model_run(max_batch, backlog_age, burst, age_ns, answered):
    monitor = Monitor(max_batch=max_batch, backlog_age=backlog_age, max_latency=1.0)
    monitor.warm()
    samples = monitor.samples(burst)
    monitor.run(samples, at_ns=samples[-1].stamp_ns + age_ns)
    assert monitor.answered_stamps == [s.stamp_ns for s in samples[-answered:]]
    assert len({id(step.result) for step in monitor.published}) == 1
    assert [step.index for step in monitor.published] == list(range(answered))
    assert monitor.counts() == (1 + answered, burst - answered, {'warming_up': WINDOW - 1})


def test_samples_older_than_max_latency_are_late_before_the_model_runs():
    # Ages 5, 15, 25, 35 ms against max_latency 20 ms: the two oldest are late, the others answered.
    monitor = Monitor(max_batch=40, backlog_age=1.0)
    monitor.warm()
    burst = monitor.samples(4)
    monitor.run(burst, at_ns=burst[-1].stamp_ns + 5 * MS)
    assert monitor.answered_stamps == [s.stamp_ns for s in burst[2:]]
    assert monitor.counts() == (3, 0, {'warming_up': WINDOW - 1, 'late': 2})
    assert sum('older than max_latency before the model ran' in line for line in monitor.lines) == 2


def test_an_answer_that_would_go_out_beyond_max_latency_is_late_not_published():
    # 0.1 ms apart, each publication taking 10 ms: at hand-over the answers are 1.2, 11.1 and 21.0 ms old,
    # and max_latency is 20 ms: the third is late.
    monitor = Monitor(max_batch=40, backlog_age=1.0)
    monitor.warm()
    burst = monitor.samples(3, step_ns=MS // 10)
    monitor.clock.publish_ns = 10 * MS
    monitor.run(burst, at_ns=burst[-1].stamp_ns + MS)
    assert monitor.answered_stamps == [s.stamp_ns for s in burst[:2]]
    assert monitor.counts() == (3, 0, {'warming_up': WINDOW - 1, 'late': 1})
    assert any('would exceed max_latency' in line for line in monitor.lines)


def test_overload_is_decimated_within_max_latency_and_clears():
    # 1 kHz in, each publication taking 4 ms of the clock: every callback finds the samples that arrived while
    # the last one published, and answers what it can within max_latency.
    monitor = Monitor(max_batch=16, backlog_age=0.003)
    monitor.warm()
    monitor.stats.report(1.0)
    monitor.clock.publish_ns = 4 * MS
    now_ns = monitor.next_ns
    for _ in range(100):
        arrived = monitor.samples(max(1, (now_ns - monitor.next_ns) // MS + 1), step_ns=MS)
        monitor.run(arrived, at_ns=arrived[-1].stamp_ns)
        now_ns = monitor.clock.now_ns
    processed, decimated, skipped = monitor.counts()
    sent = monitor.stats.total['received'] - WINDOW
    assert decimated > 0 and sent >= 3 * (processed - 1)
    assert max(monitor.latencies_ns) <= MAX_LATENCY * NS
    level, message, values = monitor.stats.report(2.0)
    assert level == 'WARN' and 'decimated' in message
    # Back to 50 Hz, one sample per callback and fast publication: the next report period is OK again.
    monitor.clock.publish_ns = 0
    monitor.one_by_one(monitor.samples(10, step_ns=20 * MS))
    level, message, _ = monitor.stats.report(3.0)
    assert level == 'OK', message
    monitor.counts()


def test_an_exact_repeat_is_a_duplicate_and_a_correction_is_restamped():
    monitor = Monitor()
    monitor.warm()
    last = monitor.next_ns - STEP_NS
    monitor.run([Sample(stamp_ns=last, q=LEVEL.copy(), grasp='')])
    corrected = LEVEL.copy()
    corrected[0] = 1e-4
    correction = Sample(stamp_ns=last, q=corrected, grasp='')
    monitor.run([correction])
    assert monitor.counts() == (2, 0, {'warming_up': WINDOW - 1, 'duplicate': 1})
    assert monitor.stats.states == {'restamped': 1} and monitor.published[-1].sample is correction
    # A duplicate is benign: it alone does not turn the report WARN.
    assert monitor.stats.report(1.0)[0] == 'OK'


def test_a_reset_drops_the_estimates_taken_before_it():
    # One callback: 3 samples, then time goes back. The 3 were estimated in the closed window (decimated);
    # the window restarts at the fourth, which warms up.
    monitor = Monitor(max_batch=40, max_latency=1.0)
    monitor.warm()
    burst = monitor.samples(3)
    back = Sample(stamp_ns=START_NS, q=LEVEL.copy(), grasp='')
    monitor.run(burst + [back], at_ns=burst[-1].stamp_ns + MS)
    assert monitor.published == []
    assert monitor.counts() == (1, 3, {'warming_up': WINDOW})
    assert monitor.stats.resets == 1 and 'backwards' in monitor.stats.last_reset_reason
    assert any(line.startswith('estimator reset: time went backwards') for line in monitor.lines)


def test_a_gap_resets_once_and_the_window_refills():
    monitor = Monitor()
    monitor.warm()
    monitor.next_ns += round(PARAMS.estimation.max_gap * NS) + STEP_NS
    monitor.one_by_one(monitor.samples(WINDOW))
    assert monitor.stats.resets == 1 and 'max_gap' in monitor.stats.last_reset_reason
    assert monitor.counts() == (2, 0, {'warming_up': 2 * (WINDOW - 1)})


def test_refused_messages_and_rejected_samples_are_counted_by_reason():
    monitor = Monitor()
    monitor.warm()
    good = monitor.samples(2)
    monitor.run([Arrival(5, refused=JointStateError('missing_joint', "joint 'joint_3' not in the message")),
                 Arrival(9, sample=good[0]),
                 Arrival(10, sample=Sample(stamp_ns=good[0].stamp_ns + MS, q=LEVEL[:5], grasp='')),
                 Arrival(11, sample=good[1])])
    # The sequence jump 5 -> 9 counts three lost before the callback.
    assert monitor.counts() == (3, 0, {'warming_up': WINDOW - 1, 'missing_joint': 1, 'estimator': 1})
    assert monitor.stats.loss.lost == 3
    assert any('sample skipped (missing_joint)' in line for line in monitor.lines)


def test_grasp_states_are_counted_and_a_closed_gripper_is_answered_as_no_object():
    monitor = Monitor()
    monitor.warm()
    closed = [Sample(stamp_ns=s.stamp_ns, q=np.r_[LEVEL[:6], 0.0], grasp='closed') for s in monitor.samples(3)]
    wide = [Sample(stamp_ns=s.stamp_ns, q=np.r_[LEVEL[:6], 0.06], grasp='open') for s in monitor.samples(2)]
    monitor.one_by_one(closed + wide)
    assert monitor.stats.states == {'gripper_closed': 3, 'no_squeeze': 2}
    assert monitor.counts()[0] == 1 + 5


def test_a_model_failure_is_counted_and_the_stream_goes_on():
    monitor = Monitor()
    monitor.warm()
    spike = LEVEL.copy()
    spike[1] = 1e155
    monitor.one_by_one(monitor.samples(1, q=spike) + monitor.samples(WINDOW + 2))
    processed, _, skipped = monitor.counts()
    assert skipped['model_error'] >= 1 and monitor.stats.last_model_error
    assert monitor.stats.report(1.0)[0] == 'ERROR'
    assert monitor.published[-1].sample.stamp_ns == monitor.next_ns - STEP_NS


def test_a_window_too_short_for_the_delay_says_so():
    # 32 samples 0.2 ms apart span 6.2 ms, less than the 20 ms delay: the window is full yet cannot answer.
    monitor = Monitor(span=0.128, capacity=WINDOW)
    monitor.one_by_one(monitor.samples(WINDOW + 3, step_ns=200_000))
    assert monitor.counts() == (0, 0, {'warming_up': WINDOW - 1, 'window_short': 4})
