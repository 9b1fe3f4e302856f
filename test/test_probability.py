"""P(slip) under calibration's uncertainty (model/probability.py, model/uncertainty.py, calibrate's section).

Oracles: Monte Carlo of the thesis's friction use (3.16, 3.18, 3.20, 3.22)
written out here from the equations, with parameter sets drawn from the
calibrated covariance; numpy's own least squares for the covariances; the
monitor's slip flag for the zero-uncertainty case.
"""

import argparse
import math
import shutil
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from slip_monitor.calibration.files import read_measurements
from slip_monitor.commands import calibrate
from slip_monitor.logs.motion_log import read_motion_log
from slip_monitor.model import analyze_sample, load_params
from slip_monitor.model.analysis import friction_state
from slip_monitor.model.friction import friction_constants, friction_quality, torsion_coefficient
from slip_monitor.model.advice import probability_advice
from slip_monitor.model.probability import SlipProbability, parameter_keys, slip_probability
from slip_monitor.model.uncertainty import (NO_UNCERTAINTY, CovarianceGroup, Uncertainty, load_uncertainty,
                                            uncertainty_from_dict)
from slip_monitor.model.params import object_width, ros_parameters
from slip_monitor.report.log_analysis import analyze_log

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config' / 'irb140_pg70_ball.yaml'
MEASUREMENTS = ROOT / 'data' / 'calibration'
GAP = 0.0457          # m, the thesis's experiments' finger gap
DRAWS = 100_000
STEPS = (('mass', 'object_mass.csv'), ('force-poly', 'force_displacement.csv'), ('friction', 'friction_pull.csv'),
         ('contact-radius', 'contact_radius.csv'))


