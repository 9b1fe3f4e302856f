"""Settings of the nodes (not of the model): frozen dataclasses, checked on creation.

Each field carries its own description and allowed range in its metadata,
so one table gives the check here, the ROS ParameterDescriptor the node
declares (:mod:`msg_bridge.parameters`) and the manual's parameter tables (doc/).
The defaults live in ``config/nodes.yaml`` (sections ``monitor`` and
``replay``, ``guard``, and ``demo`` for ``slip-monitor demo``), installed beside the
model's parameter file; a user's parameter file may override any of the
nodes' settings in the same sections.
"""

import ipaddress
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import yaml

from slip_monitor.model.params import check_choice, check_range, default_params_path, ros_parameters

RELIABILITY = ('best_effort', 'reliable')
STAMPING_MODES = ('robot_clock', 'receive_time')


def setting(doc, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False, choices=(), dynamic=False):
    """Field metadata: description, range (numbers) or choices (strings), changeable at run time."""
    return field(metadata=dict(doc=doc, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, choices=choices,
                               dynamic=dynamic))


def allowed(spec, name):
    """Human-readable allowed values of a setting, as error messages and descriptors state them."""
    if spec['choices']:
        return 'one of ' + ', '.join(spec['choices'])
    left = f'{spec["lo"]:g} {"<" if spec["lo_open"] else "<="} ' if spec['lo'] > -math.inf else ''
    right = f' {"<" if spec["hi_open"] else "<="} {spec["hi"]:g}' if spec['hi'] < math.inf else ''
    return f'{left}{name}{right}' if left or right else ''


def _check_field(section, f, value):
    key = f'{section}.{f.name}'
    spec = f.metadata
    if f.type is bool:
        if not isinstance(value, bool):
            raise ValueError(f'{key}={value!r}; expected true or false')
        return value
    if f.type is str:
        if not isinstance(value, str):
            raise ValueError(f'{key}={value!r}; expected a string')
        return check_choice(key, value, spec['choices']) if spec['choices'] else value
    if f.type is list:
        if isinstance(value, (str, bytes)) or not hasattr(value, '__len__') or not len(value):
            raise ValueError(f'{key}={value!r}; expected a list of numbers')
        return tuple(check_range(f'{key}[{i}]', v, spec['lo'], spec['hi'], spec['lo_open'], spec['hi_open'])
                     for i, v in enumerate(value))
    if f.type is tuple:
        if isinstance(value, str) or not all(isinstance(v, str) and v for v in value):
            raise ValueError(f'{key}={value!r}; expected a list of names')
        if len(set(value)) != len(value) or not value:
            raise ValueError(f'{key}={list(value)!r}; expected distinct names, at least one')
        return tuple(value)
    if f.type is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise ValueError(f'{key}={value!r}; expected an integer {allowed(spec, f.name)}')
    checked = check_range(key, value, spec['lo'], spec['hi'], spec['lo_open'], spec['hi_open'])
    return int(checked) if f.type is int else checked


def _validate(instance, section):
    for f in fields(instance):
        object.__setattr__(instance, f.name, _check_field(section, f, getattr(instance, f.name)))


