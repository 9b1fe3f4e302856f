"""``slip-monitor make-experiments``: regenerate the SYNTHETIC experiment logs of data/experiments/."""

from pathlib import Path

from slip_monitor.experiments.observations import EXPERIMENTS_DIR, default_observations_path, load_observations
from slip_monitor.experiments.reconstruct import write_experiments
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path


def register(subparsers):
    parser = subparsers.add_parser(
        'make-experiments', help='write the SYNTHETIC reconstructions of the thesis\'s experiments',
        description='Rebuild the joint logs of UD-1..12 and T-1..8 (thesis Ch. 5) from their motion programs, '
                    'deterministically: the same command writes the same bytes.')
    parser.add_argument('--out', type=Path, default=EXPERIMENTS_DIR, help='output folder (default data/experiments)')
    parser.add_argument('--only', nargs='+', metavar='NAME', help='just these experiments, e.g. UD-5 T-3')
    parser.add_argument('--observations', type=Path, default=None,
                        help='finger gaps and start offsets (default data/observations.yaml)')
    parser.add_argument('--params', type=Path, default=None,
                        help='parameter file for the kinematics (default config/irb140_pg70_ball.yaml)')
    parser.set_defaults(func=run)


def run(args):
    params = load_params(args.params or default_params_path())
    observations = load_observations(args.observations or default_observations_path())
    for path in write_experiments(args.out, params.robot, names=args.only, observations=observations):
        print(f'wrote {path}')
    return 0
