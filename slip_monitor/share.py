"""Where the package's files are: share/slip_monitor (config/, data/, launch/) and its executables.

One answer for both ways the package runs:

- development (a clone, the editable install in .venv, ``colcon build
  --symlink-install``): the source tree, whose config/, data/ and launch/
  the share directory mirrors;
- installed (``colcon build``, a ROS package): ``share/slip_monitor`` as
  ament_index_python finds it on AMENT_PREFIX_PATH, or beside the installed
  modules when no workspace is sourced.

The installed tree is read-only to the package: whatever it writes goes to
the current directory or a path the user gives.
"""

import functools
import shutil
import sysconfig
from pathlib import Path

PACKAGE = 'slip_monitor'
SOURCE_ROOT = Path(__file__).resolve().parents[1]
# site-packages/slip_monitor/share.py -> <prefix>: lib/python3.X/site-packages/slip_monitor
PREFIX_DEPTH = 4


def _ament_prefix():
    """The install prefix ament_index_python finds for the package, or None (no index, not sourced)."""
    try:
        from ament_index_python.packages import get_package_prefix
        return Path(get_package_prefix(PACKAGE))
    except (ImportError, LookupError, OSError):  # not installed / not on the index / AMENT_PREFIX_PATH unset
        return None


@functools.cache
def share_dir():
    """The folder holding package.xml, config/, data/ and launch/: the source tree or share/slip_monitor."""
    if (SOURCE_ROOT / 'package.xml').is_file():
        return SOURCE_ROOT
    prefix = _ament_prefix() or Path(__file__).resolve().parents[PREFIX_DEPTH]
    return prefix / 'share' / PACKAGE


def share_path(*parts):
    """A file or folder of the package's data: ``share_path('data', 'experiments')``, ``share_path('config')``."""
    return share_dir().joinpath(*parts)


def executable(name):
    """Path of one of the package's executables.

    lib/slip_monitor of a sourced install (AMENT_PREFIX_PATH), else the name
    on PATH, else in the running Python's scripts folder (a venv's bin, where
    pip puts them, for ``.venv/bin/python`` run without the venv on PATH).
    """
    prefix = _ament_prefix()
    if prefix is not None and (prefix / 'lib' / PACKAGE / name).is_file():
        return str(prefix / 'lib' / PACKAGE / name)
    found = shutil.which(name) or shutil.which(name, path=sysconfig.get_path('scripts'))
    if found is None:
        raise FileNotFoundError(f'{name}: not in lib/{PACKAGE} of a sourced install (AMENT_PREFIX_PATH), '
                                f'on PATH or in {sysconfig.get_path("scripts")}')
    return found
