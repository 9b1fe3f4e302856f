"""Calibration files: measurement CSVs in, the parameter file out (thesis Ch. 4).

This is the edge around ``slip_monitor.model.calibration``: units are
converted to SI here, and the parameter file is changed here and nowhere else.

A measurement file (documented in data/README.md)::

    # slip_monitor calibration measurements
    # experiment: force-displacement (4.1.3)
    displacement_mm,force_N
    1.000,0.2141

Each column is ``quantity_unit``; forces in ``N``, lengths in ``mm`` or ``m``.
A parameter file is updated by a ruamel.yaml round trip, so comments, order
and every other key survive, and written atomically after validation.
"""

import io
import os
import signal
import tempfile
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError as RuamelYAMLError
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.representer import RoundTripRepresenter
from ruamel.yaml.scalarstring import DoubleQuotedScalarString

from slip_monitor.logs.csv_table import TableFormatError, read_table, write_table
from slip_monitor.logs.joint_log import LENGTH_UNITS
from slip_monitor.logs.text_file import quoted
from slip_monitor.model.params import load_params, params_from_dict, ros_parameters
from slip_monitor.model.uncertainty import load_uncertainty, uncertainty_from_dict

FORCE_UNITS = {'N': 1.0}
# quantity -> (units, lowest allowed value, whether the bound itself is allowed)
QUANTITIES = {
    'load': (FORCE_UNITS, 0.0, True),
    'force': (FORCE_UNITS, 0.0, True),
    'slip_load': (FORCE_UNITS, 0.0, True),
    'normal': (FORCE_UNITS, 0.0, False),
    'displacement': (LENGTH_UNITS, 0.0, True),
    'gap': (LENGTH_UNITS, 0.0, False),
    'radius': (LENGTH_UNITS, 0.0, False),
}
OUR_SECTIONS = ('robot', 'gripper', 'object', 'friction')
PROVENANCE = 'calibrated from '
SIGNIFICANT_DIGITS = 8
# Signals that would otherwise end the program in the middle of replacing a parameter file.
DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class MeasurementFormatError(TableFormatError):
    """A malformed measurement file; the message starts with ``file:line:``."""


@dataclass(frozen=True)
class Measurements:
    """One measurement file in SI: values[quantity] (n,) [N or m], with the file line of each row."""

    values: dict
    lines: tuple
    meta: dict = field(default_factory=dict)
    path: str = ''


def _unit_names(quantity):
    return '/'.join(f'{quantity}_{unit}' for unit in QUANTITIES[quantity][0])


def _parse_header(path, lineno, header, wanted):
    """Column index -> (quantity, SI factor) for header columns such as ('gap_mm', 'slip_load_N')."""
    columns = {}
    for index, column in enumerate(header):
        quantity, _, unit = column.rpartition('_')
        if quantity not in wanted:
            if column in wanted:
                raise MeasurementFormatError(f'{path}:{lineno}: column {quoted(column)} has no unit; '
                                             f'expected {_unit_names(column)}')
            raise MeasurementFormatError(f'{path}:{lineno}: unknown column {quoted(column)}; expected '
                                         f'{", ".join(_unit_names(q) for q in wanted)}')
        units = QUANTITIES[quantity][0]
        if unit not in units:
            raise MeasurementFormatError(f'{path}:{lineno}: column {quoted(column)} has unknown unit {quoted(unit)}; '
                                         f'expected {_unit_names(quantity)}')
        if quantity in (q for q, _ in columns.values()):
            raise MeasurementFormatError(f'{path}:{lineno}: quantity {quantity!r} appears twice')
        columns[index] = (quantity, units[unit])
    return columns


def _in_si(path, lineno, values, columns):
    """One row's {quantity: value in SI}, each checked against its quantity's range."""
    row = {}
    for index, value in enumerate(values):
        quantity, factor = columns[index]
        _, lo, inclusive = QUANTITIES[quantity]
        if not np.isfinite(value) or value < lo or (value == lo and not inclusive):
            raise MeasurementFormatError(f'{path}:{lineno}: {quantity}={value:g}; expected a finite '
                                         f'{quantity} {">=" if inclusive else ">"} {lo:g}')
        row[quantity] = value * factor
    return row


