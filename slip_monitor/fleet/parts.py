"""Part files: each finished log stored atomically on its own, the final tables compacted from them.

Layout of a fleet's output folder DIR::

    DIR/parts/events/<log_id>.parquet   the log's slip regions (written first)
    DIR/parts/logs/<log_id>.parquet     the log's row: its presence marks the log done
    DIR/logs.parquet, DIR/events.parquet    the union of the parts, written at the end

A part is written to a temporary name in the same folder, flushed to disk
(fsync) and renamed over its final name, so at any moment a part is either
complete or absent, whenever the writer is killed. A log is done when its
logs part exists; one killed between its two parts is done again, its
events part replaced (a log without slip has none: a stale one is removed
before its logs part is written). Parts are named by log id, so the union
holds one row per log; the final tables are written the same way. The
folder is not fsynced after a rename: a rename lost to a power cut only
means that log is analysed again by --resume.
"""

import os
import uuid
from pathlib import Path

import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from slip_monitor.fleet.tables import EVENTS_SCHEMA, LOGS_SCHEMA

PARTS = 'parts'
LOGS, EVENTS = 'logs', 'events'
SCHEMAS = {LOGS: LOGS_SCHEMA, EVENTS: EVENTS_SCHEMA}
SUFFIX = '.parquet'
TEMPORARY = '.tmp'


def part_folder(out, name):
    """DIR/parts/<name> (name: 'logs' or 'events')."""
    return Path(out) / PARTS / name


def table_path(out, name):
    """DIR/<name>.parquet, the compacted table."""
    return Path(out) / f'{name}{SUFFIX}'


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


def store_log(out, log_id, logs, events):
    """Store one log's tables (pyarrow Tables of its row and its events) as its parts, events first."""
    events_part = part_folder(out, EVENTS) / f'{log_id}{SUFFIX}'
    if events.num_rows:
        write_atomic(events, events_part)
    else:
        events_part.unlink(missing_ok=True)
    write_atomic(logs, part_folder(out, LOGS) / f'{log_id}{SUFFIX}')


def prepare(out, resume):
    """Make DIR's part folders and remove temporaries of killed writers.

    Raises ValueError when DIR holds parts of an earlier run and resume is
    false: they would mix with this run's.
    """
    out = Path(out)
    if not resume and part_folder(out, LOGS).is_dir() and any(part_folder(out, LOGS).iterdir()):
        raise ValueError(f'{out}: holds an earlier fleet run; --resume continues it, or choose another --out')
    for name in SCHEMAS:
        folder = part_folder(out, name)
        folder.mkdir(parents=True, exist_ok=True)
        for temporary in folder.glob(f'.*{TEMPORARY}'):
            temporary.unlink(missing_ok=True)


def done_ids(out):
    """Ids of the logs whose logs part is there and readable (its Parquet footer parses)."""
    done = set()
    for path in part_folder(out, LOGS).glob(f'*{SUFFIX}'):
        try:
            pq.read_metadata(path)
        except (OSError, pa.ArrowException):
            continue  # cannot happen through write_atomic; such a log is simply analysed again
        done.add(path.stem)
    return done


def _union(out, name, ids):
    """The parts of table name for the log ids, read as one dataset (in parallel, by Arrow)."""
    folder = part_folder(out, name)
    files = [str(folder / f'{log_id}{SUFFIX}') for log_id in sorted(ids) if (folder / f'{log_id}{SUFFIX}').exists()]
    if not files:
        return SCHEMAS[name].empty_table()
    return ds.dataset(files, schema=SCHEMAS[name], format='parquet').to_table()


def compact(out):
    """Write DIR/logs.parquet and DIR/events.parquet from the parts of the done logs; returns their row counts."""
    ids = done_ids(out)
    logs, events = _union(out, LOGS, ids), _union(out, EVENTS, ids)
    write_atomic(logs, table_path(out, LOGS))
    write_atomic(events, table_path(out, EVENTS))
    return logs.num_rows, events.num_rows