@dataclass(frozen=True)
class MonitorSettings:
    """The ``monitor`` section: what ``slip_monitor_node`` reads besides the model."""

    joint_names: tuple = setting('JointState names of the six arm joints q1..q6, in DH order')
    gripper_joint: str = setting("JointState name carrying the finger gap q7 [m]; a message without it uses "
                                 "monitor.finger_gap; '' never reads it")
    finger_gap: float = setting('finger gap q7 [m] when the message carries none (the IRC5 does not report '
                                'the gripper); changeable at run time; must lie in (gap_min, object.diameter)',
                                0.0, 0.5, lo_open=True, dynamic=True)
    gap_min: float = setting('finger gap [m] at or below which the gripper is closed and holds nothing: reported '
                             'as a lost grasp (Q_i = inf) without running the model', 0.0, 0.5, hi_open=True)
    gap_bound: float = setting('finger gap [m] above which a sample is not believed and is skipped (out_of_range)',
                               0.0, 10.0, lo_open=True)
    joint_bound: float = setting('|q_i| [rad] of an arm joint above which a sample is not believed and is skipped '
                                 '(out_of_range); the parameter file holds no joint limits', 0.0, lo_open=True)
    window_span: float = setting('time [s] the online estimator\'s window covers, at least estimation.window '
                                 'samples; must exceed estimation.delay', 0.0, 10.0, lo_open=True)
    window_capacity: int = setting('most samples the estimator\'s window holds; above window_span * rate the '
                                   'span shrinks', 5, 100000)
    max_latency: float = setting('[s] from a sample\'s stamp to its answer: a later answer is not published '
                                 '(counted late); a backlog is decimated to its newest max_batch samples', 0.0, 10.0,
                                 lo_open=True)
    decimate: bool = setting('when samples queue up, take them all into the estimator and answer the newest '
                             'max_batch (the others counted decimated); false answers every sample in order, for '
                             'lossless replays and comparisons (latency then grows with the backlog, up to '
                             'max_latency)')
    max_batch: int = setting('most samples of a backlog answered in one run of the model, the newest ones: in '
                             'direct mode each extra one costs a tenth of the first; 1 answers the newest only',
                             1, 10000)
    backlog_age: float = setting('[s] a backlog sample older than this when the model runs is decimated, not '
                                 'answered late: a starved node keeps its answers fresh (the newest is answered '
                                 'up to max_latency)', 0.0, 10.0)
    output_period: float = setting('sample time [s] between the per-contact topics and ~/grasp_margin; ~/state '
                                   'and ~/slip go every answered sample; 0 = every sample', 0.0, 10.0)
    expected_rate: float = setting('[Hz] input rate for counting lost samples from stamp gaps when the middleware '
                                   'gives no publication sequence numbers; 0 = do not count then', 0.0, 100000.0)
    strict_parameters: bool = setting('refuse to start when a parameter file or -p names an unknown parameter '
                                      '(otherwise a warning names it)')
    warn_quality: float = setting('Q_i above which a contact is reported WARN on /diagnostics (1 is slip)',
                                  0.0, 1.0, lo_open=True)
    advice_target: float = setting('Q_i target of ~/grip_advice: the widest gap keeping both Q_i at or below it',
                                   0.0, 1.0, lo_open=True, hi_open=True)
    advice_period: float = setting('sample time [s] between ~/grip_advice messages; 0 = every sample', 0.0, 10.0)
    warn_probability: float = setting('P(slip) at or above which the slip probability is WARN on /diagnostics '
                                      '(without an uncertainty section P(slip) is the slip flag)', 0.0, 1.0,
                                      lo_open=True)
    advice_probability: float = setting('P(slip) target of ~/grip_advice instead of advice_target, with an '
                                        'uncertainty section; 0 = use advice_target', 0.0, 1.0, hi_open=True)
    advice_joint: str = setting('joint name in the ~/grip_advice JointState')
    qos_reliability: str = setting('reliability of the joint_states subscription; best_effort also matches '
                                   'reliable publishers', choices=RELIABILITY)
    qos_depth: int = setting('queue depth of the joint_states subscription [messages]', 1, 10000)
    diagnostics_period: float = setting('wall time [s] between /diagnostics reports', 0.1, 60.0)
    markers_period: float = setting('sample time [s] between ~/markers messages; 0 = every sample', 0.0, 10.0)
    marker_frame: str = setting('frame_id of ~/markers: the robot base, the model\'s world frame, without '
                                'robot.frame_prefix (prepended as for the contact frames)')
    marker_force_scale: float = setting('ellipsoid size per newton of friction limit [m/N]', 0.0, 1.0,
                                        lo_open=True)
    marker_torque_scale: float = setting('ellipsoid size along the normal per N m of torsion limit [m/(N m)]',
                                         0.0, 1000.0, lo_open=True)
    log_throttle: float = setting('shortest wall time [s] between two log lines about bad input', 0.0, 3600.0)

    def __post_init__(self):
        _validate(self, 'monitor')


