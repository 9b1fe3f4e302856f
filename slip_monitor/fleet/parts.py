"""Part files: each finished task's logs stored atomically together, the final tables compacted from them.

Layout of a fleet's output folder DIR::

    DIR/parts/events/<task_id>.parquet  the task's slip regions (written first; none when no log slips)
    DIR/parts/logs/<task_id>.parquet    its logs' rows: its presence marks them done
    DIR/logs.parquet, DIR/events.parquet    the union of the parts, written at the end

A task is a batch of logs (``fleet.logs_per_task``); its id is a hash of
its logs' ids, so Dask running it again writes the same names. A part is
written to a temporary name in the same folder, flushed to disk (fsync)
and renamed over its final name, so at any moment a part is either complete
or absent, whenever the writer is killed: a killed task's logs are all
analysed again, none half-stored. One file pair per task, not per log,
because a Parquet file and its fsync cost about as much as analysing a
short log. An events part without its logs part (the writer killed between
the two) is removed by :func:`prepare`. A log in two logs parts (a task
of a killed client still running on a cluster while ``--resume`` batches
the log anew) is one row in the final tables: the newest part's, with
that part's events. The folder is not fsynced after a rename: a rename
lost to a power cut only means those logs are analysed again by --resume.
"""

import hashlib
import os
import uuid
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from slip_monitor.fleet.tables import EVENTS_SCHEMA, LOGS_SCHEMA

PARTS = 'parts'
LOGS, EVENTS = 'logs', 'events'
SCHEMAS = {LOGS: LOGS_SCHEMA, EVENTS: EVENTS_SCHEMA}
SUFFIX = '.parquet'
TEMPORARY = '.tmp'
TASK_ID_HEX = 24


def part_folder(out, name):
    """DIR/parts/<name> (name: 'logs' or 'events')."""
    return Path(out) / PARTS / name


def table_path(out, name):
    """DIR/<name>.parquet, the compacted table."""
    return Path(out) / f'{name}{SUFFIX}'


def task_id(log_ids):
    """The id of a task of these log ids (hex; the same for the same ids in any order)."""
    return hashlib.sha256('\n'.join(sorted(log_ids)).encode()).hexdigest()[:TASK_ID_HEX]


def part_path(out, name, task):
    """DIR/parts/<name>/<task>.parquet."""
    return part_folder(out, name) / f'{task}{SUFFIX}'


def write_atomic(table, path):
    """Write a pyarrow Table as Parquet to path: temporary file, fsync, rename."""
    path = Path(path)
    temporary = path.with_name(f'.{path.name}.{uuid.uuid4().hex}{TEMPORARY}')
    try:
        with open(temporary, 'wb') as file:
            pq.write_table(table, file)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def store_task(out, task, logs, events):
    """Store one task's tables (pyarrow Tables of its logs' rows and their events) as its parts, events first."""
    events_part = part_path(out, EVENTS, task)
    if events.num_rows:
        write_atomic(events, events_part)
    else:
        events_part.unlink(missing_ok=True)
    write_atomic(logs, part_path(out, LOGS, task))


def prepare(out, resume):
    """Make DIR's part folders; remove temporaries of killed writers and events parts without their logs part.

    Raises ValueError when DIR holds parts of an earlier run and resume is
    false: they would mix with this run's.
    """
    out = Path(out)
    logs_folder = part_folder(out, LOGS)
    if not resume and logs_folder.is_dir() and any(logs_folder.iterdir()):
        raise ValueError(f'{out}: holds an earlier fleet run; --resume continues it, or choose another --out')
    for name in SCHEMAS:
        folder = part_folder(out, name)
        folder.mkdir(parents=True, exist_ok=True)
        for temporary in folder.glob(f'.*{TEMPORARY}'):
            temporary.unlink(missing_ok=True)
    for events_part in part_folder(out, EVENTS).glob(f'*{SUFFIX}'):
        if not (logs_folder / events_part.name).exists():
            events_part.unlink(missing_ok=True)


def _readable(path, columns=None):
    """The Parquet part at path (only columns), or None when it cannot be read (not through write_atomic)."""
    try:
        return pq.read_table(path, columns=columns)
    except (OSError, pa.ArrowException):
        return None


def _logs_parts(out):
    """[(task id, its logs part's log_id column)] of the readable logs parts, oldest first."""
    paths = sorted(part_folder(out, LOGS).glob(f'*{SUFFIX}'), key=lambda p: (p.stat().st_mtime_ns, p.name))
    parts = []
    for path in paths:
        ids = _readable(path, ['log_id'])
        if ids is not None:
            parts.append((path.stem, ids.column('log_id').to_pylist()))
    return parts


def done_ids(out):
    """Ids of the logs in a readable logs part."""
    return {log_id for _, ids in _logs_parts(out) for log_id in ids}


def task_statuses(out, task):
    """[(log_id, status)] of a stored task, or None when its logs part is absent or unreadable."""
    logs = _readable(part_path(out, LOGS, task), ['log_id', 'status'])
    return None if logs is None else list(zip(logs.column('log_id').to_pylist(), logs.column('status').to_pylist()))


def _kept(out):
    """{task id: set of its log ids that make the final tables}: each log from the newest part holding it."""
    owner = {}
    for task, ids in _logs_parts(out):
        owner.update(dict.fromkeys(ids, task))
    kept = {}
    for log_id, task in owner.items():
        kept.setdefault(task, set()).add(log_id)
    return kept


def _union(out, name, kept):
    """The rows of table name from the kept tasks' parts, only of their kept logs, ordered by log id."""
    tables = []
    for task, ids in sorted(kept.items()):
        part = _readable(part_path(out, name, task))
        if part is not None:
            tables.append(part.filter(pc.is_in(part.column('log_id'), value_set=pa.array(sorted(ids)))))
    if not tables:
        return SCHEMAS[name].empty_table()
    union = pa.concat_tables(tables)
    return union.take(pc.sort_indices(union, sort_keys=[('log_id', 'ascending')]))


def compact(out):
    """Write DIR/logs.parquet and DIR/events.parquet from the parts, one row per log; returns their row counts."""
    kept = _kept(out)
    logs, events = _union(out, LOGS, kept), _union(out, EVENTS, kept)
    write_atomic(logs, table_path(out, LOGS))
    write_atomic(events, table_path(out, EVENTS))
    return logs.num_rows, events.num_rows
