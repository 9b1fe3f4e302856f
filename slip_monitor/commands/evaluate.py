"""``slip-monitor evaluate``: every experiment through the model, compared as Tables 6.1 and 6.2."""

from pathlib import Path

from slip_monitor.experiments.observations import EXPERIMENTS_DIR, default_observations_path, load_observations
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path
from slip_monitor.report.evaluation import evaluate, markdown


def register(subparsers):
    parser = subparsers.add_parser(
        'evaluate', help='run every experiment and compare with the thesis (Tables 6.1, 6.2)',
        description='Analyse the log of every experiment in the observations file and print our predictions '
                    'next to the thesis\'s observations (Tables 5.1, 5.2) and predictions (Tables 6.1, 6.2).')
    parser.add_argument('--experiments', type=Path, default=EXPERIMENTS_DIR,
                        help='folder of NAME.csv logs (default data/experiments)')
    parser.add_argument('--observations', type=Path, default=None, help='default data/observations.yaml')
    parser.add_argument('--params', type=Path, default=None, help='default config/irb140_pg70_ball.yaml')
    parser.add_argument('--out', type=Path, metavar='FILE.md', help='also write the tables as Markdown')
    parser.add_argument('--plot-dir', type=Path, metavar='DIR', help='write NAME.png for every experiment')
    parser.set_defaults(func=run)


def run(args):
    params = load_params(args.params or default_params_path())
    observations = load_observations(args.observations or default_observations_path())
    if args.plot_dir:
        args.plot_dir.mkdir(parents=True, exist_ok=True)
    comparisons = evaluate(args.experiments, observations, params, args.plot_dir)
    text = markdown(comparisons, args.experiments)
    print(text)
    if args.out:
        args.out.write_text(text + '\n')
        print(f'wrote {args.out}')
    return 0
