"""Bookkeeping behind the monitor's /diagnostics, free of ROS.

:class:`InputStats` counts what came in and what was skipped, and times the
processing; :class:`ContactReport` keeps, per contact, the latest numbers and
the worst state since the last report, so a slip between two reports still
shows as ERROR. Both hand out plain ``{key: value}`` dicts that
``msg_bridge.diagnostics`` turns into messages.
"""

import numpy as np

from slip_monitor.units import NS_PER_S

# Latency percentiles reported on /diagnostics.
LATENCY_PERCENTILES = (50, 99)
MS_PER_S = 1e3


class InputStats:
    """Counts and timings of the joint_states input, per report period and in total.

    Times are wall seconds from a monotonic clock, passed in by the caller.
    """

    def __init__(self, now):
        self.received = 0
        self.processed = 0
        self.skipped = {}
        self.resets = 0
        self.last_reset_reason = ''
        self.last_skip_reason = ''
        self._period_start = now
        self._period_received = 0
        self._latencies = []

    def receive(self):
        self.received += 1
        self._period_received += 1

    def skip(self, reason, detail):
        """A sample dropped: reason is a short key (missing_joint, non_finite, ...); detail one line."""
        self.skipped[reason] = self.skipped.get(reason, 0) + 1
        self.last_skip_reason = detail

    def reset(self, reason):
        self.resets += 1
        self.last_reset_reason = reason

    def done(self, latency):
        """A sample fully processed and published, latency [s] from its arrival."""
        self.processed += 1
        self._latencies.append(latency)

    @property
    def skipped_total(self):
        return sum(self.skipped.values())

    def report(self, now):
        """Key-values for the period since the last report (then a new period starts)."""
        elapsed = now - self._period_start
        values = {'input_rate_hz': self._period_received / elapsed if elapsed > 0 else 0.0,
                  'received': self.received, 'processed': self.processed, 'skipped': self.skipped_total}
        values.update({f'skipped_{reason}': count for reason, count in sorted(self.skipped.items())})
        values['last_skip'] = self.last_skip_reason
        values['estimator_resets'] = self.resets
        values['last_reset'] = self.last_reset_reason
        if self._latencies:
            latencies = np.asarray(self._latencies) * MS_PER_S
            for p in LATENCY_PERCENTILES:
                values[f'latency_p{p}_ms'] = float(np.percentile(latencies, p))
            values['latency_max_ms'] = float(latencies.max())
        self._period_start = now
        self._period_received = 0
        self._latencies = []
        return values


class ContactReport:
    """Latest and worst-since-last-report state of one contact.

    :param contact: 1 or 2; :param warn_quality: Q_i above which it is WARN.
    """

    def __init__(self, contact, warn_quality):
        self.contact = contact
        self.warn_quality = warn_quality
        self.latest = None
        self._worst_quality = 0.0
        self._slipped = False
        self._lost = False

    def update(self, result, k=0):
        """Take sample k of a GraspResult."""
        i = self.contact - 1
        quality = float(result.quality_contacts[k, i])
        self.latest = {'Q_i': quality, 'normal_force_N': float(result.normal_force[k, i]),
                       'tangential_force_N': float(result.tangential_force[k, i]),
                       'f_t_max_N': float(result.f_t_max[k, i]), 'torsion_Nm': float(result.torsion[k, i]),
                       'm_n_max_Nm': float(result.m_n_max[k, i]), 'grip_force_N': float(result.grip_force[k])}
        self._worst_quality = max(self._worst_quality, quality)
        self._slipped |= bool(result.slip[k, i])
        self._lost |= bool(result.grasp_lost[k])

    def report(self):
        """(level, message, values); level 'OK', 'WARN' (max Q_i > warn_quality) or 'ERROR' (slipped)."""
        if self.latest is None:
            return 'OK', 'no estimate yet (estimator warming up or no input)', {}
        values = dict(self.latest, max_Q_i_since_last_report=self._worst_quality)
        if self._lost:
            level, message = 'ERROR', 'grasp lost: finger gap >= object diameter, no squeeze'
        elif self._slipped:
            level, message = 'ERROR', f'slipping (max Q_i {self._worst_quality:.3g} >= 1)'
        elif self._worst_quality > self.warn_quality:
            level, message = 'WARN', f'near the friction limit (max Q_i {self._worst_quality:.3g})'
        else:
            level, message = 'OK', f'holding (max Q_i {self._worst_quality:.3g})'
        # The next period starts from the latest sample, not from a clean slate.
        self._worst_quality, self._slipped, self._lost = self.latest['Q_i'], False, False
        return level, message, values


class SampleThrottle:
    """Lets through one sample per ``period`` of sample time [s]; 0 lets every sample through.

    Time going backwards (a replay loop) starts it afresh.
    """

    def __init__(self, period):
        self.period_ns = round(period * NS_PER_S)
        self._last_ns = None

    def due(self, stamp_ns):
        if self._last_ns is None or stamp_ns < self._last_ns or stamp_ns - self._last_ns >= self.period_ns:
            self._last_ns = stamp_ns
            return True
        return False
