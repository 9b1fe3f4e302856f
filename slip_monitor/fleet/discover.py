"""The logs under a fleet's paths: CSV joint logs and rosbag2 bags (folders with metadata.yaml, .mcap, .db3).

A folder holding ``metadata.yaml`` is one bag and is not searched further;
a ``.mcap`` / ``.db3`` file elsewhere is a bag of its own; every ``.csv``
file is taken as a joint log (one that is not is a row with its error).
A log's id is a hash of its resolved path, so the same log found twice,
or found again by a resumed run, is the same row.
"""

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

from slip_monitor.logs.bag import BAG_SUFFIXES, METADATA_FILE

CSV_SUFFIX = '.csv'
# Hex digits of the path hash kept as the log id: 64 bits, no collision in any fleet's lifetime.
ID_DIGITS = 16


@dataclass(frozen=True)
class FoundLog:
    """One log of the fleet: path (resolved); log_id: hash of it; kind: 'csv', 'bag' (folder), 'mcap' or 'db3'."""

    path: str
    log_id: str
    kind: str


def log_id(path):
    """The id of the log at path: the first ID_DIGITS hex digits of the SHA-256 of its resolved path."""
    return hashlib.sha256(str(Path(path).resolve()).encode()).hexdigest()[:ID_DIGITS]


def _found(path, kind):
    path = Path(path).resolve()
    return FoundLog(path=str(path), log_id=log_id(path), kind=kind)


def _walk(folder):
    """The logs in folder and below, in sorted order, bag folders taken whole."""
    if (folder / METADATA_FILE).is_file():
        yield _found(folder, 'bag')
        return
    for root, folders, files in os.walk(folder):
        root = Path(root)
        bags = sorted(name for name in folders if (root / name / METADATA_FILE).is_file())
        for name in bags:
            yield _found(root / name, 'bag')
        folders[:] = sorted(set(folders) - set(bags))
        for name in sorted(files):
            suffix = Path(name).suffix
            if suffix == CSV_SUFFIX:
                yield _found(root / name, 'csv')
            elif suffix in BAG_SUFFIXES:
                yield _found(root / name, suffix[1:])


def discover_logs(paths):
    """FoundLog of every log under paths (files or folders), each once, in the order found.

    Raises FileNotFoundError naming a path that does not exist.
    """
    found = {}
    for path in map(Path, paths):
        if not path.exists():
            raise FileNotFoundError(f'{path}: no such file or folder')
        if path.is_dir():
            logs = _walk(path)
        else:
            logs = [_found(path, 'csv' if path.suffix == CSV_SUFFIX else path.suffix.lstrip('.') or 'csv')]
        for log in logs:
            found.setdefault(log.log_id, log)
    return list(found.values())
