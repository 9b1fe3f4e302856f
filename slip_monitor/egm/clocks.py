"""The controller's clock and sequence numbers: :class:`ClockOffsetTracker`, :class:`SequenceTracker`."""

from collections import deque
from enum import Enum

from slip_monitor.egm.wire import SEQNO_MODULUS


class ClockOffsetTracker:
    """Maps the controller clock onto ROS time: t_ros = t_robot + offset.

    Every datagram gives ``o = t_receive - t_robot = offset + delay`` with
    delay >= 0, so the least-delayed datagram bounds the offset best
    (minimum-delay filter). The estimate drops at once to the minimum of
    ``o`` over the last ``window_s`` of robot time, and rises towards it no
    faster than ``max_slew`` (s per s of robot time), which follows the ppm
    drift between two clocks without following bursts of delay. It restarts
    when the robot clock runs backwards or the window minimum sits more
    than ``reset_s`` above the estimate (a clock was stepped).
    """

    def __init__(self, window_s=2.0, max_slew=1e-4, reset_s=0.5):
        if not window_s > 0:
            raise ValueError(f'clock window_s={window_s}; expected > 0')
        if not max_slew >= 0:
            raise ValueError(f'clock max_slew={max_slew}; expected >= 0')
        if not reset_s > 0:
            raise ValueError(f'clock reset_s={reset_s}; expected > 0')
        self.window_ns = int(window_s * 1e9)
        self.max_slew = max_slew
        self.reset_ns = int(reset_s * 1e9)
        self.offset_ns = None
        self.delay_ns = 0
        self.resets = 0
        self._window = deque()
        self._last_robot_ns = None

    def update(self, robot_ns, receive_ns):
        """Feed one datagram's robot time and receive time [ns]; return offset_ns."""
        sample = receive_ns - robot_ns
        if self.offset_ns is not None and robot_ns < self._last_robot_ns:
            self.resets += 1
            self.offset_ns = None
        if self.offset_ns is None:
            self._window.clear()
            self.offset_ns = sample
            self._last_robot_ns = robot_ns
        while self._window and self._window[-1][1] >= sample:
            self._window.pop()
        self._window.append((robot_ns, sample))
        while robot_ns - self._window[0][0] > self.window_ns:
            self._window.popleft()
        target = self._window[0][1]
        if target - self.offset_ns > self.reset_ns:
            self.resets += 1
            self.offset_ns = target
        elif target <= self.offset_ns:
            self.offset_ns = target
        else:
            step = int(self.max_slew * (robot_ns - self._last_robot_ns))
            self.offset_ns = min(target, self.offset_ns + step)
        self._last_robot_ns = robot_ns
        self.delay_ns = sample - self.offset_ns
        return self.offset_ns

    def to_ros_ns(self, robot_ns):
        """Robot time [ns] on the ROS clock, with the current offset."""
        if self.offset_ns is None:
            raise ValueError('ClockOffsetTracker.to_ros_ns: no datagram seen yet')
        return robot_ns + self.offset_ns


class Seqno(Enum):
    """What :meth:`SequenceTracker.update` made of a header.seqno."""

    FIRST = 'first'          # the first one seen
    NEXT = 'next'            # one after the newest
    GAP = 'gap'              # ahead of the newest by more than one: datagrams missing
    LATE = 'late'            # up to reorder_window behind the newest: reordered or duplicated
    RESTART = 'restart'      # further behind, or more than half the range ahead: the controller restarted its count


class SequenceTracker:
    """Counts gaps and reordering in header.seqno (uint32, wraps); :meth:`update` classifies each as a :class:`Seqno`.

    A seqno up to ``reorder_window`` behind the newest is late (reordered or
    duplicated); further behind, or more than half the range ahead, the
    controller restarted its count.
    """

    def __init__(self, reorder_window=16):
        if not 1 <= reorder_window < SEQNO_MODULUS // 2:
            raise ValueError(f'reorder_window={reorder_window}; expected 1 <= reorder_window < 2**31')
        self.reorder_window = reorder_window
        self.newest = None
        self.gaps = 0
        self.missing = 0
        self.reorders = 0
        self.restarts = 0

    def update(self, seqno):
        """Classify ``seqno`` against the newest seen so far and count it."""
        if self.newest is None:
            self.newest = seqno
            return Seqno.FIRST
        ahead = (seqno - self.newest) % SEQNO_MODULUS
        behind = (self.newest - seqno) % SEQNO_MODULUS
        if behind <= self.reorder_window:
            self.reorders += 1
            return Seqno.LATE
        self.newest = seqno
        if ahead == 1:
            return Seqno.NEXT
        if ahead < SEQNO_MODULUS // 2:
            self.gaps += 1
            self.missing += ahead - 1
            return Seqno.GAP
        self.restarts += 1
        return Seqno.RESTART

