"""Joint logs as CSV, the format shared by replay, offline analysis and data generators.

Documented in data/README.md; the file layout (metadata, header, rows) is
slip_monitor.logs.csv_table's.

This is an edge of the package: the IRC5 logs degrees and millimetres, the
model takes radians and metres, and the conversion happens here.

    # slip_monitor joint log
    # experiment: UD-5
    # source: synthetic reconstruction, not a measurement
    t_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,q7_mm
    0.000,0.0,0.0,0.0,0.0,0.0,0.0,45.70

``# key: value`` lines before the header are metadata. Column units come from
the name suffix (``_s``; ``_deg`` or ``_rad``; ``_mm`` or ``_m``); the finger
gap column may be left out when a ``finger_gap_mm`` (or ``finger_gap_m``)
metadata line gives a constant gap.
"""

from dataclasses import dataclass, field

import numpy as np

from slip_monitor.logs.csv_table import TableFormatError, read_table, write_table
from slip_monitor.logs.text_file import quoted, quoted_list

N_ARM_JOINTS = 6
ANGLE_UNITS = {'deg': np.pi / 180.0, 'rad': 1.0}
LENGTH_UNITS = {'mm': 1e-3, 'm': 1.0}
ARM_COLUMNS = tuple(f'q{i}' for i in range(1, N_ARM_JOINTS + 1))
GAP_COLUMN = 'q7'


class LogFormatError(TableFormatError):
    """A malformed joint log; the message starts with ``file:line:``."""


@dataclass(frozen=True)
class JointLog:
    """A joint log in SI: t (T,) [s], q (T, 7) [rad x6, m]."""

    t: np.ndarray
    q: np.ndarray
    meta: dict = field(default_factory=dict)
    path: str = ''


def _split_unit(path, lineno, column, units, default):
    name, _, unit = column.rpartition('_')
    if not name:
        if default is None:
            raise LogFormatError(f'{path}:{lineno}: column {quoted(column)} has no unit suffix '
                                 f'({"/".join(units)}) and none was given')
        return column, default
    if unit not in units:
        raise LogFormatError(f'{path}:{lineno}: column {quoted(column)} has unknown unit {quoted(unit)}; '
                             f'expected one of {", ".join(units)}')
    return name, unit


def read_joint_log(path, angle_unit=None, length_unit=None):
    """Read a CSV joint log into SI units.

    angle_unit, length_unit: 'deg'/'rad' and 'mm'/'m' for columns that carry
    no unit suffix (a suffix in the file always wins).
    Raises LogFormatError naming the file and line on anything malformed.
    """
    table = read_table(path, LogFormatError, 't_s,q1_deg,...', 'a CSV joint log')
    path, meta, header_line, columns = table.path, table.meta, table.header_line, table.columns
    scale = {}
    for column in columns:
        if column.startswith('t'):
            name, unit = _split_unit(path, header_line, column, {'s': 1.0}, 's')
            factor = 1.0
        elif column.startswith(GAP_COLUMN):
            name, unit = _split_unit(path, header_line, column, LENGTH_UNITS, length_unit)
            factor = LENGTH_UNITS[unit]
        else:
            name, unit = _split_unit(path, header_line, column, ANGLE_UNITS, angle_unit)
            factor = ANGLE_UNITS[unit]
        if name in scale:
            raise LogFormatError(f'{path}:{header_line}: column {quoted(name)} appears twice')
        scale[name] = (len(scale), factor)
    for needed in ('t',) + ARM_COLUMNS:
        if needed not in scale:
            raise LogFormatError(f'{path}:{header_line}: missing column {needed!r} (have {quoted_list(columns)})')
    gap = None
    if GAP_COLUMN not in scale:
        for unit, factor in LENGTH_UNITS.items():
            if f'finger_gap_{unit}' in meta:
                try:
                    gap = float(meta[f'finger_gap_{unit}']) * factor
                except ValueError:
                    raise LogFormatError(f'{path}:1: finger_gap_{unit}={quoted(meta[f"finger_gap_{unit}"])} '
                                         'is not a number') from None
        if gap is None:
            raise LogFormatError(f'{path}:{header_line}: no {GAP_COLUMN} column and no '
                                 'finger_gap_mm metadata line')

    time = scale['t'][0]
    rows = []
    for lineno, values in table.numbers():
        if not np.all(np.isfinite(values)):
            raise LogFormatError(f'{path}:{lineno}: non-finite value')
        if rows and values[time] <= rows[-1][time]:
            raise LogFormatError(f'{path}:{lineno}: time {values[time]} does not increase '
                                 f'(previous {rows[-1][time]})')
        rows.append(values)
    if not rows:
        raise LogFormatError(f'{path}:{table.n_lines}: no samples after the header')
    data = np.asarray(rows)
    q = np.empty((len(rows), N_ARM_JOINTS + 1))
    for j, name in enumerate(ARM_COLUMNS):
        index, factor = scale[name]
        q[:, j] = data[:, index] * factor
    if gap is None:
        index, factor = scale[GAP_COLUMN]
        q[:, N_ARM_JOINTS] = data[:, index] * factor
    else:
        q[:, N_ARM_JOINTS] = gap
    return JointLog(t=data[:, time].copy(), q=q, meta=meta, path=path)


def write_joint_log(path, t, q, meta=None, angle_unit='deg', length_unit='mm', decimals=6):
    """Write t (T,) [s] and q (T, 7) [rad x6, m] as a CSV joint log.

    meta: ordered ``key: value`` lines for the header. Values are written in
    angle_unit / length_unit with ``decimals`` digits after the point, so the
    file is byte-for-byte reproducible.
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1 or q.shape != (t.size, N_ARM_JOINTS + 1):
        raise ValueError(f'write_joint_log: t.shape={t.shape}, q.shape={q.shape}; '
                         f'expected (T,) and (T, {N_ARM_JOINTS + 1})')
    if angle_unit not in ANGLE_UNITS or length_unit not in LENGTH_UNITS:
        raise ValueError(f'write_joint_log: angle_unit={angle_unit!r}, length_unit={length_unit!r}; '
                         f'expected {"/".join(ANGLE_UNITS)} and {"/".join(LENGTH_UNITS)}')
    values = np.column_stack([t, q[:, :N_ARM_JOINTS] / ANGLE_UNITS[angle_unit],
                              q[:, N_ARM_JOINTS] / LENGTH_UNITS[length_unit]])
    header = ['t_s'] + [f'{c}_{angle_unit}' for c in ARM_COLUMNS] + [f'{GAP_COLUMN}_{length_unit}']
    write_table(path, 'slip_monitor joint log', [f'{key}: {value}' for key, value in (meta or {}).items()],
                header, values, decimals)
