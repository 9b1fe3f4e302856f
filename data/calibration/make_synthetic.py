"""Write the SYNTHETIC example measurement files of this folder (thesis Ch. 4 set-ups).

The thesis's raw data were not available, so each file is made from its
parameter values (4.4-4.9) plus Gaussian noise, seeded, so a rerun rewrites
the same bytes:

    .venv/bin/python data/calibration/make_synthetic.py [--seed 6] [--out data/calibration]
"""

import argparse
from pathlib import Path

import numpy as np
from slip_monitor.calibration.files import write_measurements

from slip_monitor.model.calibration import polynomial_force

# The thesis's results, (4.4)-(4.9) in SI units, and its g.
DIAMETER = 52.7e-3                                             # d_e [m]
MASS = 80.2e-3                                                 # m_b [kg]
FORCE_POLY = (8.8273544e+7, -2.8474703e+6, 6.6616791e+4, 1.5130557e+2)   # p_ob [N/m^4 ... N/m]
MU = 0.373
C = 8.8458815e-3                                               # [m/N^gamma]
GAMMA = 0.3013398
GRAVITY = 9.81

# Noise levels, chosen as plausible for a bench load cell, a caliper and a scanned imprint.
LOAD_CELL_SD = 0.004     # [N], load cell carrying the ball (4.1.2)
FORCE_SD = 0.05          # [N], material-testing machine (4.1.3)
TENSION_SD = 0.03        # [N], tension sensor's mean before slip (4.2.1)
FINGER_CELL_SD = 0.05    # [N], compression sensor behind a finger (4.2.1)
GAP_SD = 0.05e-3         # [m], caliper reading of the finger gap
# Figure 4.5 shows the gap route's N displaced from the load cell's, with a steeper slope: mu_d = 0.382 against
# mu_s = 0.373. Fitted to that: with a caliper reading the gap this much too wide, the gap route gives
# mu = 0.3819 without noise (0.3025 mm would give 0.382 exactly).
GAP_BIAS = 0.3e-3        # [m]
RADIUS_SD = 0.15e-3      # [m], centre-to-edge distance of a scanned imprint (4.2.2)


def synthetic_header(seed, experiment, truth, noise):
    return (f'SYNTHETIC: not a measurement; made by data/calibration/make_synthetic.py (seed {seed}) from the '
            "thesis's parameter values (4.4-4.9) plus Gaussian noise",
            f'experiment: {experiment}', f'truth: {truth}', f'noise: {noise}')


def object_mass_file(path, rng, seed):
    load = MASS * GRAVITY + rng.normal(0.0, LOAD_CELL_SD, 40)
    write_measurements(path, {'load_N': load}, synthetic_header(
        seed, 'object mass (4.1.2): load cell carrying only the ball', f'm_b = {MASS} kg, g = {GRAVITY} m/s^2',
        f'load sd {LOAD_CELL_SD} N'), decimals=5)


def force_displacement_file(path, rng, seed):
    dd = np.arange(1.0, 25.01, 0.5) * 1e-3
    force = polynomial_force(FORCE_POLY, dd) + rng.normal(0.0, FORCE_SD, dd.size)
    write_measurements(path, {'displacement_mm': dd * 1e3, 'force_N': force}, synthetic_header(
        seed, 'force and displacement (4.1.3): compression of the ball',
        f'p_ob = {", ".join(f"{p:.8g}" for p in FORCE_POLY)} (4.6)', f'force sd {FORCE_SD} N'))


def friction_pull_file(path, rng, seed):
    gap = np.arange(42.0, 47.51, 0.5) * 1e-3
    normal = polynomial_force(FORCE_POLY, DIAMETER - gap)
    slip_load = 2.0 * MU * normal - MASS * GRAVITY + rng.normal(0.0, TENSION_SD, gap.size)
    cell = normal + rng.normal(0.0, FINGER_CELL_SD, gap.size)
    gap_read = gap + GAP_BIAS + rng.normal(0.0, GAP_SD, gap.size)
    write_measurements(path, {'gap_mm': gap_read * 1e3, 'slip_load_N': slip_load, 'normal_N': cell},
                       synthetic_header(seed, 'static friction (4.2.1): load hung under the ball until it slips',
                                        f'mu = {MU}, d_e = {DIAMETER} m, p_ob (4.6), m_b = {MASS} kg',
                                        f'slip load sd {TENSION_SD} N, finger cell sd {FINGER_CELL_SD} N, '
                                        f'gap sd {GAP_SD * 1e3} mm and bias +{GAP_BIAS * 1e3} mm'))


def contact_radius_file(path, rng, seed):
    load = np.array([0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 12.5, 15.0])
    radius = C * (MASS * GRAVITY + load) ** GAMMA + rng.normal(0.0, RADIUS_SD, load.size)
    write_measurements(path, {'load_N': load, 'radius_mm': radius * 1e3}, synthetic_header(
        seed, 'contact radius (4.2.2): painted ball pressed on paper, N = m_b g + load',
        f'c = {C} m/N^gamma, gamma = {GAMMA}, m_b = {MASS} kg', f'radius sd {RADIUS_SD * 1e3} mm'))


FILES = {
    'object_mass.csv': object_mass_file,
    'force_displacement.csv': force_displacement_file,
    'friction_pull.csv': friction_pull_file,
    'contact_radius.csv': contact_radius_file,
}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seed', type=int, default=6)
    parser.add_argument('--out', type=Path, default=Path(__file__).resolve().parent)
    args = parser.parse_args(argv)
    for index, (name, make) in enumerate(FILES.items()):
        # One stream per file, so adding a file leaves the others' bytes alone.
        make(args.out / name, np.random.default_rng([args.seed, index]), args.seed)
        print(args.out / name)


if __name__ == '__main__':
    main()
