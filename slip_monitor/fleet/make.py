"""A SYNTHETIC fleet to test and benchmark on: varied JointState bags of several robots, and a few broken files.

The robots are the presets': the IRB 140 with the thesis's ball (three
cells' worth), the Franka-like arm with its box, the UR-like arm with its
bottle. An IRB 140 bag is a level up-down motion of
slip_monitor.experiments.synthetic (a chirp of rising frequency, a steady
oscillation, or a hold), written for its DH table; a preset arm's (a URDF)
is the grasp shake of slip_monitor.sim.shake from the preset's home, or a
hold. Amplitude, frequencies, sample rate, finger gap and storage (mcap,
sqlite3) are drawn from a seeded generator; each bag is stamped on one of
several days and labelled: SYNTHETIC in its name and its custom_data
(``source``), with ``robot``, ``cell`` and ``params`` (doc/fleet.md,
"Per-log metadata"), its JointState named as the preset's model names its
joints. The fast ones slip. A few files are broken on purpose: truncated,
emptied, corrupted, or holding no JointState topic.
"""

import math
from dataclasses import asdict, dataclass
from datetime import datetime
from functools import lru_cache
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore

from slip_monitor.experiments.synthetic import UpDownMotion, updown_chirp
from slip_monitor.logs.bag import BAG_VERSION, STORAGES, write_joint_bag
from slip_monitor.logs.motion_log import BAG_GRIPPER_JOINT, BAG_JOINT_NAMES, BAG_TOPIC
from slip_monitor.share import share_path
from slip_monitor.sim.setups import load_setup
from slip_monitor.sim.shake import Shake, grasp_shake
from slip_monitor.units import NS_PER_S

# (robot, cell, parameter file in config/, shake amplitude range [m] or None) of the made fleet: one line
# per robot. None: the synthetic up-down, made with the preset's DH table; a range: the grasp shake, whose
# amplitude is drawn from it (slip-monitor closed-loop's runs f and h: the box slides at 2.5 Hz past
# about 16 mm, the bottle past about 30 mm).
ROBOTS = (
    ('irb140-1', 'cell-a', 'irb140_pg70_ball.yaml', None),
    ('irb140-2', 'cell-a', 'irb140_pg70_ball.yaml', None),
    ('irb140-3', 'cell-b', 'irb140_pg70_ball.yaml', None),
    ('franka-1', 'cell-c', 'franka_hand_box.yaml', (0.004, 0.024)),
    ('ur-1', 'cell-d', 'ur_bottle.yaml', (0.015, 0.06)),
)
MOTION_KINDS = ('chirp', 'steady', 'hold')
SHAKE_KINDS = ('shake', 'hold')
SHAKE_FREQUENCY = (1.0, 3.0)          # [Hz] of a preset arm's shake
# Share of a shake bag's duration still at each end, and of each of its amplitude's ramps.
SHAKE_REST, SHAKE_RAMP = 0.1, 0.25
BROKEN_KINDS = ('truncated', 'empty', 'corrupt', 'no-jointstate')
SAMPLE_PERIODS = (0.004, 0.01)        # [s]: EGM's 250 Hz, the IRC5 log's 100 Hz
FINGER_GAPS = (0.04765, 0.0457)       # [m]: Table 5.1's gaps
AMPLITUDE = (0.02, 0.08)              # [m] peak-to-peak, uniform
CHIRP_END = (2.5, 5.0)                # [Hz] final frequency of a chirp: the faster ones slip
STEADY = (1.0, 4.0)                   # [Hz] frequency of a steady oscillation
# Share of a bag's duration still before and after the oscillation, and of its ramps.
REST_BEFORE, REST_AFTER, RAMP = 0.15, 0.1, 0.1
FIRST_DAY = '2026-12-01T06:00:00+00:00'
SECONDS_PER_DAY = 86400
# One broken file per this many bags (at least one of each kind when there is room for it).
BROKEN_EVERY = 50
STRING = 'std_msgs/msg/String'


@dataclass(frozen=True)
class MadeLog:
    """One file of the made fleet: path, kind (a motion kind or a broken kind), robot, whether it is broken."""

    path: Path
    kind: str
    robot: str
    broken: bool


def _motion(rng, kind, duration):
    rest_before, rest_after = REST_BEFORE * duration, REST_AFTER * duration
    oscillation = duration - rest_before - rest_after
    common = dict(rest_before=rest_before, oscillation=oscillation, rest_after=rest_after,
                  ramp=min(UpDownMotion.ramp, RAMP * duration), sample_period=float(rng.choice(SAMPLE_PERIODS)),
                  finger_gap=float(rng.choice(FINGER_GAPS)), amplitude=float(rng.uniform(*AMPLITUDE)))
    if kind == 'chirp':
        return UpDownMotion(f_start=UpDownMotion.f_start, f_end=float(rng.uniform(*CHIRP_END)), **common)
    if kind == 'steady':
        f = float(rng.uniform(*STEADY))
        return UpDownMotion(f_start=f, f_end=f, **common)
    return UpDownMotion(**dict(common, amplitude=0.0))


@lru_cache(maxsize=None)
def _setup(preset):
    """sim.setups' Setup of a parameter file in config/: its Params, arm joint names, home and cell settings."""
    return load_setup(share_path('config', preset))


def _held_gap(setup):
    """Finger gap [m] where sim_cell_node's pads settle on a rigid object held with the set force F.

    2 pad_compliance F inside the object's width.
    """
    params = setup.params
    return params.object.width_m - 2 * setup.cell.pad_compliance * params.gripper.grip_force.force


