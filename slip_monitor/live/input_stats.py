"""Bookkeeping behind the monitor's /diagnostics, free of ROS.

:class:`InputStats` accounts for every sample that reached the callback
(received = processed + decimated + skipped, by reason), counts the samples
lost before it, times stamp-to-answer latency, and rates the input over the
last report period, so a WARN clears when its cause goes.
:class:`ContactReport` keeps, per contact, the latest numbers and the worst
state since the last report, so a slip between two reports still shows as
ERROR. :class:`LossCounter` infers lost samples from publication sequence
numbers or stamp gaps. All hand out plain ``{key: value}`` dicts that
``msg_bridge.diagnostics`` turns into messages.
"""

import numpy as np

from slip_monitor.units import NS_PER_S

# Latency percentiles reported on /diagnostics.
LATENCY_PERCENTILES = (50, 99)
MS_PER_S = 1e3
# Skip reasons that are part of normal operation, not a fault worth a WARN:
# the estimator filling its window, a driver re-sending its last sample.
BENIGN_SKIPS = ('warming_up', 'duplicate')
# A stamp gap this many expected intervals long counts the samples in between as lost.
LOSS_GAP_INTERVALS = 1.5
# Latencies kept per report period for its percentiles (a uniform sample beyond that, the maximum exact),
# so a long period at a high rate keeps memory flat.
LATENCIES_KEPT = 20000


class LossCounter:
    """Samples lost before the callback (in the middleware's queue or on the wire).

    From publication sequence numbers when the middleware gives them (Fast
    DDS does): a jump of k counts k - 1; a sequence going back is a new
    publisher and starts afresh. Otherwise from stamp gaps at
    ``expected_period`` [s] (0: not counted): a gap of g periods counts
    round(g) - 1 once it exceeds 1.5.
    """

    def __init__(self, expected_period=0.0):
        self.expected_ns = expected_period * NS_PER_S
        self.lost = 0
        self._last_seq = None
        self._last_stamp = None

    def observe(self, sequence, stamp_ns):
        """One received sample: its publication sequence number (None or 0 if unknown), stamp [ns] or None."""
        if sequence:
            if self._last_seq is not None and sequence > self._last_seq + 1:
                self.lost += sequence - self._last_seq - 1
            self._last_seq = sequence
            return
        if stamp_ns is None:
            return
        if self.expected_ns > 0 and self._last_stamp is not None:
            gap = (stamp_ns - self._last_stamp) / self.expected_ns
            if gap > LOSS_GAP_INTERVALS:
                self.lost += round(gap) - 1
        self._last_stamp = stamp_ns


