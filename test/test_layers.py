"""The package's layers hold: imports only go down (nodes/commands -> msg_bridge -> the ROS-free rest).

Two checks that do not trust the modules' own word: every module outside
the ROS layers is imported in a fresh interpreter in which rclpy, the
message packages and msg_bridge cannot be imported at all; and the import
statements of every file are read (AST) for upward imports.
"""

import ast
import json
from pathlib import Path
import subprocess
import sys

import pytest

pytestmark = pytest.mark.lint

ROOT = Path(__file__).resolve().parents[1]
# Layers that may use ROS: the nodes, the ROS-facing commands and msg_bridge.
ROS_LAYERS = ('slip_monitor.nodes', 'slip_monitor.commands.demo', 'slip_monitor.commands.closed_loop',
              'slip_monitor.commands.ros_session', 'msg_bridge')
BLOCKED = ('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'rosidl_runtime_py', 'rosidl_parser', 'sensor_msgs',
           'std_msgs', 'geometry_msgs', 'diagnostic_msgs', 'visualization_msgs', 'trajectory_msgs',
           'rosgraph_msgs', 'msg_bridge')

BLOCKER = '''
import importlib.abc, sys
BLOCKED = {blocked!r}
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in BLOCKED:
            raise ImportError(f'{{name}} is blocked: this module must work without ROS')
        return None
sys.meta_path.insert(0, Block())
'''


def _module_name(path):
    return '.'.join(path.relative_to(ROOT).with_suffix('').parts).removesuffix('.__init__')


def _modules(package):
    return sorted(_module_name(p) for p in (ROOT / package).rglob('*.py'))


def _in_ros_layer(name):
    return any(name == layer or name.startswith(layer + '.') for layer in ROS_LAYERS)


ROS_FREE = [name for name in _modules('slip_monitor') if not _in_ros_layer(name)]


def _blocked_python(code):
    blocker = BLOCKER.format(blocked=BLOCKED)
    return subprocess.run([sys.executable, '-c', blocker + code], capture_output=True, text=True, cwd=ROOT)


def test_the_blocker_really_blocks():
    result = _blocked_python('import slip_monitor.nodes.monitor')
    assert result.returncode != 0 and 'is blocked' in result.stderr


@pytest.fixture(scope='module')
def blocked_imports():
    """{module: '' or its import error's last line} for every ROS-free module, all in one blocked interpreter.

    One interpreter, not one per module: a module that failed is not left in
    sys.modules, so a later one importing it fails the same way; each check
    is the one a fresh interpreter would make, without its start-up (seconds a module).
    """
    code = ('import importlib, json, traceback\nerrors = {}\n'
            f'for name in {ROS_FREE!r}:\n'
            '    try:\n        importlib.import_module(name)\n        errors[name] = ""\n'
            '    except Exception:\n        errors[name] = traceback.format_exc().strip().splitlines()[-1]\n'
            'print(json.dumps(errors))')
    result = _blocked_python(code)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize('module', ROS_FREE)
def test_ros_free_module_imports_without_ros(module, blocked_imports):
    assert not blocked_imports[module], blocked_imports[module]


def test_offline_analyze_runs_without_ros(tmp_path):
    log = ROOT / 'data' / 'synthetic' / 'updown_chirp_SYNTHETIC.csv'
    result = _blocked_python('import sys; from slip_monitor.cli import main; '
                             f'sys.exit(main(["analyze", {str(log)!r}, "--json", {str(tmp_path / "a.json")!r}]))')
    assert result.returncode == 0, result.stderr
    assert 'slip' in result.stdout.lower() and (tmp_path / 'a.json').stat().st_size > 0


def _imports(path):
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


@pytest.mark.parametrize('package', ['slip_monitor', 'msg_bridge'])
def test_imports_only_go_down(package):
    upward = []
    for path in sorted((ROOT / package).rglob('*.py')):
        name = _module_name(path)
        for imported in _imports(path):
            if name.startswith('msg_bridge') and imported.startswith(('slip_monitor.nodes', 'slip_monitor.commands')):
                upward.append(f'{name} imports {imported}')
            if name in ROS_FREE and imported.split('.')[0] == 'msg_bridge':
                upward.append(f'{name} imports {imported}')
    assert upward == []
