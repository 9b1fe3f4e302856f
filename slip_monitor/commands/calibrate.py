"""``slip-monitor calibrate``: the thesis's Chapter 4 fits, from measurement files into a parameter file.

One step per parameter, each updating only its own keys:

    mass            object.mass                     4.1.2
    force-poly      object.force_poly               4.1.3, (4.1)
    friction        friction.mu                     4.2.1
    contact-radius  friction.contact_radius_c/gamma 4.2.2, (3.18)

Each step also writes its values' covariance into the file's uncertainty
section, group named for the step (slip_monitor.model.uncertainty).
"""

import sys
from contextlib import contextmanager
from datetime import date
from pathlib import Path

import numpy as np
from tqdm import tqdm

from slip_monitor.calibration.files import PROVENANCE, read_measurements, read_parameter_file, update_parameters
from slip_monitor.model import calibration as cal
from slip_monitor.model.uncertainty import force_poly_key
from slip_monitor.report.plots import plot_force_poly, plot_friction, plot_power_law

NORMAL_ROUTES = ('auto', 'load-cell', 'diameter')
# How far a caliper reading of the gap may be off [m]; it sizes the error the diameter route passes to N.
GAP_READING_ERROR = 1e-4


def register(subparsers):
    parser = subparsers.add_parser(
        'calibrate', help='fit model parameters from measurements (thesis Ch. 4)',
        description='Fit one group of model parameters from a measurement CSV (data/README.md) and write '
                    'only those keys into a parameter file, keeping its comments and every other key.')
    steps = parser.add_subparsers(dest='step', required=True, metavar='STEP')

    _step(steps, 'mass', 'object.mass = mean load / g from load-cell readings of the object alone (4.1.2)',
          run_mass)

    force = _step(steps, 'force-poly', 'object.force_poly: least-squares F_ob(dd) without constant term '
                  '(4.1.3, eq. 4.1)', run_force_poly)
    force.add_argument('--degree', type=int,
                       help='polynomial degree; default: lowest --criterion among the degrees that increase '
                            'over the measured range')
    force.add_argument('--max-degree', type=int, default=6, help='largest degree tried (default 6)')
    force.add_argument('--criterion', choices=cal.IC_CRITERIA, default='bic', help='default bic')
    force.add_argument('--plot', type=Path, metavar='PNG', help='fit and residuals, like Figure 4.2')

    friction = _step(steps, 'friction', 'friction.mu from pull tests, F_s = 2 mu N - G_ob (4.2.1)', run_friction)
    friction.add_argument('--normal', choices=NORMAL_ROUTES, default='auto',
                          help='which N gives the written mu; auto: the load cell when the file has it')
    friction.add_argument('--plot', type=Path, metavar='PNG', help='F_s against N, like Figure 4.5')

    contact = _step(steps, 'contact-radius', 'friction.contact_radius_c and _gamma: nonlinear fit of '
                    'a = c N^gamma, N = m_b g + F_s (4.2.2, eq. 3.18)', run_contact_radius)
    contact.add_argument('--mass', type=float, metavar='KG', help='m_b [kg]; default object.mass of --params')
    contact.add_argument('--bootstrap', type=int, default=2000, metavar='N',
                         help='bootstrap resamples for percentile intervals; 0 skips (default 2000)')
    contact.add_argument('--seed', type=int, default=0, help='bootstrap seed (default 0)')
    contact.add_argument('--plot', type=Path, metavar='PNG', help='radius against N, like Figure 4.8')


def _step(steps, name, summary, func):
    parser = steps.add_parser(name, help=summary, description=summary)
    parser.add_argument('measurements', type=Path, help='measurement CSV (format in data/README.md)')
    parser.add_argument('--params', type=Path, required=True,
                        help='parameter file to read and update (e.g. a copy of config/irb140_pg70_ball.yaml)')
    parser.add_argument('--dry-run', action='store_true', help='report the fit; leave the parameter file alone')
    parser.add_argument('--confidence', type=float, default=cal.CONFIDENCE,
                        help='level of the reported intervals (default 0.95)')
    parser.set_defaults(func=func)
    return parser


