"""The package as ROS installs it: declared dependencies, installed files, and where they are found.

The rosdep keys are checked against a table written from ros/rosdistro
(jazzy/distribution.yaml, rosdep/base.yaml and rosdep/python.yaml), not
against package.xml's own word: a key that is not in the table would make
``rosdep install --from-paths src`` fail on a Jazzy machine. Under
tools/colcon-test (SLIP_MONITOR_INSTALL_PREFIX set) the same tests check
the install tree: modules, executables, data and launch files.
"""

import ast
import os
import runpy
import shutil
import subprocess
import sys
import sysconfig
import xml.etree.ElementTree as ET
from pathlib import Path
from unittest import mock

import pytest

import slip_monitor
from slip_monitor.share import executable, share_dir, share_path

ROOT = Path(__file__).resolve().parents[1]
INSTALL_PREFIX = os.environ.get('SLIP_MONITOR_INSTALL_PREFIX')

# Keys that rosdep resolves on Jazzy / Ubuntu 24.04 (ros/rosdistro, August 2026): ROS packages of
# the Jazzy distribution, and rosdep's own keys (-pip ones install with pip).
ROS_PACKAGES = {'rclpy', 'ament_index_python', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs', 'sensor_msgs',
                'geometry_msgs', 'diagnostic_msgs', 'visualization_msgs', 'rosgraph_msgs', 'trajectory_msgs',
                'launch', 'launch_ros', 'pinocchio'}
ROSDEP_KEYS = {'python3-numpy', 'python3-numba', 'python3-scipy', 'python3-yaml', 'python3-ruamel.yaml',
               'python3-matplotlib', 'python3-pil', 'python3-protobuf', 'python3-tqdm', 'python3-pytest',
               'python3-hypothesis', 'python3-rosbags-pip', 'python3-ruff-pip', 'python3-toppra-pip',
               'python3-mujoco-pip', 'python3-pytest-xdist'}
# Top-level import name -> its rosdep key.
IMPORT_KEYS = {name: name for name in ROS_PACKAGES} | {
    'numpy': 'python3-numpy', 'numba': 'python3-numba', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
    'ruamel': 'python3-ruamel.yaml',
    'matplotlib': 'python3-matplotlib', 'PIL': 'python3-pil', 'google': 'python3-protobuf', 'tqdm': 'python3-tqdm',
    'pytest': 'python3-pytest', 'hypothesis': 'python3-hypothesis', 'rosbags': 'python3-rosbags-pip',
    'toppra': 'python3-toppra-pip', 'mujoco': 'python3-mujoco-pip'}
# No rosdep key: optional, imported only where used, installable as setup.py extras.
OPTIONAL = {'osqp': 'osqp', 'ruckig': 'experiments'}
# Where the package's code is (exec_depend) and where only tests and benchmarks are (test_depend suffices).
PACKAGE_CODE = ('slip_monitor', 'msg_bridge', 'launch')
TEST_CODE = ('test', 'bench', 'data')
# The test and bench scripts import each other's modules by name (their folder is on sys.path when they run),
# and test_docs.py the manual's table generator (doc/_ext).
FIRST_PARTY = {'slip_monitor', 'msg_bridge'} | {path.stem for folder in ('test', 'bench', 'doc/_ext')
                                                for path in (ROOT / folder).glob('*.py')}
INSTALLED_FOLDERS = ('config', 'data', 'launch', 'urdf', 'layouts')


def _dependencies(*tags):
    root = ET.parse(ROOT / 'package.xml').getroot()
    return {element.text.strip() for tag in tags for element in root.iter(tag)}


def setup_arguments():
    """The keyword arguments setup.py passes to setuptools.setup, as it runs from the source tree."""
    with mock.patch('setuptools.setup') as setup:
        cwd = os.getcwd()
        os.chdir(ROOT)
        try:
            runpy.run_path(str(ROOT / 'setup.py'))
        finally:
            os.chdir(cwd)
    return setup.call_args.kwargs


def _third_party_imports(folders):
    """{top-level module: first file importing it} over the .py files of folders."""
    found = {}
    for folder in folders:
        for path in sorted((ROOT / folder).rglob('*.py')):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    top = name.split('.')[0]
                    if top not in sys.stdlib_module_names and top not in FIRST_PARTY:
                        found.setdefault(top, path.relative_to(ROOT))
    return found


@pytest.mark.lint
def test_every_dependency_is_a_rosdep_key_of_jazzy():
    unknown = _dependencies('depend', 'exec_depend', 'build_depend', 'test_depend') - ROS_PACKAGES - ROSDEP_KEYS
    assert not unknown, f'package.xml: {sorted(unknown)} are not rosdep keys on Jazzy; make them optional instead'


@pytest.mark.lint
@pytest.mark.parametrize('folders, tags', [(PACKAGE_CODE, ('depend', 'exec_depend')),
                                           (TEST_CODE, ('depend', 'exec_depend', 'test_depend'))],
                         ids=['package', 'tests'])
def test_every_import_is_declared(folders, tags):
    declared = _dependencies(*tags)
    extras = setup_arguments()['extras_require']
    missing = []
    for module, where in _third_party_imports(folders).items():
        if module in OPTIONAL:
            if module not in extras[OPTIONAL[module]]:
                missing.append(f'{module} ({where}): not in setup.py extras_require[{OPTIONAL[module]!r}]')
        elif IMPORT_KEYS.get(module) not in declared:
            missing.append(f'{module} ({where}): rosdep key {IMPORT_KEYS.get(module, "unknown")} not declared')
    assert not missing, 'undeclared imports: ' + '; '.join(missing)


