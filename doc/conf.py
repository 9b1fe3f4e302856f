"""Sphinx configuration of the slip_monitor manual, in the rosdoc2 layout (doc/conf.py, MyST Markdown pages).

Build: ``python -m sphinx -W -b html doc OUT`` (test/test_docs.py does, with
warnings as errors). No extension downloads anything: MyST for the pages and
the local ``slip_tables`` (doc/_ext), which writes the parameter tables from
the code and files that declare the parameters.
"""

import sys
from pathlib import Path

DOC = Path(__file__).resolve().parent
sys.path.insert(0, str(DOC / '_ext'))
# The package itself: installed (colcon, the venv) or, failing that, the source tree next to doc/.
sys.path.append(str(DOC.parent))

project = 'slip_monitor'
author = 'slip_monitor developers'
copyright = '2026, slip_monitor developers'
extensions = ['myst_parser', 'slip_tables']
source_suffix = {'.md': 'markdown'}
root_doc = 'index'
exclude_patterns = ['_build', '_ext', '_scripts']
myst_heading_anchors = 3
html_theme = 'alabaster'
html_static_path = []
