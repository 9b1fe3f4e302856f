"""The examples in the docstrings of slip_monitor (outside model/) and msg_bridge run and print what they show."""

import doctest
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# The model's own examples are checked with the model.
SKIP = (ROOT / 'slip_monitor' / 'model',)


def _modules_with_examples():
    for package in ('slip_monitor', 'msg_bridge'):
        for path in sorted((ROOT / package).rglob('*.py')):
            if not any(path.is_relative_to(skip) for skip in SKIP) and '>>>' in path.read_text():
                yield '.'.join(path.relative_to(ROOT).with_suffix('').parts).removesuffix('.__init__')


MODULES = list(_modules_with_examples())


def test_there_are_examples_to_run():
    assert {'slip_monitor.logs.csv_table', 'slip_monitor.logs.resample', 'slip_monitor.report.plots'} <= set(MODULES)


@pytest.mark.parametrize('name', MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS, verbose=False)
    assert result.attempted > 0
    assert result.failed == 0, f'{name}: {result.failed} of {result.attempted} examples failed (output above)'
