"""``slip-monitor check-plan PLAN``: slip verdict, grip needed, uniform scaling and a slip-safe retiming of a plan."""

from pathlib import Path

from slip_monitor.logs.plan_file import read_plan, write_plan
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path, with_grip_force
from slip_monitor.model.uncertainty import load_uncertainty
from slip_monitor.planning.assess import assess_plan, joint_map, report_lines
from slip_monitor.planning.check import plan_motion, probability_target
from slip_monitor.settings import GuardSettings, node_defaults

# Exit code of a checked plan that slips, with --fail-on-slip (2 is a bad plan or file).
EXIT_SLIP = 1


def register(subparsers):
    parser = subparsers.add_parser(
        'check-plan', help='check a planned trajectory before it runs: slip, grip needed, slip-safe retiming',
        description='Evaluate a JointTrajectory the way joint_trajectory_controller interpolates it, predict slip '
                    'over it, find the widest finger gap (position-controlled soft object) or the least grip force '
                    '(force-controlled gripper) that keeps every Q_i at or below the target, the uniform '
                    'slow-down k that would, and a time-optimal slip-safe retiming (toppra). Settings not given '
                    'here come from the guard section of config/nodes.yaml.')
    parser.add_argument('plan', type=Path, help='JointTrajectory as YAML (the layout of ros2 topic echo --once), '
                                                'or a CSV joint log (positions only)')
    parser.add_argument('--gap', type=float, metavar='M',
                        help='finger gap [m] when the plan has no gripper joint (default guard.finger_gap)')
    parser.add_argument('--force', type=float, metavar='N',
                        help='grip force [N] to check the plan with, for a force-controlled gripper (grip source '
                             'constant or measured; default gripper.grip_force.force)')
    choice = parser.add_mutually_exclusive_group()
    choice.add_argument('--target', type=float, metavar='Q', help='Q_i target, 0 < Q < 1 (default guard.target)')
    choice.add_argument('--max-probability', type=float, metavar='P',
                        help='P(slip) target instead, e.g. 1e-3: needs the parameter file\'s uncertainty section '
                             '(doc/uncertainty.md)')
    parser.add_argument('--retime', type=Path, metavar='OUT', help='write the retimed plan here (same YAML layout)')
    parser.add_argument('--plot', type=Path, metavar='PNG', help='plot Q_i over time: plan, scaled, retimed')
    parser.add_argument('--fail-on-slip', action='store_true', help=f'exit {EXIT_SLIP} when the plan slips')
    parser.add_argument('--params', type=Path, default=None,
                        help='model parameter file (default config/irb140_pg70_ball.yaml)')
    parser.set_defaults(func=run)


def with_force(params, force):
    """Params holding the set grip force [N]; ValueError unless the gripper is force-controlled."""
    grip = params.gripper.grip_force
    if not grip.force_controlled:
        raise ValueError('--force needs gripper.grip_force.source constant or measured; this parameter file '
                         'squeezes a soft object by position (use --gap)')
    return with_grip_force(params, force=force)


def run(args):
    params = load_params(args.params or default_params_path())
    if args.force is not None:
        params = with_force(params, args.force)
    settings = GuardSettings(**node_defaults('guard'))
    plan = read_plan(args.plan, settings.joint_names, settings.gripper_joint)
    target = args.target
    if args.max_probability is not None:
        uncertainty = load_uncertainty(args.params or default_params_path(), params)
        motion = plan_motion(plan, joint_map(settings), args.gap if args.gap is not None else settings.finger_gap)
        target = probability_target(motion, params, uncertainty, args.max_probability)
        print(f'P(slip) <= {args.max_probability:g} asked: Q_i target {target:.4g} at the plan\'s widest spread')
    assessment = assess_plan(plan, params, settings, gap=args.gap, target=target)
    print('\n'.join(report_lines(assessment)))
    retiming = assessment.retiming
    if args.retime:
        if retiming.plan is None:
            raise ValueError(f'--retime {args.retime}: nothing written, {retiming.reason}')
        write_plan(args.retime, retiming.plan)
        print(f'wrote {args.retime}')
    if args.plot:
        from slip_monitor.report.plots import plot_assessment
        plot_assessment(assessment, params, args.plot, title=args.plan.name)
        print(f'wrote {args.plot}')
    return EXIT_SLIP if args.fail_on_slip and assessment.check.first_slip is not None else 0
