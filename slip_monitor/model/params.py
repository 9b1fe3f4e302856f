"""Model parameters: frozen dataclasses, validated once on creation.

The parameter file is a ROS 2 parameter file (``/**: ros__parameters: ...``)
so that the nodes can load it with ``--params-file``; :func:`load_params`
reads the same file for offline use. Every bad value raises ``ValueError``
naming the dotted key, the value and the allowed range.
"""

import math
from dataclasses import MISSING, dataclass, field, fields, is_dataclass, replace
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


GRIP_FORCE_SOURCES = ('polynomial', 'constant', 'measured')
ON_STALE = ('fallback', 'skip')


@dataclass(frozen=True)
class GripForceParams:
    """Where the grip force F comes from (``gripper.grip_force``), added to both contact normals.

    source: 'polynomial' (the thesis's soft object, F_ob(d_e - q_7) of 4.3,
    object.force_poly), 'constant' (a force-controlled gripper's set force,
    ``force`` [N], which a node may change at run time) or 'measured' (a
    per-sample reading: effort_scale * effort + effort_offset [N] of the
    finger joint ``effort_joint``, '' for the first of gripper.finger_joints).
    A reading older than stale_after [s], or missing, is counted and either
    replaced by ``force`` (on_stale 'fallback') or skips the sample
    ('skip'). max_force [N]: the gripper's limit, bounding the grip advice
    (0: unlimited). Whatever the source, a gap at or above the object's
    width squeezes nothing (F = 0).
    """

    source: str = 'polynomial'
    force: float = 0.0
    max_force: float = 0.0
    effort_joint: str = ''
    effort_scale: float = 1.0
    effort_offset: float = 0.0
    stale_after: float = 0.1
    on_stale: str = 'fallback'

    def __post_init__(self):
        key = 'gripper.grip_force'
        check_choice(f'{key}.source', self.source, GRIP_FORCE_SOURCES)
        check_choice(f'{key}.on_stale', self.on_stale, ON_STALE)
        for name, hi in (('force', 1e4), ('max_force', 1e4), ('stale_after', 60.0)):
            object.__setattr__(self, name, check_range(f'{key}.{name}', getattr(self, name), 0.0, hi))
        object.__setattr__(self, 'effort_scale', check_range(f'{key}.effort_scale', self.effort_scale, -1e6, 1e6))
        object.__setattr__(self, 'effort_offset', check_range(f'{key}.effort_offset', self.effort_offset, -1e4, 1e4))
        if not isinstance(self.effort_joint, str):
            raise ValueError(f'{key}.effort_joint={self.effort_joint!r}; expected a joint name or empty')
        if self.effort_scale == 0.0:
            raise ValueError(f'{key}.effort_scale=0.0; expected a non-zero scale from effort to newtons')
        needs_force = self.source == 'constant' or (self.source == 'measured' and self.on_stale == 'fallback')
        if needs_force and self.force <= 0.0:
            raise ValueError(f'{key}.force={self.force!r}; expected force > 0 with source {self.source!r}'
                             + (' (the fallback for a stale reading)' if self.source == 'measured' else ''))
        if 0.0 < self.max_force < self.force:
            raise ValueError(f'{key}.force={self.force!r}; expected force <= max_force={self.max_force:g}')

    @property
    def force_controlled(self):
        """Whether the gripper sets its force (source constant or measured) rather than its gap (polynomial)."""
        return self.source != 'polynomial'


