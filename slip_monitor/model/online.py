"""The model run sample by sample, as the live monitor needs it (no ROS here).

:class:`OnlineGrasp` feeds each joint sample to the online estimator
(:class:`~slip_monitor.model.smoothing.JointStateWindow`, 3.8.1) and runs the
grasp model on the estimate, in direct mode (all of a sample at once) or
reference mode (the RK4 of 3.8.3 carried from one sample to the next).
Adding a sample, taking the estimate and answering are separate steps
(:meth:`OnlineGrasp.add`, :meth:`~OnlineGrasp.estimate`,
:meth:`~OnlineGrasp.answer`), so a caller that falls behind adds every
pending sample, takes the window's estimate after each one it will answer,
and answers them all in one run of the model: in direct mode its cost grows
by about a tenth per extra sample, so a backlog costs little more than one.
An estimator reset drops the estimates taken before it: they describe the
window the reset closed.
:class:`SlipEdgeTracker` turns the per-sample slip flags into region start
and end events, the online counterpart of
:func:`~slip_monitor.model.slip.slip_regions`.

A gripper closed to ``gap_min`` or less holds nothing: that is a state, not
an error. The answer is then :func:`no_object_result` (grasp lost, Q_i =
inf, slip true, no wrench) without running the model, whose grasp matrix is
singular when the two contacts meet. Any exception the model raises on one
sample is caught and returned as :attr:`OnlineStep.error`, so one bad
estimate never ends a stream.

Samples: anything with ``stamp_ns`` (integer nanoseconds, a ROS stamp) and
``q`` (n,) (:class:`slip_monitor.live.samples.Sample`, whose other fields
ride along to the step that answers it); the model sees
seconds since the first sample of the current window, so a stamp near 1.7e9 s
of wall time loses no precision in the spline fit.
"""

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from slip_monitor.model.analysis import (MODES, GraspResult, analyze_sample, direct_result, friction_state,
                                         result_from_motion, warm_up)
from slip_monitor.model.motion import ReferenceMotion, arm_motion
from slip_monitor.model.robot import robot_model
from slip_monitor.model.slip import SlipRegion
from slip_monitor.model.smoothing import JointStateWindow, MIN_STEP, SampleOutcome
from slip_monitor.units import NS_PER_S


@dataclass(frozen=True)
class SlipEvent:
    """A slip region opening ('start') or closing ('end') at one contact.

    t: time [s] of the region's first slipping sample (start) or its last
    one (end), in the caller's clock; region: the closed SlipRegion for
    'end', None for 'start'; quality: Q_i at t; grasp_lost: the finger gap
    left no squeeze at t (Q_i = inf).
    """

    kind: str
    contact: int
    t: float
    quality: float
    grasp_lost: bool
    region: SlipRegion = None


class SlipEdgeTracker:
    """Slip regions (3.7) built one sample at a time.

    :meth:`update` with each sample's slip flags returns the events that
    sample causes; a region ends at its last slipping sample, as in
    :func:`~slip_monitor.model.slip.slip_regions`, so the closed regions
    equal the offline ones over the same samples. :meth:`close` ends every
    open region (an estimator reset, the end of a run).

    :param n_contacts: contacts tracked (2 for the parallel gripper).
    :param regions_kept: closed regions kept in ``regions`` (the newest);
        None keeps all (an offline comparison), a number keeps a live
        monitor's memory flat.
    """

    def __init__(self, n_contacts=2, regions_kept=None):
        self.n_contacts = n_contacts
        self.regions = deque(maxlen=regions_kept)
        self._open = [None] * n_contacts   # per contact: [start, peak_quality, peak_time]
        self._last = [None] * n_contacts   # per contact: (t, quality) of the previous sample

    def update(self, t, slip, quality, grasp_lost=False):
        """Events caused by one sample: t [s]; slip (n,) bool; quality (n,) Q_i."""
        events = []
        for i in range(self.n_contacts):
            q_i = float(quality[i])
            if slip[i]:
                region = self._open[i]
                if region is None:
                    self._open[i] = [t, q_i, t]
                    events.append(SlipEvent(kind='start', contact=i + 1, t=t, quality=q_i,
                                            grasp_lost=bool(grasp_lost)))
                elif q_i > region[1]:
                    region[1], region[2] = q_i, t
            elif self._open[i] is not None:
                events.append(self._end(i))
            self._last[i] = (t, q_i)
        return events

    def _end(self, i):
        start, peak_quality, peak_time = self._open[i]
        end, quality = self._last[i]
        region = SlipRegion(contact=i + 1, start=start, end=end, peak_quality=peak_quality, peak_time=peak_time)
        self._open[i] = None
        self.regions.append(region)
        return SlipEvent(kind='end', contact=i + 1, t=end, quality=quality, grasp_lost=math.isinf(quality),
                         region=region)

    def close(self):
        """End every open region at its last slipping sample; returns those events."""
        return [self._end(i) for i in range(self.n_contacts) if self._open[i] is not None]


