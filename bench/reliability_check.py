"""Is P(slip) calibrated? Predicted P(slip) against the physics cell's slip frequency (doc/uncertainty.md).

    .venv/bin/python bench/reliability_check.py [--runs 240] [--plot doc/reliability.png]

The thesis's parameter file is calibrated from the SYNTHETIC files in
data/calibration/ (bench_probability.calibrated_copy). Each run: a short
vertical sine of the level gripper (q7 = 47.65 mm) whose amplitude is drawn
around the one at which the calibrated model reaches Q_i = 1; its predicted
P(slip) is the largest P of any sample and contact of the calibrated model's
run (exact when mu alone is uncertain: the events are nested); then a
parameter set (mu, p_ob, c, gamma, m_b) is drawn from the uncertainty and the
cell (slip_monitor.sim) runs the same motion with it: observed slip = the
ball slides. Prints the Brier score and each bin's predicted and observed
frequency; writes the reliability diagram.
"""

import argparse
import math
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from bench_probability import calibrated_copy
from slip_monitor.experiments.synthetic import UpDownMotion, updown_chirp
from slip_monitor.model import analyze, load_params
from slip_monitor.model.probability import SlipProbability, parameter_keys
from slip_monitor.model.uncertainty import load_uncertainty
from slip_monitor.sim.cell import Cell
from slip_monitor.sim.motion import palm_poses, simulate
from slip_monitor.sim.settings import CellSettings

GAP = 0.04765          # m, Table 5.1 experiments 6-9
FREQUENCY = 3.0        # Hz of the sine
SPREAD = 0.12          # amplitudes drawn within +/- this fraction of the critical one
BINS = np.array([0.0, 0.05, 0.2, 0.4, 0.6, 0.8, 0.95, 1.0])


def motion(amplitude, h):
    """(t (T,), q (T, 7), qd, qdd) of the short sine at the cell's step h [s]."""
    spec = UpDownMotion(amplitude=amplitude, f_start=FREQUENCY, f_end=FREQUENCY, rest_before=0.05, oscillation=0.8,
                        rest_after=0.05, ramp=0.2, sample_period=h, finger_gap=GAP)
    t, q = updown_chirp(spec, None)
    qd = np.gradient(q, h, axis=0)
    return t, q, qd, np.gradient(qd, h, axis=0)


def peak_quality(amplitude, params, h):
    result = analyze(*motion(amplitude, h), params)
    return float(np.max(result.quality_contacts))


def critical_amplitude(params, h, lo=0.005, hi=0.2):
    """The amplitude [m] at which the calibrated model's peak Q_i is 1, by bisection."""
    for _ in range(30):
        middle = 0.5 * (lo + hi)
        lo, hi = (middle, hi) if peak_quality(middle, params, h) < 1.0 else (lo, middle)
    return 0.5 * (lo + hi)


def drawn_params(params, keys, theta):
    """Params with the drawn values of theta (parameter_keys order)."""
    degree = len(params.object.force_poly)
    values = dict(zip(keys, theta, strict=True))
    obj = replace(params.object, mass=values['object.mass'], force_poly=tuple(theta[1:1 + degree]))
    friction = replace(params.friction, mu=values['friction.mu'], contact_radius_c=values['friction.contact_radius_c'],
                       contact_radius_gamma=values['friction.contact_radius_gamma'])
    return replace(params, object=obj, friction=friction)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=240)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--plot', type=Path, help='reliability diagram PNG')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        path = calibrated_copy(folder)
        params = load_params(path)
        uncertainty = load_uncertainty(path, params)
    settings = CellSettings.defaults()
    h = settings.timestep
    keys = parameter_keys(params)
    theta = np.array([params.friction.mu, *params.object.force_poly, params.friction.contact_radius_c,
                      params.friction.contact_radius_gamma, params.object.mass])
    rng = np.random.default_rng(args.seed)
    critical = critical_amplitude(params, h)
    probability = SlipProbability(params, uncertainty)
    predicted, observed = [], []
    for run in range(args.runs):
        amplitude = critical * (1.0 + SPREAD * rng.uniform(-1.0, 1.0))
        t, q, qd, qdd = motion(amplitude, h)
        predicted.append(float(np.max(probability(analyze(t, q, qd, qdd, params))[0])))
        truth = drawn_params(params, keys, rng.multivariate_normal(theta, uncertainty.covariance(keys)))
        pose = palm_poses(q, truth)
        cell = Cell(truth, settings, pose[0], GAP)
        observed.append(simulate(cell, pose).first_slide is not None)
        print(f'run {run}: amplitude {amplitude * 1e3:.2f} mm, P(slip) {predicted[-1]:.3f}, '
              f'slid {observed[-1]}', flush=True)
    predicted, observed = np.array(predicted), np.array(observed, dtype=float)
    brier = float(np.mean((predicted - observed) ** 2))
    print(f'{args.runs} runs, critical amplitude {critical * 1e3:.2f} mm, Brier score {brier:.4f} '
          f'(climatology {np.mean(observed) * (1 - np.mean(observed)):.4f})')
    index = np.clip(np.digitize(predicted, BINS) - 1, 0, BINS.size - 2)
    rows = []
    for b in range(BINS.size - 1):
        inside = index == b
        if inside.any():
            rows.append((BINS[b], BINS[b + 1], int(inside.sum()), predicted[inside].mean(), observed[inside].mean()))
            lo, hi, n, p, f = rows[-1]
            se = math.sqrt(max(p * (1 - p), 1e-12) / n)
            print(f'  P in [{lo:.2f}, {hi:.2f}): {n:3d} runs, mean predicted {p:.3f}, observed {f:.3f} '
                  f'(gap {f - p:+.3f}, binomial se {se:.3f})')
    worst = max(rows, key=lambda r: abs(r[4] - r[3]))
    print(f'worst bin [{worst[0]:.2f}, {worst[1]:.2f}): gap {worst[4] - worst[3]:+.3f} over {worst[2]} runs')
    if args.plot:
        from slip_monitor.report.plots import new_figure, save
        figure = new_figure((5.0, 5.0))
        axis = figure.add_subplot()
        axis.plot([0, 1], [0, 1], color='k', lw=0.8, label='perfectly calibrated')
        axis.plot([r[3] for r in rows], [r[4] for r in rows], 'o-', label='cell runs, by bin')
        for _, _, n, p, f in rows:
            axis.annotate(str(n), (p, f), textcoords='offset points', xytext=(4, -10), fontsize='small')
        axis.set_xlabel('predicted P(slip)')
        axis.set_ylabel('observed slip frequency in the cell')
        axis.set_title(f'{args.runs} SYNTHETIC cell runs, Brier {brier:.3f}')
        axis.legend(loc='upper left')
        save(figure, args.plot)
        print(f'wrote {args.plot}')


if __name__ == '__main__':
    main()
