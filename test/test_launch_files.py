"""launch/*.launch.py, read as source (the launch package has no wheel here, so they are never run).

Every Node must name an executable setup.py installs, every parameter it
sets must be one that executable declares (the model's parameter file and
the settings tables of slip_monitor.settings), with the
declared type (ROS refuses an int for a double; a substituted launch
argument needs ParameterValue's value_type, or it is guessed from its text),
every file it points into share/slip_monitor must exist and be installed,
and every LaunchConfiguration must be a declared launch argument.
"""

import ast
from dataclasses import fields
from pathlib import Path

import pytest
import yaml
from test_packaging import setup_arguments

from slip_monitor.model.params import default_params_path, ros_parameters
from slip_monitor.settings import EgmBridgeSettings, MonitorSettings, ReplaySettings

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILES = sorted((ROOT / 'launch').glob('*.launch.py'))
EXPECTED = {'monitor.launch.py', 'replay.launch.py'}
# Every rclpy node declares these.
NODE_PARAMETERS = {'use_sim_time': bool}
VALUE_TYPES = {'bool': bool, 'int': int, 'float': float, 'str': str}


def _flatten(tree, prefix=''):
    for key, value in tree.items():
        if isinstance(value, dict):
            yield from _flatten(value, f'{prefix}{key}.')
        else:
            yield prefix + key, type(value)


def declared_parameters():
    """executable -> {parameter name: Python type}, from the tables the nodes declare them from."""
    path = default_params_path()
    model = dict(_flatten(ros_parameters(yaml.safe_load(path.read_text()), path)))
    return {
        'slip_monitor_node': NODE_PARAMETERS | model | {f'monitor.{f.name}': f.type for f in fields(MonitorSettings)},
        'slip_replay_node': NODE_PARAMETERS | {f'replay.{f.name}': f.type for f in fields(ReplaySettings)},
        'irc5_egm_bridge': NODE_PARAMETERS | {f'egm_bridge.{f.name}': f.type for f in fields(EgmBridgeSettings)},
    }


def _value_type(value):
    """The type a launch parameter value arrives as: a literal's, or ParameterValue's value_type."""
    if isinstance(value, ast.Call) and getattr(value.func, 'id', None) == 'ParameterValue':
        return VALUE_TYPES[_keyword(value, 'value_type').id]
    if isinstance(value, ast.Name):  # a variable of the launch file holding a ParameterValue
        return None
    return type(ast.literal_eval(value))


def _calls(tree, name):
    return [node for node in ast.walk(tree) if isinstance(node, ast.Call)
            and (getattr(node.func, 'id', None) == name or getattr(node.func, 'attr', None) == name)]


def _keyword(call, name):
    return next((k.value for k in call.keywords if k.arg == name), None)


def _assignment(tree, name):
    """The value assigned to a variable of the launch file."""
    return next(node.value for node in ast.walk(tree) if isinstance(node, ast.Assign)
                and any(getattr(target, 'id', None) == name for target in node.targets))


def _share_paths(tree):
    """os.path.join(share, 'a', 'b', ...) with share = get_package_share_directory(...): ('a', 'b', ...)."""
    for call in _calls(tree, 'join'):
        if call.args and isinstance(call.args[0], ast.Name) and call.args[0].id == 'share':
            yield tuple(ast.literal_eval(arg) for arg in call.args[1:])


def test_the_launch_files_are_there():
    assert {path.name for path in LAUNCH_FILES} == EXPECTED


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_nodes_are_installed_executables_with_declared_parameters(path):
    tree = ast.parse(path.read_text(), str(path))
    scripts = {entry.split('=')[0].strip() for entry in setup_arguments()['entry_points']['console_scripts']}
    declared = declared_parameters()
    nodes = _calls(tree, 'Node')
    assert nodes, f'{path.name}: no Node'
    for node in nodes:
        assert ast.literal_eval(_keyword(node, 'package')) == 'slip_monitor'
        executable = ast.literal_eval(_keyword(node, 'executable'))
        assert executable in scripts, f'{path.name}: {executable} is not a console script of setup.py'
        parameters = _keyword(node, 'parameters')
        for entry in parameters.elts if parameters is not None else ():
            if isinstance(entry, ast.Dict):
                for key, value in zip(entry.keys, entry.values):
                    name = ast.literal_eval(key)
                    assert name in declared[executable], f'{path.name}: {executable} declares no {name}'
                    arrives = _value_type(value) or _value_type(_assignment(tree, value.id))
                    wanted = declared[executable][name]
                    assert arrives is wanted, \
                        f'{path.name}: {name} is {arrives.__name__}; {executable} declares {wanted.__name__}'


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_files_in_share_exist_and_are_installed(path):
    tree = ast.parse(path.read_text(), str(path))
    installed = {str(Path(folder) / Path(source).name) for folder, sources in setup_arguments()['data_files']
                 for source in sources}
    parts = list(_share_paths(tree))
    assert parts, f'{path.name}: no file of share/slip_monitor'
    for relative in parts:
        assert (ROOT.joinpath(*relative)).is_file(), f'{path.name}: {"/".join(relative)} is not in the source tree'
        assert str(Path('share', 'slip_monitor', *relative)) in installed, f'{"/".join(relative)} is not installed'
    get_share = _calls(tree, 'get_package_share_directory')
    assert [ast.literal_eval(call.args[0]) for call in get_share] == ['slip_monitor']


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_every_launch_configuration_is_a_declared_argument(path):
    tree = ast.parse(path.read_text(), str(path))
    declared = {ast.literal_eval(call.args[0]) for call in _calls(tree, 'DeclareLaunchArgument')}
    used = {ast.literal_eval(call.args[0]) for call in _calls(tree, 'LaunchConfiguration')}
    assert used == declared, f'{path.name}: used but not declared {sorted(used - declared)}, ' \
                             f'declared but unused {sorted(declared - used)}'
    for call in _calls(tree, 'DeclareLaunchArgument'):
        assert _keyword(call, 'description') is not None, f'{path.name}: {ast.literal_eval(call.args[0])} undocumented'
