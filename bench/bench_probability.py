"""Benchmark of P(slip) (slip_monitor.model.probability): one sample's extra cost on the live path.

    taskset -c 0 .venv/bin/python bench/bench_probability.py [--params FILE]

Target: <= 20 us a sample over what the monitor already pays for the
sample (analyze_sample with T = 1). The parameter file must carry an
uncertainty section; by default a copy of the thesis's file is calibrated
from the SYNTHETIC files in data/calibration/ first. Prints the median and
p99 of SlipProbability on a T = 1 result, and the same for analyze_sample,
over SAMPLES calls each after a warm-up.
"""

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from slip_monitor.model import analyze_sample, load_params
from slip_monitor.model.probability import SlipProbability
from slip_monitor.model.uncertainty import load_uncertainty

ROOT = Path(__file__).resolve().parents[1]
SAMPLES, WARMUP = 20000, 200
STEPS = (('mass', 'object_mass.csv'), ('force-poly', 'force_displacement.csv'), ('friction', 'friction_pull.csv'),
         ('contact-radius', 'contact_radius.csv'))


def calibrated_copy(folder):
    """The thesis's file calibrated from data/calibration/ (SYNTHETIC) in folder: its path."""
    path = Path(folder) / 'params.yaml'
    shutil.copy(ROOT / 'config' / 'irb140_pg70_ball.yaml', path)
    for step, name in STEPS:
        extra = ['--bootstrap', '200'] if step == 'contact-radius' else []
        subprocess.run([sys.executable, '-m', 'slip_monitor.cli', 'calibrate', step,
                        str(ROOT / 'data' / 'calibration' / name), '--params', str(path), *extra],
                       check=True, capture_output=True)
    return path


def timings_us(call, samples=SAMPLES, warmup=WARMUP):
    """(samples,) wall time of call() [us], after warmup calls."""
    for _ in range(warmup):
        call()
    out = np.empty(samples)
    for k in range(samples):
        start = time.perf_counter()
        call()
        out[k] = time.perf_counter() - start
    return out * 1e6


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', type=Path, help='parameter file with an uncertainty section')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        path = args.params or calibrated_copy(folder)
        params = load_params(path)
        uncertainty = load_uncertainty(path, params)
    if not uncertainty.known:
        raise SystemExit(f'{path}: no uncertainty section; calibrate it first')
    q, qd, qdd = np.r_[0.1, 0.2, -0.3, 0.4, 0.5, 0.6, 0.0457], np.full(7, 0.5), np.full(7, 2.0)
    qd[6] = qdd[6] = 0.0
    result = analyze_sample(q, qd, qdd, params)
    probability = SlipProbability(params, uncertainty)
    rows = (('analyze_sample (what a sample costs today)', timings_us(lambda: analyze_sample(q, qd, qdd, params))),
            ('SlipProbability, T = 1 (the extra cost)', timings_us(lambda: probability(result))))
    print(f'{SAMPLES} calls each; uncertainty groups: {", ".join(g.name for g in uncertainty.groups)}')
    for name, us in rows:
        print(f'  {name:<45} median {np.median(us):6.1f} us, p99 {np.percentile(us, 99):6.1f} us')


if __name__ == '__main__':
    main()
