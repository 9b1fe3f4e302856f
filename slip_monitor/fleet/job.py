"""The fleet run on Dask distributed: logs cut into tasks, each log analysed and stored on a worker as it finishes.

A worker needs the logs and DIR at the same paths as the client (one
machine, or a shared file system). Each worker loads the compiled model
once, when it joins (:class:`WarmUp`), not per task. A task analyses its
logs in turn and stores them together (fleet.parts). A task that dies with
its worker is run again by Dask; one that keeps killing workers, or fails
outside the per-log analysis, is stored by the client as an error row of
each of its logs, so every log ends as one row.
"""

import asyncio
import os
import socket
import time
from dataclasses import dataclass
from functools import lru_cache

import dask
from distributed import Client, LocalCluster, WorkerPlugin, as_completed
from tqdm import tqdm

from slip_monitor.experiments.observations import observations_or_default
from slip_monitor.fleet.discover import discover_logs
from slip_monitor.fleet.overrides import log_metadata, log_options, params_file
from slip_monitor.fleet.parts import compact, done_ids, prepare, store_task, task_id, task_statuses
from slip_monitor.fleet.tables import EVENTS_SCHEMA, LOGS_SCHEMA, error_row, event_rows, log_row, table
from slip_monitor.model import load_params
from slip_monitor.model.analysis import warm_up
from slip_monitor.report.log_analysis import LogOptions, analyze_file

WARM_UP_PLUGIN = 'slip-monitor-warm-up'
LOCAL_WORKER_CONFIG = {'distributed.worker.profile.enabled': False, 'distributed.admin.tick.interval': '1s',
                       'distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_': None}


@dataclass(frozen=True)
class FleetJob:
    """What every log of a run is analysed with.

    out: DIR; params: the default parameter file; options: LogOptions (the
    command line's, before each log's metadata); observations: file or None
    (data/observations.yaml where there is one); settings: FleetSettings.
    """

    out: str
    params: str
    options: LogOptions
    observations: str
    settings: object


@lru_cache(maxsize=16)
def _params(path):
    return load_params(path)


@lru_cache(maxsize=4)
def _observations(path):
    return observations_or_default(path)


def _worker_name():
    return f'{socket.gethostname()}:{os.getpid()}'


def analyze_found(found, meta, params_path, job):
    """``analyze``'s function on a FoundLog, with the options its metadata meta sets and the parameter file found.

    Returns (LogAnalysis, Comparison or None), as report.log_analysis.analyze_file.
    """
    return analyze_file(found.path, _params(str(params_path)), log_options(meta, found, job.options),
                        _observations(job.observations), custom_data=None if found.kind == 'csv' else meta)


def analyze_one(found, job):
    """One FoundLog through ``analyze``'s function: (logs row, [events rows]); an error is a row with its text.

    The row's analysis_s and analysis_cpu_s time all of it, from reading the
    log's metadata to its rows.
    """
    begin, cpu = time.perf_counter(), time.process_time()
    meta, params_path = {}, None
    try:
        meta = log_metadata(found)
        params_path = params_file(meta, found, job.params)
        analysis, _ = analyze_found(found, meta, params_path, job)
        row = log_row(found, analysis, params_path, job.settings.warn_quality, _worker_name())
        events = event_rows(found, analysis, row['start_time'])
    except Exception as err:  # any failure of one log is that log's row; the run goes on
        row, events = error_row(found, meta, params_path, err, _worker_name()), []
    row.update(analysis_s=time.perf_counter() - begin, analysis_cpu_s=time.process_time() - cpu)
    return row, events


def store(out, logs, results):
    """Store a task's results [(logs row, [events rows])] as its parts; returns [(log_id, status)]."""
    rows = [row for row, _ in results]
    events = [event for _, log_events in results for event in log_events]
    store_task(out, task_id(found.log_id for found in logs), table(rows, LOGS_SCHEMA), table(events, EVENTS_SCHEMA))
    return [(row['log_id'], row['status']) for row in rows]


def analyze_and_store(logs, job):
    """A task: analyse each FoundLog in turn, then store them together; returns [(log_id, status)]."""
    return store(job.out, logs, [analyze_one(found, job) for found in logs])


