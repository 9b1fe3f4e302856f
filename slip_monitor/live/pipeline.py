"""The monitor's sample path, free of ROS: admission, batching, deadline and the count of every outcome.

:class:`SamplePipeline` takes what one callback of the monitor received,
oldest first, as :class:`Arrival` records (a read
:class:`~slip_monitor.live.samples.Sample`, or why the message is not one):

* every sample enters the estimator (:class:`~slip_monitor.model.online.OnlineGrasp`);
  one it refuses (non-finite, an exact repeat) is skipped;
* of those, the newest ``max_batch`` are answered, in one run of the model,
  the rest decimated; an estimator reset drops the estimates taken before
  it (they describe the closed window), counted as decimated;
* at the deadline, a sample older than ``max_latency`` is late; one older
  than ``backlog_age`` (but the newest) is decimated, so a monitor that fell
  behind answers fresh samples rather than a stale backlog; an answer that
  would go out beyond ``max_latency`` after its sample's stamp is late too;
* everything else is published through the ``publish`` callback.

Each received sample ends in exactly one of processed, decimated or skipped
(by reason) in :class:`~slip_monitor.live.input_stats.InputStats`. The clock
is passed in (``clock_ns``, the node's clock: sim time in a replay), so all
of it runs under a test's fake clock.
"""

from dataclasses import dataclass
from enum import StrEnum

from slip_monitor.joints import JointStateError
from slip_monitor.live.samples import Sample
from slip_monitor.model.smoothing import SampleOutcome
from slip_monitor.units import NS_PER_S


class Skip(StrEnum):
    """Why the pipeline did not answer a sample it read: the key it is counted under on /diagnostics.

    Messages that are not samples at all are counted under their
    JointStateError's reason (missing_joint, non_finite, ...).
    """

    ESTIMATOR = 'estimator'          # the estimator rejected it (SampleOutcome.REJECTED)
    DUPLICATE = 'duplicate'          # an exact repeat (SampleOutcome.DUPLICATE)
    LATE = 'late'                    # older than max_latency, before the model ran or at hand-over
    MODEL_ERROR = 'model_error'      # the model raised on it
    WARMING_UP = 'warming_up'        # the estimator's window is still filling
    WINDOW_SHORT = 'window_short'    # the full window spans less than estimation.delay


# The window's outcomes that drop a sample, and what they count as.
OUTCOME_SKIPS = {SampleOutcome.REJECTED: Skip.ESTIMATOR, SampleOutcome.DUPLICATE: Skip.DUPLICATE}
GRASP_STATES = {'closed': 'gripper_closed', 'open': 'no_squeeze'}


@dataclass(frozen=True)
class Arrival:
    """One received message: publication sequence number (None if unknown), and its sample or why it has none."""

    sequence: int | None
    sample: Sample | None = None
    refused: JointStateError | None = None


def describe_event(event):
    """One log line for a SlipEvent."""
    if event.kind == 'start':
        what = 'grasp lost: no squeeze or no object' if event.grasp_lost else f'friction use {event.quality:.3g}'
        return f'slip START contact {event.contact} at t = {event.t:.3f} s ({what})'
    region = event.region
    return (f'slip END   contact {event.contact}: {region.start:.3f} -> {region.end:.3f} s '
            f'({region.end - region.start:.3f} s, peak friction use {region.peak_quality:.3g} '
            f'at {region.peak_time:.3f} s)')


def _quiet(text):
    """The default log: nothing."""


