"""What the replay node plays and when, free of ROS.

:func:`load_replay_source` reads a CSV joint log or a rosbag2 bag into one
stream of (stamp, joint positions). :class:`ReplaySchedule` says which
samples are due at a given wall time:

- rate > 0: sample k at start + (t_k - t_0) / rate;
- rate = 0: as fast as the monitor keeps up. After publishing sample k it
  waits for the monitor's answer for it, an output stamped t_k - ack_lag
  (the monitor describes each newest sample delay seconds behind), or for
  ack_timeout, whichever comes first (the estimator's warm-up and skipped
  samples give no answer).

Stamps always keep the log's time intervals, whatever the rate, so the
monitor sees the logged motion: the log's times shifted so that its first
sample is stamped with a clock's start (and they drive /clock), or with the
wall time of the start. The clock starts above 0, as ROS time 0 means "no
time yet" (the monitor refuses such a stamp), while a CSV log starts at
t = 0. Each loop starts again at the first stamp, so time jumps back, as
with ``ros2 bag play --loop``.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slip_monitor.logs.bag import is_bag, read_joint_bag
from slip_monitor.logs.joint_log import read_joint_log
from slip_monitor.units import NS_PER_S

# Slack on the monitor's answer stamp: it is rebuilt from float seconds, exact to well under 1 us.
ACK_SLACK_NS = 1_000


@dataclass(frozen=True)
class ReplaySource:
    """stamps_ns (T,) int, increasing; names (n,); positions (T, n) [rad, m]; meta: the log's metadata."""

    stamps_ns: np.ndarray
    names: tuple
    positions: np.ndarray
    path: str
    meta: dict = field(default_factory=dict)


def load_replay_source(path, joint_names, gripper_joint='', bag_topic='/joint_states'):
    """Read a CSV log (q1..q6 as joint_names, q7 as gripper_joint unless '') or a bag.

    A bag gives joint_names and, when its messages carry it, gripper_joint;
    its metadata is its custom_data (slip_monitor.logs.bag).
    Raises ValueError (LogFormatError, BagFormatError) naming the file.
    """
    if not str(path).strip():
        raise ValueError(f"replay.log={str(path)!r}; expected a CSV joint log or a rosbag2 bag")
    path = Path(path)
    if is_bag(path):
        bag = read_joint_bag(path, joint_names, bag_topic, optional=(gripper_joint,) if gripper_joint else ())
        stamps_ns, names, positions, meta = bag.stamps_ns, bag.names, bag.positions, bag.meta
    else:
        log = read_joint_log(path)
        stamps_ns = np.round(log.t * NS_PER_S).astype(np.int64)
        names = tuple(joint_names) + ((gripper_joint,) if gripper_joint else ())
        positions = log.q if gripper_joint else log.q[:, :len(joint_names)]
        meta = log.meta
    if positions.shape[1] != len(names):
        raise ValueError(f'{path}: {positions.shape[1]} joints for names {list(names)}')
    if np.any(np.diff(stamps_ns) <= 0):
        k = int(np.flatnonzero(np.diff(stamps_ns) <= 0)[0]) + 1
        raise ValueError(f'{path}: sample {k + 1}: stamp {stamps_ns[k]} ns does not increase')
    return ReplaySource(stamps_ns=stamps_ns, names=names, positions=positions, path=str(path), meta=meta)


class ReplaySchedule:
    """When each sample of a stream is due, and with which stamp.

    :param stamps_ns: (T,) source stamps [ns]; :param rate: >= 0;
    :param loop: start again after the last sample;
    :param clock_start_ns: the first sample's stamp [ns] (for /clock; > 0),
        or None: the wall time of the start; later samples keep their offsets;
    :param ack_lag, ack_timeout: [s], rate 0 only (module doc).
    Times passed in: ``now`` monotonic wall seconds, ``wall_ns`` ROS time.
    """

    def __init__(self, stamps_ns, rate, loop, clock_start_ns, ack_lag, ack_timeout):
        self._stamps = np.asarray(stamps_ns, dtype=np.int64)
        self._offsets = (self._stamps - self._stamps[0]) / NS_PER_S
        if clock_start_ns is not None and clock_start_ns <= 0:
            raise ValueError(f'clock_start_ns={clock_start_ns!r}; expected > 0 (ROS time 0 is no time)')
        self.rate, self.loop, self.clock_start_ns = rate, loop, clock_start_ns
        self._ack_lag_ns = round(ack_lag * NS_PER_S)
        self._ack_timeout = ack_timeout
        self.next_index = 0
        self.passes = 0
        self.finished = False
        self._start = None
        self._base_ns = 0
        self._pending = None   # rate 0: (answer stamp awaited, sent at)

    def start(self, now, wall_ns):
        self._start = now
        first_ns = int(wall_ns) if self.clock_start_ns is None else int(self.clock_start_ns)
        self._base_ns = first_ns - int(self._stamps[0])

    def stamp(self, k):
        """Stamp [ns] sample k is published with."""
        return int(self._stamps[k]) + self._base_ns

    def ack(self, stamp_ns):
        """A monitor output stamped stamp_ns arrived; True if it answers the pending sample."""
        if self._pending is not None and stamp_ns + ACK_SLACK_NS >= self._pending[0]:
            self._pending = None
            return True
        return False

    def _advance(self, now):
        k = self.next_index
        self.next_index += 1
        if self.next_index == self._stamps.size:
            self.passes += 1
            if self.loop:
                self.next_index = 0
                self._start = now
            else:
                self.finished = True
        return k

    def due(self, now):
        """Indices of the samples to publish now, in order."""
        if self._start is None or self.finished:
            return []
        if self.rate == 0.0:
            if self._pending is not None and now - self._pending[1] < self._ack_timeout:
                return []
            k = self._advance(now)
            self._pending = (self.stamp(k) - self._ack_lag_ns, now)
            return [k]
        due = []
        while not self.finished and now - self._start >= self._offsets[self.next_index] / self.rate:
            due.append(self._advance(now))
            if self.next_index == 0:
                break  # a new pass starts from now: its first sample is due on the next call
        return due
