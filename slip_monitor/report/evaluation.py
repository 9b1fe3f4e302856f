"""Every experiment's log through the model, compared with the thesis as its Tables 6.1 and 6.2 do."""

import sys
from pathlib import Path

from tqdm import tqdm

from slip_monitor.experiments.observations import linear_table, throw_table
from slip_monitor.logs.motion_log import read_motion_log
from slip_monitor.report.log_analysis import analyze_log, comparison_for
from slip_monitor.report.plots import plot_analysis


def evaluate(experiments_dir, observations, params, plot_dir=None):
    """Comparisons of every experiment with a log NAME.csv in experiments_dir, in the observations' order.

    plot_dir: when given, NAME.png (Figure 6.1 / 6.2 style) for every experiment.
    """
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
