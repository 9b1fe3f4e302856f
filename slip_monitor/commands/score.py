"""``slip-monitor score``: the monitor's online prediction against the physics cell, over a set of motions.

Motions for the thesis's set-up (slip_monitor.sim.score.motions): the
vertical sine of the thesis's linear experiments at three gaps, a six-joint
move at three speeds, twists of joint 6 at two frequencies and two throws.
With ``--params`` another set-up (a preset: config/franka_hand_box.yaml,
config/ur_bottle.yaml): its arm held still at its home
(sim_cell.initial_joints_deg of that file) and shaken across the closing
axis (slip_monitor.sim.score.preset_motions), the cell taking the file's
``cell`` keys over the defaults. Each runs
through the cell and, at the joint-state rate, through the online model the
monitor node runs. Prints per motion and overall: onset error, precision
and recall of slip intervals (within ``--tolerance``), false alarms per
minute. No ROS: the same model code as the node, without the network.
"""

import json
from dataclasses import asdict
from pathlib import Path

from slip_monitor.model.params import default_params_path
from slip_monitor.sim.score import motions, overall, preset_motions, score_motion
from slip_monitor.sim.setups import load_setup
from slip_monitor.warm_up import say_if_cold


def register(subparsers):
    parser = subparsers.add_parser('score', help='score the monitor against the physics cell over a set of motions',
                                   description=__doc__.split('\n\n')[0])
    parser.add_argument('--only', default='', help='score only the motions whose name contains this')
    parser.add_argument('--rate', type=float, default=250.0, help='joint-state rate [Hz] the monitor sees '
                                                                  '(default 250, as EGM)')
    parser.add_argument('--tolerance', type=float, default=0.02,
                        help='[s] a prediction this close to a slide counts (default 0.02, estimation.delay)')
    parser.add_argument('--params', type=Path, default=None,
                        help='parameter file of the set-up (default the thesis\'s, config/irb140_pg70_ball.yaml)')
    parser.add_argument('--json', type=Path, help='write the scores here')
    parser.set_defaults(func=run)


def _fmt(value, scale=1.0, unit=''):
    return '-' if value is None else f'{value * scale:.3g}{unit}'


def run(args):
    path = default_params_path() if args.params is None else args.params
    setup = load_setup(path)
    params, settings = setup.params, setup.cell
    if not 0.0 < args.rate <= 1.0 / settings.timestep:
        raise ValueError(f'--rate={args.rate!r}; expected 0 < rate <= {1.0 / settings.timestep:g} Hz')
    if args.params is None:
        candidates = motions(settings.timestep)
    else:
        candidates = preset_motions(params, setup.home, settings.timestep)
    chosen = {name: motion for name, motion in candidates.items() if args.only in name}
    if not chosen:
        raise ValueError(f'--only={args.only!r} matches no motion')
    say_if_cold('slip-monitor score')
    print(f'{"motion":28s} {"slide":>8s} {"predicted":>9s} {"onset err":>9s} {"precision":>9s} {"recall":>6s} '
          f'{"false al.":>9s} {"peak Q":>7s}')
    scores = []
    for name, (t, q) in chosen.items():
        score = score_motion(name, t, q, params, settings, 1.0 / args.rate, args.tolerance)
        scores.append(score)
        lost = f'  (ball lost at {score.lost_at:.2f} s)' if score.lost_at is not None else ''
        print(f'{name:28s} {_fmt(score.first_slide, 1, " s"):>8s} {_fmt(score.first_predicted, 1, " s"):>9s} '
              f'{_fmt(score.onset_error, 1e3, " ms"):>9s} {_fmt(score.precision):>9s} {_fmt(score.recall):>6s} '
              f'{score.false_alarms:9d} {score.peak_quality:7.3g}{lost}', flush=True)
    totals = overall(scores)
    print(f'overall: |onset error| mean {totals["mean_abs_onset_error"] * 1e3:.3g} ms, max '
          f'{totals["max_abs_onset_error"] * 1e3:.3g} ms; precision {totals["mean_precision"]:.3g}, recall '
          f'{totals["mean_recall"]:.3g} (means over motions where defined); '
          f'{totals["false_alarms_per_minute"]:.3g} false alarms per minute')
    if args.json:
        args.json.write_text(json.dumps({'motions': [asdict(s) for s in scores], 'overall': totals}))
    return 0