@contextmanager
def _about(path):
    """Name the measurement file in a fit's error, as the reader does in its own."""
    try:
        yield
    except ValueError as err:
        raise ValueError(f'{path}: {err}') from None


def _interval(lo_hi, scale=1.0, digits=4):
    return f'[{lo_hi[0] * scale:.{digits}g}, {lo_hi[1] * scale:.{digits}g}]'


def _source(data):
    """The measurement file's name, marked when its header says it is synthetic."""
    return f'{data.path} (SYNTHETIC)' if any('SYNTHETIC' in key for key in data.meta) else data.path


def _uncertainty(data, keys, values, covariance, method, samples):
    """An uncertainty group (slip_monitor.model.uncertainty) for the fitted values of keys."""
    return {'keys': list(keys), 'values': [float(v) for v in values],
            'covariance': [float(v) for v in np.asarray(covariance, dtype=float).ravel()],
            'method': method, 'samples': int(samples), 'source': _source(data), 'date': date.today().isoformat()}


def _write(args, data, updates, group, uncertainty, detail=''):
    """Write updates and the uncertainty group called group, unless --dry-run."""
    if args.dry_run:
        print(f'dry run: {args.params} not changed')
        return 0
    note = f'{PROVENANCE}{_source(data)} on {date.today().isoformat()}{detail}'
    update_parameters(args.params, updates, note, {group: uncertainty})
    for key, value in updates.items():
        shown = ', '.join(f'{v:.8g}' for v in value) if isinstance(value, (list, tuple)) else f'{value:.8g}'
        print(f'wrote {key} = {shown} to {args.params}')
    stderr = ', '.join(f'{v:.3g}' for v in np.sqrt(np.diag(np.reshape(uncertainty['covariance'],
                                                                      (len(uncertainty['keys']),) * 2))))
    print(f'wrote uncertainty.{group} ({uncertainty["method"].replace("_", " ")}; standard errors {stderr})')
    return 0


def _gravity(params):
    return float(np.linalg.norm(params.robot.gravity))


def run_mass(args):
    params = read_parameter_file(args.params)
    data = read_measurements(args.measurements, ('load',))
    with _about(args.measurements):
        fit = cal.object_mass(data.values['load'], gravity=_gravity(params))
    print(f'object mass (4.1.2) from {_source(data)}: {fit.n} load-cell readings')
    print(f'  mean load F = {fit.mean_load:.5f} N (se {fit.stderr * fit.gravity:.2g} N)')
    print(f'  m_b = F / g = {fit.mass * 1e3:.2f} g (se {fit.stderr * 1e3:.2g} g), g = {fit.gravity:g} m/s^2')
    return _write(args, data, {'object.mass': fit.mass}, 'mass',
                  _uncertainty(data, ['object.mass'], [fit.mass], [[fit.stderr ** 2]], 'least_squares', fit.n))


def _describe_decreasing(fit):
    return ', '.join(f'{start * 1e3:.2f}-{end * 1e3:.2f} mm' for start, end in fit.decreasing)