@dataclass(frozen=True)
class ReplaySettings:
    """The ``replay`` section: what ``slip_replay_node`` reads."""

    log: str = setting("joint log to play: a CSV log (data/README.md), or a rosbag2 bag (.mcap, .db3, or its "
                       "folder)")
    rate: float = setting('playback speed: 1 = real time, 2 = twice as fast; 0 = as fast as the monitor keeps up '
                          '(see ack_topic)', 0.0, 100.0)
    resample_rate: float = setting('[Hz] replay the log as a live stream (EGM) would arrive: positions of its offline '
                                   'smoothing spline (the tolerance for its motion kind, as slip-monitor analyze) '
                                   'on a uniform grid at this rate; 0 = the logged samples as they are', 0.0, 1000.0)
    loop: bool = setting('start again at the end (stamps jump back, as ros2 bag play --loop)')
    publish_clock: bool = setting('publish /clock from the log time, starting at clock_start, and stamp with it '
                                  '(for use_sim_time); otherwise stamps are wall time from the start')
    clock_start: float = setting('with publish_clock: /clock and stamp of the first sample [s]; later ones keep '
                                 "the log's offsets (ROS time 0 means no time yet)", 0.0, 1e9, lo_open=True)
    joint_names: tuple = setting('JointState names of q1..q6 (CSV) / arm joints read from the bag')
    gripper_joint: str = setting("JointState name of the finger gap q7 [m]; '' publishes the arm joints only")
    bag_topic: str = setting('JointState topic read from a bag')
    qos_depth: int = setting('queue depth of the reliable joint_states publisher [messages]', 1, 10000)
    ack_topic: str = setting("rate 0 only: the monitor's stamped output (sensor_msgs/JointState ~/state) whose "
                             "arrival releases the next sample; '' paces by ack_timeout alone")
    ack_lag: float = setting('rate 0 only: the monitor answers for sample t at t - ack_lag, its '
                             'estimation.delay [s]', 0.0, 10.0)
    ack_timeout: float = setting('rate 0 only: wall time [s] to wait for the answer before sending the next '
                                 'sample anyway (estimator warm-up, skipped samples)', 0.0, 10.0, lo_open=True)
    wait_for_subscribers: int = setting('subscribers of joint_states to wait for before the first sample',
                                        0, 1000)
    wait_timeout: float = setting('longest wall time [s] to wait for them; then start anyway', 0.0, 600.0)
    linger: float = setting('wall time [s] to stay up after the last sample so reliable readers get it',
                            0.0, 60.0)
    tick: float = setting('timer period [s] that checks which samples are due; their timing jitter',
                          0.0, 1.0, lo_open=True)

    def __post_init__(self):
        _validate(self, 'replay')


def ip_address(key, text, allow_empty=False):
    """The IPv4/IPv6 address ``text`` normalised ('' if allowed); ValueError naming key otherwise."""
    if allow_empty and text == '':
        return ''
    try:
        return str(ipaddress.ip_address(text))
    except ValueError:
        empty = " or '' for any" if allow_empty else ''
        raise ValueError(f'{key}={text!r}; expected an IP address such as 127.0.0.1{empty}') from None


