"""One analysed log as table rows: its row of ``logs.parquet`` and its slip regions' rows of ``events.parquet``.

The columns are the schemas below (doc/fleet.md lists them). Times ``*_s``
are log time as ``slip-monitor analyze`` prints it (a bag's: seconds since
its first message); ``start_time`` columns are absolute (UTC): a bag's first
header stamp, a CSV log's ``start_time`` metadata (ISO 8601), else the
file's modification time.
"""

import json
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np
import pyarrow as pa

from slip_monitor.fleet.overrides import LABEL_KEYS

TIME = pa.timestamp('us', tz='UTC')
LOGS_SCHEMA = pa.schema([
    ('log_id', pa.string()), ('path', pa.string()), ('kind', pa.string()), ('size_bytes', pa.int64()),
    ('robot', pa.string()), ('cell', pa.string()), ('params', pa.string()), ('experiment', pa.string()),
    ('motion', pa.string()), ('start_time', TIME), ('duration_s', pa.float64()), ('samples', pa.int64()),
    ('model_points', pa.int64()), ('tolerance_pct', pa.float64()), ('peak_q1', pa.float64()),
    ('peak_q2', pa.float64()), ('peak_q', pa.float64()), ('warn_quality', pa.float64()),
    ('time_above_warn_s', pa.float64()), ('slip_regions', pa.int64()), ('first_slip_s', pa.float64()),
    ('status', pa.string()), ('error_type', pa.string()), ('error', pa.string()), ('analysis_s', pa.float64()),
    ('analysis_cpu_s', pa.float64()), ('analyzed_at', TIME), ('worker', pa.string()), ('meta_json', pa.string()),
])
EVENTS_SCHEMA = pa.schema([
    ('log_id', pa.string()), ('path', pa.string()), ('robot', pa.string()), ('cell', pa.string()),
    ('contact', pa.int64()), ('start_s', pa.float64()), ('end_s', pa.float64()), ('duration_s', pa.float64()),
    ('start_time', TIME), ('peak_quality', pa.float64()), ('peak_time_s', pa.float64()),
    ('max_speed_m_s', pa.float64()), ('max_acceleration_m_s2', pa.float64()),
])
STATUS_OK, STATUS_ERROR = 'ok', 'error'


def size_bytes(path):
    """Bytes of a log file, or of every file in a bag folder."""
    path = Path(path)
    if path.is_dir():
        return sum(p.stat().st_size for p in path.rglob('*') if p.is_file())
    return path.stat().st_size if path.exists() else 0


def start_time(path, meta):
    """Absolute time (UTC datetime) of a log's first sample (module docstring), or None if none is known."""
    if 't0_ns' in meta:
        return datetime.fromtimestamp(int(meta['t0_ns']) / 1e9, tz=timezone.utc)
    if 'start_time' in meta:
        try:
            stamp = datetime.fromisoformat(meta['start_time'])
        except ValueError:
            raise ValueError(f'{path}: metadata start_time={meta["start_time"]!r} is not an ISO 8601 time') from None
        return stamp if stamp.tzinfo else stamp.replace(tzinfo=timezone.utc)
    path = Path(path)
    return datetime.fromtimestamp(path.stat().st_mtime, tz=timezone.utc) if path.exists() else None


def _base_row(found, meta, params_path, worker):
    labels = {key: meta.get(key) for key in LABEL_KEYS}
    return dict(log_id=found.log_id, path=found.path, kind=found.kind, size_bytes=size_bytes(found.path), **labels,
                params=str(params_path) if params_path else None, experiment=meta.get('experiment'),
                motion=meta.get('motion'), analyzed_at=datetime.now(timezone.utc),
                worker=worker, meta_json=json.dumps(meta, sort_keys=True))


def error_row(found, meta, params_path, err, worker):
    """The logs row of a log that could not be analysed: status 'error', the exception's type and one-line text."""
    return dict(_base_row(found, meta, params_path, worker), status=STATUS_ERROR,
                error_type=type(err).__name__, error=' '.join(str(err).split()) or repr(err))


def _time_above(t, quality, warn_quality):
    """Time [s] during which either Q_i exceeds warn_quality on the uniform grid t (N,), quality (N, 2)."""
    step = float(t[1] - t[0]) if t.size > 1 else 0.0
    # Two columns compared elementwise: numpy's max along a length-2 axis is one reduction per row.
    return step * int(np.count_nonzero(np.maximum(quality[:, 0], quality[:, 1]) > warn_quality))


def log_row(found, analysis, params_path, warn_quality, worker):
    """The logs row of an analysed log (LogAnalysis)."""
    log, result = analysis.log, analysis.result
    # Column by column: numpy's max over the long axis of an (N, 2) array is 30 times slower.
    peaks = [float(np.max(result.quality_contacts[:, i])) for i in range(result.quality_contacts.shape[1])]
    meta = dict(log.meta)
    first = min((r.start for r in result.regions), default=None)
    return dict(_base_row(found, meta, params_path, worker), experiment=analysis.experiment,
                motion=analysis.motion, start_time=start_time(found.path, meta),
                duration_s=float(log.t[-1] - log.t[0]), samples=int(log.t.size), model_points=int(result.t.size),
                tolerance_pct=float(analysis.tolerance_pct), peak_q1=peaks[0], peak_q2=peaks[1],
                peak_q=float(np.max(peaks)), warn_quality=float(warn_quality),
                time_above_warn_s=_time_above(result.t, result.quality_contacts, warn_quality),
                slip_regions=len(result.regions), first_slip_s=first, status=STATUS_OK)


def _largest_norm(vectors):
    """Largest Euclidean norm of the rows of vectors (M, 3); its rows are few, a region's."""
    return float(np.sqrt(np.max(np.einsum('ij,ij->i', vectors, vectors))))


def event_rows(found, analysis, start):
    """One events row per predicted slip region of an analysed log; start: its absolute start time or None.

    Speed and acceleration are the object's (the grasp's CoM, linear part of
    nu and nu_dot, world frame), their largest values over the region
    (the grid points t with start <= t <= end).
    """
    log, result = analysis.log, analysis.result
    rows = []
    for region in result.regions:
        inside = slice(int(np.searchsorted(result.t, region.start, side='left')),
                       int(np.searchsorted(result.t, region.end, side='right')))
        offset = region.start - log.t[0]
        rows.append(dict(log_id=found.log_id, path=found.path, robot=log.meta.get('robot'),
                         cell=log.meta.get('cell'), contact=int(region.contact), start_s=float(region.start),
                         end_s=float(region.end), duration_s=float(region.end - region.start),
                         start_time=None if start is None else start + timedelta(seconds=float(offset)),
                         peak_quality=float(region.peak_quality), peak_time_s=float(region.peak_time),
                         max_speed_m_s=_largest_norm(result.motion.nu[inside, :3]),
                         max_acceleration_m_s2=_largest_norm(result.motion.nu_dot[inside, :3])))
    return rows


def table(rows, schema):
    """A pyarrow Table of rows ({column: value}; missing columns are null) in schema."""
    return pa.Table.from_pylist([{name: row.get(name) for name in schema.names} for row in rows], schema=schema)
