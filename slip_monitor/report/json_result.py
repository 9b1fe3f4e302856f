"""One analysed log as a JSON document: the model's every output, the splines and the comparison."""

import math
from dataclasses import fields, is_dataclass

import numpy as np


def _jsonable(value):
    if is_dataclass(value):
        return {f.name: _jsonable(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, dict):
        return {key: _jsonable(v) for key, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    return value


def result_json(analysis, comparison=None, probability=None):
    """Everything of a LogAnalysis as JSON-ready dicts; non-finite numbers (a lost grasp's Q_i) become null.

    ``joints``: the splines' q, q_d, q_dd on the model's grid and, per joint,
    their smoothing weight, achieved error and error bound (3.8.1).
    ``slip_probability`` (only with probability, the (P, sigma_Q, sigma_h)
    of log_slip_probability): per sample and contact, as ``result``'s
    ``quality_contacts``.
    """
    fit = analysis.fit
    document = {
        'log': analysis.log.path,
        'experiment': analysis.experiment,
        'meta': analysis.log.meta,
        'tolerance_pct': analysis.tolerance_pct,
        'motion_start_s': analysis.motion_start,
        'first_slip_s': min((r.start for r in analysis.result.regions), default=None),
        'result': _jsonable(analysis.result),
        'joints': _jsonable(dict(zip(('q', 'qd', 'qdd'), fit(analysis.result.t)), spline_lam=fit.smoothing_lam,
                                     spline_error=fit.error, spline_bound=fit.bound)),
    }
    if probability is not None:
        document['slip_probability'] = _jsonable(dict(zip(('p', 'sigma_quality', 'sigma_h'), probability)))
    if comparison is not None:
        document['comparison'] = {
            'first_slip_since_start_s': comparison.first_slip,
            'predicted_since_start_s': _jsonable(comparison.predicted),
            'slip_within_observed': comparison.within_observed,
            'slip_at_object_loss': comparison.at_object_loss,
            'comment': comparison.comment,
            'thesis': comparison.observation.thesis,
        }
    return document