@dataclass(frozen=True)
class EgmBridgeSettings:
    """The ``egm_bridge`` section (in config/nodes.yaml too): what ``irc5_egm_bridge`` reads, all at start-up."""

    bind_address: str = setting('local address to listen on; 0.0.0.0 listens on every interface')
    port: int = setting('UDP port the controller sends to (its UDPUC Remote Port Number)', 1, 65535)
    allowed_sender: str = setting("the controller's address; datagrams from any other are dropped; '' accepts all")
    joint_names: tuple = setting('JointState names of feedBack.joints, in order; a datagram with another number '
                                 'of joints is dropped (wrong_joint_count)')
    stamping: str = setting("robot_clock: feedBack.time mapped onto ROS time; receive_time: the arrival time",
                            choices=STAMPING_MODES)
    topic: str = setting('JointState topic')
    qos_depth: int = setting('queue depth of the reliable JointState publisher [messages]', 1, 10000)
    joint_bound: float = setting('[rad] sanity bound: a datagram holding a joint beyond +-joint_bound is dropped '
                                 '(out_of_range), never published; the monitor\'s monitor.joint_bound', 0.0, 1e6,
                                 lo_open=True)
    receive_buffer: int = setting('[bytes] kernel receive buffer (SO_RCVBUF) to ask for; the OS caps it at '
                                  'net.core.rmem_max; 0 keeps the OS default (net.core.rmem_default)', 0, 2 ** 31 - 1)
    reorder_window: int = setting('a seqno up to this far behind the newest is late (dropped, out_of_order); '
                                  'further behind, the controller restarted its count', 1, 1000)
    diagnostics_period: float = setting('wall time [s] between /diagnostics reports', 0.1, 60.0)
    clock_window: float = setting('[s] of robot time the clock-offset minimum filter looks back', 0.1, 60.0)

    def __post_init__(self):
        _validate(self, 'egm_bridge')
        object.__setattr__(self, 'bind_address', ip_address('egm_bridge.bind_address', self.bind_address))
        object.__setattr__(self, 'allowed_sender',
                           ip_address('egm_bridge.allowed_sender', self.allowed_sender, allow_empty=True))
        if not self.topic:
            raise ValueError("egm_bridge.topic=''; expected a topic name such as joint_states")


@dataclass(frozen=True)
class DemoSettings:
    """The ``demo`` section: how ``slip-monitor demo`` streams the log and sizes the estimator for it."""

    resample_rate: float = setting('[Hz] replay.resample_rate of the demo: kept low enough that the monitor has '
                                   'CPU to spare on a shared machine; 0 = the logged samples', 0.0, 1000.0)
    delay_intervals: float = setting('estimation.delay at least this many resampled intervals (the online '
                                     'spline\'s end effect, doc/estimation.md)', 0.0, 100.0, lo_open=True)
    window_span: float = setting('[s] estimation.window at least this much time of resampled samples',
                                 0.0, 10.0, lo_open=True)

    def __post_init__(self):
        _validate(self, 'demo')


# What slip_guard_node does with a goal that breaks the target (guard.on_unsafe).
ON_UNSAFE = ('retime', 'reject', 'forward')