def read_measurements(path, required, optional=(), increasing=()):
    """Read a calibration CSV into SI units.

    :param required: quantities that must have a column, e.g. ('displacement', 'force')
    :param optional: quantities that may have one
    :param increasing: quantities whose values must strictly increase down the file
    :return: Measurements; MeasurementFormatError naming file and line on anything malformed
    """
    table = read_table(path, MeasurementFormatError, ', '.join(map(_unit_names, required)),
                       'a calibration measurement CSV')
    path = table.path
    columns = _parse_header(path, table.header_line, table.columns, tuple(required) + tuple(optional))
    present = {quantity for quantity, _ in columns.values()}
    missing = [q for q in required if q not in present]
    if missing:
        raise MeasurementFormatError(f'{path}:{table.header_line}: missing column {_unit_names(missing[0])}')
    rows, numbers = [], []
    for lineno, values in table.numbers():
        row = _in_si(path, lineno, values, columns)
        for quantity in increasing:
            if rows and row[quantity] <= rows[-1][quantity]:
                raise MeasurementFormatError(
                    f'{path}:{lineno}: {quantity} does not increase ({row[quantity]:g} after '
                    f'{rows[-1][quantity]:g}, SI units); expected sorted, distinct values')
        rows.append(row)
        numbers.append(lineno)
    if not rows:
        raise MeasurementFormatError(f'{path}:{table.n_lines}: no measurements after the header')
    values = {quantity: np.array([row[quantity] for row in rows]) for quantity, _ in columns.values()}
    return Measurements(values=values, lines=tuple(numbers), meta=table.meta, path=path)


def write_measurements(path, columns, comments=(), decimals=4):
    """Write a calibration CSV: columns maps a header such as 'gap_mm' to (n,) values already in that unit.

    comments: header lines written after ``# `` (e.g. ``SYNTHETIC: ...``); fixed decimals make the file
    byte-for-byte reproducible.
    """
    names = list(columns)
    for name in names:
        quantity, _, unit = name.rpartition('_')
        if quantity not in QUANTITIES or unit not in QUANTITIES[quantity][0]:
            raise ValueError(f'write_measurements: column {name!r}; expected one of '
                             f'{", ".join(_unit_names(q) for q in QUANTITIES)}')
    table = np.column_stack([np.asarray(columns[name], dtype=float) for name in names])
    write_table(path, 'slip_monitor calibration measurements', comments, names, table, decimals)


# --- Parameter file ---------------------------------------------------------

def format_float(value):
    """A YAML float both YAML 1.2 (ruamel) and YAML 1.1 (PyYAML, load_params) read as a float.

    YAML 1.1 needs a dot in the mantissa and a sign on the exponent: 1e-05 would load as a string.
    """
    text = f'{value:.{SIGNIFICANT_DIGITS}g}'
    mantissa, e, exponent = text.partition('e')
    if '.' not in mantissa:
        mantissa += '.0'
    return mantissa + (f'e{exponent[0]}{int(exponent[1:])}' if e else '')


class _Representer(RoundTripRepresenter):
    """Round-trip representer that writes new floats with format_float (loaded ones keep their text)."""


_Representer.add_representer(
    float, lambda self, value: self.represent_scalar('tag:yaml.org,2002:float', format_float(value)))


def _round_trip_yaml():
    handler = YAML()
    handler.Representer = _Representer
    handler.width = 4096  # never re-wrap the file's long flow sequences
    return handler


def _annotate(section, key, note):
    """Put note on key's end-of-line comment, after the existing text, replacing an earlier note."""
    token = section.ca.items.get(key, [None, None, None, None])[2]
    if token is None:
        columns = [t[2].column for t in section.ca.items.values() if len(t) > 2 and t[2] is not None]
        section.yaml_add_eol_comment(f'# {note}', key, column=columns[0] if columns else None)
        return
    # The token also carries the full-line comments that follow the key; only its first line is ours.
    first, newline, rest = token.value.partition('\n')
    kept = first.split(PROVENANCE)[0].rstrip().rstrip(';').rstrip()
    token.value = (f'# {note}' if kept in ('', '#') else f'{kept}; {note}') + newline + rest


def _set(section, key, value):
    current = section.get(key)
    if isinstance(value, (list, tuple)) and isinstance(current, list):
        # The comment lines after a block sequence belong to its last item; they move to the new last item.
        trailing = current.ca.items.pop(len(current) - 1, None)
        current[:] = [float(v) for v in value]   # in place, so the sequence keeps its flow style
        current.ca.items.clear()
        if trailing is not None:
            current.ca.items[len(current) - 1] = trailing
    elif isinstance(value, (list, tuple)):
        section[key] = [float(v) for v in value]
    else:
        section[key] = float(value)


