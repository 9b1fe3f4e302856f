"""``slip-monitor fleet PATH... --out DIR``: every log under the paths through ``analyze``, on Dask, into Parquet.

    slip-monitor fleet /data/bags --out /data/fleet            # a LocalCluster of one worker per core
    slip-monitor fleet /data/bags --out /data/fleet --scheduler tcp://10.0.0.5:8786
    slip-monitor fleet /data/bags --out /data/fleet --resume   # after a killed run: only what is missing

doc/fleet.md: the tables' columns, the per-log metadata, example queries.
"""

from dataclasses import replace
from pathlib import Path

from slip_monitor.commands.analyze import add_analysis_arguments, log_options
from slip_monitor.fleet.job import FleetJob, run_fleet
from slip_monitor.fleet.parts import EVENTS, LOGS, table_path
from slip_monitor.fleet.settings import FleetSettings
from slip_monitor.model.params import default_params_path


def register(subparsers):
    defaults = FleetSettings.defaults()
    parser = subparsers.add_parser('fleet', help='analyse every log under the paths on Dask, into Parquet tables',
                                   description=__doc__.split('\n\n')[0])
    parser.add_argument('paths', nargs='+', type=Path, metavar='PATH',
                        help='CSV joint logs, bags (folders, .mcap, .db3) or folders holding them')
    parser.add_argument('--out', type=Path, required=True, metavar='DIR',
                        help='output folder: logs.parquet, events.parquet and the part files')
    parser.add_argument('--workers', type=int, metavar='N', help='LocalCluster worker processes (default the cores)')
    parser.add_argument('--scheduler', metavar='tcp://HOST:PORT',
                        help='run on this Dask cluster instead of a LocalCluster (its workers must see the paths '
                             'and DIR)')
    parser.add_argument('--resume', action='store_true',
                        help='continue a run in DIR: analyse only the logs it has no row for')
    parser.add_argument('--max-samples', type=int, default=defaults.max_samples, metavar='N',
                        help=f'longer logs are error rows (default fleet.max_samples, {defaults.max_samples})')
    parser.add_argument('--logs-per-task', type=int, default=defaults.logs_per_task, metavar='N',
                        help=f'logs per Dask task (default {defaults.logs_per_task})')
    parser.add_argument('--warn-quality', type=float, default=defaults.warn_quality, metavar='Q',
                        help=f'Q_i counted in time_above_warn_s (default {defaults.warn_quality:g})')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    add_analysis_arguments(parser)
    parser.set_defaults(func=run)


def run(args):
    if args.workers is not None and args.workers < 1:
        raise ValueError(f'--workers={args.workers}; expected at least 1')
    if args.workers is not None and args.scheduler:
        raise ValueError('--workers and --scheduler: the workers of a --scheduler cluster are its own')
    settings = replace(FleetSettings.defaults(), max_samples=args.max_samples, logs_per_task=args.logs_per_task,
                       warn_quality=args.warn_quality)
    options = replace(log_options(args), max_samples=settings.max_samples)
    job = FleetJob(out=str(args.out.resolve()), params=str(Path(args.params or default_params_path()).resolve()),
                   options=options, observations=args.observations and str(args.observations.resolve()),
                   settings=settings)
    args.out.mkdir(parents=True, exist_ok=True)
    summary = run_fleet(args.paths, job, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                        progress=not args.no_progress)
    print(f'{summary.found} logs found: {summary.skipped} already done, {summary.analysed} analysed now '
          f'({summary.failed} of them failed) in {summary.seconds:.1f} s')
    print(f'wrote {table_path(args.out, LOGS)} ({summary.log_rows} rows) and {table_path(args.out, EVENTS)} '
          f'({summary.event_rows} slip events)')
    return 0