def run_force_poly(args):
    read_parameter_file(args.params)
    if args.max_degree < 1:
        raise ValueError(f'--max-degree={args.max_degree}; expected >= 1')
    data = read_measurements(args.measurements, ('displacement', 'force'), increasing=('displacement',))
    dd, force = data.values['displacement'], data.values['force']
    # The table stops where a degree would leave no residual to judge it by (n - 1).
    top = max(1, min(args.max_degree, dd.size - 1))
    with _about(args.measurements):
        chosen = None if args.degree is None else cal.force_poly_fit(dd, force, args.degree, args.confidence)
        fits = cal.force_poly_fits(dd, force, top, args.confidence)
    print(f'force-displacement (4.1.3) from {_source(data)}: {dd.size} measurements, '
          f'dd {dd[0] * 1e3:.2f}-{dd[-1] * 1e3:.2f} mm')
    if top < args.max_degree:
        print(f'  degrees above {top} need more than {dd.size} measurements')
    print('  degree  RMS [N]      AIC        BIC   increasing over the measured range')
    for fit in fits:
        shape = 'yes' if fit.monotonic else f'no, decreasing on {_describe_decreasing(fit)}'
        print(f'  {fit.degree:6d}  {fit.residual_rms:7.4f}  {fit.aic:9.2f}  {fit.bic:9.2f}   {shape}')
    if chosen is None:
        with _about(args.measurements):
            chosen = cal.select_force_poly(fits, args.criterion)
        reason = f'lowest {args.criterion.upper()} among the degrees that increase over the measured range'
    elif chosen.monotonic:
        reason = 'chosen by --degree'
    else:
        raise ValueError(f'{args.measurements}: degree {chosen.degree} decreases on {_describe_decreasing(chosen)} '
                         'of the measured range; a grip force must grow with squeeze, choose another degree')
    print(f'degree {chosen.degree}: {reason}')
    for power, (p, se, ci) in enumerate(zip(chosen.coefficients, chosen.stderr, chosen.intervals, strict=True)):
        exponent = chosen.degree - power
        print(f'  p{exponent} = {p: .7e} N/m^{exponent}  (se {se:.2g}; {chosen.confidence:.0%} {_interval(ci)})')
    if args.plot:
        plot_force_poly(args.plot, dd, force, chosen)
        print(f'figure: {args.plot}')
    keys = [force_poly_key(i) for i in range(chosen.degree)]
    return _write(args, data, {'object.force_poly': list(chosen.coefficients)}, 'force_poly',
                  _uncertainty(data, keys, chosen.coefficients, chosen.covariance, 'least_squares', chosen.n))


def _friction_line(label, fit, weight):
    return (f'  {label:<38} mu = {fit.mu:.4f} (se {fit.mu_stderr:.2g}; {fit.confidence:.0%} '
            f'{_interval(fit.mu_interval)}), G_ob = {fit.weight:.3f} N (m_b g = {weight:.3f} N)')


def run_friction(args):
    params = read_parameter_file(args.params)
    data = read_measurements(args.measurements, ('slip_load',), optional=('normal', 'gap'))
    slip_load = data.values['slip_load']
    has_cell, has_gap = 'normal' in data.values, 'gap' in data.values
    route = args.normal if args.normal != 'auto' else ('load-cell' if has_cell else 'diameter')
    if not (has_cell or has_gap):
        raise ValueError(f'{args.measurements}: needs a normal_N (finger load cell) or a gap_mm column')
    if (route == 'load-cell' and not has_cell) or (route == 'diameter' and not has_gap):
        raise ValueError(f'{args.measurements}: --normal {route} needs a '
                         f'{"normal_N" if route == "load-cell" else "gap_mm"} column')
    obj = params.object
    fits = {}
    with _about(args.measurements):
        if has_cell:
            fits['load-cell'] = (data.values['normal'],
                                 cal.friction_coefficient(data.values['normal'], slip_load, args.confidence))
        if has_gap:
            normal = cal.normal_from_gap(obj.force_poly, obj.diameter, data.values['gap'])
            fits['diameter'] = (normal, cal.friction_coefficient(normal, slip_load, args.confidence))
    weight = obj.mass * _gravity(params)
    labels = {'load-cell': 'N from the finger load cell', 'diameter': 'N = F_ob(d_e - d) from the gaps (4.3)'}
    print(f'static friction (4.2.1) from {_source(data)}: {slip_load.size} pull tests, F_s = 2 mu N - G_ob')
    for name, (_, fit) in fits.items():
        print(_friction_line(labels[name], fit, weight))
    if len(fits) == 2:
        (lo_a, hi_a), (lo_b, hi_b) = (fit.mu_interval for _, fit in fits.values())
        overlap = 'overlap' if lo_a <= hi_b and lo_b <= hi_a else 'do not overlap'
        print(f'  the two intervals {overlap}')
    chosen = fits[route][1]
    if route == 'load-cell':
        why = 'it reads N at the finger, as the thesis chose (4.2.1)'
        if has_gap:
            squeeze = obj.diameter - float(np.mean(data.values['gap']))
            slope = float(cal.polynomial_force_slope(obj.force_poly, squeeze))
            why += (f'; the gap route adds the caliper error ({GAP_READING_ERROR * 1e3:g} mm of gap is '
                    f'{slope * GAP_READING_ERROR:.2f} N here) and shifts every point with any error in d_e '
                    'or object.force_poly')
    else:
        why = 'asked for by --normal' if args.normal == 'diameter' else 'the file has no load-cell column'
        why += '; this mu depends on d_e and object.force_poly of the parameter file'
    print(f'friction.mu <- {chosen.mu:.4f}, N from the {route.replace("-", " ")}: {why}')
    if args.plot:
        plot_friction(args.plot, slip_load, {labels[name]: value for name, value in fits.items()})
        print(f'figure: {args.plot}')
    return _write(args, data, {'friction.mu': chosen.mu}, 'friction',
                  _uncertainty(data, ['friction.mu'], [chosen.mu], [[chosen.mu_stderr ** 2]], 'least_squares',
                               chosen.n),
                  f', N from the {route.replace("-", " ")}')