class SamplePipeline:
    """Joint samples in, answered OnlineSteps out through ``publish``, every outcome counted.

    :param online: the OnlineGrasp the samples feed.
    :param stats: the InputStats that count them.
    :param clock_ns: () -> now [ns] on the samples' clock (their stamps').
    :param publish: (OnlineStep) -> None, called for each answer in time.
    :param max_batch: most samples of one call answered (the newest), >= 1.
    :param max_latency: [s] sample stamp to publication beyond which an answer is late.
    :param backlog_age: [s] age beyond which a queued sample other than the newest is decimated.
    :param warn: (str) -> None, one line per skipped sample (the node throttles it).
    :param info: (str) -> None, one line per estimator reset and slip event.
    """

    def __init__(self, online, stats, clock_ns, publish, *, max_batch, max_latency, backlog_age, warn=_quiet,
                 info=_quiet):
        self.online = online
        self.stats = stats
        self.max_batch = max_batch
        self.max_latency_ns = round(max_latency * NS_PER_S)
        self.backlog_age_ns = round(backlog_age * NS_PER_S)
        self._clock_ns = clock_ns
        self._publish = publish
        self._warn = warn
        self._info = info

    def run(self, arrivals):
        """Admit what one callback received (Arrivals, oldest first), then answer and publish what is in time."""
        answered_from = len(arrivals) - self.max_batch
        for position, arrival in enumerate(arrivals):
            if not self._admit(arrival):
                continue
            if position < answered_from:
                self.stats.decimated()
            else:
                self.online.estimate()
        if self.online.queued:
            self._answer()

    def skip(self, reason, detail):
        """Count a sample not answered, reason a short key (late, missing_joint, ...), and log detail."""
        self.stats.skip(reason, detail)
        self._warn(f'sample skipped ({reason}): {detail} [{self.stats.skipped_total} skipped so far]')

    def _admit(self, arrival):
        """One arrival into the estimator: whether it took the sample (anything else is counted as skipped)."""
        sample = arrival.sample
        self.stats.receive(arrival.sequence, None if sample is None else sample.stamp_ns)
        if sample is None:
            self.skip(arrival.refused.reason, str(arrival.refused))
            return False
        queued = len(self.online.queued)
        outcome = self.online.add(sample)
        if outcome in OUTCOME_SKIPS:
            detail = self.online.window.last_reject_reason if outcome is SampleOutcome.REJECTED else \
                f'exact repeat of the sample stamped {sample.stamp_ns} ns'
            self.skip(OUTCOME_SKIPS[outcome], detail)
            return False
        # A reset dropped the estimates queued before it.
        self.stats.decimated(queued - len(self.online.queued))
        if outcome is SampleOutcome.RESTAMPED:
            self.stats.state('restamped')
        if sample.grasp:
            self.stats.state(GRASP_STATES[sample.grasp])
        return True

    def _answer(self):
        """Apply the deadline to the queued samples, run the model on the rest and publish what is in time."""
        now_ns = self._clock_ns()
        queued = self.online.queued
        ages = [now_ns - sample.stamp_ns for sample in queued]
        for sample, age in zip(queued, ages):
            if age > self.max_latency_ns:
                self.skip(Skip.LATE, f'sample stamped {sample.stamp_ns} ns is older than max_latency before the '
                          'model ran')
        newest = len(queued) - 1
        in_time = [age <= self.max_latency_ns for age in ages]
        keep = [ok and (k == newest or age <= self.backlog_age_ns) for k, (ok, age) in enumerate(zip(in_time, ages))]
        self.stats.decimated(sum(in_time) - sum(keep))
        steps = self.online.answer(keep)
        if steps and steps[0].reset:
            self.stats.reset(steps[0].reset)
            self._info(f'estimator reset: {steps[0].reset}')
        for step in steps:
            for event in step.events:
                self._info(describe_event(event))
            if step.error:
                self.skip(Skip.MODEL_ERROR, step.error)
            elif step.result is None:
                self._skip_unanswered()
            else:
                # Checked at the hand-over to the middleware: what is reported is what the deadline saw.
                latency_ns = self._clock_ns() - step.sample.stamp_ns
                if latency_ns > self.max_latency_ns:
                    self.skip(Skip.LATE, f'answer for the sample stamped {step.sample.stamp_ns} ns would exceed '
                              'max_latency')
                    continue
                self._publish(step)
                self.stats.processed(latency_ns / NS_PER_S)

    def _skip_unanswered(self):
        window = self.online.window
        if window.short:
            self.skip(Skip.WINDOW_SHORT, f'{window.capacity} samples (window_capacity) span {window.covered_span:g} s, '
                      'less than estimation.delay')
        else:
            self.skip(Skip.WARMING_UP, 'the estimator window is still filling')
