"""The ``slip-monitor`` command line: offline analysis, calibration, demo.

Each subcommand's module is imported only when that subcommand runs, so the
offline commands work without rclpy and start quickly; ``--help`` lists them
all from the table below without importing any.
"""

import argparse
import importlib
import sys

# name -> (module under slip_monitor.commands, one-line help)
COMMANDS = {
    'demo': ('demo', 'replay a logged experiment through the live monitor (ROS)'),
    'calibrate': ('calibrate', 'fit model parameters from measurements (thesis Ch. 4)'),
    'log-to-bag': ('log_to_bag', 'write a CSV joint log as a rosbag2 bag (JointState)'),
    'make-experiments': ('make_experiments', "write the SYNTHETIC reconstructions of the thesis's experiments"),
    'analyze': ('analyze', 'predict slip over a whole joint log (thesis Ch. 6)'),
    'evaluate': ('evaluate', 'run every experiment and compare with the thesis (Tables 6.1, 6.2)'),
    'closed-loop': ('closed_loop', 'a ball-dropping motion in the physics cell, open and closed loop (ROS)'),
    'score': ('score', 'score the monitor against the physics cell over a set of motions'),
    'animate': ('animate', 'animate the gripper, the ball and the friction ellipsoids (Figure 3.6)'),
    'check-plan': ('check_plan', 'check a planned trajectory before it runs: slip, grip needed, slip-safe retiming'),
    'warm-up': ('warm_up', 'compile the model into its cache (once after an install)'),
}


def _chosen(argv):
    """The subcommand named in argv (the first word that is not an option), or None."""
    for word in argv:
        if not word.startswith('-'):
            return word if word in COMMANDS else None
    return None


def build_parser(argv=()):
    """The parser; only the subcommand named in argv is imported and gets its full arguments."""
    parser = argparse.ArgumentParser(
        prog='slip-monitor',
        description='Slip prediction for two-finger grasps from manipulator joint motion.')
    subparsers = parser.add_subparsers(dest='command', required=True)
    chosen = _chosen(argv)
    for name, (module, summary) in COMMANDS.items():
        if name == chosen:
            importlib.import_module(f'slip_monitor.commands.{module}').register(subparsers)
        else:
            subparsers.add_parser(name, help=summary)
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        parser = build_parser(argv)
    except ModuleNotFoundError as err:  # an optional package (doc/development.md, "Optional packages")
        print(f'slip-monitor {_chosen(argv)}: needs the {err.name} package: pip install {err.name}', file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError) as err:
        print(f'slip-monitor {args.command}: {err}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