def run(*argv):
    parser = argparse.ArgumentParser(prog='slip-monitor')
    calibrate.register(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(['calibrate', *map(str, argv)])
    return args.func(args)


@pytest.fixture(scope='module')
def calibrated(tmp_path_factory):
    """A copy of the thesis's file, calibrated from the SYNTHETIC measurement files."""
    path = tmp_path_factory.mktemp('calibrated') / 'params.yaml'
    shutil.copy(CONFIG, path)
    for step, name in STEPS:
        extra = ('--bootstrap', '200') if step == 'contact-radius' else ()
        assert run(step, MEASUREMENTS / name, '--params', path, *extra) == 0
    return path


# --- the uncertainty section -------------------------------------------------

def test_calibration_writes_the_uncertainty_and_the_model_reads_it_back(calibrated):
    params = load_params(calibrated)
    uncertainty = load_uncertainty(calibrated, params)
    assert [g.name for g in uncertainty.groups] == ['mass', 'force_poly', 'friction', 'contact_radius']
    for group in uncertainty.groups:
        assert 'SYNTHETIC' in group.source and group.date
    # mu: half the slope of F_s = 2 mu N - G_ob; numpy's polyfit covariance is the same least squares.
    pull = read_measurements(MEASUREMENTS / 'friction_pull.csv', ('slip_load',), optional=('normal', 'gap'))
    _, cov = np.polyfit(pull.values['normal'], pull.values['slip_load'], 1, cov=True)
    friction = uncertainty.group('friction')
    assert friction.keys == ('friction.mu',) and friction.values == (params.friction.mu,)
    assert friction.stderr[0] == pytest.approx(math.sqrt(cov[0, 0]) / 2.0, rel=1e-6)
    # m_b: s / sqrt(n) / g.
    load = read_measurements(MEASUREMENTS / 'object_mass.csv', ('load',)).values['load']
    assert uncertainty.group('mass').stderr[0] == pytest.approx(load.std(ddof=1) / math.sqrt(load.size) / 9.81,
                                                                rel=1e-6)
    # p_ob: sigma^2 (X^T X)^-1 of the unscaled regressors.
    fd = read_measurements(MEASUREMENTS / 'force_displacement.csv', ('displacement', 'force'))
    X = fd.values['displacement'][:, None] ** np.arange(4, 0, -1)
    beta, rss, *_ = np.linalg.lstsq(X, fd.values['force'], rcond=None)
    expected = rss[0] / (X.shape[0] - 4) * np.linalg.inv(X.T @ X)
    assert uncertainty.group('force_poly').matrix == pytest.approx(expected, rel=1e-5)
    assert params.object.force_poly == pytest.approx(beta, rel=1e-6)
    # (c, gamma) from the bootstrap: its spread near the least-squares standard errors.
    radius = uncertainty.group('contact_radius')
    assert radius.method == 'bootstrap' and radius.samples == 200
    assert radius.stderr == pytest.approx([8e-5, 4e-3], rel=0.3)


def test_a_file_without_the_section_knows_no_uncertainty():
    assert load_uncertainty(CONFIG) is NO_UNCERTAINTY or not load_uncertainty(CONFIG).known


def _section(calibrated):
    return ros_parameters(yaml.safe_load(calibrated.read_text()), calibrated)


@pytest.mark.parametrize('edit, message', [
    (lambda u: u['friction'].update(covariance=[-1e-6]), 'uncertainty.friction.covariance[0]=-1e-06; expected a '
                                                          'variance >= 0'),
    (lambda u: u['contact_radius'].update(covariance=[1e-8, 1e-7, 0.0, 1e-5]), 'expected a symmetric matrix'),
    (lambda u: u['friction'].update(values=[0.5]), 'uncertainty.friction.values[0]=0.5 but friction.mu='),
    (lambda u: u['friction'].update(keys=['friction.nu']), "uncertainty.friction.keys[0]='friction.nu'; expected"),
    (lambda u: u.update(gripper={}), 'uncertainty.gripper is not a known group'),
    (lambda u: u['mass'].update(method='guess'), "uncertainty.mass.method='guess'; expected one of"),
    (lambda u: u['mass'].pop('date'), 'uncertainty.mass.date is missing'),
])
def test_a_bad_section_is_refused_naming_key_and_value(calibrated, edit, message):
    raw = _section(calibrated)
    edit(raw['uncertainty'])
    with pytest.raises(ValueError) as err:
        uncertainty_from_dict(raw, load_params(calibrated))
    assert message in str(err.value)


def test_a_value_recalibrated_without_its_group_drops_the_stale_group(calibrated, tmp_path):
    from slip_monitor.calibration.files import update_parameters
    path = tmp_path / 'p.yaml'
    shutil.copy(calibrated, path)
    update_parameters(path, {'friction.mu': 0.5}, 'set by hand')
    assert [g.name for g in load_uncertainty(path).groups] == ['mass', 'force_poly', 'contact_radius']


# --- P(slip) against Monte Carlo of the model ---------------------------------

def _draws(params, covariance, draws, seed=7):
    """(draws, K) parameter sets theta = (mu, p_ob, c, gamma, m_b) from N(theta_0, covariance)."""
    theta = np.array([params.friction.mu, *params.object.force_poly, params.friction.contact_radius_c,
                      params.friction.contact_radius_gamma, params.object.mass])
    return np.random.default_rng(seed).multivariate_normal(theta, covariance, size=draws, method='eigh')


def _monte_carlo_quality(params, sample, lam, gap):
    """Q_1 of (3.22), or of the limit surface, for each parameter set of sample (draws, K): (draws,)."""
    degree = len(params.object.force_poly)
    mu, p_ob, c, gamma, mass = (sample[:, 0], sample[:, 1:1 + degree], sample[:, 1 + degree],
                                sample[:, 2 + degree], sample[:, 3 + degree])
    scale = mass / params.object.mass                     # the object's wrench is proportional to m_b
    if params.gripper.grip_force.source == 'polynomial':
        grip = p_ob @ (object_width(params.object) - gap) ** np.arange(degree, 0, -1)   # F_ob (4.3)
    else:
        grip = params.gripper.grip_force.force
    normal = scale * lam[0] + grip
    f_t, m_n = scale * math.hypot(lam[1], lam[2]), scale * abs(lam[3])
    radius = c * normal ** gamma if params.friction.patch == 'power_law' else params.friction.pad_radius  # (3.18)
    kappa = torsion_coefficient(params.friction.pressure_exponent)
    table = friction_constants(params.friction)[-1]
    return friction_quality(f_t, m_n, mu * normal, kappa * mu * radius * normal, table if table.size else None)


def _state(params, lam, gap):
    lam = np.broadcast_to(np.asarray(lam, dtype=float), (1, 2, 4)).copy()
    return SimpleNamespace(**friction_state(np.zeros(1), lam, np.array([gap]), params))


def _scaled(uncertainty, factor):
    return Uncertainty(tuple(replace(g, covariance=tuple(np.array(g.covariance) * factor ** 2))
                             for g in uncertainty.groups))


def test_the_wrench_scales_with_the_mass():
    # The mass enters P(slip) as a scale on the whole wrench (doc/uncertainty.md); the model must agree.
    params = load_params(CONFIG)
    q, qd, qdd = np.r_[0.1, 0.2, -0.3, 0.4, 0.5, 0.6, GAP], np.full(7, 0.5), np.full(7, 2.0)
    qd[6] = qdd[6] = 0.0
    light = analyze_sample(q, qd, qdd, params)
    heavy = analyze_sample(q, qd, qdd, replace(params, object=replace(params.object, mass=2 * params.object.mass)))
    assert heavy.lam == pytest.approx(2.0 * light.lam, rel=1e-9, abs=1e-12)


def _checked_against_monte_carlo(params, uncertainty, shapes, scales, gap):
    """How many hand-built wrenches (shape * scale) with Monte-Carlo P in [1e-4, 0.5] matched it within 3 SE."""
    sample = _draws(params, uncertainty.covariance(parameter_keys(params)), DRAWS)
    probability = SlipProbability(params, uncertainty)
    checked = 0
    for shape in shapes:
        for scale in scales:
            lam = np.array(shape) * scale
            observed = float(np.mean(_monte_carlo_quality(params, sample, lam, gap) >= 1.0))
            if not 1e-4 <= observed <= 0.5:
                continue
            predicted = probability(_state(params, lam, gap))[0][0, 0]
            standard_error = math.sqrt(observed * (1.0 - observed) / DRAWS)
            assert abs(predicted - observed) <= 3.0 * standard_error, (shape, scale, predicted, observed)
            checked += 1
    return checked


@pytest.mark.parametrize('inflate, limit', [(1.0, 'ellipsoid'), (2.0, 'ellipsoid'), (1.0, 'limit_surface')])
def test_slip_probability_matches_monte_carlo_of_the_model(calibrated, inflate, limit):
    params = load_params(calibrated)
    uncertainty = _scaled(load_uncertainty(calibrated, params), inflate)
    params = replace(params, friction=replace(params.friction, limit=limit))
    # Hand-built wrenches (lambda_n, f_y, f_z, tau_x): sliding, mixed, mostly torsion, pure torsion.
    shapes = [(0.3, 1.0, 0.0, 0.0), (-0.5, 0.6, 0.6, 0.002), (1.0, 0.2, 0.0, 0.01), (0.0, 0.0, 0.0, 0.01)]
    assert _checked_against_monte_carlo(params, uncertainty, shapes, np.linspace(0.5, 3.0, 36), GAP) >= 6


def test_a_force_controlled_hand_with_pads_and_the_limit_surface_matches_monte_carlo():
    # The Franka-like preset: a constant grip force, a fixed pad, the exact limit surface; mu and m_b uncertain.
    params = load_params(ROOT / 'config' / 'franka_hand_box.yaml')
    groups = (CovarianceGroup('friction', ('friction.mu',), (params.friction.mu,), (0.03 ** 2,), 'least_squares',
                              12, 'SYNTHETIC test', '2026-12-22'),
              CovarianceGroup('mass', ('object.mass',), (params.object.mass,), (0.02 ** 2,), 'least_squares',
                              40, 'SYNTHETIC test', '2026-12-22'))
    shapes = [(0.0, 10.0, 0.0, 0.0), (2.0, 6.0, 6.0, 0.1), (0.0, 0.0, 0.0, 0.1)]
    assert _checked_against_monte_carlo(params, Uncertainty(groups), shapes, np.linspace(0.5, 4.0, 36),
                                        0.5 * object_width(params.object)) >= 6


def test_with_mu_alone_uncertain_the_probability_is_the_normal_tail():
    # Q_i >= 1 <=> mu <= mu_0 sqrt(Q_i(mu_0)): P = Phi((mu_0 sqrt(Q) - mu_0) / sigma_mu), worked here by hand.
    params = load_params(CONFIG)
    sigma = 0.01
    group = CovarianceGroup('friction', ('friction.mu',), (params.friction.mu,), (sigma ** 2,), 'least_squares',
                            12, 'test', '2026-12-22')
    state = _state(params, (0.3, 1.45, 0.0, 0.003), GAP)
    quality = state.quality_contacts[0, 0]
    expected = 0.5 * math.erfc(-(params.friction.mu * math.sqrt(quality) - params.friction.mu) / sigma / math.sqrt(2))
    assert 1e-3 < expected < 0.999
    assert SlipProbability(params, Uncertainty((group,)))(state)[0][0, 0] == \
        pytest.approx(expected, rel=1e-12)


def test_without_uncertainty_the_probability_is_the_slip_flag():
    params = load_params(CONFIG)
    analysis = analyze_log(read_motion_log(ROOT / 'data' / 'experiments' / 'T-1.csv'), params, step=0.01)
    result = analysis.result
    assert 0 < result.slip.sum() < result.slip.size
    probability, sigma, spread = slip_probability(result, params, NO_UNCERTAINTY)
    assert set(np.unique(probability)) == {0.0, 1.0}
    assert np.array_equal(probability == 1.0, result.quality_contacts >= 1.0)
    assert not sigma.any() and not spread.any()


# --- outputs ------------------------------------------------------------------

def _analyze(capsys, *argv):
    from slip_monitor.cli import main
    assert main(['analyze', str(ROOT / 'data' / 'experiments' / 'T-3.csv'), '--step', '0.004', *map(str, argv)]) == 0
    return capsys.readouterr().out.splitlines()


def test_analyze_adds_the_probability_only_when_the_file_knows_its_uncertainty(calibrated, tmp_path, capsys):
    import json

    import matplotlib.image
    from scipy import stats
    plain = tmp_path / 'plain.yaml'
    plain.write_text(calibrated.read_text().partition('    uncertainty:\n')[0])   # the same values, no uncertainty
    without, with_ = (_analyze(capsys, '--params', path, '--json', tmp_path / f'{path.stem}.json',
                               '--plot', tmp_path / f'{path.stem}.png') for path in (plain, calibrated))
    assert with_[:len(without) - 2] == without[:-2]               # all but the 'wrote JSON', 'wrote PNG' lines
    assert [line.split(':')[0] for line in with_[len(without) - 2:-2]] == ['P(slip) contact 1', 'P(slip) contact 2']
    heights = [matplotlib.image.imread(lines[-1].split()[-1]).shape[0] for lines in (without, with_)]
    assert heights[1] == 2 * heights[0]                        # the Q_i band and P(slip) panel below
    documents = [json.loads((tmp_path / f'{path.stem}.json').read_text()) for path in (plain, calibrated)]
    assert 'slip_probability' not in documents[0]
    chance, result = documents[1]['slip_probability'], documents[1]['result']
    p = np.array(chance['p'], dtype=float)
    quality = np.array(result['quality_contacts'], dtype=float)
    assert p.shape == quality.shape == np.array(chance['sigma_quality'], dtype=float).shape
    assert np.all((p >= 0.0) & (p <= 1.0))
    # P = Phi((sqrt(Q_i) - 1) / sigma_h), the section's definition, from the document's own Q_i and sigma_h.
    spread = np.array(chance['sigma_h'], dtype=float)
    assert np.all(spread > 0.0)
    np.testing.assert_allclose(p, stats.norm.cdf((np.sqrt(quality) - 1.0) / spread), rtol=1e-9, atol=1e-12)


# --- decisions by probability ---------------------------------------------------

def test_the_advice_for_a_probability_meets_it_by_monte_carlo(calibrated):
    params = load_params(calibrated)
    uncertainty = load_uncertainty(calibrated, params)
    lam = np.array([[0.2, 0.5, 0.3, 0.002]] * 2)
    target = 1e-2
    advice = probability_advice(lam, params, uncertainty, target)
    assert advice.feasible and 'P(slip)' in advice.reason
    sample = _draws(params, uncertainty.covariance(parameter_keys(params)), DRAWS)
    observed = float(np.mean(_monte_carlo_quality(params, sample, lam[0], advice.gap) >= 1.0))
    assert abs(observed - target) <= 3.0 * math.sqrt(target * (1.0 - target) / DRAWS)
    # The Q_i margin that a 1 % chance allows is far thinner than the guard's usual 0.5.
    assert 0.5 < max(advice.quality_contacts) < 1.0


def test_a_plan_target_from_mu_alone_is_the_normal_quantile():
    from scipy import stats

    from slip_monitor.logs.plan_file import read_plan
    from slip_monitor.planning.assess import joint_map
    from slip_monitor.planning.check import plan_motion, probability_target
    from slip_monitor.settings import GuardSettings, node_defaults
    params = load_params(CONFIG)
    sigma = 0.01
    uncertainty = Uncertainty((CovarianceGroup('friction', ('friction.mu',), (params.friction.mu,), (sigma ** 2,),
                                               'least_squares', 12, 'SYNTHETIC test', '2026-12-22'),))
    settings = GuardSettings(**node_defaults('guard'))
    plan = read_plan(ROOT / 'data' / 'plans' / 'pick_and_place_SYNTHETIC.yaml', settings.joint_names,
                     settings.gripper_joint)
    motion = plan_motion(plan, joint_map(settings), settings.finger_gap)
    # Q_i <= q* <=> mu_0 sqrt(Q_i) <= mu_0 + sigma z_p: q* = (1 + z_p sigma / mu_0)^2.
    expected = (1.0 + stats.norm.ppf(1e-3) * sigma / params.friction.mu) ** 2
    assert probability_target(motion, params, uncertainty, 1e-3) == pytest.approx(expected, rel=1e-9)
    with pytest.raises(ValueError, match='uncertainty section'):
        probability_target(motion, params, NO_UNCERTAINTY, 1e-3)
