"""What calibration knows about the parameters: the ``uncertainty`` section of a parameter file.

Each calibration step (thesis 4.1.2, 4.1.3, 4.2.1, 4.2.2) writes one group,
named for the step, holding the covariance of the values it fitted::

    uncertainty:
      contact_radius:
        keys: [friction.contact_radius_c, friction.contact_radius_gamma]
        values: [8.8458815e-3, 0.3013398]       # the fitted values it describes
        covariance: [c_c, c_g, c_g, g_g]        # row-major len(keys) x len(keys), the keys' units squared
        method: least_squares                   # least_squares | bootstrap
        samples: 20                             # measurements, or bootstrap resamples
        source: data/calibration/contact_radius.csv (SYNTHETIC)
        date: '2026-12-22'

Groups are independent of one another (separate experiments); a key that
no group names is known exactly. A file without the section means "no
uncertainty known", the :data:`NO_UNCERTAINTY` below.
"""

import datetime
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from slip_monitor.model.params import check_choice, check_names, check_vector, load_params, ros_parameters

GROUPS = ('mass', 'force_poly', 'friction', 'contact_radius')
METHODS = ('least_squares', 'bootstrap')
SCALAR_KEYS = ('object.mass', 'friction.mu', 'friction.contact_radius_c', 'friction.contact_radius_gamma')
GROUP_KEYS = ('keys', 'values', 'covariance', 'method', 'samples', 'source', 'date')
# Round-off a symmetric positive semidefinite covariance may carry, relative to its largest diagonal entry.
SYMMETRY_TOL = 1e-9


def force_poly_key(i):
    """The dotted key of coefficient i of object.force_poly (highest power first)."""
    return f'object.force_poly[{i}]'


def parameter_value(params, key):
    """The value of a dotted key (SCALAR_KEYS or object.force_poly[i]) in Params."""
    if key.startswith('object.force_poly['):
        return params.object.force_poly[int(key[len('object.force_poly['):-1])]
    section, _, name = key.partition('.')
    return getattr(getattr(params, section), name)


def _known_key(prefix, key, params):
    if key in SCALAR_KEYS:
        return
    n = len(params.object.force_poly)
    if key not in {force_poly_key(i) for i in range(n)}:
        raise ValueError(f'{prefix}={key!r}; expected one of {", ".join(SCALAR_KEYS)} or '
                         f'object.force_poly[0..{n - 1}]')


@dataclass(frozen=True)
class CovarianceGroup:
    """One calibration step's covariance of its fitted values; covariance (n, n) in the keys' units squared."""

    name: str
    keys: tuple
    values: tuple
    covariance: tuple   # row-major, n * n
    method: str
    samples: int
    source: str
    date: str

    @property
    def matrix(self):
        """(n, n) covariance."""
        return np.array(self.covariance).reshape(len(self.keys), len(self.keys))

    @property
    def stderr(self):
        """(n,) standard errors, in the keys' units."""
        return np.sqrt(np.diag(self.matrix))


@dataclass(frozen=True)
class Uncertainty:
    """The uncertainty section: CovarianceGroup per calibration step; empty when none is known."""

    groups: tuple = ()

    @property
    def known(self):
        return bool(self.groups)

    def covariance(self, keys):
        """(n, n) covariance over keys (dotted), zero across groups and for keys no group names."""
        index = {key: i for i, key in enumerate(keys)}
        out = np.zeros((len(keys), len(keys)))
        for group in self.groups:
            rows = [index.get(key) for key in group.keys]
            matrix = group.matrix
            for a, i in enumerate(rows):
                for b, j in enumerate(rows):
                    if i is not None and j is not None:
                        out[i, j] = matrix[a, b]
        return out

    def group(self, name):
        """The group called name, or None."""
        return next((g for g in self.groups if g.name == name), None)


NO_UNCERTAINTY = Uncertainty()


def _string(key, value):
    if isinstance(value, datetime.date):  # an unquoted date in YAML 1.1
        return value.isoformat()
    if not isinstance(value, str) or not value:
        raise ValueError(f'{key}={value!r}; expected a non-empty string')
    return value