def check_finite_result(result):
    """ValueError unless the answer is usable: finite wrenches and grip force, Q_i finite or inf (no grasp), no NaN.

    A NaN Q_i would read as "no slip" (NaN >= 1 is false), the one answer a
    controller must never get from nonsense.
    """
    for name in ('lam', 'grip_force', 'normal_force', 'f_t_max', 'm_n_max'):
        if not np.all(np.isfinite(getattr(result, name))):
            raise ValueError(f'model answer {name} is not finite')
    if np.any(np.isnan(result.quality_contacts)) or np.any(np.isnan(result.quality)):
        raise ValueError('model answer Q_i or Q is NaN')


def no_object_result(t, params):
    """The answer for an empty gripper at times t (T,): grasp lost, Q_i = inf, slip, zero wrenches.

    Built as the model's own answer for a gap with no squeeze (F_ob = 0,
    4.3), with no contact wrench, contact frames at the base (T_wc = I) and
    no object motion (``motion`` None).
    """
    t = np.asarray(t, dtype=float)
    lam = np.zeros((t.size, 2, 4))
    state = friction_state(t, lam, np.full(t.size, params.object.width_m), params)
    return GraspResult(t=t, lam=lam, wrench=np.zeros((t.size, 6)), motion=None,
                       T_wc=np.broadcast_to(np.eye(4), (t.size, 2, 4, 4)).copy(), mode='no_object', **state)


@dataclass(frozen=True, kw_only=True)
class OnlineStep:
    """What one sample produced; :meth:`empty` is the step without an answer.

    stamp_ns: the stamp the outputs describe (its sample - delay), or None
    while the estimator warms up, after a rejected sample or a model error;
    result: GraspResult whose row ``index`` is that time (T = 1 for one
    sample, the batch's for several), or None; events: SlipEvents; reset:
    why the estimator restarted since the last answer ('' if it did not);
    rejected: why the sample was dropped ('' if it was not); error: the
    model's exception on this sample as 'Type: message' ('' if none);
    no_object: the gripper was closed (gap <= gap_min); sample: the sample
    answered (None for a rejected one).
    """

    stamp_ns: int
    result: object
    events: tuple = ()
    reset: str = ''
    rejected: str = ''
    error: str = ''
    no_object: bool = False
    index: int = 0
    sample: object = None

    @classmethod
    def empty(cls, sample=None, rejected='', error=''):
        """The step of a sample that got no answer: warming up, rejected (why) or a model error (which)."""
        return cls(stamp_ns=None, result=None, rejected=rejected, error=error, sample=sample)