@dataclass(frozen=True)
class GripperParams:
    """The gripper in the robot model and its contact frames H_c1, H_c2 (3.8.2).

    finger_links: the two finger frames; finger_joints: the joint(s) whose
    values add up to the finger gap q_7 (a joint mimicking another follows
    it); squeeze_axis_i: contact i's normal into the object, in finger i's
    frame; approach_axis: the approach direction in the finger frames;
    contact_offset d_c [m]: the contact points sit d_c along it from the
    finger frames' origins; grip_force: GripForceParams. The defaults are
    the thesis's DH gripper and its position-controlled squeeze.
    """

    contact_offset: float = 0.0
    finger_links: tuple = ('finger_1', 'finger_2')
    finger_joints: tuple = ('finger_joint_1', 'finger_joint_2')
    squeeze_axis_1: tuple = (0.0, 0.0, -1.0)
    squeeze_axis_2: tuple = (0.0, 0.0, 1.0)
    approach_axis: tuple = (0.0, -1.0, 0.0)
    grip_force: GripForceParams = field(default_factory=GripForceParams)

    def __post_init__(self):
        object.__setattr__(self, 'contact_offset',
                           check_range('gripper.contact_offset', self.contact_offset, -0.5, 0.5))
        object.__setattr__(self, 'finger_links', check_names('gripper.finger_links', self.finger_links))
        if len(self.finger_links) != 2:
            raise ValueError(f'gripper.finger_links has {len(self.finger_links)} entries; expected 2')
        object.__setattr__(self, 'finger_joints', check_names('gripper.finger_joints', self.finger_joints))
        for key in ('squeeze_axis_1', 'squeeze_axis_2', 'approach_axis'):
            object.__setattr__(self, key, check_vector(f'gripper.{key}', getattr(self, key), 3))
        if isinstance(self.grip_force, dict):
            object.__setattr__(self, 'grip_force', _build(GripForceParams, 'gripper.grip_force', self.grip_force))

    @property
    def effort_joint(self):
        """The finger joint whose effort a 'measured' grip force reads."""
        return self.grip_force.effort_joint or self.finger_joints[0]


INERTIA_KINDS = ('soft_sphere', 'sphere', 'box', 'cylinder', 'tensor')
GRASP_AXES = ('x', 'y', 'z')
# Relative slack on the triangle inequality of principal moments (a thin rod or plate sits on it).
_TRIANGLE_SLACK = 1e-9


@dataclass(frozen=True)
class ObjectParams:
    """The held object, in the grasp frame: y the closing axis, z the approach, x = y x z, origin the grasp centre.

    mass [kg]; com_offset [m]: the centre of mass from the grasp centre (the
    midpoint of the contacts); inertia: about the CoM, 'soft_sphere' (the
    thesis's squeezed ball, 3.25, from diameter d_e and the gap), 'sphere'
    (radius), 'box' (size, xyz), 'cylinder' (radius, length, axis) or
    'tensor' (Ixx Iyy Izz Ixy Ixz Iyz [kg m^2]); width [m]: the object's
    size along the closing axis, at or above which a gap squeezes nothing
    (0: from the shape, see :func:`object_width`); force_poly: p_ob of
    F_ob(d_e - q_7) (4.3), highest power first, no constant term [N/m^n ...
    N/m], for gripper.grip_force.source 'polynomial'.
    """

    mass: float
    diameter: float = 0.0
    force_poly: tuple = ()
    com_offset: tuple = (0.0, 0.0, 0.0)
    inertia: str = 'soft_sphere'
    width: float = 0.0
    radius: float = 0.0
    size: tuple = (0.0, 0.0, 0.0)
    length: float = 0.0
    axis: str = 'z'
    tensor: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, 'mass', check_range('object.mass', self.mass, 0.0, 100.0, lo_open=True))
        check_choice('object.inertia', self.inertia, INERTIA_KINDS)
        check_choice('object.axis', self.axis, GRASP_AXES)
        for key in ('diameter', 'width', 'radius', 'length'):
            object.__setattr__(self, key, check_range(f'object.{key}', getattr(self, key), 0.0, 2.0))
        object.__setattr__(self, 'com_offset', check_vector('object.com_offset', self.com_offset, 3))
        for i, offset in enumerate(self.com_offset):
            check_range(f'object.com_offset[{i}]', offset, -1.0, 1.0)
        object.__setattr__(self, 'size', check_vector('object.size', self.size, 3))
        for i, side in enumerate(self.size):
            check_range(f'object.size[{i}]', side, 0.0, 2.0)
        object.__setattr__(self, 'tensor', check_vector('object.tensor', self.tensor, 6))
        object.__setattr__(self, 'force_poly', check_vector('object.force_poly', self.force_poly))
        needed = {'soft_sphere': ('diameter',), 'sphere': ('radius',), 'cylinder': ('radius', 'length')}
        for key in needed.get(self.inertia, ()):
            if getattr(self, key) <= 0.0:
                raise ValueError(f'object.{key}={getattr(self, key)!r}; expected 0 < {key} <= 2 with inertia '
                                 f'{self.inertia!r}')
        if self.inertia == 'box' and min(self.size) <= 0.0:
            raise ValueError(f'object.size={list(self.size)!r}; expected three sides 0 < side <= 2 with inertia box')
        if self.inertia == 'tensor':
            _check_tensor(self.tensor)
        if self.width_m <= 0.0:
            raise ValueError(f'object.width={self.width!r}; expected 0 < width <= 2 (the shape gives none)')

    @property
    def width_m(self):
        """The object's size along the closing axis [m] (:func:`object_width`)."""
        return object_width(self)