@pytest.mark.lint
def test_tools_the_tests_run_are_declared():
    # ruff runs as a program (test_lint.py); colcon runs pytest only when setup.py names it a test dependency.
    assert {'python3-pytest', 'python3-ruff-pip'} <= _dependencies('test_depend')
    assert {'pytest', 'ruff'} <= set(setup_arguments()['extras_require']['test'])


@pytest.mark.lint
def test_config_data_and_launch_files_are_installed_under_share():
    installed = {str(Path(folder) / Path(source).name) for folder, sources in setup_arguments()['data_files']
                 for source in sources}
    wanted = {str(Path('share', 'slip_monitor', path.relative_to(ROOT)))
              for folder in INSTALLED_FOLDERS for path in (ROOT / folder).rglob('*')
              if path.is_file() and '__pycache__' not in path.parts}
    assert wanted - installed == set()
    assert 'share/slip_monitor/package.xml' in installed
    assert 'share/ament_index/resource_index/packages/slip_monitor' in installed


def test_console_scripts_name_existing_functions():
    import importlib
    for entry in setup_arguments()['entry_points']['console_scripts']:
        name, target = (part.strip() for part in entry.split('='))
        module, function = target.split(':')
        assert callable(getattr(importlib.import_module(module), function)), name


def test_files_are_found_where_this_package_runs_from():
    assert share_path('config', 'irb140_pg70_ball.yaml').is_file()
    # The presets and the URDFs they name (relative to the installed config folder).
    for preset, urdf in (('franka_hand_box.yaml', 'franka_like.urdf'), ('ur_bottle.yaml', 'ur_like_adaptive.urdf')):
        assert share_path('config', preset).is_file() and share_path('urdf', urdf).is_file()
    assert share_path('data', 'experiments', 'UD-7.csv').is_file()
    assert share_path('launch', 'monitor.launch.py').is_file()
    if INSTALL_PREFIX is None:
        assert share_dir() == ROOT
    else:
        prefix = Path(INSTALL_PREFIX).resolve()
        assert share_dir().resolve() == prefix / 'share' / 'slip_monitor'
        assert prefix in Path(slip_monitor.__file__).resolve().parents, 'the suite must test the installed modules'
        assert Path(executable('slip_monitor_node')) == prefix / 'lib' / 'slip_monitor' / 'slip_monitor_node'


def _fake_install(prefix):
    """An install prefix holding a copy of slip_monitor/share.py, the ament index marker and package.xml."""
    package = prefix / 'lib' / 'python3.12' / 'site-packages' / 'slip_monitor'
    package.mkdir(parents=True)
    (package / '__init__.py').write_text('')
    (package / 'share.py').write_text((ROOT / 'slip_monitor' / 'share.py').read_text())
    (prefix / 'share' / 'slip_monitor').mkdir(parents=True)
    (prefix / 'share' / 'slip_monitor' / 'package.xml').write_text('<package/>')
    (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages').mkdir(parents=True)
    (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'slip_monitor').write_text('')
    (prefix / 'lib' / 'slip_monitor').mkdir()
    (prefix / 'lib' / 'slip_monitor' / 'slip_monitor_node').write_text('')
    return package.parent


@pytest.mark.parametrize('sourced', [True, False], ids=['ament index', 'beside the modules'])
def test_an_install_tree_finds_its_share_folder_and_executables(tmp_path, sourced):
    # Sourced, the index's prefix wins over the one the modules were loaded from (two distinct prefixes here).
    site = _fake_install(tmp_path / 'modules' if sourced else tmp_path / 'install')
    env = {key: value for key, value in os.environ.items() if key not in ('AMENT_PREFIX_PATH', 'PYTHONPATH')}
    if sourced:
        _fake_install(tmp_path / 'install')
        env['AMENT_PREFIX_PATH'] = str(tmp_path / 'install')
    code = ('from slip_monitor.share import share_path, executable\n'
            'print(share_path("data"))\n'
            'try:\n    print(executable("slip_monitor_node"))\nexcept FileNotFoundError:\n    print("none")\n')
    result = subprocess.run([sys.executable, '-P', '-c', code], capture_output=True, text=True, cwd=site,
                            env=dict(env, PYTHONPATH=str(site)))
    assert result.returncode == 0, result.stderr
    found_share, found_node = result.stdout.split()
    assert found_share == str(tmp_path / 'install' / 'share' / 'slip_monitor' / 'data')
    # Without a sourced install, from PATH, else the running Python's scripts folder (this venv's bin).
    unsourced = (shutil.which('slip_monitor_node', path=env['PATH'])
                 or shutil.which('slip_monitor_node', path=sysconfig.get_path('scripts')) or 'none')
    assert found_node == (str(tmp_path / 'install' / 'lib' / 'slip_monitor' / 'slip_monitor_node') if sourced
                          else unsourced)


def test_an_unknown_executable_is_named():
    with pytest.raises(FileNotFoundError, match='no_such_node'):
        executable('no_such_node')


def test_osqp_is_needed_only_for_the_osqp_solver():
    blocker = ('import sys; sys.modules["osqp"] = None\n'  # "import osqp" then raises ImportError
               'from slip_monitor.model import wrench\n'
               'try:\n    wrench.OsqpContactWrenches()\n'
               'except ImportError as err:\n    print(err)\n')
    result = subprocess.run([sys.executable, '-c', blocker], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == 'simulation.wrench_solver: osqp needs the osqp package: pip install osqp'


def test_make_experiments_without_ruckig_says_how_to_install_it():
    code = ('import sys; sys.modules["ruckig"] = None\n'
            'from slip_monitor.cli import main\n'
            'sys.exit(main(["make-experiments", "--help"]))\n')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.strip() == 'slip-monitor make-experiments: needs the ruckig package: pip install ruckig'
