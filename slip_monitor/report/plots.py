"""Every figure the package draws (thesis Figures 4.2, 4.5, 4.8, 6.1, 6.2; the demo, closed loop, plan check).

Figures are ``matplotlib.figure.Figure`` objects drawn off screen (no pyplot
state, no display), made by :func:`new_figure` and written by :func:`save`;
the animation (slip_monitor.report.animation) draws its frames on the same
kind of figure. Forces and the friction limit, and slip spans, look the same
in every figure that shows them.
"""

from pathlib import Path

import numpy as np

from slip_monitor.experiments.observations import merge_intervals
from slip_monitor.model.calibration import force_poly_band, polynomial_force, power_law_band
from slip_monitor.planning.check import check_motion
from slip_monitor.planning.retime import scaled

DPI = 100
# Offline analysis plot, like the thesis's Figures 6.1 and 6.2 on a page; a plan's check.
ANALYSIS_SIZE_PX = (1200, 500)
PLAN_SIZE_PX = (1100, 500)
# The live demo's and the closed loop's plots and the calibration figures [inch], at their own resolution.
LIVE_SIZE_IN = (10.0, 6.0)
CALIBRATION_SIZE_IN = (7.0, 5.0)
FORCE_POLY_SIZE_IN = (7.0, 6.0)
PRINT_DPI = 120
# A slip of a few milliseconds is narrower than a pixel over a whole log: draw
# every slip span at least this wide.
MIN_SPAN_PX = 3
PREDICTED_COLOUR, PREDICTED_ALPHA = 'tab:green', 0.35
OBSERVED_COLOUR, OBSERVED_ALPHA = 'tab:red', 0.25
TANGENTIAL_COLOUR, LIMIT_COLOUR = 'black', 'tab:blue'
MEASURED_COLOUR = 'tab:red'
ROUTE_COLOURS = ('tab:red', 'tab:green', 'tab:blue')
RUN_COLOURS = ('tab:red', 'tab:green', 'tab:blue', 'tab:purple')
# Floor of the log-scale slip distance [m]: a ball that has not moved is drawn here, not at -inf.
MIN_LOG_SLIP = 1e-12
# Points of a fitted curve drawn over the measured range.
CURVE_POINTS = 400
# The friction line runs this far past the largest measured normal force.
LINE_OVERHANG = 1.05
CONTACT_COLOURS = ('tab:purple', 'tab:orange')
# Opacity of a confidence band around a fitted curve.
BAND_ALPHA = 0.2


def new_figure(inches, dpi=DPI, **options):
    """An off-screen Figure of inches (width, height) at dpi; options go to Figure (e.g. layout)."""
    # Imported here: matplotlib takes longer to load than the commands that draw nothing need.
    from matplotlib.figure import Figure
    return Figure(figsize=inches, dpi=dpi, **options)


def size_in(size_px, dpi=DPI):
    """(width, height) [inch] of a figure size_px (width, height) [pixel] at dpi."""
    return size_px[0] / dpi, size_px[1] / dpi


def save(figure, path, dpi=DPI):
    """Write figure as PNG to path at dpi; returns the Path."""
    figure.savefig(path, dpi=dpi)
    return Path(path)


def label_axes(axis, xlabel, ylabel, title=None, legend='best', legend_size='medium'):
    """Axis labels, an optional title and a legend at ``legend`` (a matplotlib location) in legend_size."""
    axis.set_xlabel(xlabel)
    axis.set_ylabel(ylabel)
    if title is not None:
        axis.set_title(title)
    axis.legend(loc=legend, fontsize=legend_size)


def min_span_width(axis, t):
    """Data width [s] of MIN_SPAN_PX pixels on axis, whose x range is that of t (N,)."""
    axes_px = axis.get_position().width * axis.figure.get_figwidth() * axis.figure.dpi
    return MIN_SPAN_PX * (t[-1] - t[0]) / axes_px


def shade_spans(axis, spans, colour, alpha, label, min_width=0.0):
    """Full-height bands over the union of spans [(start, end)], each at least min_width wide; label on the first.

    Returns the band artists, in time order.
    """
    bands = []
    for k, (start, end) in enumerate(merge_intervals(spans)):
        middle, half = (start + end) / 2, max(end - start, min_width) / 2
        bands.append(axis.axvspan(middle - half, middle + half, color=colour, alpha=alpha, lw=0,
                                  label=label if k == 0 else None))
    return bands


