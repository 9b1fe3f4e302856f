"""Calibration (thesis Ch. 4): fits against known parameters, the thesis's numbers, bad input, the YAML round trip.

Data are made here with numpy from the thesis's values (4.4-4.9); golden values are worked by hand
in the comments. The command is driven through its own argparse registration, as cli.py does.
"""

import argparse
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats

from slip_monitor.commands import calibrate
from slip_monitor.model import calibration as cal
from slip_monitor.model.params import load_params

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config' / 'irb140_pg70_ball.yaml'

D_E = 52.7e-3
M_B = 80.2e-3
P_OB = (8.8273544e+7, -2.8474703e+6, 6.6616791e+4, 1.5130557e+2)
MU = 0.373
C = 8.8458815e-3
GAMMA = 0.3013398
G = 9.81


def f_ob(dd):
    """(4.3) written out, independent of the package's polynomial helper."""
    return P_OB[0] * dd ** 4 + P_OB[1] * dd ** 3 + P_OB[2] * dd ** 2 + P_OB[3] * dd


def write_csv(path, header, rows, comment='# test data'):
    lines = [comment, header] + [','.join(f'{v:.10g}' for v in row) for row in rows]
    path.write_text('\n'.join(lines) + '\n')
    return path


def run(*argv):
    """Run ``slip-monitor calibrate ...``: (exit code, error text), errors handled as cli.main does."""
    parser = argparse.ArgumentParser(prog='slip-monitor')
    calibrate.register(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(['calibrate', *map(str, argv)])
    try:
        return args.func(args), ''
    except (ValueError, OSError) as err:
        return 2, str(err)


@pytest.fixture
def params(tmp_path):
    path = tmp_path / 'params.yaml'
    shutil.copy(CONFIG, path)
    return path


def coverage(trials, fit_contains):
    return np.mean([fit_contains(np.random.default_rng(seed)) for seed in range(trials)])


# --- 4.1.2 mass -------------------------------------------------------------

def test_mass_reproduces_thesis_value():
    # 4.1.2: mean 0.7870 N / 9.81 = 80.2 g; s = 0.001 N over n = 3 gives se = 0.001 / sqrt(3) / 9.81 kg.
    fit = cal.object_mass([0.7860, 0.7870, 0.7880])
    assert fit.mass == pytest.approx(0.7870 / 9.81)
    assert round(fit.mass * 1e3, 1) == 80.2
    assert fit.stderr == pytest.approx(0.001 / math.sqrt(3) / 9.81)


def test_mass_interval_covers_truth_and_shrinks():
    def covered(rng):
        fit = cal.object_mass(M_B * G + rng.normal(0, 0.004, 40))
        return abs(fit.mass - M_B) <= stats.t.ppf(0.975, 39) * fit.stderr
    assert 0.90 <= coverage(300, covered) <= 0.99
    rng = np.random.default_rng(1)
    small = cal.object_mass(M_B * G + rng.normal(0, 0.004, 40)).stderr
    large = cal.object_mass(M_B * G + rng.normal(0, 0.004, 4000)).stderr
    assert large == pytest.approx(small / 10, rel=0.2)


# --- 4.1.3 force and displacement -------------------------------------------

def test_force_poly_golden_by_hand():
    # dd = 1, 2, 3 m; F = 1, 2, 4 N; degree 1: p = sum(dd F) / sum(dd^2) = 17/14, RSS = 5/14,
    # se^2 = RSS / (n - 1) / sum(dd^2) = 5/392, AIC = 3 ln(RSS/3) + 2, BIC = 3 ln(RSS/3) + ln 3.
    fit = cal.force_poly_fit([1.0, 2.0, 3.0], [1.0, 2.0, 4.0], 1)
    assert fit.coefficients == pytest.approx((17 / 14,))
    assert fit.stderr == pytest.approx((math.sqrt(5 / 392),))
    assert fit.residual_rms == pytest.approx(math.sqrt(5 / 42))
    assert fit.aic == pytest.approx(3 * math.log(5 / 42) + 2)
    assert fit.bic == pytest.approx(3 * math.log(5 / 42) + math.log(3))
    half = stats.t.ppf(0.975, 2) * math.sqrt(5 / 392)
    assert fit.intervals[0] == pytest.approx((17 / 14 - half, 17 / 14 + half))


def test_force_poly_recovers_thesis_coefficients_exactly():
    dd = np.linspace(0.5e-3, 25e-3, 50)
    fit = cal.force_poly_fit(dd, f_ob(dd), 4)
    assert fit.coefficients == pytest.approx(P_OB, rel=1e-7)
    assert fit.monotonic


def test_force_poly_intervals_cover_truth_and_shrink():
    def fit(rng, n):
        dd = np.linspace(1e-3, 25e-3, n)
        return cal.force_poly_fit(dd, f_ob(dd) + rng.normal(0, 0.05, n), 4)

    def covered(rng):
        intervals = fit(rng, 49).intervals
        return [lo <= p <= hi for p, (lo, hi) in zip(P_OB, intervals, strict=True)]
    rate = coverage(200, covered)
    assert 0.90 <= rate <= 0.99
    widths = [np.subtract(*np.array(fit(np.random.default_rng(3), n).intervals).T[::-1]) for n in (25, 400)]
    assert np.all(widths[1] < widths[0] / 2)


def test_bic_picks_the_thesis_degree_on_thesis_shaped_data():
    def chosen(rng):
        dd = np.linspace(1e-3, 25e-3, 49)
        return cal.select_force_poly(cal.force_poly_fits(dd, f_ob(dd) + rng.normal(0, 0.05, 49), 6)).degree
    picks = [chosen(np.random.default_rng(seed)) for seed in range(40)]
    assert min(picks) == 4
    assert picks.count(4) >= 32


def test_decreasing_interval_found_by_hand():
    # F = x^3 - 1.5 x^2 + 0.6 x with x = dd / 10 mm: dF/dx = 3x^2 - 3x + 0.6 < 0 for x in (0.5 -+ sqrt(0.05)).
    p = (1e6, -1.5e4, 60.0)
    (start, end), = cal.decreasing_intervals(p, 0.0, 0.01)
    assert start == pytest.approx((0.5 - math.sqrt(0.05)) * 0.01)
    assert end == pytest.approx((0.5 + math.sqrt(0.05)) * 0.01)
    assert cal.decreasing_intervals(P_OB, 0.0, 0.03) == ()


# --- 4.2.1 static friction --------------------------------------------------

def test_friction_golden_by_hand():
    # N = 1, 2, 3; F_s = 0, 1, 1.5: slope 1.5 / 2 = 0.75 so mu = 0.375, intercept -2/3; RSS = 1/24,
    # se(slope)^2 = RSS / (n - 2) / Sxx = 1/48, se(mu) = se(slope) / 2, t(0.975, 1) = 12.706.
    fit = cal.friction_coefficient([1.0, 2.0, 3.0], [0.0, 1.0, 1.5])
    assert fit.mu == pytest.approx(0.375)
    assert fit.weight == pytest.approx(2 / 3)
    assert fit.mu_stderr == pytest.approx(math.sqrt(1 / 48) / 2)
    assert fit.mu_interval == pytest.approx((0.375 - 12.7062 * math.sqrt(1 / 48) / 2,
                                             0.375 + 12.7062 * math.sqrt(1 / 48) / 2), rel=1e-4)


@pytest.mark.parametrize('mu', [0.373, 0.382])
def test_friction_is_the_slope_halved(mu):
    normal = np.linspace(2.0, 7.0, 12)
    fit = cal.friction_coefficient(normal, 2 * mu * normal - 0.7870)
    assert fit.mu == pytest.approx(mu)
    assert fit.weight == pytest.approx(0.7870)


def test_friction_interval_covers_truth_and_shrinks():
    def fit(rng, n):
        normal = np.linspace(2.0, 7.0, n)
        return cal.friction_coefficient(normal, 2 * MU * normal - M_B * G + rng.normal(0, 0.03, n))

    def covered(rng):
        lo, hi = fit(rng, 12).mu_interval
        return lo <= MU <= hi
    assert 0.90 <= coverage(300, covered) <= 0.99
    small, large = (np.diff(fit(np.random.default_rng(5), n).mu_interval)[0] for n in (12, 300))
    assert large < small / 3


def test_friction_both_routes_reproduce_thesis_numbers(tmp_path, params, capsys):
    # Shaped like Figure 4.5: the diameter route's N sits below the load cell's, by the ratio of the
    # thesis's two results, so the gap route reads mu_d = 0.382 and the load cell mu_s = 0.373 (4.2.1).
    gap = np.linspace(42e-3, 47.5e-3, 12)
    normal_gap = f_ob(D_E - gap)
    slip = 2 * 0.382 * normal_gap - 0.7870
    normal_cell = normal_gap * 0.382 / 0.373
    rows = np.column_stack([gap * 1e3, slip, normal_cell])
    data = write_csv(tmp_path / 'pull.csv', 'gap_mm,slip_load_N,normal_N', rows)
    assert run('friction', data, '--params', params) == (0, '')
    out = capsys.readouterr().out
    assert 'mu = 0.3730' in out and 'mu = 0.3820' in out
    assert 'friction.mu <- 0.3730, N from the load cell' in out
    assert load_params(params).friction.mu == pytest.approx(0.373)
    assert run('friction', data, '--params', params, '--normal', 'diameter') == (0, '')
    assert load_params(params).friction.mu == pytest.approx(0.382)


# --- 4.2.2 power law --------------------------------------------------------

def test_normal_force_adds_object_weight():
    # 4.2.2: N = m_b g + F_s = 0.0802 * 9.81 + 1 = 1.786762 N.
    assert cal.normal_from_load([1.0], M_B) == pytest.approx([1.786762])


def test_power_law_recovers_thesis_values_exactly():
    normal = np.linspace(1.0, 16.0, 10)
    fit = cal.contact_radius_power_law(normal, C * normal ** GAMMA)
    assert fit.c == pytest.approx(C, rel=1e-6)
    assert fit.gamma == pytest.approx(GAMMA, rel=1e-6)


def test_power_law_intervals_cover_truth_and_shrink():
    def fit(rng, n):
        normal = M_B * G + np.linspace(0.5, 15.0, n)
        return cal.contact_radius_power_law(normal, C * normal ** GAMMA + rng.normal(0, 0.15e-3, n))

    def covered(rng):
        f = fit(rng, 10)
        return [f.c_interval[0] <= C <= f.c_interval[1], f.gamma_interval[0] <= GAMMA <= f.gamma_interval[1]]
    assert 0.90 <= coverage(300, covered) <= 0.99
    small, large = fit(np.random.default_rng(2), 10), fit(np.random.default_rng(2), 160)
    assert np.diff(large.c_interval)[0] < np.diff(small.c_interval)[0] / 2
    assert np.diff(large.gamma_interval)[0] < np.diff(small.gamma_interval)[0] / 2


def test_power_law_bootstrap_is_reproducible_and_shrinks():
    rng = np.random.default_rng(4)

    def data(n):
        normal = M_B * G + np.linspace(0.5, 15.0, n)
        return normal, C * normal ** GAMMA + rng.normal(0, 0.15e-3, n)
    small, large = data(12), data(120)
    first = cal.power_law_bootstrap(*small, resamples=300, seed=1)
    assert first == cal.power_law_bootstrap(*small, resamples=300, seed=1)
    fit = cal.contact_radius_power_law(*small)
    assert first.c_interval[0] < fit.c < first.c_interval[1]
    assert first.gamma_interval[0] < fit.gamma < first.gamma_interval[1]
    wide = cal.power_law_bootstrap(*large, resamples=300, seed=1)
    assert np.diff(wide.gamma_interval)[0] < np.diff(first.gamma_interval)[0] / 2


def test_contact_radius_in_mm_gives_thesis_c_in_m(tmp_path, params):
    # 4.2.2 reports c = 8.8458815 mm/N^gamma; (4.8) stores 8.8458815e-3 m/N^gamma.
    load = np.linspace(0.5, 15.0, 10)
    radius_mm = 8.8458815 * (M_B * G + load) ** GAMMA
    data = write_csv(tmp_path / 'imprints.csv', 'load_N,radius_mm', np.column_stack([load, radius_mm]))
    assert run('contact-radius', data, '--params', params, '--bootstrap', '0') == (0, '')
    friction = load_params(params).friction
    assert friction.contact_radius_c == pytest.approx(8.8458815e-3, rel=1e-6)
    assert friction.contact_radius_gamma == pytest.approx(GAMMA, rel=1e-6)


# --- measurement files ------------------------------------------------------

def test_millimetres_and_metres_read_alike(tmp_path, params):
    dd = np.linspace(1e-3, 25e-3, 30)
    rows_mm = np.column_stack([dd * 1e3, f_ob(dd)])
    rows_m = np.column_stack([dd, f_ob(dd)])
    in_mm = write_csv(tmp_path / 'mm.csv', 'displacement_mm,force_N', rows_mm)
    in_m = write_csv(tmp_path / 'm.csv', 'force_N,displacement_m', rows_m[:, ::-1])
    assert run('force-poly', in_mm, '--params', params, '--degree', '4') == (0, '')
    from_mm = load_params(params).object.force_poly
    assert run('force-poly', in_m, '--params', params, '--degree', '4') == (0, '')
    assert load_params(params).object.force_poly == pytest.approx(from_mm, rel=1e-6)
    assert from_mm == pytest.approx(P_OB, rel=1e-6)


def good_force_rows():
    dd = np.linspace(1e-3, 25e-3, 20)
    return np.column_stack([dd * 1e3, f_ob(dd)])


BAD_INPUTS = {
    'too few points': (['--degree', '4'], 'displacement_mm,force_N', good_force_rows()[:3],
                       'expected at least 5'),
    'negative force': ([], 'displacement_mm,force_N', np.vstack([[[0.5, -0.1]], good_force_rows()]),
                       ':3: force=-0.1'),
    'unsorted': ([], 'displacement_mm,force_N', good_force_rows()[[0, 2, 1, 3, 4, 5, 6]], 'does not increase'),
    'duplicated': ([], 'displacement_mm,force_N', good_force_rows()[[0, 1, 1, 2, 3, 4, 5]], 'does not increase'),
    'unknown unit': ([], 'displacement_mm,force_lbf', good_force_rows(), "unknown unit 'lbf'"),
    'no unit': ([], 'displacement_mm,force', good_force_rows(), "column 'force' has no unit"),
    'decreasing fit': (['--degree', '3'], 'displacement_mm,force_N',
                       np.column_stack([np.linspace(0, 10, 21),
                                        np.polyval([1e6, -1.5e4, 60.0, 0.0], np.linspace(0, 10e-3, 21))]),
                       'decreases on 2.76-7.24 mm'),
}


@pytest.mark.parametrize('case', BAD_INPUTS)
def test_bad_measurements_give_one_line_and_leave_params_alone(tmp_path, params, case):
    extra, header, rows, expected = BAD_INPUTS[case]
    data = write_csv(tmp_path / 'bad.csv', header, rows)
    before = params.read_bytes()
    code, error = run('force-poly', data, '--params', params, *extra)
    assert code == 2
    assert expected in error and str(data) in error
    assert '\n' not in error
    assert params.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ['bad.csv', 'params.yaml']


def test_result_outside_parameter_range_is_not_written(tmp_path, params):
    # mu = 2.5 fits the data but params_from_dict allows mu <= 2: the file must stay as it was.
    normal = np.linspace(2.0, 7.0, 8)
    data = write_csv(tmp_path / 'pull.csv', 'normal_N,slip_load_N',
                     np.column_stack([normal, 2 * 2.5 * normal - 0.787]))
    before = params.read_bytes()
    code, error = run('friction', data, '--params', params)
    assert code == 2 and 'friction.mu' in error and '\n' not in error
    assert params.read_bytes() == before


@pytest.mark.parametrize('text', [
    'robot: {a: 1}\n',
    '/**:\n  ros__parameters:\n    camera: {rate: 30.0}\n',
    'other_node:\n  ros__parameters:\n    robot: {}\n    object: {}\n',
    '[1, 2, 3]\n',
    'key: [unclosed\n',
])
def test_yaml_that_is_not_ours_is_refused(tmp_path, text):
    foreign = tmp_path / 'foreign.yaml'
    foreign.write_text(text)
    data = write_csv(tmp_path / 'mass.csv', 'load_N', [[0.787], [0.788]])
    code, error = run('mass', data, '--params', foreign)
    assert code == 2 and str(foreign) in error and '\n' not in error
    assert 'not a slip_monitor parameter file' in error or 'not valid YAML' in error
    assert foreign.read_text() == text


def test_synthetic_input_is_marked_in_the_parameter_file(tmp_path, params):
    data = write_csv(tmp_path / 'mass.csv', 'load_N', [[0.786], [0.788]], comment='# SYNTHETIC: made up')
    assert run('mass', data, '--params', params) == (0, '')
    assert f'calibrated from {data} (SYNTHETIC) on ' in params.read_text()


def test_dry_run_leaves_params_alone(tmp_path, params):
    data = write_csv(tmp_path / 'mass.csv', 'load_N', [[0.786], [0.788]])
    before = params.read_bytes()
    assert run('mass', data, '--params', params, '--dry-run') == (0, '')
    assert params.read_bytes() == before


# --- parameter file round trip ----------------------------------------------

UPDATED = {('object', 'mass'), ('object', 'force_poly'), ('friction', 'mu'),
           ('friction', 'contact_radius_c'), ('friction', 'contact_radius_gamma')}


def calibrate_everything(tmp_path, params):
    rng = np.random.default_rng(11)
    files = {
        'mass': write_csv(tmp_path / 'mass.csv', 'load_N', (M_B * G + rng.normal(0, 0.004, 30))[:, None]),
        'force-poly': write_csv(tmp_path / 'fd.csv', 'displacement_mm,force_N', good_force_rows()),
        'friction': write_csv(tmp_path / 'pull.csv', 'normal_N,slip_load_N',
                              [[n, 2 * MU * n - M_B * G] for n in np.linspace(2, 7, 12)]),
        'contact-radius': write_csv(tmp_path / 'a.csv', 'load_N,radius_mm',
                                    [[f, 1e3 * C * (M_B * G + f) ** GAMMA] for f in np.linspace(0.5, 15, 10)]),
    }
    for step, path in files.items():
        assert run(step, path, '--params', params, '--bootstrap', '200')[0] == 0 if step == 'contact-radius' \
            else run(step, path, '--params', params)[0] == 0
    return files


def test_round_trip_keeps_comments_and_other_keys(tmp_path, params):
    files = calibrate_everything(tmp_path, params)
    # Every step appends its group to the uncertainty section, after the file's own lines.
    text, uncertainty, _ = params.read_text().partition('    uncertainty:\n')
    assert uncertainty
    assert list(yaml.safe_load(params.read_text())['/**']['ros__parameters']['uncertainty']) == \
        ['mass', 'force_poly', 'friction', 'contact_radius']
    original, updated = CONFIG.read_text().splitlines(), text.splitlines()
    assert len(original) == len(updated)
    for old, new in zip(original, updated, strict=True):
        key = old.split(':')[0].strip()
        if key in {k for _, k in UPDATED}:
            comment = old.partition('#')[2].strip()
            assert new.startswith(old.split(':')[0] + ':')
            assert comment in new and 'calibrated from ' in new
        else:
            assert new == old
    before = yaml.safe_load(CONFIG.read_text())['/**']['ros__parameters']
    after = yaml.safe_load(params.read_text())['/**']['ros__parameters']
    for section, body in before.items():
        for key, value in body.items():
            if (section, key) not in UPDATED:
                assert after[section][key] == value, (section, key)
    loaded = load_params(params)
    assert loaded.object.mass == pytest.approx(M_B, rel=0.01)
    assert loaded.object.force_poly == pytest.approx(P_OB, rel=1e-6)
    assert loaded.friction.mu == pytest.approx(MU)
    # The contact step adds the just-calibrated m_b g to each load, so c moves with the mass estimate.
    assert loaded.friction.contact_radius_c == pytest.approx(C, rel=1e-3)
    assert str(files['friction']) in params.read_text()
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith('.')) == []


