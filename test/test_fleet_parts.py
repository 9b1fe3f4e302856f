"""The fleet's part files: a task's logs stored together, one row per log whatever was stored twice or half.

Plain unit tests on a folder: the rows are written by hand with the real
schemas, so each rule of fleet.parts (orphans, temporaries, a log in two
parts, a task that failed after storing) is checked on its own, without Dask.
"""

import os

import pyarrow.parquet as pq
import pytest

from slip_monitor.fleet.discover import FoundLog
from slip_monitor.fleet.job import FleetJob, _store_failed_task, store
from slip_monitor.fleet.parts import (EVENTS, LOGS, compact, done_ids, part_folder, part_path, prepare, store_task,
                                      table_path, task_id, task_statuses)
from slip_monitor.fleet.tables import EVENTS_SCHEMA, LOGS_SCHEMA, table


def _row(log_id, status='ok', peak=0.5):
    return dict(log_id=log_id, path=f'/fleet/{log_id}', kind='bag', status=status, peak_q=peak)


def _event(log_id, start):
    return dict(log_id=log_id, path=f'/fleet/{log_id}', contact=1, start_s=start, end_s=start + 0.1)


def _store(out, rows, events, mtime_ns=None):
    task = task_id(row['log_id'] for row in rows)
    store_task(out, task, table(rows, LOGS_SCHEMA), table(events, EVENTS_SCHEMA))
    if mtime_ns is not None:
        os.utime(part_path(out, LOGS, task), ns=(mtime_ns, mtime_ns))
    return task


@pytest.fixture
def out(tmp_path):
    prepare(tmp_path, resume=False)
    return tmp_path


def test_a_task_id_names_its_logs_in_any_order_and_nothing_else():
    assert task_id(['b', 'a']) == task_id(['a', 'b'])
    assert len({task_id(['a', 'b']), task_id(['a']), task_id(['b']), task_id(['a', 'b', 'c'])}) == 4


def test_a_task_is_stored_as_one_pair_of_parts_and_compacts_to_one_row_per_log(out):
    task = _store(out, [_row('a'), _row('b', peak=1.2)], [_event('b', 0.3), _event('b', 0.1)])
    assert [p.name for p in part_folder(out, LOGS).iterdir()] == [f'{task}.parquet']
    assert done_ids(out) == {'a', 'b'} and task_statuses(out, task) == [('a', 'ok'), ('b', 'ok')]
    assert compact(out) == (2, 2)
    logs = pq.read_table(table_path(out, LOGS)).to_pylist()
    assert [(r['log_id'], r['peak_q']) for r in logs] == [('a', 0.5), ('b', 1.2)]
    # Events keep their order within a log.
    assert [e['start_s'] for e in pq.read_table(table_path(out, EVENTS)).to_pylist()] == [0.3, 0.1]


def test_a_task_without_slip_has_no_events_part_and_a_stale_one_goes(out):
    task = _store(out, [_row('a')], [_event('a', 0.2)])
    _store(out, [_row('a')], [])
    assert not part_path(out, EVENTS, task).exists()
    assert compact(out) == (1, 0)


def test_prepare_removes_temporaries_and_events_parts_whose_logs_part_never_came(out):
    # A writer killed between the two parts leaves an events part alone; one killed mid-write a temporary.
    orphan = part_path(out, EVENTS, task_id(['x']))
    pq.write_table(table([_event('x', 0.0)], EVENTS_SCHEMA), orphan)
    temporary = part_folder(out, LOGS) / '.y.parquet.0123.tmp'
    temporary.write_bytes(b'PAR1 half')
    kept = _store(out, [_row('k')], [_event('k', 0.5)])
    prepare(out, resume=True)
    assert not orphan.exists() and not temporary.exists() and part_path(out, EVENTS, kept).exists()
    assert done_ids(out) == {'k'} and compact(out) == (1, 1)


def test_a_log_stored_by_two_tasks_is_one_row_the_newest_with_its_own_events(out):
    # A killed client's task that kept running on a cluster, and --resume's task holding the same log.
    _store(out, [_row('a', peak=0.9), _row('b', peak=0.9)], [_event('a', 0.1), _event('b', 0.1)], mtime_ns=10 ** 18)
    _store(out, [_row('b', peak=0.4), _row('c', peak=0.4)], [_event('b', 0.7)], mtime_ns=2 * 10 ** 18)
    assert compact(out) == (3, 2)
    logs = {r['log_id']: r['peak_q'] for r in pq.read_table(table_path(out, LOGS)).to_pylist()}
    assert logs == {'a': 0.9, 'b': 0.4, 'c': 0.4}
    events = sorted((e['log_id'], e['start_s']) for e in pq.read_table(table_path(out, EVENTS)).to_pylist())
    assert events == [('a', 0.1), ('b', 0.7)]


def test_an_unreadable_logs_part_counts_as_not_done(out):
    (part_folder(out, LOGS) / f'{task_id(["z"])}.parquet').write_bytes(b'not parquet')
    assert done_ids(out) == set() and compact(out) == (0, 0)


def test_a_failed_task_is_error_rows_unless_it_stored_its_logs_before_failing(out):
    job = FleetJob(out=str(out), params='', options=None, observations=None, settings=None)
    stored = [FoundLog(path='/fleet/a', log_id='a', kind='bag'), FoundLog(path='/fleet/b', log_id='b', kind='bag')]
    assert store(out, stored, [(_row('a'), []), (_row('b', status='error'), [])]) == [('a', 'ok'), ('b', 'error')]
    assert _store_failed_task(job, stored, RuntimeError('killed 3 workers')) == [('a', 'ok'), ('b', 'error')]
    lost = [FoundLog(path='/fleet/c', log_id='c', kind='bag')]
    assert _store_failed_task(job, lost, RuntimeError('killed 3 workers')) == [('c', 'error')]
    compact(out)
    rows = {r['log_id']: r for r in pq.read_table(table_path(out, LOGS)).to_pylist()}
    assert rows['a']['status'] == 'ok' and rows['c']['error'] == 'killed 3 workers' and rows['c']['worker'] == 'client'
