"""Every datagram an EGM bridge receives: checked, stamped and counted (:class:`EgmInput`)."""

import math
from dataclasses import dataclass

import numpy as np

from slip_monitor.egm.clocks import ClockOffsetTracker, Seqno, SequenceTracker
from slip_monitor.egm.wire import EgmDecodeError, decode_egm_robot

DROP_REASONS = ('malformed', 'truncated', 'foreign_sender', 'wrong_joint_count', 'out_of_order',
                'out_of_range', 'stale_time')


class EgmDrop(Exception):
    """A datagram not published: ``reason`` (one of DROP_REASONS) and ``detail`` (one line, for last_error)."""

    def __init__(self, reason, detail):
        super().__init__(f'{reason}: {detail}')
        self.reason = reason
        self.detail = detail


@dataclass
class _Period:
    start_ns: int
    lost_before: int
    received: int = 0
    dropped: int = 0
    gaps: int = 0


class EgmInput:
    """Every datagram a bridge receives goes through :meth:`feed`, and is counted.

    settings: slip_monitor.settings.EgmBridgeSettings (allowed_sender,
    joint_names, stamping, joint_bound, reorder_window, clock_window);
    start_ns: ROS time [ns] at which the first reporting period starts.
    received == published + sum(dropped.values()) at all times. Datagrams
    the kernel dropped before the bridge could read them are counted apart
    (``lost_receive_buffer``, from :meth:`note_receive_buffer_drops`).

    The stamps it returns strictly increase: a datagram whose stamp would
    not be later than the last published one is dropped as ``stale_time``.
    With robot_clock that is a feedBack.time that does not advance (a
    controller resending old feedback under a new seqno; its positions
    cannot be placed in time), or a clock-offset correction larger than the
    sample interval (a first datagram that was delayed); late seqnos are
    dropped before (``out_of_order``), so reordering never makes stamps run
    backwards either.
    """

    def __init__(self, settings, start_ns=0):
        self.settings = settings
        self.received = 0
        self.published = 0
        self.dropped = dict.fromkeys(DROP_REASONS, 0)
        self.lost_receive_buffer = None
        self.last_error = ''
        self.last_sender = ''
        self.last_receive_ns = None
        self.last_stamp_ns = None
        self._last_robot_ns = None
        self.sequence = SequenceTracker(settings.reorder_window)
        self.clock = ClockOffsetTracker(window_s=settings.clock_window)
        self._period = _Period(start_ns=start_ns, lost_before=0)

    def note_receive_buffer_drops(self, total):
        """The kernel's running count of datagrams lost to a full receive buffer (None: not known)."""
        if total is not None:
            self.lost_receive_buffer = max(total, self.lost_receive_buffer or 0)

    def _check_bounds(self, sample):
        beyond = np.flatnonzero(np.abs(sample.q) > self.settings.joint_bound)
        if beyond.size:
            j = int(beyond[0])
            raise EgmDrop('out_of_range', f'seqno {sample.seqno}: joint {j + 1} = {np.degrees(sample.q[j]):.6g} deg '
                          f'beyond the sanity bound +-{self.settings.joint_bound:g} rad (joint_bound)')

    def _check_advances(self, sample, stamp_ns):
        if self.last_stamp_ns is None or stamp_ns > self.last_stamp_ns:
            return
        if self.settings.stamping == 'robot_clock' and sample.robot_time_ns <= self._last_robot_ns:
            raise EgmDrop('stale_time', f'seqno {sample.seqno}: feedBack.time {sample.robot_time_ns * 1e-9:.6f} s '
                          f'does not advance past the last published datagram\'s {self._last_robot_ns * 1e-9:.6f} s')
        raise EgmDrop('stale_time', f'seqno {sample.seqno}: stamp {stamp_ns} ns not after the last published '
                      f'{self.last_stamp_ns} ns')

    def _admit(self, data, address, sender, receive_ns):
        """(stamp_ns, EgmSample) of a datagram to publish; raises EgmDrop naming why not."""
        allowed = self.settings.allowed_sender
        if allowed and address != allowed:
            raise EgmDrop('foreign_sender', f'datagram from {address}, allowed {allowed}')
        try:
            sample = decode_egm_robot(data, len(self.settings.joint_names), sender)
        except EgmDecodeError as err:
            raise EgmDrop(err.reason, f'from {address}: {err}') from None
        gaps_before = self.sequence.gaps
        if self.sequence.update(sample.seqno) is Seqno.LATE:
            raise EgmDrop('out_of_order', f'seqno {sample.seqno} after {self.sequence.newest}')
        self._period.gaps += self.sequence.gaps - gaps_before
        self._check_bounds(sample)
        self.clock.update(sample.robot_time_ns, receive_ns)
        stamp_ns = self.clock.to_ros_ns(sample.robot_time_ns) if self.settings.stamping == 'robot_clock' else receive_ns
        self._check_advances(sample, stamp_ns)
        return stamp_ns, sample

    def feed(self, data, sender, receive_ns):
        """Handle one datagram received at ``receive_ns`` (ROS time) from ``sender`` (address, port).

        Returns (stamp_ns, EgmSample) for a datagram to publish, or None if it
        was dropped (the reason is counted in ``dropped``).
        """
        self.received += 1
        self.last_receive_ns = receive_ns
        self._period.received += 1
        address = sender[0] if sender else ''
        try:
            stamp_ns, sample = self._admit(data, address, sender, receive_ns)
        except EgmDrop as drop:
            self.dropped[drop.reason] += 1
            self.last_error = drop.detail
            self._period.dropped += 1
            return None
        self.last_stamp_ns = stamp_ns
        self._last_robot_ns = sample.robot_time_ns
        self.last_sender = address
        self.published += 1
        return stamp_ns, sample

    def report(self, now_ns):
        """Close a reporting period: (level, message, values) for a diagnostic status.

        level is 'OK', 'WARN' (waiting for a first datagram, or drops,
        sequence gaps or datagrams lost in the receive buffer in the period)
        or 'ERROR' (the stream stopped: nothing in a whole period after
        datagrams had arrived). values: counters and the input rate over the
        period [Hz], the clock offset [s].
        """
        period = self._period
        lost = self.lost_receive_buffer or 0
        self._period = _Period(start_ns=now_ns, lost_before=lost)
        lost_now = lost - period.lost_before
        span_s = (now_ns - period.start_ns) * 1e-9
        rate = period.received / span_s if span_s > 0 else 0.0
        values = {
            'received': self.received,
            'published': self.published,
            **{f'dropped_{reason}': count for reason, count in self.dropped.items()},
            'lost_receive_buffer': 'unknown' if self.lost_receive_buffer is None else self.lost_receive_buffer,
            'sequence_gaps': self.sequence.gaps,
            'sequence_missing': self.sequence.missing,
            'sequence_reorders': self.sequence.reorders,
            'sequence_restarts': self.sequence.restarts,
            'input_rate_hz': round(rate, 3),
            'clock_offset_s': math.nan if self.clock.offset_ns is None else self.clock.offset_ns * 1e-9,
            'clock_delay_s': self.clock.delay_ns * 1e-9,
            'clock_resets': self.clock.resets,
            'stamping': self.settings.stamping,
            'last_sender': self.last_sender,
            'last_error': self.last_error,
        }
        if self.received == 0:
            return 'WARN', 'waiting for EGM datagrams', values
        if period.received == 0:
            silent_s = (now_ns - self.last_receive_ns) * 1e-9
            return 'ERROR', f'no EGM datagram for {silent_s:.1f} s', values
        if period.dropped or period.gaps or lost_now:
            return 'WARN', (f'{period.dropped} dropped, {period.gaps} sequence gaps, {lost_now} lost in the receive '
                            f'buffer in the last {span_s:.1f} s; {rate:.0f} Hz'), values
        return 'OK', f'streaming at {rate:.0f} Hz', values