def flag_spans(t, flags):
    """Spans [(start, end)] of the runs of true flags (N,) at times t (N,), half an interval past each end sample.

    >>> flag_spans(np.array([0.0, 1.0, 2.0, 3.0, 4.0]), np.array([False, True, True, False, True]))
    [(0.5, 2.5), (3.5, 4.0)]
    """
    t = np.asarray(t, dtype=float)
    edges = np.concatenate([[t[0]], (t[1:] + t[:-1]) / 2, [t[-1]]])
    padded = np.concatenate([[False], np.asarray(flags, dtype=bool), [False]])
    changes = np.flatnonzero(np.diff(padded.astype(int)))
    return [(float(edges[a]), float(edges[b])) for a, b in zip(changes[::2], changes[1::2], strict=True)]


def draw_forces(axis, t, tangential, limit):
    """The combined tangential force and the combined friction limit [N] against t (N,), as in Figure 6.1."""
    axis.plot(t, tangential, color=TANGENTIAL_COLOUR, lw=1.0, label='combined tangential force $f_{1,t} + f_{2,t}$')
    axis.plot(t, limit, color=LIMIT_COLOUR, lw=1.2, label=r'combined friction limit $\mu (N_1 + N_2)$')


# --- Offline analysis (Figures 6.1, 6.2) and the live demo --------------------

def draw_probability(axis, t, quality, probability):
    """Q_i with its band of 2 sigma_Q, and P(slip) of each contact on a second axis, against t (T,)."""
    slip, sigma = probability[:2]
    chance = axis.twinx()
    for i, colour in zip(range(quality.shape[1]), CONTACT_COLOURS, strict=False):
        finite = np.isfinite(quality[:, i])
        axis.plot(t[finite], quality[finite, i], color=colour, lw=1.0, label=f'$Q_{i + 1}$ and its 2 sigma band')
        axis.fill_between(t[finite], (quality - 2 * sigma)[finite, i], (quality + 2 * sigma)[finite, i], color=colour,
                          alpha=BAND_ALPHA, lw=0)
        chance.plot(t, slip[:, i], color=colour, lw=1.0, ls='--', label=f'P(slip) contact {i + 1}')
    axis.axhline(1.0, color='k', lw=0.8)
    chance.set_ylim(-0.02, 1.02)
    chance.set_ylabel('P(slip) (dashed)')
    label_axes(axis, 'time since the motion start [s]', 'friction use $Q_i$ (3.22)', legend='upper left',
               legend_size='small')
    chance.legend(loc='upper right', fontsize='small')


def analysis_figure(analysis, comparison=None, size_px=ANALYSIS_SIZE_PX, probability=None):
    """Figure like 6.1 / 6.2 of a LogAnalysis: combined tangential force, friction limit, slip spans.

    Green spans: predicted slip; red spans: the observed first slide and the
    window before the observed loss, when comparison (a Comparison) has them.
    Time axis: seconds since the motion start. probability: (P, sigma_Q, sigma_h) of
    slip_monitor.model.probability, drawn below as Q_i's band and P(slip).
    """
    result, t0 = analysis.result, analysis.motion_start
    t = result.t - t0
    if probability is None:
        figure = new_figure(size_in(size_px))
        axis = figure.add_subplot()
    else:
        figure = new_figure(size_in((size_px[0], 2 * size_px[1])))
        axis, below = figure.subplots(2, 1, sharex=True)
        draw_probability(below, t, result.quality_contacts, probability)
    draw_forces(axis, t, result.tangential_force.sum(axis=1), result.f_t_max.sum(axis=1))
    shade_spans(axis, analysis.slip_intervals(), PREDICTED_COLOUR, PREDICTED_ALPHA, 'predicted slip',
                min_span_width(axis, t))
    if comparison is not None:
        observed = [(start, end) for start, end, _ in comparison.observation.observed_intervals()]
        shade_spans(axis, observed, OBSERVED_COLOUR, OBSERVED_ALPHA, 'observed slip')
    name = analysis.experiment or Path(analysis.log.path).name
    title = f'{name}: q7 = {analysis.log.q[0, -1] * 1e3:.2f} mm, splines at {analysis.tolerance_pct:g} % of range'
    if comparison is not None and comparison.observation.outcome:
        title += f'; observed: {comparison.observation.outcome}'
    if 'SYNTHETIC' in analysis.log.meta.get('source', ''):
        title += ' (synthetic log)'
    axis.set_xlim(t[0], t[-1])
    axis.grid(True, alpha=0.3)
    label_axes(axis, 'time since the motion start [s]', 'force [N]', title, 'upper left', 'small')
    return figure


def plot_analysis(analysis, path, comparison=None, size_px=ANALYSIS_SIZE_PX, probability=None):
    """Write :func:`analysis_figure` as a PNG of size_px (width, height; twice as high with probability) to path."""
    return save(analysis_figure(analysis, comparison, size_px, probability), path)