def _check_tensor(tensor):
    moments = np.linalg.eigvalsh(inertia_matrix(tensor))
    if moments[0] <= 0.0:
        raise ValueError(f'object.tensor={list(tensor)!r}; expected a positive definite inertia '
                         f'(principal moments {moments.tolist()})')
    if moments[2] > (moments[0] + moments[1]) * (1.0 + _TRIANGLE_SLACK):
        raise ValueError(f'object.tensor={list(tensor)!r}; expected principal moments with I_3 <= I_1 + I_2 '
                         f'(a rigid body\'s), got {moments.tolist()}')


def inertia_matrix(tensor):
    """The symmetric (3, 3) matrix of (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) [kg m^2]."""
    xx, yy, zz, xy, xz, yz = (float(v) for v in tensor)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def object_width(obj):
    """The object's size along the closing axis (grasp y) [m]: object.width, else from the shape.

    soft_sphere: d_e; sphere: 2 r; box: size[1]; cylinder: its length when
    its axis is y, else 2 r; tensor: object.width (it has no shape).
    """
    if obj.width > 0.0:
        return obj.width
    if obj.inertia == 'soft_sphere':
        return obj.diameter
    if obj.inertia == 'sphere':
        return 2.0 * obj.radius
    if obj.inertia == 'box':
        return obj.size[1]
    if obj.inertia == 'cylinder':
        return obj.length if obj.axis == 'y' else 2.0 * obj.radius
    return 0.0


PATCHES = ('power_law', 'fixed')
LIMITS = ('ellipsoid', 'limit_surface')