class WarmUp(WorkerPlugin):
    """Loads the compiled model on each worker once, as it joins, so no task pays for it."""

    def __init__(self, params, mode):
        self.params, self.mode = params, mode

    async def setup(self, worker):
        params = _params(self.params)
        modes = (self.mode or params.simulation.mode,)
        # Off the worker's event loop: loading (or compiling) takes seconds, and heartbeats must go on.
        await asyncio.to_thread(warm_up, params, modes)


def _batches(logs, size):
    return [logs[i:i + size] for i in range(0, len(logs), size)]


def _store_failed_task(job, batch, err):
    """Error rows for the logs of a task that failed as a whole (e.g. it killed its workers), unless it stored them."""
    stored = task_statuses(job.out, task_id(found.log_id for found in batch))
    if stored is not None:
        return stored
    rows = [dict(error_row(found, {}, None, err, 'client'), analysis_s=0.0) for found in batch]
    return store(job.out, batch, [(row, []) for row in rows])


@dataclass(frozen=True)
class FleetSummary:
    """A finished run: logs found, skipped as already done (resume), analysed now, failed now; rows written.

    seconds: the whole run's wall time; analysis_seconds: from the first
    task submitted to the last one done (the cluster up and warmed).
    """

    found: int
    skipped: int
    analysed: int
    failed: int
    log_rows: int
    event_rows: int
    seconds: float
    analysis_seconds: float


def _cluster(workers, scheduler):
    """(Client, LocalCluster or None): the cluster at scheduler, else a LocalCluster of workers processes."""
    if scheduler:
        return Client(scheduler), None
    # The workers' config comes from here: no statistical profiler taking the GIL every 10 ms from a
    # compute thread, no event-loop health tick every 20 ms; on a busy machine each costs a wait for a core.
    # Nor Dask's MALLOC_TRIM_THRESHOLD_ (64 KiB): it turns off glibc's adaptive mmap threshold, so each of
    # the model's large temporary arrays is mapped and faulted in anew, ~15 % of a 20 s log's analysis.
    with dask.config.set(LOCAL_WORKER_CONFIG):
        cluster = LocalCluster(n_workers=workers or os.cpu_count(), threads_per_worker=1, processes=True,
                               host='127.0.0.1', dashboard_address=None)
    return Client(cluster), cluster


def run_fleet(paths, job, workers=None, scheduler=None, resume=False, progress=True):
    """Analyse every log under paths into job.out's tables; returns FleetSummary."""
    begin = time.perf_counter()
    found = discover_logs(paths)
    prepare(job.out, resume)
    done = done_ids(job.out) if resume else set()
    todo = [log for log in found if log.log_id not in done]
    analysed = failed = 0
    analysis_seconds = 0.0
    if todo:
        client, cluster = _cluster(workers, scheduler)
        try:
            client.register_plugin(WarmUp(job.params, job.options.mode), name=WARM_UP_PLUGIN)
            batches = _batches(todo, job.settings.logs_per_task)
            submitted = time.perf_counter()
            futures = client.map(analyze_and_store, batches, job=job, pure=False)
            batch_of = {future.key: batch for future, batch in zip(futures, batches)}
            with tqdm(total=len(todo), unit='log', desc='fleet', disable=not progress, dynamic_ncols=True) as bar:
                for future in as_completed(futures):
                    try:
                        results = future.result()
                    except Exception as err:  # the task, not one log, failed: its logs become error rows
                        results = _store_failed_task(job, batch_of[future.key], err)
                    analysed += len(results)
                    failed += sum(status != 'ok' for _, status in results)
                    bar.update(len(results))
                    bar.set_postfix(done=analysed - failed, failed=failed)
            analysis_seconds = time.perf_counter() - submitted
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    log_rows, events = compact(job.out)
    return FleetSummary(found=len(found), skipped=len(found) - len(todo), analysed=analysed, failed=failed,
                        log_rows=log_rows, event_rows=events, seconds=time.perf_counter() - begin,
                        analysis_seconds=analysis_seconds)