def plot_live_run(path, rows, title):
    """The live demo's PNG: combined tangential force, friction limit, predicted slip; Q_i below.

    rows: per ``~/state`` sample (t [s], f_t,1 + f_t,2 [N], f_t,max,1 + f_t,max,2 [N], Q_1, Q_2, slip_1, slip_2).
    """
    data = np.array(rows, dtype=float)
    t = data[:, 0]
    figure = new_figure(LIVE_SIZE_IN)
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    draw_forces(top, t, data[:, 1], data[:, 2])
    slipping = (data[:, 5] > 0) | (data[:, 6] > 0)
    shade_spans(top, flag_spans(t, slipping), PREDICTED_COLOUR, PREDICTED_ALPHA, 'predicted slip (live monitor)',
                min_span_width(top, t))
    top.set_ylabel('force [N]')
    top.legend(loc='upper left', fontsize='small')
    top.set_title(title)
    bottom.plot(t, data[:, 3], lw=1.0, label='Q_1')
    bottom.plot(t, data[:, 4], lw=1.0, ls='--', label='Q_2')
    bottom.axhline(1.0, color=OBSERVED_COLOUR, lw=1.0, label='slip (Q_i = 1)')
    finite = data[:, 3:5][np.isfinite(data[:, 3:5])]
    bottom.set_ylim(0.0, max(1.2, float(finite.max()) * 1.05) if finite.size else 1.2)
    label_axes(bottom, 'time [s]', 'Q_i (3.22)', legend='upper left', legend_size='small')
    figure.tight_layout()
    return save(figure, path, PRINT_DPI)


# --- The closed loop in the physics cell ---------------------------------------

def plot_closed_loop(path, results, bound):
    """PNG: slip distance (log scale) and finger gap, commanded and actual, per closed-loop run in the cell.

    results: the runs of ``slip-monitor closed-loop``; bound [m]: the slip distance that counts as lost.
    """
    figure = new_figure(LIVE_SIZE_IN)
    top, bottom = figure.subplots(2, 1, sharex=True)
    for result, colour in zip(results, RUN_COLOURS, strict=False):
        top.semilogy(result.slip_t, np.maximum(result.slip_distance, MIN_LOG_SLIP), color=colour,
                     label=f'({result.name}) slip')
        if result.first_slide is not None:
            top.axvline(result.first_slide, color=colour, ls=':', lw=1.0)
        if result.monitor_first_slip is not None:
            top.axvline(result.monitor_first_slip, color=colour, ls='--', lw=1.0)
        bottom.plot(result.t, np.array(result.gap_actual) * 1e3, color=colour, label=f'({result.name}) gap, actual')
        if result.gap_command:
            command = np.array(result.gap_command)
            bottom.step(command[:, 0], command[:, 1] * 1e3, where='post', color=colour, ls='--', lw=0.8,
                        label=f'({result.name}) gap, commanded')
    top.axhline(bound, color='k', lw=0.8, label=f'bound {bound * 1e3:g} mm')
    top.set_ylabel('ball against fingers [m]')
    top.set_title('closed loop in the cell: dotted = first slide (cell), dashed = first predicted slip (monitor)')
    top.legend(loc='lower right', fontsize='small')
    label_axes(bottom, 'motion time [s]', 'finger gap [mm]', legend='lower right', legend_size='small')
    figure.tight_layout()
    return save(figure, path, PRINT_DPI)


# --- A plan's check -----------------------------------------------------------

def plot_assessment(assessment, params, path, title=''):
    """PNG: max(Q_1, Q_2) against time for the plan, the plan k times slower, and the retimed plan.

    assessment: a slip_monitor.planning.assess assessment; the horizontal
    lines are the target and Q_i = 1 (slip).
    """
    check = assessment.check
    figure = new_figure(size_in(PLAN_SIZE_PX))
    axis = figure.add_subplot()
    axis.plot(check.t, np.max(check.quality_contacts, axis=1), color='black', lw=1.0, label='plan')
    scaling = assessment.scaling
    if scaling is not None and scaling.feasible and scaling.k > 1.0:
        slow = check_motion(scaled(check.motion, scaling.k), params, check.target)
        axis.plot(slow.t, np.max(slow.quality_contacts, axis=1), color='tab:blue', lw=1.0,
                  label=f'uniformly scaled, k = {scaling.k:.3g}')
    retiming = assessment.retiming
    if retiming is not None and retiming.plan is not None:
        axis.plot(retiming.check.t, np.max(retiming.check.quality_contacts, axis=1), color=PREDICTED_COLOUR,
                  lw=1.0, label=f'retimed (toppra), {retiming.duration:.3f} s')
    axis.axhline(check.target, color='tab:orange', ls='--', lw=1.0, label=f'target {check.target:g}')
    axis.axhline(1.0, color=OBSERVED_COLOUR, ls=':', lw=1.0, label='slip (Q_i = 1)')
    label_axes(axis, 'time from the plan\'s start [s]', 'max(Q_1, Q_2)', title or 'Q_i over the plan', 'upper right')
    figure.tight_layout()
    return save(figure, path)