def test_calibrating_again_replaces_the_note(tmp_path, params):
    calibrate_everything(tmp_path, params)
    first = params.read_text()
    calibrate_everything(tmp_path, params)
    assert params.read_text() == first
    assert first.count('calibrated from ') == len(UPDATED)


# --- the example files ------------------------------------------------------

def test_example_files_are_synthetic_and_reproducible(tmp_path):
    script = ROOT / 'data' / 'calibration' / 'make_synthetic.py'
    subprocess.run([sys.executable, str(script), '--out', str(tmp_path)], check=True, capture_output=True)
    made = sorted(tmp_path.glob('*.csv'))
    assert [p.name for p in made] == sorted(p.name for p in (ROOT / 'data' / 'calibration').glob('*.csv'))
    for path in made:
        assert 'SYNTHETIC' in path.read_text().split('\n')[1]
        assert path.read_bytes() == (ROOT / 'data' / 'calibration' / path.name).read_bytes()


@pytest.mark.parametrize('measurement_row, log_row, measurement_words, log_words', [
    ('1.5,x', '0.1,x,0,0,0,0,-26,45.7', "'x' is not a number", "'x' is not a number"),
    ('1.5,0.4,9', '0.1,0,0', '3 cells; expected 2', '3 cells; expected 8'),
])
def test_measurements_and_joint_logs_share_one_reader(tmp_path, measurement_row, log_row, measurement_words,
                                                      log_words):
    from slip_monitor.calibration.files import read_measurements
    from slip_monitor.logs.csv_table import TableFormatError
    from slip_monitor.logs.joint_log import read_joint_log

    measurement = tmp_path / 'force.csv'
    measurement.write_text(f'# m\ndisplacement_mm,force_N\n1.0,0.2\n{measurement_row}\n')
    log = tmp_path / 'log.csv'
    log.write_text(f'# l\nt_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,q7_mm\n0.0,0,0,0,0,0,-26,45.7\n{log_row}\n')
    with pytest.raises(TableFormatError) as from_measurement:
        read_measurements(measurement, ('displacement', 'force'))
    with pytest.raises(TableFormatError) as from_log:
        read_joint_log(log)
    assert str(from_measurement.value) == f'{measurement}:4: {measurement_words}'
    assert str(from_log.value) == f'{log}:4: {log_words}'
