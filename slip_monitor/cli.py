"""The ``slip-monitor`` command line: offline analysis, calibration, demo."""

import argparse
import sys

from slip_monitor.commands import analyze, animate, calibrate, demo, evaluate, log_to_bag, make_experiments

COMMANDS = (demo, calibrate, log_to_bag, make_experiments, analyze, evaluate, animate)


def build_parser():
    parser = argparse.ArgumentParser(
        prog='slip-monitor',
        description='Slip prediction for two-finger grasps from manipulator joint motion.')
    subparsers = parser.add_subparsers(dest='command', required=True)
    for command in COMMANDS:
        command.register(subparsers)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError) as err:
        print(f'slip-monitor {args.command}: {err}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
