"""The package's CSV data format, read and written for joint logs and calibration measurements alike.

A file is ``#`` lines, a header row naming the columns, and rows of numbers::

    # slip_monitor joint log
    # experiment: UD-5
    t_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,q7_mm
    0.000000,0.000000,0.000000,0.000000,0.000000,0.000000,0.000000,45.700000

``# key: value`` lines before the header are metadata; other ``#`` lines and
blank lines are skipped; a file that is no text at all is refused by
slip_monitor.logs.text_file. What the columns mean, their units and their ranges
is the business of the reader of each kind of file (slip_monitor.logs.joint_log,
slip_monitor.calibration.files); this module splits the file and parses the
numbers, naming the file and line of anything malformed.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slip_monitor.logs.text_file import quoted, read_text_lines


class TableFormatError(ValueError):
    """A malformed data file; the message starts with ``file:line:``."""


@dataclass(frozen=True)
class Table:
    """A data file split into its parts.

    meta: the ``key: value`` lines before the header; columns: the header's
    names, stripped; header_line, and the first item of each of rows
    ((line, text), ...), are 1-based file lines; n_lines: lines in the file;
    error: the TableFormatError subclass raised for this kind of file.
    """

    path: str
    meta: dict
    columns: tuple
    header_line: int
    rows: tuple
    n_lines: int
    error: type = TableFormatError

    def numbers(self):
        """(line, [value, ...]) of every row in file order, one float per column.

        Raises ``error`` naming file and line for a row with the wrong number of
        cells or a cell that is not a number. Non-finite values pass: what a
        column accepts is the caller's to check.
        """
        for lineno, text in self.rows:
            cells = text.split(',')
            if len(cells) != len(self.columns):
                raise self.error(f'{self.path}:{lineno}: {len(cells)} cells; expected {len(self.columns)}')
            values = []
            for cell in cells:
                try:
                    values.append(float(cell))
                except ValueError:
                    raise self.error(f'{self.path}:{lineno}: {quoted(cell.strip())} is not a number') from None
            yield lineno, values


def read_table(path, error=TableFormatError, header_hint='', expected='a CSV data file'):
    r"""Split the data file at path into metadata, header and rows (:class:`Table`).

    error: the TableFormatError subclass to raise, naming the file and line,
    when the file is no text file (``expected`` says what it should be, see
    slip_monitor.logs.text_file) or has no header row (``header_hint`` says
    what one looks like).

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = Path(folder) / 'x.csv'
    ...     _ = path.write_text("# title\n# unit: mm\n\ngap_mm,slip_load_N\n45.0,0.5\n# note\n46.0,0.25\n")
    ...     table = read_table(path)
    >>> table.meta, table.columns, table.header_line, list(table.numbers())
    ({'unit': 'mm'}, ('gap_mm', 'slip_load_N'), 4, [(5, [45.0, 0.5]), (7, [46.0, 0.25])])
    """
    path = Path(path)
    lines = read_text_lines(path, expected, error)
    meta, header, rows = {}, None, []
    for lineno, line in enumerate(lines, start=1):
        if line.startswith('#'):
            if header is None:
                meta.update(_meta_entry(line))
        elif not line.strip():
            continue
        elif header is None:
            header = (lineno, tuple(c.strip() for c in line.split(',')))
        else:
            rows.append((lineno, line))
    if header is None:
        raise error(f'{path}:{len(lines)}: no header row ({header_hint})')
    return Table(path=str(path), meta=meta, columns=header[1], header_line=header[0], rows=tuple(rows),
                 n_lines=len(lines), error=error)


def _meta_entry(line):
    """{key: value} of a ``# key: value`` line, {} for another ``#`` line."""
    key, sep, value = line[1:].partition(':')
    return {key.strip(): value.strip()} if sep else {}


def read_table_meta(path):
    """The ``# key: value`` metadata before the header of the data file at path, reading no further: {str: str}.

    Undecodable bytes are replaced: what the file holds is :func:`read_table`'s to judge.
    """
    meta = {}
    with open(path, encoding='utf-8', errors='replace') as file:
        for line in file:
            if line.startswith('#'):
                meta.update(_meta_entry(line.rstrip('\n')))
            elif line.strip():
                break
    return meta


def write_table(path, title, comments, columns, values, decimals):
    """Write a data file: ``# title``, ``# comment`` lines, the header of columns, values (n, len(columns)).

    Fixed ``decimals`` after the point make the file byte-for-byte reproducible.
    """
    lines = [f'# {title}', *(f'# {line}' for line in comments), ','.join(columns)]
    fmt = f'{{:.{decimals}f}}'
    lines += [','.join(fmt.format(v) for v in row) for row in np.asarray(values, dtype=float)]
    Path(path).write_text('\n'.join(lines) + '\n')