@contextmanager
def _signals_deferred(signals=DEFERRED_SIGNALS):
    """Hold back the given signals until the block is done, then deliver them with their own handling.

    So a Ctrl-C or a ``kill`` during the write ends the program after it, with
    the file replaced and no temporary file left. Signal handlers belong to
    the main thread: elsewhere the block runs unguarded.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = {}
    for signum in signals:
        handler = signal.getsignal(signum)
        if handler in (signal.SIG_IGN, None):
            continue  # ignored stays ignored (nohup); None: set outside Python, left alone
        previous[signum] = handler
        signal.signal(signum, lambda number, _frame: caught.append(number))
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(caught):
            signal.raise_signal(signum)


def _atomic_write(path, text):
    """Replace path by text so a reader sees the old file or the new one, never half of one.

    The temporary file beside it (``.<name>.*.tmp``) is removed on any
    exception, and SIGINT, SIGTERM and SIGHUP wait until the write is over,
    so only SIGKILL or a crash of the machine can leave one behind.
    """
    mode = path.stat().st_mode & 0o7777
    with _signals_deferred():
        handle, temp = tempfile.mkstemp(dir=path.parent, prefix=f'.{path.name}.', suffix='.tmp')
        try:
            with os.fdopen(handle, 'w') as stream:
                stream.write(text)
                stream.flush()
                os.fsync(stream.fileno())
            os.chmod(temp, mode)
            os.replace(temp, path)
        except BaseException:
            os.unlink(temp)
            raise


def _load_ours(path, handler):
    """(document, ros__parameters block) of a slip_monitor parameter file; one-line ValueError otherwise."""
    try:
        document = handler.load(path.read_text())
    except RuamelYAMLError as err:
        raise ValueError(f'{path}: not valid YAML ({" ".join(str(err).split())})') from None
    try:
        block = ros_parameters(document, path)
    except ValueError:
        block = None
    if block is None or not all(isinstance(block.get(s), dict) for s in OUR_SECTIONS):
        raise ValueError(f'{path}: not a slip_monitor parameter file (expected a ros__parameters block '
                         f'with sections {", ".join(OUR_SECTIONS)})')
    return document, block


def read_parameter_file(path):
    """The validated Params of a slip_monitor parameter file, refusing any other YAML in one line.

    Its uncertainty section, when it has one, must be valid too.
    """
    path = Path(path)
    _load_ours(path, _round_trip_yaml())
    try:
        params = load_params(path)
        load_uncertainty(path, params)
    except ValueError as err:
        raise ValueError(' '.join(str(err).split())) from None
    return params


def _flow(values):
    sequence = CommentedSeq(values)
    sequence.fa.set_flow_style()
    return sequence


def _uncertainty_group(group):
    """An uncertainty group (a dict as in the file) in the file's layout: flow lists, quoted strings."""
    return CommentedMap(
        (key, _flow([str(v) if key == 'keys' else float(v) for v in value]) if isinstance(value, (list, tuple))
         else DoubleQuotedScalarString(value) if isinstance(value, str) else value)
        for key, value in group.items())


def _set_uncertainty(block, updates, uncertainty):
    """Replace the groups of uncertainty ({group: dict}); drop a group that describes a value updated without it."""
    section = block.get('uncertainty')
    updated = {key.split('[')[0] for key in updates}
    if section is not None:
        for name in list(section):
            keys = section[name].get('keys', []) if isinstance(section[name], dict) else []
            if name not in uncertainty and any(str(key).split('[')[0] in updated for key in keys):
                del section[name]
    if uncertainty:
        if section is None:
            block['uncertainty'] = section = CommentedMap()
        for name, group in uncertainty.items():
            section[name] = _uncertainty_group(group)
    if section is not None and not section:
        del block['uncertainty']


def update_parameters(path, updates, note, uncertainty=None):
    """Set dotted keys (e.g. {'object.mass': 0.0802}) in a slip_monitor parameter file, in place.

    Comments and all other keys are kept; note (e.g. 'calibrated from FILE on DATE') goes on each
    updated key's comment. uncertainty: {group: dict} replaces those groups of the uncertainty
    section (slip_monitor.model.uncertainty); a group left describing an updated key is removed,
    as it no longer describes its value. The result must pass params_from_dict and
    uncertainty_from_dict as load_params and load_uncertainty read it, or the file is left
    untouched; it is replaced atomically.
    :return: the validated Params
    """
    path = Path(path)
    handler = _round_trip_yaml()
    document, block = _load_ours(path, handler)
    for dotted, value in updates.items():
        section_name, _, key = dotted.partition('.')
        section = block[section_name]
        _set(section, key, value)
        _annotate(section, key, note)
    _set_uncertainty(block, updates, uncertainty or {})
    stream = io.StringIO()  # nothing reaches the file before validation
    handler.dump(document, stream)
    text = stream.getvalue()
    try:
        raw = ros_parameters(yaml.safe_load(text), path)
        params = params_from_dict(raw)
        uncertainty_from_dict(raw, params)
    except ValueError as err:
        raise ValueError(f'{path}: not written, the result would be invalid: {err}') from None
    _atomic_write(path, text)
    return params