def _shake(rng, kind, duration, preset, sample_period, amplitudes):
    """(t, q (T, n + 1), Shake) of a preset arm's shake (or hold) filling duration."""
    setup = _setup(preset)
    params, home, gap = setup.params, setup.home, _held_gap(setup)
    rest, ramp = SHAKE_REST * duration, SHAKE_RAMP * duration
    shake = Shake(frequency=float(rng.uniform(*SHAKE_FREQUENCY)),
                  amplitude=float(rng.uniform(*amplitudes)) if kind == 'shake' else 0.0,
                  gap=gap, ramp=ramp, hold=duration - 2 * (rest + ramp), rest=rest)
    t, q = grasp_shake(params, home, shake, sample_period)
    return t, q, shake


def _kinds(robot):
    """The motion kinds of a ROBOTS line: the up-down's for a DH arm, the shake's for a preset's URDF arm."""
    return MOTION_KINDS if robot[3] is None else SHAKE_KINDS


def _start_ns(index, n, days):
    """Stamp [ns] of bag index's first message: the bags spread evenly over the days."""
    first = int(datetime.fromisoformat(FIRST_DAY).timestamp())
    return (first + int(index * days * SECONDS_PER_DAY / max(n, 1))) * NS_PER_S


def _write_motion_bag(path, rng, index, n, days, duration, storage, robot, kind):
    name, cell, preset, amplitudes = robot
    setup = _setup(preset)
    if amplitudes is None:
        motion = _motion(rng, kind, duration)
        t, q = updown_chirp(motion, setup.params.robot)
    else:
        t, q, motion = _shake(rng, kind, duration, preset, float(rng.choice(SAMPLE_PERIODS)), amplitudes)
    stamps = _start_ns(index, n, days) + np.round(t * NS_PER_S).astype(np.int64)
    meta = {'experiment': f'fleet-{index:05d} (SYNTHETIC)',
            'source': 'SYNTHETIC: made by slip-monitor make-fleet, not a measurement',
            'robot': name, 'cell': cell, 'params': preset, 'motion': 'linear', 'motion_kind': kind,
            'settings': ', '.join(f'{key}={value:g}' for key, value in asdict(motion).items())}
    names = (list(BAG_JOINT_NAMES) if amplitudes is None else list(setup.joint_names)) + [BAG_GRIPPER_JOINT]
    write_joint_bag(path, stamps, names, q, topic=BAG_TOPIC, storage=storage, meta=meta)


def _storage_file(folder):
    return next(p for p in Path(folder).iterdir() if p.suffix in ('.mcap', '.db3'))


def _write_string_bag(path, storage):
    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(path, version=BAG_VERSION, storage_plugin=STORAGES[storage])
    writer.set_custom_data('source', 'SYNTHETIC: made by slip-monitor make-fleet, a bag without JointState')
    with writer:
        connection = writer.add_connection('/chatter', STRING, typestore=typestore)
        for k in range(10):
            message = typestore.types[STRING](data=f'SYNTHETIC message {k}')
            writer.write(connection, k * NS_PER_S // 10, typestore.serialize_cdr(message, STRING))


def _break(path, how, rng):
    """Make the good bag at path broken in the way ``how``: 'truncated', 'empty' or 'corrupt'."""
    data_file = _storage_file(path)
    data = bytearray(data_file.read_bytes())
    if how == 'truncated':
        data = data[:len(data) // 2]
    elif how == 'empty':
        data = bytearray()
    else:
        third = len(data) // 3
        data[third:2 * third] = rng.integers(0, 256, third, dtype=np.uint8).tobytes()
    data_file.write_bytes(bytes(data))


def make_fleet(out, n, duration=4.0, days=7, seed=0, broken=None):
    """Write n SYNTHETIC bags into the folder out (created; must not hold bags of these names): [MadeLog].

    duration [s] of each motion; days over which their stamps spread;
    broken: how many of the n are broken files (default one in
    BROKEN_EVERY, at least one of each kind when n allows).
    """
    if n < 1:
        raise ValueError(f'--logs={n}; expected at least 1')
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f'--duration={duration!r}; expected a finite duration > 0 [s]')
    if broken is None:
        broken = min(max(len(BROKEN_KINDS), n // BROKEN_EVERY), n // 2)
    if not 0 <= broken <= n:
        raise ValueError(f'--broken={broken}; expected 0 <= broken <= --logs ({n})')
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    # The broken files are spread through the fleet, not bunched at its end.
    broken_at = set(np.linspace(0, n - 1, broken, dtype=int).tolist()) if broken else set()
    storages = sorted(STORAGES)
    made = []
    for index in range(n):
        robot = ROBOTS[index % len(ROBOTS)]
        storage = storages[index % len(storages)]
        if index in broken_at:
            how = BROKEN_KINDS[len([i for i in broken_at if i < index]) % len(BROKEN_KINDS)]
            path = out / f'{index:05d}_broken-{how}_{storage}_SYNTHETIC'
            if how == 'no-jointstate':
                _write_string_bag(path, storage)
            else:
                _write_motion_bag(path, rng, index, n, days, duration, storage, robot, _kinds(robot)[0])
                _break(path, how, rng)
            made.append(MadeLog(path=path, kind=how, robot=robot[0], broken=True))
            continue
        # Each robot goes through its kinds in turn, over its own bags.
        kind = _kinds(robot)[(index // len(ROBOTS)) % len(_kinds(robot))]
        path = out / f'{index:05d}_{robot[0]}_{kind}_{storage}_SYNTHETIC'
        _write_motion_bag(path, rng, index, n, days, duration, storage, robot, kind)
        made.append(MadeLog(path=path, kind=kind, robot=robot[0], broken=False))
    return made
