"""``slip-monitor fleet-report DIR``: top logs by peak Q_i, slip per robot and per day, a histogram; text and a PNG."""

from dataclasses import replace
from pathlib import Path

from slip_monitor.fleet.report import answers, plot_report, report_text
from slip_monitor.fleet.settings import FleetSettings


def register(subparsers):
    defaults = FleetSettings.defaults()
    parser = subparsers.add_parser('fleet-report', help="answer the common questions from a fleet run's tables",
                                   description=__doc__)
    parser.add_argument('out', type=Path, metavar='DIR', help='the --out folder of slip-monitor fleet')
    parser.add_argument('--png', type=Path, metavar='FILE', help='plot file (default DIR/fleet_report.png)')
    parser.add_argument('--top', type=int, default=defaults.top_logs, metavar='N',
                        help=f'rows of the top logs table (default {defaults.top_logs})')
    parser.set_defaults(func=run)


def run(args):
    settings = replace(FleetSettings.defaults(), top_logs=args.top)
    found = answers(args.out, settings)
    print('\n'.join(report_text(found, settings)))
    png = args.png or args.out / 'fleet_report.png'
    plot_report(found, settings, png)
    print(f'wrote {png}')
    return 0
