"""Static checks: ruff over the package, tests, benchmarks and the manual's extension and scripts."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.lint
def test_ruff_clean():
    result = subprocess.run(
        [sys.executable, '-m', 'ruff', 'check', '--no-cache', 'slip_monitor', 'msg_bridge', 'test', 'bench', 'launch',
         'doc'],
        cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.lint
def test_package_xml_is_format_3():
    import xml.etree.ElementTree as ET
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.get('format') == '3'
    assert root.findtext('name') == 'slip_monitor'
    assert root.find('export/build_type').text == 'ament_python'
