"""The examples in the docstrings of slip_monitor (the model too) and msg_bridge run and print what they show.

Run from here rather than by pytest's --doctest-modules, which would collect the
source files themselves: in a colcon workspace the package is imported from
install/, and the source copies would clash with it.
"""

import doctest
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _modules_with_examples():
    for package in ('slip_monitor', 'msg_bridge'):
        for path in sorted((ROOT / package).rglob('*.py')):
            if '>>>' in path.read_text():
                yield '.'.join(path.relative_to(ROOT).with_suffix('').parts).removesuffix('.__init__')


MODULES = list(_modules_with_examples())


def test_there_are_examples_to_run():
    assert {'slip_monitor.logs.csv_table', 'slip_monitor.logs.resample', 'slip_monitor.report.plots',
            'slip_monitor.model.friction'} <= set(MODULES)


@pytest.mark.parametrize('name', MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS, verbose=False)
    assert result.attempted > 0
    assert result.failed == 0, f'{name}: {result.failed} of {result.attempted} examples failed (output above)'
