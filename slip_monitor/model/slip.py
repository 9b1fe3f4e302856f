"""Slip events (thesis 3.7): contiguous runs of samples where Q_i >= 1."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SlipRegion:
    """One run of slipping samples at one contact.

    contact: 1 or 2; start, end: times [s] of its first and last slipping
    samples; peak_quality: the largest Q_i in it (inf where the grasp was
    lost); peak_time: when that happened.
    """

    contact: int
    start: float
    end: float
    peak_quality: float
    peak_time: float


def runs(flags):
    """(start, stop) index pairs of the True runs in a 1-D bool array, stop exclusive."""
    padded = np.concatenate([[False], np.asarray(flags, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist()))


def slip_regions(t, slip, quality_contacts):
    """Slip regions of every contact, ordered by start time.

    t (T,) [s]; slip (T, 2) bool; quality_contacts (T, 2) Q_i.
    """
    regions = []
    if not slip.any():  # the common case online: one sample, no slip
        return ()
    for i in range(slip.shape[1]):
        for start, stop in runs(slip[:, i]):
            peak = start + int(np.argmax(quality_contacts[start:stop, i]))
            regions.append(SlipRegion(contact=i + 1, start=float(t[start]), end=float(t[stop - 1]),
                                      peak_quality=float(quality_contacts[peak, i]), peak_time=float(t[peak])))
    return tuple(sorted(regions, key=lambda region: (region.start, region.contact)))
