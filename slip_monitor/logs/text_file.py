"""Text files read for data, and pieces of them quoted in one-line errors, whatever the file holds.

A user may give any file where a CSV is expected: a binary, a bag's storage
file, a JSON report. :func:`read_text_lines` refuses what is not text by
name; :func:`quoted` and :func:`quoted_list` keep a message about a file's
content one short line.
"""

from pathlib import Path

# Longest piece of a file an error message quotes [characters]: a binary or foreign file stays one short line.
QUOTE_CHARS = 40
# Columns an error message lists at most.
QUOTE_COLUMNS = 10


def quoted(text, limit=QUOTE_CHARS):
    """The repr of text, cut to ``limit`` characters with the full length said, for one-line errors.

    >>> quoted('t_s'), quoted('x' * 100, limit=5)
    ("'t_s'", "'xxxxx'... (100 characters)")
    """
    if len(text) <= limit:
        return repr(text)
    return f'{text[:limit]!r}... ({len(text)} characters)'


def read_text_lines(path, expected, error=ValueError):
    """The lines of a text file, or ``error`` in one line (``file:0: ...``) for anything that is not one.

    expected: what the file should be, for the message (e.g. 'a CSV joint log'):
    a folder, an unreadable file, bytes that are not UTF-8 and binary data
    (NUL bytes) are each refused naming the file.
    """
    path = Path(path)
    if path.is_dir():
        raise error(f'{path}:0: a folder; expected {expected}')
    try:
        text = path.read_text()
    except UnicodeDecodeError as err:
        raise error(f'{path}:0: not a text file (byte {err.object[err.start]:#04x} at offset {err.start} is not '
                    f'UTF-8); expected {expected}') from None
    except OSError as err:
        raise error(f'{path}:0: cannot read ({err.strerror}); expected {expected}') from None
    if '\0' in text:
        raise error(f'{path}:0: binary data (NUL bytes); expected {expected}')
    return text.splitlines()


def quoted_list(names, limit=QUOTE_COLUMNS):
    """The names, each :func:`quoted`, at most ``limit`` of them with the full count said.

    >>> quoted_list(['a', 'b', 'c'], limit=2)
    "'a', 'b', ... (3 columns)"
    """
    shown = ', '.join(quoted(name) for name in names[:limit])
    return shown + (f', ... ({len(names)} columns)' if len(names) > limit else '')
