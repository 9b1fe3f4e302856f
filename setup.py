from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

package_name = 'slip_monitor'


def share_tree(folder):
    """data_files entries that install folder/ with its sub-folders under share/slip_monitor/."""
    entries = {}
    for path in sorted(Path(folder).rglob('*')):
        if path.is_file() and '__pycache__' not in path.parts:
            entries.setdefault(str(Path('share', package_name, path.parent)), []).append(str(path))
    return list(entries.items())


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(include=['slip_monitor', 'slip_monitor.*', 'msg_bridge', 'msg_bridge.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/urdf', glob('urdf/*.urdf')),
        ('share/' + package_name + '/layouts', glob('layouts/*')),   # RViz, PlotJuggler, Foxglove
        *share_tree('data'),
    ],
    # The run-time dependencies are package.xml's (rosdep); pip users get them from requirements.txt.
    install_requires=['setuptools'],
    extras_require={
        'test': ['pytest', 'ruff'],      # colcon test runs pytest only when it is named here
        # Optional, without a rosdep key; each is imported only by the feature that needs it.
        'osqp': ['osqp'],                # simulation.wrench_solver: osqp
        'experiments': ['ruckig'],       # slip-monitor make-experiments
    },
    zip_safe=True,
    maintainer='slip_monitor developers',
    maintainer_email='slip-monitor@example.com',
    description='Slip prediction for two-finger grasps from manipulator joint motion.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'slip-monitor = slip_monitor.cli:main',
            'irc5_egm_bridge = slip_monitor.nodes.egm_bridge:main',
            'irc5_egm_simulator = slip_monitor.commands.egm_simulator:main',
            'slip_monitor_node = slip_monitor.nodes.monitor:main',
            'slip_replay_node = slip_monitor.nodes.replay:main',
            'sim_cell_node = slip_monitor.nodes.sim_cell:main',
            'grip_controller_node = slip_monitor.nodes.grip_controller:main',
            'slip_guard_node = slip_monitor.nodes.guard:main',
        ],
    },
)
