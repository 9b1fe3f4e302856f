"""Benchmark of ``slip-monitor fleet``: a made fleet on a LocalCluster of 1 and 2 workers against a plain loop.

    .venv/bin/python bench/bench_fleet.py [--logs 1000] [--duration 1.0]

Makes a SYNTHETIC fleet (make-fleet: short bags of five robots, both
storages, a few broken), then times (a) a sequential loop of analyze's
function (report.log_analysis.analyze_file through the fleet's own
fleet.job.analyze_found: each log with the parameter file and options its
metadata names) over it in this process, (b) the fleet
on 1 worker, (c) on 2 workers. Rates count the analysis phase (tasks
submitted to the last one done, the cluster up and warmed); the whole
run's wall time, cluster start and compaction included, is printed too.
Scheduling overhead per log, two ways: by wall time, (1-worker analysis
phase per log - the mean analysis_s measured inside the tasks) / that mean;
by CPU, (CPU of every process of the run, less that of a run over one log
(cluster start and warm-up), per log - the mean analysis_cpu_s) / that mean,
which a machine shared with other work disturbs less. Both count Dask's and
the part files' cost. Targets: 2 workers >= 1.8x the loop; overhead <= 5 %.
Then the rate against real time, per log in its worker and for the whole
run, on the fleet's bags (``--duration``), and per log on 20 s bags in this
process, direct mode (bench_model.py: 418x real time for the model alone
on a 20 s log).
"""

import argparse
import os
import resource
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import pyarrow.parquet as pq

from slip_monitor.fleet.discover import discover_logs
from slip_monitor.fleet.job import FleetJob, _params, analyze_found, run_fleet
from slip_monitor.fleet.overrides import log_metadata, params_file
from slip_monitor.fleet.make import make_fleet
from slip_monitor.fleet.parts import LOGS, table_path
from slip_monitor.fleet.settings import FleetSettings
from slip_monitor.logs.bag import BagFormatError
from slip_monitor.model.analysis import warm_up
from slip_monitor.model.params import default_params_path
from slip_monitor.report.log_analysis import LogOptions

LONG_DURATION, LONG_LOGS = 20.0, 8


def cpu_seconds():
    """CPU time [s] of this process and of its finished children (the LocalCluster's workers, once closed)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def fleet_job(out, settings):
    """The FleetJob of these runs: the default parameter file and options, into out."""
    return FleetJob(out=str(out), params=str(default_params_path()), options=LogOptions(), observations=None,
                    settings=settings)


def analyze_log_file(found, job):
    """analyze's function on a FoundLog with the parameter file and options its metadata names, as fleet does."""
    meta = log_metadata(found)
    return analyze_found(found, meta, params_file(meta, found, job.params), job)


def sequential(logs, job):
    """(wall, CPU) seconds of analyze_log_file over logs in this process (a failed log: analyze's error exit)."""
    begin, cpu = time.perf_counter(), time.process_time()
    for log in logs:
        try:
            analyze_log_file(log, job)
        except (ValueError, OSError, BagFormatError):
            pass
    return time.perf_counter() - begin, time.process_time() - cpu


