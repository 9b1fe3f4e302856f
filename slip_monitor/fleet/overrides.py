"""Per-log settings from a log's own metadata: a bag's rosbag2 ``custom_data``, a CSV log's ``# key: value`` lines.

The fleet command's options apply to every log; these keys, where a log
has them, apply to that log instead (doc/fleet.md, "Per-log metadata"):

- ``robot``, ``cell``: labels copied into the tables;
- ``params``: its parameter file: an absolute path, a path relative to the
  folder holding the log (a bag folder's parent), or a file of the
  package's ``config/`` (a preset, e.g. ``irb140_pg70_ball.yaml``);
- ``tolerance_pct``, ``step_s``, ``mode``: as analyze's options;
- bags only: ``topic``, ``joint_names`` (comma-separated, one per arm joint),
  ``gripper_joint`` and ``finger_gap_mm`` (a CSV log's finger_gap_mm line
  keeps its own meaning: the gap when there is no q7 column).

``experiment``, ``motion`` and ``motion_start_s`` are read by the analysis
itself, as for ``slip-monitor analyze``.
"""

import math
from dataclasses import replace
from pathlib import Path

from slip_monitor.logs.bag import read_custom_data
from slip_monitor.logs.csv_table import read_table_meta
from slip_monitor.logs.motion_log import parse_joint_names
from slip_monitor.model.analysis import MODES
from slip_monitor.share import share_path

LABEL_KEYS = ('robot', 'cell')
BAG_ONLY_KEYS = ('topic', 'joint_names', 'gripper_joint', 'finger_gap_mm')


def log_metadata(found):
    """The metadata of a FoundLog, read without reading its samples: {str: str}."""
    return read_table_meta(found.path) if found.kind == 'csv' else read_custom_data(found.path)


def _number(meta, key, where):
    text = meta[key]
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f'{where}: metadata {key}={text!r} is not a number') from None
    if not math.isfinite(value) or value < 0:
        raise ValueError(f'{where}: metadata {key}={text!r}; expected a finite number >= 0')
    return value


def params_file(meta, found, default):
    """The parameter file for a log: its ``params`` metadata resolved (module docstring), else default."""
    name = meta.get('params')
    if not name:
        return Path(default)
    candidates = [Path(name)] if Path(name).is_absolute() else [Path(found.path).parent / name,
                                                                 share_path('config', name)]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    tried = ', '.join(str(c) for c in candidates)
    raise FileNotFoundError(f'{found.path}: metadata params={name!r}: no such parameter file (looked for {tried})')


def log_options(meta, found, options):
    """The LogOptions options with the overrides in a log's metadata applied."""
    changes = {}
    if 'tolerance_pct' in meta:
        changes['tolerance_pct'] = _number(meta, 'tolerance_pct', found.path)
    if 'step_s' in meta:
        changes['step'] = _number(meta, 'step_s', found.path)
    if 'mode' in meta:
        if meta['mode'] not in MODES:
            raise ValueError(f'{found.path}: metadata mode={meta["mode"]!r}; expected one of {", ".join(MODES)}')
        changes['mode'] = meta['mode']
    if found.kind != 'csv':
        for key in ('topic', 'gripper_joint'):
            if key in meta:
                changes[key] = meta[key]
        if 'joint_names' in meta:
            changes['joint_names'] = parse_joint_names(meta['joint_names'], f'{found.path}: metadata joint_names')
        if 'finger_gap_mm' in meta:
            changes['finger_gap_mm'] = _number(meta, 'finger_gap_mm', found.path)
    return replace(options, **changes)
