"""Model parameters: frozen dataclasses, validated once on creation.

The parameter file is a ROS 2 parameter file (``/**: ros__parameters: ...``)
so that the nodes can load it with ``--params-file``; :func:`load_params`
reads the same file for offline use. Every bad value raises ``ValueError``
naming the dotted key, the value and the allowed range.
"""

import math
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import yaml

from slip_monitor.share import share_path

JOINT_TYPES = ('revolute', 'prismatic')


def check_range(key, value, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False):
    """Raise ValueError unless lo (<|<=) value (<|<=) hi; return value as float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f'{key}={value!r}; expected a number')
    value = float(value)
    low_ok = value > lo if lo_open else value >= lo
    high_ok = value < hi if hi_open else value <= hi
    if not (math.isfinite(value) and low_ok and high_ok):
        left = f'{lo:g} {"<" if lo_open else "<="} ' if lo > -math.inf else ''
        right = f' {"<" if hi_open else "<="} {hi:g}' if hi < math.inf else ''
        raise ValueError(f'{key}={value!r}; expected {left}{key.rsplit(".", 1)[-1]}{right}')
    return value


def check_vector(key, value, length=None):
    """Raise ValueError unless value is a list of finite numbers (of length)."""
    if isinstance(value, (str, bytes)) or not hasattr(value, '__len__'):
        raise ValueError(f'{key}={value!r}; expected a list of numbers')
    items = tuple(check_range(f'{key}[{i}]', v) for i, v in enumerate(value))
    if length is not None and len(items) != length:
        raise ValueError(f'{key} has {len(items)} entries; expected {length}')
    return items


def check_names(key, value):
    """Raise ValueError unless value is a list of non-empty strings; return it as a tuple."""
    if isinstance(value, str) or not hasattr(value, '__len__') or not all(isinstance(v, str) and v for v in value):
        raise ValueError(f'{key}={value!r}; expected a list of names')
    return tuple(value)


def check_choice(key, value, choices):
    if value not in choices:
        raise ValueError(f'{key}={value!r}; expected one of {", ".join(choices)}')
    return value


ROBOT_SOURCES = ('dh', 'urdf_file', 'urdf', 'robot_description')


@dataclass(frozen=True)
class RobotParams:
    """Where the robot model comes from, and the DH table when it is that (2.20, Table 3.2).

    source: 'dh' (the table below), 'urdf_file' (a URDF file), 'urdf' (URDF
    text in ``urdf``) or 'robot_description' (the node fills ``urdf`` from
    that topic). joints: the arm joints in the order of the joint vector
    (default: the model's movable joints less the fingers); base_xyz [m] and
    base_rpy [rad]: the URDF root in the world frame; description_timeout
    [s]: how long the monitor waits for /robot_description; frame_prefix:
    prepended to the TF frames of the outputs.
    DH rows: theta_i = joint_scale_i q_i + theta_offset_i for a revolute
    joint, d_i = joint_scale_i q_i + d_i for a prismatic one; the last row is
    the finger. Lengths in m, angles in rad (the file holds degrees in
    ``*_deg`` keys).
    """

    joint_type: tuple = ()
    a: tuple = ()
    alpha: tuple = ()
    d: tuple = ()
    theta_offset: tuple = ()
    joint_scale: tuple = ()
    gravity: tuple = (0.0, 0.0, -9.81)
    source: str = 'dh'
    urdf_file: str = ''
    urdf: str = ''
    joints: tuple = ()
    base_xyz: tuple = (0.0, 0.0, 0.0)
    base_rpy: tuple = (0.0, 0.0, 0.0)
    description_timeout: float = 10.0   # s the monitor waits for /robot_description
    frame_prefix: str = ''              # prepended to TF frame names, as robot_state_publisher's frame_prefix

    def __post_init__(self):
        check_choice('robot.source', self.source, ROBOT_SOURCES)
        object.__setattr__(self, 'joint_type', tuple(self.joint_type))
        object.__setattr__(self, 'gravity', check_vector('robot.gravity', self.gravity, 3))
        object.__setattr__(self, 'base_xyz', check_vector('robot.base_xyz', self.base_xyz, 3))
        object.__setattr__(self, 'base_rpy', check_vector('robot.base_rpy', self.base_rpy, 3))
        object.__setattr__(self, 'joints', check_names('robot.joints', self.joints))
        object.__setattr__(self, 'description_timeout',
                           check_range('robot.description_timeout', self.description_timeout, 0.0, 600.0,
                                       lo_open=True))
        for key in ('urdf_file', 'urdf', 'frame_prefix'):
            if not isinstance(getattr(self, key), str):
                raise ValueError(f'robot.{key}={getattr(self, key)!r}; expected a string')
        if self.source == 'urdf_file' and not self.urdf_file:
            raise ValueError("robot.urdf_file is empty; robot.source='urdf_file' needs the URDF's path")
        if self.source == 'urdf' and not self.urdf:
            raise ValueError("robot.urdf is empty; robot.source='urdf' needs the URDF text")
        if self.source != 'dh':
            for name in ('a', 'alpha', 'd', 'theta_offset', 'joint_scale'):  # unused, but kept hashable
                object.__setattr__(self, name, tuple(getattr(self, name)))
            return
        n = len(self.joint_type)
        if n < 1:
            raise ValueError('robot.joint_type is empty; expected one entry per joint')
        for i, kind in enumerate(self.joint_type):
            check_choice(f'robot.joint_type[{i}]', kind, JOINT_TYPES)
        if self.joint_type[-1] != 'prismatic':
            raise ValueError(f'robot.joint_type[{n - 1}]={self.joint_type[-1]!r}; the last joint is the finger gap '
                             'and must be prismatic')
        for name in ('a', 'alpha', 'd', 'theta_offset', 'joint_scale'):
            object.__setattr__(self, name, check_vector(f'robot.{name}', getattr(self, name), n))

    @property
    def n_joints(self):
        """Rows of the DH table (the joint vector's length for source 'dh')."""
        return len(self.joint_type)

    @property
    def prismatic(self):
        """(n,) bool mask of prismatic DH joints."""
        return np.array([kind == 'prismatic' for kind in self.joint_type])


@dataclass(frozen=True)
class GripperParams:
    """The gripper in the robot model and its contact frames H_c1, H_c2 (3.8.2).

    finger_links: the two finger frames; finger_joints: the joint(s) whose
    values add up to the finger gap q_7 (a joint mimicking another follows
    it); squeeze_axis_i: contact i's normal into the object, in finger i's
    frame; approach_axis: the approach direction in the finger frames;
    contact_offset d_c [m]: the contact points sit d_c along it from the
    finger frames' origins. The defaults are the thesis's DH gripper.
    """

    contact_offset: float = 0.0
    finger_links: tuple = ('finger_1', 'finger_2')
    finger_joints: tuple = ('finger_joint_1', 'finger_joint_2')
    squeeze_axis_1: tuple = (0.0, 0.0, -1.0)
    squeeze_axis_2: tuple = (0.0, 0.0, 1.0)
    approach_axis: tuple = (0.0, -1.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, 'contact_offset',
                           check_range('gripper.contact_offset', self.contact_offset, -0.5, 0.5))
        object.__setattr__(self, 'finger_links', check_names('gripper.finger_links', self.finger_links))
        if len(self.finger_links) != 2:
            raise ValueError(f'gripper.finger_links has {len(self.finger_links)} entries; expected 2')
        object.__setattr__(self, 'finger_joints', check_names('gripper.finger_joints', self.finger_joints))
        for key in ('squeeze_axis_1', 'squeeze_axis_2', 'approach_axis'):
            object.__setattr__(self, key, check_vector(f'gripper.{key}', getattr(self, key), 3))


@dataclass(frozen=True)
class ObjectParams:
    """Soft object (4.4-4.6): equilibrium diameter, mass, force polynomial."""

    diameter: float           # d_e [m]
    mass: float               # m_b [kg]
    force_poly: tuple         # p_ob, highest power first [N/m^n ... N/m]

    def __post_init__(self):
        object.__setattr__(self, 'diameter',
                           check_range('object.diameter', self.diameter, 0.0, 2.0, lo_open=True))
        object.__setattr__(self, 'mass', check_range('object.mass', self.mass, 0.0, 100.0, lo_open=True))
        poly = check_vector('object.force_poly', self.force_poly)
        if not poly:
            raise ValueError('object.force_poly is empty; expected at least the linear coefficient')
        object.__setattr__(self, 'force_poly', poly)


@dataclass(frozen=True)
class FrictionParams:
    """Friction ellipsoid (3.16-3.21) and contact-radius power law (3.18)."""

    mu: float                      # static friction coefficient
    contact_radius_c: float        # c [m/N^gamma]
    contact_radius_gamma: float    # gamma
    pressure_exponent: float = 4.0  # k of (3.19)

    def __post_init__(self):
        object.__setattr__(self, 'mu', check_range('friction.mu', self.mu, 0.0, 2.0, lo_open=True))
        object.__setattr__(self, 'contact_radius_c',
                           check_range('friction.contact_radius_c', self.contact_radius_c, 0.0, 1.0,
                                        lo_open=True))
        object.__setattr__(self, 'contact_radius_gamma',
                           check_range('friction.contact_radius_gamma', self.contact_radius_gamma, 0.0, 1.0))
        object.__setattr__(self, 'pressure_exponent',
                           check_range('friction.pressure_exponent', self.pressure_exponent, 0.0, 100.0,
                                        lo_open=True))


@dataclass(frozen=True)
class SimulationParams:
    """Object motion and wrench solver settings (3.8.3, 3.8.4)."""

    mode: str = 'direct'            # direct | reference
    wrench_solver: str = 'exact'    # exact | osqp
    baumgarte_alpha: float = 100.0  # alpha = 1 / T_stab [1/s], on the twist error
    baumgarte_beta: float = 0.0     # beta [1/s^2], on the pose error; alpha^2 / 4 damps it critically
    step: float = 1e-3              # RK4 step h [s]

    def __post_init__(self):
        check_choice('simulation.mode', self.mode, ('direct', 'reference'))
        check_choice('simulation.wrench_solver', self.wrench_solver, ('exact', 'osqp'))
        object.__setattr__(self, 'baumgarte_alpha',
                           check_range('simulation.baumgarte_alpha', self.baumgarte_alpha, 0.0, 1e6))
        object.__setattr__(self, 'baumgarte_beta',
                           check_range('simulation.baumgarte_beta', self.baumgarte_beta, 0.0, 1e12))
        object.__setattr__(self, 'step', check_range('simulation.step', self.step, 0.0, 1.0, lo_open=True))


@dataclass(frozen=True)
class EstimationParams:
    """Joint velocity and acceleration estimation (3.8.1, Ch. 6; slip_monitor.model.smoothing).

    tolerance_pct is read as an RMS deviation of tolerance_pct/100 times each
    joint's range (see smoothing.spaps_bound). online_cutoff sets the online
    spline's fixed smoothing: it halves a sinusoid of that frequency; the
    natural spline's end effect decays over about 0.7 / online_cutoff
    seconds, so delay should exceed that (and q_dd at delay 0 is 0).
    """

    tolerance_pct: float = 0.002   # offline spaps tolerance, % of each joint's range
    window: int = 32               # online sliding window [samples]
    delay: float = 0.02            # online evaluation time behind the newest sample [s]
    max_gap: float = 0.25          # a longer gap between samples resets the online estimator [s]
    online_cutoff: float = 50.0    # online smoothing: half gain at this frequency [Hz]

    def __post_init__(self):
        object.__setattr__(self, 'tolerance_pct',
                           check_range('estimation.tolerance_pct', self.tolerance_pct, 0.0, 100.0))
        # The upper bound keeps the per-sample refit cost bounded (linear in window).
        if isinstance(self.window, bool) or not isinstance(self.window, int) or not 5 <= self.window <= 1000:
            raise ValueError(f'estimation.window={self.window!r}; expected an integer 5 <= window <= 1000')
        object.__setattr__(self, 'delay', check_range('estimation.delay', self.delay, 0.0, 10.0))
        object.__setattr__(self, 'max_gap',
                           check_range('estimation.max_gap', self.max_gap, 0.0, 60.0, lo_open=True))
        object.__setattr__(self, 'online_cutoff',
                           check_range('estimation.online_cutoff', self.online_cutoff, 0.0, 1e4, lo_open=True))


@dataclass(frozen=True)
class Params:
    """Everything the model needs; built by :func:`load_params` or :func:`params_from_dict`."""

    robot: RobotParams
    gripper: GripperParams
    object: ObjectParams
    friction: FrictionParams
    simulation: SimulationParams = field(default_factory=SimulationParams)
    estimation: EstimationParams = field(default_factory=EstimationParams)


_SECTIONS = {
    'robot': RobotParams,
    'gripper': GripperParams,
    'object': ObjectParams,
    'friction': FrictionParams,
    'simulation': SimulationParams,
    'estimation': EstimationParams,
}

# Keys the file holds in degrees, converted at this edge.
_DEGREE_KEYS = {('robot', 'alpha_deg'): 'alpha', ('robot', 'theta_offset_deg'): 'theta_offset',
                ('robot', 'base_rpy_deg'): 'base_rpy'}


def _section_kwargs(name, raw):
    if not isinstance(raw, dict):
        raise ValueError(f'{name}={raw!r}; expected a mapping of keys')
    kwargs = {}
    for key, value in raw.items():
        target = _DEGREE_KEYS.get((name, key))
        if target is not None:
            value = np.deg2rad(check_vector(f'{name}.{key}', value)).tolist()
            key = target
        kwargs[key] = value
    allowed = {f.name for f in fields(_SECTIONS[name])}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise ValueError(f'{name}.{unknown[0]} is not a known key; expected one of {", ".join(sorted(allowed))}')
    required = [f.name for f in fields(_SECTIONS[name])
                if f.default is MISSING and f.default_factory is MISSING]
    missing = [key for key in required if key not in kwargs]
    if missing:
        raise ValueError(f'{name}.{missing[0]} is missing; it has no default')
    return kwargs


def params_from_dict(raw):
    """Build :class:`Params` from nested dicts shaped like the parameter file.

    Sections other than the model's (node settings) are ignored, so one file
    serves the model and every node.
    """
    if not isinstance(raw, dict):
        raise ValueError(f'parameters={raw!r}; expected a mapping of sections')
    built = {}
    for name, cls in _SECTIONS.items():
        if name not in raw:
            if name in ('simulation', 'estimation'):
                continue
            raise ValueError(f'{name} section is missing; expected keys {", ".join(f.name for f in fields(cls))}')
        built[name] = cls(**_section_kwargs(name, raw[name]))
    return Params(**built)


def ros_parameters(document, path='<parameters>'):
    """Return the ``ros__parameters`` mapping of a parameter-file document.

    Takes the ``/**`` block when present, else the only node block.
    """
    if not isinstance(document, dict) or not document:
        raise ValueError(f'{path}: expected a ROS parameter file (node: ros__parameters: ...)')
    blocks = {node: body['ros__parameters'] for node, body in document.items()
              if isinstance(body, dict) and isinstance(body.get('ros__parameters'), dict)}
    if '/**' in blocks:
        return blocks['/**']
    if len(blocks) == 1:
        return next(iter(blocks.values()))
    raise ValueError(f'{path}: expected one ros__parameters block (or /**), found {len(blocks)}')


def load_params(path):
    """Read a parameter file (config/*.yaml) into validated :class:`Params`."""
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        detail = ' '.join(str(err).split())  # one line: PyYAML's message spans several
        raise ValueError(f'{path}: not valid YAML ({detail})') from None
    try:
        params = params_from_dict(ros_parameters(document, path))
    except ValueError as err:
        raise ValueError(f'{path}: {err}') from None
    urdf_file = params.robot.urdf_file
    if urdf_file and not Path(urdf_file).is_absolute():
        # A URDF path in a parameter file is relative to that file, so the installed share/ layout works too.
        robot = replace(params.robot, urdf_file=str((path.parent / urdf_file).resolve()))
        params = replace(params, robot=robot)
    return params


def default_params_path():
    """The thesis's set-up, config/irb140_pg70_ball.yaml, as installed or in the source tree."""
    return share_path('config', 'irb140_pg70_ball.yaml')
