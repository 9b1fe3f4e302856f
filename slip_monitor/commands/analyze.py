"""``slip-monitor analyze LOG``: the model over a whole joint log, with slip regions, JSON and a plot (Ch. 6)."""

import json
from pathlib import Path

from slip_monitor.experiments.observations import observations_or_default
from slip_monitor.logs.motion_log import (
    BAG_GRIPPER_JOINT,
    BAG_JOINT_NAMES,
    BAG_TOPIC,
    THESIS_TOLERANCE_PCT,
    parse_joint_names,
)
from slip_monitor.model import load_params
from slip_monitor.model.analysis import MODES
from slip_monitor.model.params import default_params_path
from slip_monitor.report.json_result import result_json
from slip_monitor.model.uncertainty import load_uncertainty
from slip_monitor.report.log_analysis import LogOptions, analyze_file, log_slip_probability
from slip_monitor.report.plots import plot_analysis
from slip_monitor.report.text import probability_lines, report_lines


def add_log_arguments(parser):
    """Options shared by the commands that read one log and run the model over it."""
    parser.add_argument('log', type=Path, help='CSV joint log (data/README.md) or rosbag2 bag (folder, .mcap, .db3)')
    add_analysis_arguments(parser)


def add_analysis_arguments(parser):
    """How a log is read and analysed: every option of :func:`add_log_arguments` but the log itself."""
    parser.add_argument('--params', type=Path, default=None,
                        help='parameter file (default config/irb140_pg70_ball.yaml)')
    parser.add_argument('--angle-unit', choices=('deg', 'rad'),
                        help='unit of CSV joint columns without a suffix (a suffix in the file wins)')
    parser.add_argument('--length-unit', choices=('mm', 'm'),
                        help='unit of a CSV q7 column without a suffix')
    parser.add_argument('--finger-gap-mm', type=float, metavar='MM',
                        help='constant finger gap q7, replacing the log\'s (bags without a gripper joint need it)')
    parser.add_argument('--topic', default=BAG_TOPIC, help=f'bag: JointState topic (default {BAG_TOPIC})')
    parser.add_argument('--joint-names', default=','.join(BAG_JOINT_NAMES), metavar='NAMES',
                        help='bag: comma-separated JointState names of the arm joints (default joint_1,...,joint_6, '
                             'or a URDF arm\'s own names)')
    parser.add_argument('--gripper-joint', default=BAG_GRIPPER_JOINT,
                        help=f'bag: JointState name of the finger gap [m] (default {BAG_GRIPPER_JOINT})')
    parser.add_argument('--tolerance-pct', type=float, metavar='PCT',
                        help='spline tolerance in %% of each joint range (default by the log\'s motion: '
                             '0.002 linear, 5e-4 throw; else estimation.tolerance_pct)')
    parser.add_argument('--step', type=float, metavar='S', help='model grid step [s] (default simulation.step)')
    parser.add_argument('--mode', choices=MODES, help='object motion (default simulation.mode)')
    parser.add_argument('--motion', choices=sorted(THESIS_TOLERANCE_PCT),
                        help='kind of motion, for the spline tolerance (default: the log\'s "motion" metadata, else '
                             'the experiment\'s in the observations)')
    parser.add_argument('--motion-start', type=float, metavar='S',
                        help='log time of the motion start, where the observed times begin (default: the log\'s '
                             '"motion_start_s" metadata, else 0)')
    parser.add_argument('--experiment', help='experiment name to match in the observations (default: the log\'s '
                                             '"experiment" metadata)')
    parser.add_argument('--observations', type=Path, default=None,
                        help='observed slip (default data/observations.yaml)')


def log_options(args):
    """LogOptions of the parsed log arguments (all but the log, the parameter file and the observations)."""
    return LogOptions(angle_unit=args.angle_unit, length_unit=args.length_unit, topic=args.topic,
                      joint_names=parse_joint_names(args.joint_names, '--joint-names'),
                      gripper_joint=args.gripper_joint, finger_gap_mm=args.finger_gap_mm,
                      tolerance_pct=args.tolerance_pct, step=args.step, mode=args.mode, motion=args.motion,
                      motion_start=args.motion_start, experiment=args.experiment)


def load_analysis(args):
    """(LogAnalysis, Params, Comparison or None) for the parsed log arguments."""
    params = load_params(args.params or default_params_path())
    analysis, comparison = analyze_file(args.log, params, log_options(args), observations_or_default(args.observations))
    return analysis, params, comparison


def register(subparsers):
    parser = subparsers.add_parser(
        'analyze', help='predict slip over a whole joint log (thesis Ch. 6)',
        description='Fit smoothing splines to a joint log, run the grasp model, print the slip regions and the '
                    'first slip; optionally write the full result as JSON and a plot like Figures 6.1 / 6.2.')
    add_log_arguments(parser)
    parser.add_argument('--json', type=Path, metavar='FILE', help='write the full result as JSON')
    parser.add_argument('--plot', type=Path, metavar='PNG', help='write a plot like Figures 6.1 / 6.2')
    parser.set_defaults(func=run)


def run(args):
    analysis, params, comparison = load_analysis(args)
    print('\n'.join(report_lines(analysis, comparison)))
    # P(slip) when the parameter file knows its uncertainty (doc/uncertainty.md); without, today's outputs.
    uncertainty = load_uncertainty(args.params or default_params_path(), params)
    probability = log_slip_probability(analysis, params, uncertainty) if uncertainty.known else None
    if probability is not None:
        print('\n'.join(probability_lines(analysis, probability)))
    if args.json:
        args.json.write_text(json.dumps(result_json(analysis, comparison, probability), allow_nan=False))
        print(f'wrote {args.json}')
    if args.plot:
        plot_analysis(analysis, args.plot, comparison, probability=probability)
        print(f'wrote {args.plot}')
    return 0