def fleet(root, out, workers, settings):
    """(FleetSummary, logs rows, CPU seconds of all the run's processes)."""
    job = fleet_job(out, settings)
    cpu = cpu_seconds()
    summary = run_fleet([root], job, workers=workers, progress=False)
    cpu = cpu_seconds() - cpu
    rows = pq.read_table(table_path(out, LOGS)).to_pylist()
    return summary, rows, cpu


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--logs', type=int, default=1000)
    parser.add_argument('--duration', type=float, default=1.0, help='seconds of each bag (default 1)')
    parser.add_argument('--logs-per-task', type=int, default=FleetSettings.defaults().logs_per_task)
    args = parser.parse_args(argv)
    settings = replace(FleetSettings.defaults(), logs_per_task=args.logs_per_task)
    warm_up(_params(str(default_params_path())), ('direct',))
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        begin = time.perf_counter()
        made = make_fleet(folder / 'bags', args.logs, duration=args.duration)
        print(f'made {len(made)} SYNTHETIC bags of {args.duration:g} s ({sum(m.broken for m in made)} broken) '
              f'in {time.perf_counter() - begin:.1f} s; {os.cpu_count()} cores; load average '
              f'{" ".join(f"{x:.1f}" for x in os.getloadavg())}')
        logs = discover_logs([folder / 'bags'])
        megabytes = sum(f.stat().st_size for f in (folder / 'bags').rglob('*') if f.is_file()) / 1e6
        loop, loop_cpu = sequential(logs, fleet_job(folder / 'loop', settings))
        print(f'sequential analyze loop, 1 process: {loop:.1f} s, {len(logs) / loop:.1f} logs/s, '
              f'{megabytes / loop:.2f} MB/s ({megabytes:.1f} MB); CPU {1e3 * loop_cpu / len(logs):.1f} ms per log')
        one = folder / 'one'
        make_fleet(one, 1, duration=args.duration, broken=0)
        rates = {}
        for workers in (1, 2):
            _, _, start_cpu = fleet(one, folder / f'one{workers}', workers, settings)
            summary, rows, run_cpu = fleet(folder / 'bags', folder / f'out{workers}', workers, settings)
            rates[workers] = len(logs) / summary.analysis_seconds
            print(f'fleet, {workers} worker(s): analysis phase {summary.analysis_seconds:.1f} s, '
                  f'{rates[workers]:.1f} logs/s, {megabytes / summary.analysis_seconds:.2f} MB/s, '
                  f'{rates[workers] * loop / len(logs):.2f}x the loop; whole run {summary.seconds:.1f} s; '
                  f'{summary.log_rows} rows, {summary.failed} failed, {summary.event_rows} slip events')
            ok = [row for row in rows if row['status'] == 'ok']
            realtime = statistics.mean(row['duration_s'] / row['analysis_s'] for row in ok)
            throughput = sum(row['duration_s'] for row in ok) / summary.analysis_seconds
            print(f'  {realtime:.0f}x real time per log in its worker, {throughput:.0f}x for the run '
                  f'({args.duration:g} s bags: seconds of log analysed per second of the analysis phase)')
            if workers == 1:
                inside = statistics.mean(row['analysis_s'] for row in rows)
                per_log = summary.analysis_seconds / len(logs)
                print(f'  per log: {1e3 * per_log:.1f} ms in the phase, {1e3 * inside:.1f} ms analysing '
                      f'(analysis_s): scheduling overhead {100 * (per_log - inside) / inside:.1f} % by wall time')
            inside_cpu = statistics.mean(row['analysis_cpu_s'] for row in rows)
            per_log_cpu = (run_cpu - start_cpu) / (len(logs) - 1)
            print(f'  CPU per log: {1e3 * per_log_cpu:.1f} ms for the run (all processes, less a 1-log run\'s '
                  f'{start_cpu:.1f} s), {1e3 * inside_cpu:.1f} ms analysing (analysis_cpu_s): overhead '
                  f'{100 * (per_log_cpu - inside_cpu) / inside_cpu:.1f} % by CPU')
        print(f'2 workers / sequential loop: {rates[2] * loop / len(logs):.2f}x (target >= 1.8x); '
              f'2 workers / 1 worker: {rates[2] / rates[1]:.2f}x')
        make_fleet(folder / 'long', LONG_LOGS, duration=LONG_DURATION, broken=0)
        long_logs = discover_logs([folder / 'long'])
        times = []
        for log in long_logs:
            begin = time.perf_counter()
            analysis, _ = analyze_log_file(log, fleet_job(folder / 'loop', settings))
            times.append((time.perf_counter() - begin, analysis.log.t[-1] - analysis.log.t[0]))
        print(f'{LONG_LOGS} bags of {LONG_DURATION:g} s, analyze_file in this process: '
              f'{statistics.median(d / s for s, d in times):.0f}x real time per log, median '
              f'({1e3 * statistics.median(s for s, _ in times):.0f} ms each)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