class InputStats:
    """Counts and latencies of the joint_states input, per report period and in total.

    Wall times are seconds from a monotonic clock, passed in by the caller.
    Every received sample ends in exactly one of :meth:`processed`,
    :meth:`decimated` or :meth:`skip`; :meth:`state` and :meth:`restamped`
    note samples that were used.
    """

    def __init__(self, now, expected_period=0.0, seed=0):
        self._rng = np.random.default_rng(seed)
        self.total = {'received': 0, 'processed': 0, 'decimated': 0}
        self.skipped = {}
        self.states = {}
        self.loss = LossCounter(expected_period)
        self.resets = 0
        self.last_reset_reason = ''
        self.last_skip_reason = ''
        self.last_model_error = ''
        self._period_start = now
        self._period = self._new_period()

    @staticmethod
    def _new_period():
        return {'received': 0, 'processed': 0, 'decimated': 0, 'lost': 0, 'faults': {}, 'latencies': [],
                'latency_max': -np.inf}

    def receive(self, sequence=None, stamp_ns=None):
        """A sample reached the callback; sequence: publication sequence number (None if unknown)."""
        self.total['received'] += 1
        self._period['received'] += 1
        before = self.loss.lost
        self.loss.observe(sequence, stamp_ns)
        self._period['lost'] += self.loss.lost - before

    def skip(self, reason, detail):
        """A sample not answered: reason is a short key (missing_joint, late, ...); detail one line."""
        self.skipped[reason] = self.skipped.get(reason, 0) + 1
        if reason not in BENIGN_SKIPS:
            faults = self._period['faults']
            faults[reason] = faults.get(reason, 0) + 1
            self.last_skip_reason = detail
        if reason == 'model_error':
            self.last_model_error = detail

    def decimated(self, count=1):
        """Samples taken into the estimator but not answered: newer ones were pending, or they were too old."""
        self.total['decimated'] += count
        self._period['decimated'] += count

    def state(self, name):
        """A used sample in a grasp state worth counting (gripper_closed, no_squeeze, restamped)."""
        self.states[name] = self.states.get(name, 0) + 1

    def reset(self, reason):
        self.resets += 1
        self.last_reset_reason = reason

    def processed(self, latency):
        """A sample answered, latency [s] from its stamp to the publication of its answer."""
        self.total['processed'] += 1
        period = self._period
        period['processed'] += 1
        period['latency_max'] = max(period['latency_max'], latency)
        latencies = period['latencies']
        if len(latencies) < LATENCIES_KEPT:
            latencies.append(latency)
        else:
            # Reservoir sampling: every latency of the period equally likely to be kept.
            slot = int(self._rng.integers(period['processed']))
            if slot < LATENCIES_KEPT:
                latencies[slot] = latency

    @property
    def skipped_total(self):
        return sum(self.skipped.values())

    def report(self, now):
        """(level, message, values) for the period since the last report; then a new period starts.

        ERROR: the model failed on a sample; WARN: no input, no sample
        answered, or samples skipped (other than warming up and
        duplicates), decimated or lost; OK otherwise.
        """
        period, elapsed = self._period, now - self._period_start
        values = {'input_rate_hz': period['received'] / elapsed if elapsed > 0 else 0.0,
                  **self.total, 'skipped': self.skipped_total, 'lost': self.loss.lost}
        values.update({f'skipped_{reason}': count for reason, count in sorted(self.skipped.items())})
        values.update({f'state_{name}': count for name, count in sorted(self.states.items())})
        values.update({f'period_{key}': period[key] for key in ('received', 'processed', 'decimated', 'lost')})
        values['period_skipped'] = sum(period['faults'].values())
        if period['latencies']:
            latencies = np.asarray(period['latencies']) * MS_PER_S
            for p in LATENCY_PERCENTILES:
                values[f'latency_p{p}_ms'] = float(np.percentile(latencies, p))
            values['latency_max_ms'] = period['latency_max'] * MS_PER_S
        values.update(last_skip=self.last_skip_reason, last_model_error=self.last_model_error,
                      estimator_resets=self.resets, last_reset=self.last_reset_reason)
        level, message = self._rate(period, elapsed)
        self._period_start = now
        self._period = self._new_period()
        return level, message, values

    @staticmethod
    def _rate(period, elapsed):
        faults = period['faults']
        if faults.get('model_error'):
            return 'ERROR', f'model failed on {faults["model_error"]} samples in the last {elapsed:.3g} s'
        if not period['received']:
            return 'WARN', f'no joint_states sample in the last {elapsed:.3g} s'
        if not period['processed']:
            return 'WARN', f'none of {period["received"]} samples answered in the last {elapsed:.3g} s'
        trouble = [f'{count} {reason}' for reason, count in sorted(faults.items())]
        trouble += [f'{period[key]} {key}' for key in ('decimated', 'lost') if period[key]]
        if trouble:
            return 'WARN', f'in the last {elapsed:.3g} s: ' + ', '.join(trouble) + f' of {period["received"]} received'
        return 'OK', f'{period["processed"]} of {period["received"]} samples answered in the last {elapsed:.3g} s'


class ContactReport:
    """Latest and worst-since-last-report state of one contact.

    :param contact: 1 or 2; :param warn_quality: friction use Q_i above which it is WARN.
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
        self.latest = {'friction_use': quality, 'normal_force_N': float(result.normal_force[k, i]),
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
        values = dict(self.latest, max_friction_use_since_last_report=self._worst_quality)
        if self._lost:
            level, message = 'ERROR', 'grasp lost: gripper closed or open beyond the object, no squeeze'
        elif self._slipped:
            level, message = 'ERROR', f'slipping (friction use Q_i {self._worst_quality:.3g} >= 1)'
        elif self._worst_quality > self.warn_quality:
            level, message = 'WARN', f'near the friction limit (friction use Q_i {self._worst_quality:.3g})'
        else:
            level, message = 'OK', f'holding (friction use Q_i {self._worst_quality:.3g})'
        # The next period starts from the latest sample, not from a clean slate.
        self._worst_quality, self._slipped, self._lost = self.latest['friction_use'], False, False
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