@dataclass(frozen=True)
class FrictionParams:
    """The contact patch and the friction limit (3.16-3.22).

    mu: static coefficient; patch: 'power_law' (a = c N^gamma, 3.18, with
    contact_radius_c [m/N^gamma] and contact_radius_gamma) or 'fixed' (a
    rigid pad of radius pad_radius [m]); pressure_exponent: k of the
    pressure profile (3.19); limit: 'ellipsoid' (3.17, 3.22, the thesis) or
    'limit_surface' (the exact soft-finger limit of that profile, see
    friction.limit_surface_curve).
    """

    mu: float
    contact_radius_c: float = 0.0
    contact_radius_gamma: float = 0.0
    pressure_exponent: float = 4.0
    patch: str = 'power_law'
    pad_radius: float = 0.0
    limit: str = 'ellipsoid'

    def __post_init__(self):
        object.__setattr__(self, 'mu', check_range('friction.mu', self.mu, 0.0, 2.0, lo_open=True))
        check_choice('friction.patch', self.patch, PATCHES)
        check_choice('friction.limit', self.limit, LIMITS)
        power_law = self.patch == 'power_law'
        object.__setattr__(self, 'contact_radius_c',
                           check_range('friction.contact_radius_c', self.contact_radius_c, 0.0, 1.0,
                                       lo_open=power_law))
        object.__setattr__(self, 'contact_radius_gamma',
                           check_range('friction.contact_radius_gamma', self.contact_radius_gamma, 0.0, 1.0))
        object.__setattr__(self, 'pad_radius',
                           check_range('friction.pad_radius', self.pad_radius, 0.0, 1.0, lo_open=not power_law))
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

    def __post_init__(self):
        grip = self.gripper.grip_force
        if grip.source == 'polynomial' and not self.object.force_poly:
            raise ValueError('object.force_poly is empty; gripper.grip_force.source polynomial needs at least the '
                             'linear coefficient')
        if self.friction.limit == 'limit_surface' and self.friction.pressure_exponent < 1.0:
            raise ValueError(f'friction.pressure_exponent={self.friction.pressure_exponent!r}; expected >= 1 with '
                             'limit limit_surface')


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
# Fields the file gives in degrees (or, for the DH table, only with robot.source dh): no default declared.
_DEGREE_FIELDS = {RobotParams: ('joint_type', 'a', 'alpha', 'd', 'theta_offset', 'joint_scale', 'base_rpy', 'urdf')}


def _section_kwargs(name, raw, cls=None):
    cls = _SECTIONS[name] if cls is None else cls
    if not isinstance(raw, dict):
        raise ValueError(f'{name}={raw!r}; expected a mapping of keys')
    kwargs = {}
    for key, value in raw.items():
        target = _DEGREE_KEYS.get((name, key))
        if target is not None:
            value = np.deg2rad(check_vector(f'{name}.{key}', value)).tolist()
            key = target
        kwargs[key] = value
    allowed = {f.name for f in fields(cls)}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise ValueError(f'{name}.{unknown[0]} is not a known key; expected one of {", ".join(sorted(allowed))}')
    required = [f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING]
    missing = [key for key in required if key not in kwargs]
    if missing:
        raise ValueError(f'{name}.{missing[0]} is missing; it has no default')
    return kwargs


def _build(cls, name, raw):
    """cls(**raw) for a nested section (gripper.grip_force), its keys checked as a section's are."""
    return cls(**_section_kwargs(name, raw, cls))


def schema_defaults():
    """Every model key with its default, nested like the parameter file (required keys left out).

    The nodes declare the model's ROS parameters from the thesis's file
    merged onto this (:func:`with_defaults`), so a preset may set a key
    that the thesis's file leaves at its default.
    """
    return {name: _dataclass_defaults(cls) for name, cls in _SECTIONS.items()}


def _dataclass_defaults(cls):
    tree = {}
    for f in fields(cls):
        if f.default_factory is not MISSING:
            default = f.default_factory()
            tree[f.name] = _dataclass_defaults(type(default)) if is_dataclass(default) else list(default)
        elif f.default is not MISSING and f.name not in _DEGREE_FIELDS.get(cls, ()):
            tree[f.name] = list(f.default) if isinstance(f.default, tuple) else f.default
    return tree


def with_grip_force(params, **changes):
    """Params whose gripper.grip_force has these fields changed (checked as any GripForceParams)."""
    grip = replace(params.gripper.grip_force, **changes)
    return replace(params, gripper=replace(params.gripper, grip_force=grip))


def with_defaults(tree):
    """The nested parameter tree with every model key :func:`schema_defaults` has that it lacks filled in."""
    def merge(defaults, given):
        merged = dict(defaults)
        for key, value in given.items():
            merged[key] = merge(defaults[key], value) if isinstance(value, dict) and isinstance(
                defaults.get(key), dict) else value
        return merged
    return merge(schema_defaults(), tree)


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