def run_contact_radius(args):
    params = read_parameter_file(args.params)
    data = read_measurements(args.measurements, ('load', 'radius'))
    mass = params.object.mass if args.mass is None else args.mass
    with _about(args.measurements):
        normal = cal.normal_from_load(data.values['load'], mass, _gravity(params))
        radius = data.values['radius']
        fit = cal.contact_radius_power_law(normal, radius, args.confidence)
        boot = None
        if args.bootstrap:
            def progress(iterable):
                # delay: the bar shows only when the bootstrap runs long enough to need one.
                return tqdm(iterable, desc='bootstrap', unit='fit', delay=2.0, disable=None, file=sys.stderr)
            boot = cal.power_law_bootstrap(normal, radius, args.bootstrap, args.seed, args.confidence, progress)
    level = f'{fit.confidence:.0%}'
    print(f'contact radius (4.2.2) from {_source(data)}: {fit.n} imprints, '
          f'N = m_b g + F_s with m_b = {mass * 1e3:.1f} g, a = c N^gamma (3.18)')
    c_boot = gamma_boot = ''
    if boot is not None:
        c_boot = f'; bootstrap {_interval(boot.c_interval, 1e3)}'
        gamma_boot = f'; bootstrap {_interval(boot.gamma_interval)}'
    print(f'  c     = {fit.c * 1e3:.5f} mm/N^gamma (se {fit.c_stderr * 1e3:.2g}; {level} '
          f'{_interval(fit.c_interval, 1e3)}{c_boot})')
    print(f'  gamma = {fit.gamma:.5f} (se {fit.gamma_stderr:.2g}; {level} {_interval(fit.gamma_interval)}{gamma_boot})')
    if boot is not None:
        print(f'  bootstrap: {boot.resamples} resamples, seed {args.seed}, {boot.failed} dropped')
    print(f'  residual RMS {fit.residual_rms * 1e3:.3f} mm')
    # The bootstrap's covariance when it ran: it does not lean on the fit's linearisation.
    covariance, method, samples = ((fit.covariance, 'least_squares', fit.n) if boot is None
                                   else (boot.covariance, 'bootstrap', boot.resamples))
    if args.plot:
        plot_power_law(args.plot, normal, radius, fit, covariance, method.replace('_', ' '))
        print(f'figure: {args.plot}')
    keys = ['friction.contact_radius_c', 'friction.contact_radius_gamma']
    return _write(args, data, dict(zip(keys, (fit.c, fit.gamma), strict=True)), 'contact_radius',
                  _uncertainty(data, keys, (fit.c, fit.gamma), covariance, method, samples))
