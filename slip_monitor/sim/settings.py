"""Settings of the physics cell (the ``cell`` section of config/nodes.yaml), checked on creation."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from slip_monitor.model.params import check_vector, ros_parameters
from slip_monitor.settings import _validate, node_defaults, setting


@dataclass(frozen=True)
class CellSettings:
    """The ``cell`` section: the MuJoCo cell's palm, pads, gripper, contact and ground-truth settings."""

    timestep: float = setting('physics step [s]', 0.0, 0.01, lo_open=True)
    palm_mass: float = setting('mass of the gripper palm, the free body the arm carries [kg]', 0.0, 100.0,
                               lo_open=True)
    palm_inertia: float = setting('principal moment of inertia of the palm about its origin [kg m^2]', 0.0, 10.0,
                                  lo_open=True)
    pad_mass: float = setting('mass of each finger pad [kg]', 0.0, 10.0, lo_open=True)
    pad_half_size: float = setting('half edge of the square pad face [m]', 0.0, 0.1, lo_open=True)
    pad_half_thickness: float = setting('half thickness of a pad along the closing axis [m]', 0.0, 0.05,
                                        lo_open=True)
    tracking_frequency: float = setting('natural frequency of the palm\'s pose PD around the inverse-dynamics '
                                        'feed-forward [Hz]', 0.0, 1000.0, lo_open=True)
    tracking_damping: float = setting('damping ratio of the palm\'s pose PD', 0.0, 10.0, lo_open=True)
    contact_timeconst: float = setting('time constant of the ball-pad contacts [s]: soft enough (10-20 ms) '
                                       'that a sliding ball stays between the pads', 0.0, 1.0, lo_open=True)
    contact_dampratio: float = setting('damping ratio of the ball-pad contacts', 0.0, 10.0, lo_open=True)
    contact_impedance: float = setting('MuJoCo solimp d of the ball-pad contacts (constant over penetration)',
                                       0.0, 1.0, lo_open=True, hi_open=True)
    impratio: float = setting('friction-to-normal impedance ratio: high values stop the ball creeping', 1.0, 1e4)
    noslip_iterations: int = setting('iterations of MuJoCo\'s no-slip solver (about 50 hold the ball)', 0, 1000)
    noslip_tolerance: float = setting('no-slip solver tolerance (1e-15: the default leaves um/s creep)', 0.0, 1.0)
    pad_compliance: float = setting('force-controlled grip: each pad\'s face gives this much [m/N] under the '
                                    'grip force on a rigid object', 0.0, 1e-3)
    min_gap: float = setting('smallest finger gap the gripper can close to [m]', 0.0, 1.0)
    max_gap: float = setting('widest finger gap the gripper can open to [m]', 0.0, 1.0, lo_open=True)
    gripper_speed: float = setting('fastest change of the finger gap [m/s]', 0.0, 10.0, lo_open=True)
    gripper_force: float = setting('largest force a pad can push with [N]', 0.0, 1e4, lo_open=True)
    settle_time: float = setting('time [s] the cell holds still at the start so the contacts settle; ground '
                                 'truth counts from its end', 0.0, 10.0)
    slide_speed: float = setting('the ball slides when the slip speed at a contact exceeds this [m/s]',
                                 0.0, 1.0, lo_open=True)
    onset_speed: float = setting('a slide is dated from the last step whose slip speeds were all at or below '
                                 'this [m/s] (creep level)', 0.0, 1.0, lo_open=True)

    def __post_init__(self):
        _validate(self, 'cell')
        if self.onset_speed > self.slide_speed:
            raise ValueError(f'cell.onset_speed={self.onset_speed!r}; expected onset_speed <= cell.slide_speed='
                             f'{self.slide_speed!r}')
        if self.min_gap >= self.max_gap:
            raise ValueError(f'cell.min_gap={self.min_gap!r}; expected min_gap < cell.max_gap={self.max_gap!r}')

    @classmethod
    def defaults(cls):
        """The package's defaults from config/nodes.yaml."""
        return cls(**node_defaults('cell'))

    @classmethod
    def for_file(cls, path):
        """The defaults with a parameter file's own ``cell`` keys over them (a preset's wider gripper)."""
        return cls(**{**node_defaults('cell'), **file_section(path, 'cell')})


@dataclass(frozen=True)
class SimCellSettings:
    """The ``sim_cell`` section: what ``sim_cell_node`` reads besides the cell and the model.

    The section's ``initial_joints_deg`` (a list of numbers, which these
    string-or-scalar settings do not hold) is read by :func:`initial_joints`.
    """

    joint_names: tuple = setting('JointState / JointTrajectory names of the six arm joints q1..q6, in DH order')
    gripper_joint: str = setting('joint name of the finger gap q7 [m] in joint_states and gripper commands')
    initial_gap: float = setting('finger gap q7 [m] the gripper holds the ball with at the start', 0.0, 1.0,
                                 lo_open=True)
    rate: float = setting('simulated seconds per wall second: 1 = real time, 2 = twice as fast', 0.0, 100.0,
                          lo_open=True)
    publish_rate: float = setting('[Hz] of simulated time for joint_states and ~/object (EGM: 250)', 0.0, 10000.0,
                                  lo_open=True)
    publish_clock: bool = setting('publish /clock (simulated time, starting at clock_start) and stamp with it; '
                                  'otherwise stamps are wall time from the start')
    clock_start: float = setting('/clock at the start of the motion [s] (ROS time 0 means "now" in plans)',
                                 0.0, 1e9)
    tick: float = setting('wall period [s] of the loop that steps the physics up to the wall clock', 0.0, 1.0,
                          lo_open=True)

    def __post_init__(self):
        _validate(self, 'sim_cell')


def initial_joints(value, count):
    """sim_cell.initial_joints_deg checked: count finite numbers [deg] -> (count,) [rad]."""
    return np.radians(check_vector('sim_cell.initial_joints_deg', value, count))


def file_section(path, section):
    """One node section of a parameter file as a mapping; {} when the file has none."""
    path = Path(path)
    found = ros_parameters(yaml.safe_load(path.read_text()), path).get(section, {})
    if not isinstance(found, dict):
        raise ValueError(f'{path}: {section}={found!r}; expected a mapping of keys')
    return found


def home_joints(path, count):
    """The arm's home (count,) [rad]: the file's sim_cell.initial_joints_deg, else the package default's."""
    value = file_section(path, 'sim_cell').get('initial_joints_deg', node_defaults('sim_cell')['initial_joints_deg'])
    return initial_joints(value, count)
