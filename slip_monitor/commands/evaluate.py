"""``slip-monitor evaluate``: every experiment through the model, compared as Tables 6.1 and 6.2."""

import sys
from pathlib import Path

from tqdm import tqdm

from slip_monitor.experiments.observations import (
    EXPERIMENTS_DIR,
    default_observations_path,
    linear_table,
    load_observations,
    throw_table,
)
from slip_monitor.logs.motion_log import read_motion_log
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path
from slip_monitor.report.offline import analyze_log, comparison_for, plot_analysis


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


def evaluate(experiments_dir, observations, params, plot_dir=None):
    """Comparisons of every experiment with a log in experiments_dir, in the observations' order."""
    names = [name for name in observations if (Path(experiments_dir) / f'{name}.csv').exists()]
    if not names:
        raise ValueError(f'{experiments_dir}: no experiment logs (NAME.csv for {", ".join(observations)})')
    comparisons = []
    for name in tqdm(names, desc='evaluate', unit='log', delay=2.0, disable=None, file=sys.stderr):
        analysis = analyze_log(read_motion_log(Path(experiments_dir) / f'{name}.csv'), params, experiment=name)
        comparison = comparison_for(analysis, observations)
        if plot_dir is not None:
            plot_analysis(analysis, Path(plot_dir) / f'{name}.png', comparison)
        comparisons.append(comparison)
    return comparisons


def markdown(comparisons, experiments_dir):
    """The comparison as a Markdown document."""
    synthetic = ' (SYNTHETIC reconstructions of the motion programs, not the thesis\'s measurements)'
    lines = ['# Slip predictions against the thesis\'s observations', '',
             f'Logs: `{experiments_dir}`{synthetic}. Times are seconds since the start of the motion. '
             '"Ours" is this package\'s model on these logs; "thesis" is the thesis\'s own column '
             '(Tables 6.1, 6.2); observations are Tables 5.1 and 5.2.', '']
    linear = [c for c in comparisons if c.observation.motion == 'linear']
    throw = [c for c in comparisons if c.observation.motion == 'throw']
    if linear:
        lines += ['## Linear motion with increasing frequency (Table 6.1)', ''] + linear_table(linear) + ['']
    if throw:
        lines += ['## Throwing motion (Table 6.2)', ''] + throw_table(throw) + ['']
    return '\n'.join(lines)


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