class OnlineGrasp:
    """Estimator plus grasp model, per joint sample.

    :param params: Params; the estimation section sizes the window.
    :param mode: 'direct' or 'reference' (default params.simulation.mode).
    :param span: time the estimator's window covers [s] (0: estimation.window samples).
    :param capacity: most samples the window holds (default estimation.window).
    :param gap_min: finger gap [m] at or below which the gripper holds nothing, >= 0.
    :param regions_kept: closed slip regions kept (None: all; see :class:`SlipEdgeTracker`).
    """

    def __init__(self, params, mode=None, span=0.0, capacity=None, gap_min=0.0, regions_kept=None):
        mode = params.simulation.mode if mode is None else mode
        if mode not in MODES:
            raise ValueError(f"mode={mode!r}; expected 'direct' or 'reference'")
        width = params.object.width_m
        if not (isinstance(gap_min, (int, float)) and 0.0 <= gap_min < width):
            raise ValueError(f'gap_min={gap_min!r}; expected 0 <= gap_min < the object\'s width={width:g}')
        self.params = params
        self.mode = mode
        self.gap_min = float(gap_min)
        self.window = JointStateWindow.from_params(params.estimation,
                                                   n_joints=robot_model(params.robot, params.gripper).n_joints,
                                                   span=span, capacity=capacity)
        warm_up(params, (mode,))
        self.window.warm_up()
        self.tracker = SlipEdgeTracker(regions_kept=regions_kept)
        self._origin_ns = None
        self._reference = None
        self._resets_seen = 0
        self._pending_reset = ''
        self._pending_events = []
        self._newest = None
        self._queued = []
        # (t [s], grip reading [N]) of the samples the window holds, newest last: the grip at an estimate's time.
        self._grips = deque(maxlen=self.window.capacity)
        self.processed = 0

    def add(self, sample):
        """Store one sample (stamp_ns [ns], q (n,) joints [rad, m]); returns the window's SampleOutcome.

        The sample's grip_force [N] (a Sample field; NaN or absent: no
        reading, the set force stands in) is the measured grip of source
        'measured' for the estimates at or after its time. A reset closes the open slip regions,
        whose events the next :meth:`answer` returns, and drops the
        estimates queued since the last answer: they describe the closed window.
        """
        if self._origin_ns is None:
            self._origin_ns = int(sample.stamp_ns)
        t = (int(sample.stamp_ns) - self._origin_ns) / NS_PER_S
        outcome = self.window.add(t, sample.q)
        if outcome.taken:
            self._newest = sample
            self._grips.append((t, float(getattr(sample, 'grip_force', math.nan))))
        if self.window.resets != self._resets_seen:
            self._resets_seen = self.window.resets
            # The readings before a reset are of the closed window (a stamp jumped back: later times than the new).
            kept = [self._grips[-1]] if outcome.taken else []
            self._grips = deque(kept, maxlen=self.window.capacity)
            self._pending_reset = self.window.last_reset_reason
            self._pending_events += self.tracker.close()
            self._reference = None
            self._queued = []
        return outcome

    def estimate(self):
        """Queue the window's estimate at the newest sample - delay for the next :meth:`answer`; returns it.

        A JointEstimate (seconds since the origin), or None while the window
        fills (its step then has no answer). Take it right after the
        :meth:`add` of each sample to be answered.
        """
        estimate = self.window.estimate()
        self._queued.append((self._newest, estimate))
        return estimate

    @property
    def queued(self):
        """The samples whose estimates wait for :meth:`answer`, oldest first."""
        return tuple(sample for sample, _ in self._queued)

    def answer(self, keep=None):
        """One :class:`OnlineStep` per queued estimate kept (oldest first), the model run once over them all.

        keep: one bool per :attr:`queued` sample (None: all); the others are
        dropped unanswered, and the queue empties. The first step carries the
        reset and the slip events of :meth:`add` since the last answer; with
        nothing kept there is no step, and they wait for the next answer.
        """
        queued, self._queued = self._queued, []
        if keep is not None:
            queued = [entry for entry, kept in zip(queued, keep, strict=True) if kept]
        if not queued:
            return []
        events, reset = tuple(self._pending_events), self._pending_reset
        self._pending_events, self._pending_reset = [], ''
        usable = [(sample, estimate) for sample, estimate in queued if estimate is not None]
        batch = self._batch([estimate for _, estimate in usable])
        answered = iter([self._step(batch, k, False, sample) for k, (sample, _) in enumerate(usable)]
                        if batch is not None else [self._single(sample, estimate) for sample, estimate in usable])
        steps = [OnlineStep.empty(sample) if estimate is None else next(answered) for sample, estimate in queued]
        steps[0] = replace(steps[0], events=events + steps[0].events, reset=reset)
        return steps

    def _batch(self, estimates):
        """The GraspResult over all estimates from one direct-mode run, or None to go one by one.

        One by one: reference mode (its RK4 carries a state from sample to
        sample), a batch that mixes a closed gripper with a held object, and
        a batch the model fails on, so the failure costs only its sample.
        """
        if len(estimates) < 2 or self.mode != 'direct' or any(e.q[-1] <= self.gap_min for e in estimates):
            return None
        t = np.array([e.t for e in estimates])
        q, qd, qdd = (np.stack(column) for column in zip(*((e.q, e.q_d, e.q_dd) for e in estimates)))
        grips = np.array([self.grip_at(e.t) for e in estimates])
        try:
            with np.errstate(all='ignore'):
                result = direct_result(t, q, qd, qdd, self.params, self.params.simulation.wrench_solver, grips)
            check_finite_result(result)
        # The samples then go one by one, and each failure is reported against its own sample.
        except Exception:
            return None
        return result

    def _single(self, sample, estimate):
        """The step of one sample's estimate, the model's failure caught."""
        t = np.array([estimate.t])
        no_object = bool(estimate.q[-1] <= self.gap_min)
        try:
            # Overflow on absurd input is reported below as a non-finite answer, not as a warning per sample.
            with np.errstate(all='ignore'):
                result = no_object_result(t, self.params) if no_object else self._model(t, estimate)
            check_finite_result(result)
        # Whatever the model raises costs this sample, never the stream.
        except Exception as err:
            self._reference = None
            return OnlineStep.empty(sample, error=f'{type(err).__name__}: {err}')
        return self._step(result, 0, no_object, sample)

    def _step(self, result, k, no_object, sample):
        """The step of row k of a result: its stamp and the slip events it raises."""
        self.processed += 1
        stamp_ns = self._origin_ns + round(float(result.t[k]) * NS_PER_S)
        events = tuple(self.tracker.update(stamp_ns / NS_PER_S, result.slip[k], result.quality_contacts[k],
                                           result.grasp_lost[k]))
        return OnlineStep(stamp_ns=stamp_ns, result=result, events=events, no_object=no_object, index=k,
                          sample=sample)

    def grip_at(self, t):
        """The grip reading [N] of the newest sample at or before t [s] (seconds since the origin), NaN if none."""
        # From the newest: an estimate lags the newest sample by the delay, a few samples. A sample stamped at
        # the estimate's time counts though the seconds differ in the last bits (newest - delay).
        for sample_t, grip in reversed(self._grips):
            if sample_t <= t + MIN_STEP:
                return grip
        return math.nan

    def _model(self, t, estimate):
        grip = self.grip_at(estimate.t)
        if self.mode == 'direct':
            return analyze_sample(estimate.q, estimate.q_d, estimate.q_dd, self.params, t=t[0], measured_grip=grip)
        q_e, qd_e, qdd_e = estimate.q[None], estimate.q_d[None], estimate.q_dd[None]
        if self._reference is None:
            self._reference = ReferenceMotion(self.params)
        arm = arm_motion(q_e, qd_e, qdd_e, self.params.robot, self.params.gripper)
        motion = self._reference.run(t, q_e, qd_e, qdd_e, arm=arm)
        return result_from_motion(t, q_e[:, -1], arm, motion, self.params, 'reference',
                                  self.params.simulation.wrench_solver, np.array([grip]))

    def push(self, sample):
        """:meth:`add`, :meth:`estimate` then :meth:`answer`: one sample -> its :class:`OnlineStep`."""
        outcome = self.add(sample)
        if not outcome.taken:
            reason = self.window.last_reject_reason if outcome is SampleOutcome.REJECTED else \
                'exact repeat of the last sample'
            return OnlineStep.empty(rejected=reason)
        self.estimate()
        return self.answer()[0]

    def finish(self):
        """Close the regions still open (end of input); returns their events."""
        return self.tracker.close()