@dataclass(frozen=True)
class GuardSettings:
    """The ``guard`` section: ``slip_guard_node`` and ``slip-monitor check-plan`` (plans before and while they run)."""

    joint_names: tuple = setting('names of the arm joints in plans and joint_states, in the robot model\'s order '
                                 '(the default, the IRB 140\'s q1..q6, stands for a URDF robot\'s own names)')
    gripper_joint: str = setting("name of the finger gap q7 [m] in plans and joint_states; '' never reads it")
    finger_gap: float = setting('finger gap q7 [m] for plans and joint states without the gripper joint; '
                                'changeable at run time', 0.0, 0.5, lo_open=True, dynamic=True)
    target: float = setting('Q_i target: verdict, grip needed, retiming and grip advice keep every Q_i at or '
                            'below it', 0.0, 1.0, lo_open=True, hi_open=True)
    max_probability: float = setting('P(slip) target instead of target: each plan and goal is held to the Q_i '
                                     'at which P(slip) is this at its widest spread; needs the parameter file\'s '
                                     'uncertainty section; 0 = use target', 0.0, 1.0, hi_open=True)
    min_gap: float = setting('tightest finger gap the gripper may close to [m]', 0.0, 0.5, lo_open=True)
    retime: bool = setting('publish the slip-safe time-optimal retiming of every plan on ~/plan_safe')
    velocity_limits: list = setting('joint speed limits [rad/s or m/s], one per arm joint, then the finger gap\'s '
                                    '[m/s], for the retiming', 0.0, 1000.0, lo_open=True)
    acceleration_limits: list = setting('joint acceleration limits [rad/s^2 or m/s^2], one per arm joint, then the '
                                        'finger gap\'s [m/s^2], for the retiming', 0.0, 1e5, lo_open=True)
    grid_points: int = setting('toppra grid points over a plan', 10, 100000)
    output_step: float = setting('[s] spacing of the retimed plan\'s points (closer where needed to hold the '
                                 'target)', 0.0005, 1.0)
    min_step: float = setting('[s] closest spacing of the retimed plan\'s points', 0.0001, 1.0)
    smoothing: float = setting('[s] the retiming\'s path acceleration is averaged over this long, so the '
                               'controller\'s quintic does not overshoot its steps', 0.0, 1.0)
    polygon_sides: int = setting('sides of the inscribed friction polygons of the retiming (a multiple of 4)',
                                 8, 256)
    forecast_horizon: float = setting('[s] ~/forecast: the largest Q_i predicted over this much of the running '
                                      'plan ahead', 0.0, 10.0, lo_open=True)
    gripper_speed: float = setting('[m/s] finger gap speed of the gripper: grip advice comes early enough for it',
                                   0.0, 10.0, lo_open=True)
    tracking_tolerance: float = setting('[rad or m] largest joint deviation from the running plan; beyond it '
                                        '~/forecast falls back to the reactive estimate', 0.0, 10.0, lo_open=True)
    reactive_topic: str = setting("the monitor's stamped record (sensor_msgs/JointState ~/state), the reactive "
                                  "estimate when the joints leave the plan; '' = none")
    qos_depth: int = setting('queue depth of the subscriptions [messages]', 1, 10000)
    controller_action: str = setting("the controller's FollowJointTrajectory action that ~/follow_joint_trajectory "
                                     "forwards goals to (e.g. /arm_controller/follow_joint_trajectory); '' serves "
                                     "no action")
    on_unsafe: str = setting('a goal whose check breaks the target: retime (forward the slip-safe retiming), '
                             'reject (refuse it, saying where and how badly) or forward (as it is, with the '
                             'forecast alarm); changeable at run time', choices=ON_UNSAFE, dynamic=True)
    max_slowdown: float = setting('a retimed goal may take at most this many times the goal\'s duration; a longer '
                                  'retiming is refused', 1.0, 100.0)
    controller_wait: float = setting('[s] how long a goal waits for the controller\'s action server before it is '
                                     'refused', 0.0, 60.0)

    def __post_init__(self):
        _validate(self, 'guard')
        if not self.joint_names:
            raise ValueError('guard.joint_names is empty; expected the arm joints')
        if self.polygon_sides % 4:
            raise ValueError(f'guard.polygon_sides={self.polygon_sides}; expected a multiple of 4')
        if self.min_step > self.output_step:
            raise ValueError(f'guard.min_step={self.min_step:g}; expected min_step <= output_step '
                             f'({self.output_step:g})')


def nodes_config_path():
    """config/nodes.yaml, the nodes' default settings, beside the model's parameter file."""
    return Path(default_params_path()).with_name('nodes.yaml')


def node_defaults(section):
    """The default values of one section (``monitor``, ``replay``, ``guard``, ``demo``) of nodes.yaml."""
    path = nodes_config_path()
    try:
        raw = ros_parameters(yaml.safe_load(path.read_text()), path)
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f'{path}: cannot read the nodes\' default settings ({err})') from None
    if not isinstance(raw.get(section), dict):
        raise ValueError(f'{path}: no {section} section')
    return raw[section]


def package_sections():
    """The top-level sections of the package's parameter files: the model's and every node's settings."""
    sections = set()
    for path in (default_params_path(), nodes_config_path()):
        sections.update(ros_parameters(yaml.safe_load(Path(path).read_text()), path))
    return sections
