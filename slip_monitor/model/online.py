"""The model run sample by sample, as the live monitor needs it (no ROS here).

:class:`OnlineGrasp` feeds each joint sample to the online estimator
(:class:`~slip_monitor.model.smoothing.JointStateWindow`, 3.8.1) and runs the
grasp model on every estimate it returns, in direct mode (all of a sample
at once) or reference mode (the RK4 of 3.8.3 carried from one sample to the
next). :class:`SlipEdgeTracker` turns the per-sample slip flags into region
start and end events, the online counterpart of
:func:`~slip_monitor.model.slip.slip_regions`.

Times: the caller passes integer nanoseconds (ROS stamps); the model sees
seconds since the first sample of the current window, so a stamp near 1.7e9 s
of wall time loses no precision in the spline fit.
"""

import math
from dataclasses import dataclass

import numpy as np

from slip_monitor.model.analysis import MODES, analyze, result_from_motion, warm_up
from slip_monitor.model.motion import ReferenceMotion, arm_motion
from slip_monitor.model.robot import robot_model
from slip_monitor.model.slip import SlipRegion
from slip_monitor.model.smoothing import JointStateWindow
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
    """

    def __init__(self, n_contacts=2):
        self.n_contacts = n_contacts
        self.regions = []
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
                    events.append(SlipEvent('start', i + 1, t, q_i, bool(grasp_lost)))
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
        return SlipEvent('end', i + 1, end, quality, math.isinf(quality), region)

    def close(self):
        """End every open region at its last slipping sample; returns those events."""
        return [self._end(i) for i in range(self.n_contacts) if self._open[i] is not None]

    @property
    def slipping(self):
        """(n,) bool: which contacts are inside a region now."""
        return np.array([region is not None for region in self._open])


@dataclass(frozen=True)
class OnlineStep:
    """What one sample produced.

    stamp_ns: the stamp the outputs describe (newest sample - delay), or
    None while the estimator warms up or after a rejected sample; result:
    GraspResult with T = 1 at that time, or None; events: SlipEvents;
    reset: why the estimator restarted on this sample ('' if it did not);
    rejected: why the sample was dropped ('' if it was not).
    """

    stamp_ns: int
    result: object
    events: tuple
    reset: str
    rejected: str


class OnlineGrasp:
    """Estimator plus grasp model, per joint sample.

    :param params: Params; estimation section sizes the window.
    :param mode: 'direct' or 'reference' (default params.simulation.mode).
    """

    def __init__(self, params, mode=None):
        mode = params.simulation.mode if mode is None else mode
        if mode not in MODES:
            raise ValueError(f"mode={mode!r}; expected 'direct' or 'reference'")
        self.params = params
        self.mode = mode
        self.window = JointStateWindow.from_params(params.estimation,
                                                  n_joints=robot_model(params.robot, params.gripper).n_joints)
        warm_up(params, (mode,))
        self.tracker = SlipEdgeTracker()
        self._origin_ns = None
        self._reference = None
        self._resets_seen = 0
        self.processed = 0

    def push(self, stamp_ns, q):
        """One sample: stamp_ns [ns], q (n,) joints [rad, m] -> :class:`OnlineStep`."""
        if self._origin_ns is None:
            self._origin_ns = int(stamp_ns)
        rejected_before = self.window.rejected
        estimate = self.window.push((int(stamp_ns) - self._origin_ns) / NS_PER_S, q)
        if self.window.rejected != rejected_before:
            return OnlineStep(None, None, (), '', self.window.last_reject_reason)
        events, reset = [], ''
        if self.window.resets != self._resets_seen:
            self._resets_seen = self.window.resets
            reset = self.window.last_reset_reason
            events += self.tracker.close()
            self._reference = None
        if estimate is None:
            return OnlineStep(None, None, tuple(events), reset, '')
        t = np.array([estimate.t])
        q_e, qd_e, qdd_e = estimate.q[None], estimate.q_d[None], estimate.q_dd[None]
        if self.mode == 'direct':
            result = analyze(t, q_e, qd_e, qdd_e, self.params, mode='direct')
        else:
            if self._reference is None:
                self._reference = ReferenceMotion(self.params)
            arm = arm_motion(q_e, qd_e, qdd_e, self.params.robot, self.params.gripper)
            motion = self._reference.run(t, q_e, qd_e, qdd_e, arm=arm)
            result = result_from_motion(t, q_e[:, -1], arm, motion, self.params, 'reference',
                                        self.params.simulation.wrench_solver)
        self.processed += 1
        stamp_ns = self._origin_ns + round(estimate.t * NS_PER_S)
        events += self.tracker.update(stamp_ns / NS_PER_S, result.slip[0], result.quality_contacts[0],
                                      result.grasp_lost[0])
        return OnlineStep(stamp_ns, result, tuple(events), reset, '')

    def finish(self):
        """Close the regions still open (end of input); returns their events."""
        return self.tracker.close()