# --- Calibration (Figures 4.2, 4.5 and 4.8) -----------------------------------

def plot_force_poly(path, displacement, force, fit):
    """Figure 4.2: measured force, the polynomial of (4.1) over dd [mm], and its residuals, to a PNG."""
    figure = new_figure(FORCE_POLY_SIZE_IN, PRINT_DPI, layout='constrained')
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    dd_mm = np.asarray(displacement) * 1e3
    dense = np.linspace(fit.displacement_range[0], fit.displacement_range[1], CURVE_POINTS)
    top.plot(dd_mm, force, 'o', ms=3, color=MEASURED_COLOUR, label='measured')
    top.plot(dense * 1e3, polynomial_force(fit.coefficients, dense), color='k',
             label=f'degree {fit.degree} fit, RMS {fit.residual_rms:.3g} N')
    top.fill_between(dense * 1e3, *force_poly_band(fit, dense), color='k', alpha=BAND_ALPHA, lw=0,
                     label=f'{fit.confidence:.0%} confidence band of the fit')
    for start, end in fit.decreasing:
        for axis in (top, bottom):
            axis.axvspan(start * 1e3, end * 1e3, color='tab:orange', alpha=0.3)
    top.set_ylabel('F_ob [N]')
    top.set_title('Force and displacement (4.1)')
    top.legend()
    bottom.axhline(0.0, color='k', lw=0.8)
    bottom.plot(dd_mm, force - polynomial_force(fit.coefficients, displacement), 'o', ms=3, color=MEASURED_COLOUR)
    bottom.set_xlabel('displacement dd = d_e - d [mm]')
    bottom.set_ylabel('residual [N]')
    return save(figure, path, PRINT_DPI)


def plot_friction(path, slip_load, fits):
    """Figure 4.5: load at slip against normal force, one data set and line per route to N, to a PNG.

    fits: {label: (normal (n,) [N], FrictionFit)}.
    """
    figure = new_figure(CALIBRATION_SIZE_IN, PRINT_DPI, layout='constrained')
    axis = figure.subplots()
    for (label, (normal, fit)), colour in zip(fits.items(), ROUTE_COLOURS, strict=False):
        axis.plot(normal, slip_load, 'o', color=colour)
        line = np.array([0.0, np.max(normal) * LINE_OVERHANG])
        axis.plot(line, 2.0 * fit.mu * line - fit.weight, color=colour,
                  label=f'{label}: mu = {fit.mu:.3f} [{fit.mu_interval[0]:.3f}, {fit.mu_interval[1]:.3f}]')
        # The slope's interval as a fan about the mean point, where the line's own intercept error vanishes.
        centre_n, centre_f = float(np.mean(normal)), float(np.mean(2.0 * fit.mu * normal - fit.weight))
        axis.fill_between(line, *(centre_f + 2.0 * mu * (line - centre_n) for mu in fit.mu_interval),
                          color=colour, alpha=BAND_ALPHA, lw=0)
    label_axes(axis, 'normal force N [N]', 'load at slip F_s [N]', 'Static friction, F_s = 2 mu N - G_ob')
    return save(figure, path, PRINT_DPI)


def plot_power_law(path, normal, radius, fit, covariance=None, band_label='least squares'):
    """Figure 4.8: contact radius [mm] against normal force, with the dashed fit of (3.18), to a PNG.

    The band is the fit's confidence band from covariance (2, 2) of (c, gamma), the fit's own by default.
    """
    figure = new_figure(CALIBRATION_SIZE_IN, PRINT_DPI, layout='constrained')
    axis = figure.subplots()
    dense = np.linspace(np.min(normal), np.max(normal), CURVE_POINTS)
    axis.plot(normal, np.asarray(radius) * 1e3, 'o', color=MEASURED_COLOUR, label='measured')
    axis.plot(dense, fit.c * dense ** fit.gamma * 1e3, '--', color='k',
              label=f'a = {fit.c * 1e3:.4g} mm x (N / 1 N)^{fit.gamma:.4g}')
    lo, hi = power_law_band(fit, dense, covariance)
    axis.fill_between(dense, lo * 1e3, hi * 1e3, color='k', alpha=BAND_ALPHA, lw=0,
                      label=f'{fit.confidence:.0%} confidence band ({band_label})')
    label_axes(axis, 'normal force N = m_b g + F_s [N]', 'contact radius a [mm]', 'Contact radius power law (3.18)')
    return save(figure, path, PRINT_DPI)
