"""The text report of one analysed log: the log, the fit, every slip region, the first slip, the observation."""

import numpy as np


def probability_lines(analysis, probability, thresholds=(1e-3, 0.5)):
    """Report lines of P(slip): per contact its peak and the time it spends at or above each threshold.

    probability: (P, sigma_Q, sigma_h), each (T, 2), of analysis.result (slip_monitor.model.probability).
    """
    result, t0 = analysis.result, analysis.motion_start
    slip, sigma = probability[:2]
    step = float(np.median(np.diff(result.t))) if result.t.size > 1 else 0.0
    lines = []
    for i in range(slip.shape[1]):
        k = int(np.argmax(slip[:, i]))
        above = ', '.join(f'P >= {level:g} for {np.count_nonzero(slip[:, i] >= level) * step:.3f} s'
                          for level in thresholds)
        lines.append(f'P(slip) contact {i + 1}: peak {slip[k, i]:.3g} at {result.t[k]:.3f} s '
                     f'({result.t[k] - t0:.3f} s; Q_{i + 1} = {result.quality_contacts[k, i]:.3f} '
                     f'+/- {sigma[k, i]:.3f}); {above}')
    return lines


def report_lines(analysis, comparison=None):
    """Text report of a LogAnalysis and its Comparison (or None), one string per line."""
    log, result, t0 = analysis.log, analysis.result, analysis.motion_start
    lines = [f'{log.path}: {analysis.experiment or "(no experiment name)"}, {log.t.size} samples over '
             f'{log.t[-1] - log.t[0]:.2f} s, motion {analysis.motion or "unknown"}',
             f'splines at {analysis.tolerance_pct:g} % of each joint range; model ({result.mode}) on '
             f'{result.t.size} points; times in log time and since the motion start ({t0:g} s)']
    if not result.regions:
        lines.append('no slip predicted; peak Q_i = '
                     f'{analysis.peak_quality:.3f} at {result.t[np.argmax(np.max(result.quality_contacts, 1))]:.3f} s')
    for region in result.regions:
        lines.append(f'slip contact {region.contact}: {region.start:.3f} - {region.end:.3f} s '
                     f'({region.start - t0:.3f} - {region.end - t0:.3f} s), peak Q_{region.contact} = '
                     f'{region.peak_quality:.3f} at {region.peak_time:.3f} s')
    if result.regions:
        first = min(r.start for r in result.regions)
        lines.append(f'first slip: {first:.3f} s ({first - t0:.3f} s since the motion start)')
    if comparison is not None:
        o = comparison.observation
        seen = []
        if o.first_slide is not None:
            seen.append(f'first slide {o.first_slide[0]:.2f} - {o.first_slide[1]:.2f} s')
        if o.object_lost is not None:
            seen.append(f'object lost {o.object_lost:.2f} s')
        if o.outcome is not None:
            seen.append(o.outcome)
        lines.append(f'observed (thesis Table {"5.1" if o.motion == "linear" else "5.2"}, since the motion start): '
                     + (', '.join(seen) or 'no slip'))
        lines.append(f'comparison: {comparison.comment}')
    return lines