def covariance_group(name, raw, params):
    """Validate one group of the section (a dict as in the file) against params: CovarianceGroup."""
    prefix = f'uncertainty.{name}'
    check_choice('uncertainty group', name, GROUPS)
    if not isinstance(raw, dict):
        raise ValueError(f'{prefix}={raw!r}; expected a mapping with keys {", ".join(GROUP_KEYS)}')
    unknown = sorted(set(raw) - set(GROUP_KEYS))
    if unknown:
        raise ValueError(f'{prefix}.{unknown[0]} is not a known key; expected one of {", ".join(GROUP_KEYS)}')
    missing = [key for key in GROUP_KEYS if key not in raw]
    if missing:
        raise ValueError(f'{prefix}.{missing[0]} is missing')
    keys = check_names(f'{prefix}.keys', raw['keys'])
    if len(set(keys)) != len(keys):
        raise ValueError(f'{prefix}.keys={list(keys)}; expected each key once')
    for i, key in enumerate(keys):
        _known_key(f'{prefix}.keys[{i}]', key, params)
    n = len(keys)
    values = check_vector(f'{prefix}.values', raw['values'], n)
    for i, (key, value) in enumerate(zip(keys, values, strict=True)):
        current = parameter_value(params, key)
        # The file's own digits (format_float keeps 8): a hand edit of the value leaves this behind.
        if not math.isclose(value, current, rel_tol=1e-7, abs_tol=0.0):
            raise ValueError(f'{prefix}.values[{i}]={value!r} but {key}={current!r}; expected the value the '
                             f'covariance describes (recalibrate, or remove {prefix})')
    covariance = np.array(check_vector(f'{prefix}.covariance', raw['covariance'], n * n)).reshape(n, n)
    scale = float(np.max(np.abs(np.diag(covariance)))) if n else 0.0
    if np.any(np.diag(covariance) < 0.0):
        i = int(np.flatnonzero(np.diag(covariance) < 0.0)[0])
        raise ValueError(f'{prefix}.covariance[{i * n + i}]={float(covariance[i, i])!r}; expected a variance >= 0')
    asymmetric = np.abs(covariance - covariance.T) > SYMMETRY_TOL * scale
    if asymmetric.any():
        i, j = map(int, np.argwhere(asymmetric)[0])
        raise ValueError(f'{prefix}.covariance[{i * n + j}]={float(covariance[i, j])!r} and [{j * n + i}]='
                         f'{float(covariance[j, i])!r}; expected a symmetric matrix')
    lowest = float(np.linalg.eigvalsh(covariance).min()) if n else 0.0
    if lowest < -SYMMETRY_TOL * scale:
        raise ValueError(f'{prefix}.covariance has eigenvalue {lowest:g}; expected a positive semidefinite matrix')
    samples = raw['samples']
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ValueError(f'{prefix}.samples={samples!r}; expected an integer >= 1')
    return CovarianceGroup(name=name, keys=keys, values=values,
                           covariance=tuple(float(v) for v in covariance.ravel()),
                           method=check_choice(f'{prefix}.method', raw['method'], METHODS), samples=samples,
                           source=_string(f'{prefix}.source', raw['source']),
                           date=_string(f'{prefix}.date', raw['date']))


def uncertainty_from_dict(raw, params):
    """The uncertainty section of a ros__parameters mapping (None or absent: NO_UNCERTAINTY), checked against params.

    Errors name the dotted key, the value and what is expected.
    """
    section = raw.get('uncertainty') if isinstance(raw, dict) else None
    if section is None:
        return NO_UNCERTAINTY
    if not isinstance(section, dict):
        raise ValueError(f'uncertainty={section!r}; expected a mapping of groups {", ".join(GROUPS)}')
    groups = tuple(covariance_group(name, section[name], params) for name in GROUPS if name in section)
    unknown = sorted(set(section) - set(GROUPS))
    if unknown:
        raise ValueError(f'uncertainty.{unknown[0]} is not a known group; expected one of {", ".join(GROUPS)}')
    seen = {}
    for group in groups:
        for key in group.keys:
            if key in seen:
                raise ValueError(f'uncertainty.{group.name}.keys names {key}, as uncertainty.{seen[key]} does; '
                                 'expected each key in one group')
            seen[key] = group.name
    return Uncertainty(groups=groups)


def load_uncertainty(path, params=None):
    """The validated Uncertainty of a parameter file (params: its Params, loaded when not given)."""
    path = Path(path)
    params = load_params(path) if params is None else params
    try:
        return uncertainty_from_dict(ros_parameters(yaml.safe_load(path.read_text()), path), params)
    except ValueError as err:
        raise ValueError(f'{path}: {err}') from None
