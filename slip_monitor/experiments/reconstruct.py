"""SYNTHETIC reconstructions of the thesis's experiments (Chapter 5), as IRC5-style joint logs.

The thesis's joint logs were not available, so each experiment is rebuilt
from its motion program the way the IRC5 would have run and logged it:

- moves between programmed targets are time-optimal and jerk-limited
  (``ruckig``); a target with zone data is blended the way the IRC5 starts
  the next move when the TCP enters the zone: the next move begins from the
  current position, velocity and acceleration;
- the linear motion (UD, 5.1) is a Cartesian line of the level gripper along
  world z, turned into joints by damped least-squares inverse kinematics;
- the throw (T, 5.2, 6.2) moves joint 3 alone;
- the log holds positions only, in degrees and mm, at irregular intervals
  between 0.01 and 0.16 s (Ch. 6), from a seeded generator, so a rerun
  writes the same bytes.

The thesis gives neither the programs nor its logs, so the programs are
ours. Accelerations, jerks and axis speeds are the IRB 140's published limits
(the constants below, with their sources). Two settings were fitted to the
thesis rather than taken from a source: the UD stroke of 150 mm, set so that
the motion lasts as long as the thesis's timeline needs (12.34 s; slides are
seen up to 12.35 s after the start, Table 5.1), and the throws' zone z10,
read off the bends of Figure 6.2. The UD logs all run one program at the
same speeds (v100 ... v1500) and differ only in the finger gap q7 and their
seeded sample times, so whether the model predicts slip in a UD log depends
on its q7 alone; the throws likewise differ only in q7, the AccSet ramp of
T-6 and T-7, and their sample times. Finger gaps and the "Start" offsets come
from Tables 5.1 and 5.2 (data/observations.yaml).
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from slip_monitor.experiments.observations import load_observations
from slip_monitor.logs.joint_log import write_joint_log
from slip_monitor.model.params import GripperParams
from slip_monitor.model.robot import robot_model

SOURCE = 'SYNTHETIC reconstruction of the motion program, not the thesis\'s measurement'

# IRB 140 performance, ABB data sheet "IRB 140 Industrial Robot" (ROB0011EN):
# axis speeds (the same table as ARTE's IRB140 parameters.m), maximum TCP
# velocity, maximum TCP acceleration and the TCP's 0 -> 1 m/s acceleration time.
AXIS_MAX_SPEED_DEG_S = (200.0, 200.0, 260.0, 360.0, 360.0, 450.0)
TCP_MAX_SPEED = 2.5                 # [m/s]
TCP_MAX_ACCELERATION = 20.0         # [m/s^2]
TCP_ACCELERATION_TIME = 0.15        # [s] for 0 -> 1 m/s
# ABB publishes no jerk. Reaching 1 m/s in 0.15 s with a symmetric ramp up and
# down of the acceleration (its peak stays below 20 m/s^2) needs
# j = 4 dv / t^2 = 178 m/s^3; that is the jerk of AccSet 100, 100.
TCP_MAX_JERK = 4.0 * 1.0 / TCP_ACCELERATION_TIME ** 2   # [m/s^3]

# The IRC5's reported angle at the gripper's true zero on joint 6 (3.8.2): a
# log of the level gripper reads q6 = -26 deg.
Q6_LEVEL_DEG = -26.0

# IRC5 logging (Ch. 6): irregular intervals in [0.01, 0.16] s. Nothing more is
# known of their distribution; log-uniform covers the range without favouring
# either end. Times are whole microseconds so that the written 6-decimal
# times are exact.
SAMPLE_INTERVAL_S = (0.01, 0.16)
# Logging runs a little before and after the motion, as when it is started and
# stopped by hand.
LEAD_IN_S = 1.0
TAIL_S = 1.0
# Seeds of the sample-time generator: 100 + n for UD-n, 200 + n for T-n.
SEED_BASE = {'UD': 100, 'T': 200}

# 5.1, linear motion: up and down along world z with a rising frequency,
# about ten repetitions, from and back to the zero position. The program is
# not in the thesis; ours: ten repetitions of MoveL 150 mm down and back up,
# fine points (a reversal stops anyway), with RAPID's predefined speeddata
# from v100 to v1500. The stroke is set so that the motion lasts as long as the
# thesis's timeline needs (slides seen up to 12.35 s after the start, Table 5.1).
UD_STROKE = 0.150                                            # [m]
UD_SPEEDS = (0.100, 0.150, 0.200, 0.300, 0.400, 0.500, 0.600, 0.800, 1.000, 1.500)   # [m/s]

# 5.2 / 6.2, throw: joint 3 from 0 to -90 deg in three motion commands,
# -30 and -60 deg with zone data, a fine stop at -90 deg, at vmax (the
# IRB 140's maximum TCP speed). The zone is not in the thesis; the sharp bends
# of Figure 6.2 at -30 and -60 deg speak for a small one: z10, 10 mm of TCP path.
THROW_TARGETS_DEG = (-30.0, -60.0, -90.0)
THROW_ZONE_TCP = 0.010                                       # [m]
# AccSet's ramp (jerk) in % for the throws that set one (6.2); 100 % otherwise.
THROW_RAMP_PCT = {'T-6': 20.0, 'T-7': 50.0}

# Damped least squares for the Cartesian line: damping [m, rad], the pose
# error at which it stops [m, rad], and an iteration cap.
IK_DAMPING = 1e-4
IK_TOLERANCE = 1e-12
IK_MAX_ITERATIONS = 50
# Relative singular-value cut-off of the pseudo-inverse for joint rates.
PINV_RCOND = 1e-9


@dataclass(frozen=True)
class Move:
    """One motion command along a single path coordinate (TCP height [m] or joint angle [rad]).

    zone: blend distance to the target in path units; 0 is a fine point.
    """

    target: float
    max_velocity: float
    max_acceleration: float
    max_jerk: float
    zone: float = 0.0


@dataclass(frozen=True)
class Segment:
    """A move as executed: it runs from ``t_start`` for ``duration`` seconds of ``trajectory``."""

    t_start: float
    duration: float
    trajectory: Trajectory


def run_program(moves, start, t_start=0.0):
    """Execute moves from rest at ``start``, blending at zones, as jerk-limited ruckig trajectories.

    A move with a zone ends when the coordinate comes within ``zone`` of its
    target; the next move starts from that state (position, velocity,
    acceleration). Every other move ends at rest on its target.
    Returns the list of Segment.
    """
    otg = Ruckig(1)
    state = ([float(start)], [0.0], [0.0])
    segments = []
    t = t_start
    for k, move in enumerate(moves):
        inp = InputParameter(1)
        inp.current_position, inp.current_velocity, inp.current_acceleration = state
        inp.target_position = [float(move.target)]
        inp.max_velocity = [move.max_velocity]
        inp.max_acceleration = [move.max_acceleration]
        inp.max_jerk = [move.max_jerk]
        trajectory = Trajectory(1)
        result = otg.calculate(inp, trajectory)
        if result not in (Result.Working, Result.Finished):
            raise ValueError(f'move {k} to {move.target!r}: ruckig failed with {result}')
        duration = trajectory.duration
        if move.zone > 0.0 and k + 1 < len(moves):
            entry = move.target - math.copysign(move.zone, move.target - state[0][0])
            reached = trajectory.get_first_time_at_position(0, entry)
            if reached is not None:
                duration = reached
        position, velocity, acceleration = trajectory.at_time(duration)
        state = (list(position), list(velocity), list(acceleration))
        segments.append(Segment(t_start=t, duration=duration, trajectory=trajectory))
        t += duration
    return segments


def program_end(segments):
    return segments[-1].t_start + segments[-1].duration


def evaluate_program(segments, t, start):
    """Path coordinate and its rate at times t (N,): ``start`` before the first move, the last target after.

    Returns (position (N,), velocity (N,)).
    """
    t = np.asarray(t, dtype=float)
    position = np.empty(t.shape)
    velocity = np.zeros(t.shape)
    starts = np.array([s.t_start for s in segments])
    index = np.searchsorted(starts, t, side='right') - 1
    for i, (tk, k) in enumerate(zip(t, index)):
        if k < 0:
            position[i] = start
            continue
        segment = segments[k]
        local = min(tk - segment.t_start, segment.duration)
        p, v, _ = segment.trajectory.at_time(local)
        position[i], velocity[i] = p[0], v[0]
    return position, velocity


def sample_times(duration, rng):
    """IRC5-like sample times [s] from 0 past ``duration``, intervals log-uniform in SAMPLE_INTERVAL_S."""
    lo_us, hi_us = (round(x * 1e6) for x in SAMPLE_INTERVAL_S)
    n = int(duration / SAMPLE_INTERVAL_S[0]) + 2
    steps = np.rint(np.exp(rng.uniform(math.log(lo_us), math.log(hi_us), size=n))).astype(np.int64)
    steps = np.clip(steps, lo_us, hi_us)
    t_us = np.concatenate([[0], np.cumsum(steps)])
    last = int(np.searchsorted(t_us, round(duration * 1e6))) + 1
    return t_us[:last] / 1e6


def zero_pose(gap):
    """(7,) joints of the level gripper at the zero position, as the IRC5 reports them [rad, m]."""
    q = np.zeros(7)
    q[5] = math.radians(Q6_LEVEL_DEG)
    q[6] = gap
    return q


TCP_FRAME = 'link_6'      # the gripper's TCP, midway between the fingers: frame 6 (d6 = 234.9 mm, 3.8.2)
ELBOW_FRAME = 'link_2'    # frame 2, whose z axis is joint 3's


def _model(robot):
    return robot_model(robot, GripperParams())


def tcp_pose(q, robot):
    """T_w6 (N, 4, 4) of the TCP for joints q (N, 7)."""
    return _model(robot).frame_poses(q, TCP_FRAME)


def line_ik(p_target, R_target, q_start, robot):
    """Joints (N, 7) that put the TCP at p_target (N, 3) with orientation R_target (3, 3).

    Damped least squares on the six arm joints from q_start (7,) for every
    sample at once; the finger gap stays q_start[6].
    """
    q = np.tile(np.asarray(q_start, dtype=float), (len(p_target), 1))
    for _ in range(IK_MAX_ITERATIONS):
        tcp = tcp_pose(q, robot)
        p, R = tcp[:, :3, 3], tcp[:, :3, :3]
        # Small-angle orientation error, 1/2 sum_i r_i x r_d,i (Siciliano et al., 3.7.3).
        error = np.concatenate([p_target - p, 0.5 * np.cross(np.swapaxes(R, 1, 2), R_target.T).sum(axis=1)],
                               axis=1)
        if np.max(np.abs(error)) < IK_TOLERANCE:
            return q
        J = _model(robot).frame_jacobian(q, TCP_FRAME)[:, :, :6]
        JJt = J @ np.swapaxes(J, 1, 2) + IK_DAMPING ** 2 * np.eye(6)
        q[:, :6] += np.einsum('tji,tj->ti', J, np.linalg.solve(JJt, error[:, :, None])[:, :, 0])
    raise ValueError(f'line_ik: pose error {np.max(np.abs(error)):.3g} after {IK_MAX_ITERATIONS} iterations')


def joint_rates(q, tcp_velocity, robot):
    """Arm joint rates (N, 6) [rad/s] for a TCP translating at tcp_velocity (N, 3) without turning."""
    J = _model(robot).frame_jacobian(q, TCP_FRAME)[:, :, :6]
    twist = np.concatenate([tcp_velocity, np.zeros_like(tcp_velocity)], axis=1)
    # The zero position has q5 = 0, a wrist singularity (axes 4 and 6 aligned)
    # that a pure translation does not excite: a pseudo-inverse, not a solve.
    return np.einsum('tij,tj->ti', np.linalg.pinv(J, rcond=PINV_RCOND), twist)


def _check_axis_speeds(name, qd):
    peak = np.degrees(np.max(np.abs(qd), axis=0))
    over = np.flatnonzero(peak > np.asarray(AXIS_MAX_SPEED_DEG_S))
    if over.size:
        k = over[0]
        raise ValueError(f'{name}: axis {k + 1} reaches {peak[k]:.0f} deg/s; the IRB 140 allows '
                         f'{AXIS_MAX_SPEED_DEG_S[k]:.0f} deg/s')
    return peak


def linear_program():
    """Moves of the UD program along the TCP height above the zero position [m]."""
    moves = []
    for speed in UD_SPEEDS:
        for target in (-UD_STROKE, 0.0):
            moves.append(Move(target, speed, TCP_MAX_ACCELERATION, TCP_MAX_JERK))
    return moves


def throw_radius(robot):
    """Distance [m] from joint 3's axis to the TCP at the zero position."""
    q = zero_pose(0.0)[None]
    elbow = _model(robot).frame_poses(q, ELBOW_FRAME)[0]
    axis_point, axis = elbow[:3, 3], elbow[:3, 2]
    lever = tcp_pose(q, robot)[0, :3, 3] - axis_point
    return float(np.linalg.norm(lever - axis * (lever @ axis)))


def throw_program(ramp_pct, robot):
    """Moves of the T program along q3 [rad], and the joint limits used [rad/s, rad/s^2, rad/s^3]."""
    radius = throw_radius(robot)
    speed = min(math.radians(AXIS_MAX_SPEED_DEG_S[2]), TCP_MAX_SPEED / radius)
    acceleration = TCP_MAX_ACCELERATION / radius
    jerk = TCP_MAX_JERK / radius * ramp_pct / 100.0
    zone = THROW_ZONE_TCP / radius
    moves = [Move(math.radians(target), speed, acceleration, jerk, zone if k < len(THROW_TARGETS_DEG) - 1 else 0.0)
             for k, target in enumerate(THROW_TARGETS_DEG)]
    return moves, (speed, acceleration, jerk, radius)


def _seed(name):
    kind, number = name.split('-')
    return SEED_BASE[kind] + int(number)


def make_linear(name, observation, robot):
    """(t, q, meta) of a UD experiment."""
    gap = observation.finger_gap_mm * 1e-3
    q0 = zero_pose(gap)
    segments = run_program(linear_program(), 0.0, t_start=LEAD_IN_S)
    t = sample_times(program_end(segments) + TAIL_S, np.random.default_rng(_seed(name)))
    height, rate = evaluate_program(segments, t, 0.0)
    tcp0 = tcp_pose(q0[None], robot)[0]
    up = np.array([0.0, 0.0, 1.0])
    q = line_ik(tcp0[:3, 3] + height[:, None] * up, tcp0[:3, :3], q0, robot)
    # Rounding noise on the joints the line never moves would be logged as -0.000000.
    q[np.abs(q) < IK_TOLERANCE] = 0.0
    peak = _check_axis_speeds(name, joint_rates(q, rate[:, None] * up, robot))
    meta = _common_meta(name, observation, t, 'linear')
    meta.update({
        'note_program': f'start at the zero position, gripper level (q6 = {Q6_LEVEL_DEG:g} deg); '
                        f'{len(UD_SPEEDS)} x (MoveL {UD_STROKE * 1e3:g} mm down along world z, MoveL back up), '
                        'fine points; speeddata ' + ' '.join(f'v{v * 1e3:g}' for v in UD_SPEEDS) + ' mm/s',
        'note_limits': f'TCP path: a <= {TCP_MAX_ACCELERATION:g} m/s^2, j <= {TCP_MAX_JERK:.0f} m/s^3 '
                       '(AccSet 100, 100)',
        'note_limits_source': _LIMITS_SOURCE,
        'note_axis_speeds': 'peak over the samples ' + ' '.join(f'{x:.0f}' for x in peak)
                            + ' deg/s; IRB 140 limits ' + ' '.join(f'{x:.0f}' for x in AXIS_MAX_SPEED_DEG_S),
        'note_ik': 'damped least squares on the TCP pose (frame 6 origin), orientation held',
    })
    return t, q, meta


def make_throw(name, observation, robot):
    """(t, q, meta) of a T experiment."""
    gap = observation.finger_gap_mm * 1e-3
    ramp = THROW_RAMP_PCT.get(name, 100.0)
    moves, (speed, acceleration, jerk, radius) = throw_program(ramp, robot)
    segments = run_program(moves, 0.0, t_start=LEAD_IN_S)
    t = sample_times(program_end(segments) + TAIL_S, np.random.default_rng(_seed(name)))
    q3, _ = evaluate_program(segments, t, 0.0)
    q = np.tile(zero_pose(gap), (t.size, 1))
    q[:, 2] = q3
    meta = _common_meta(name, observation, t, 'throw')
    meta.update({
        'note_program': 'from the zero position, joint 3 only: MoveAbsJ to '
                        + ', '.join(f'{x:g}' for x in THROW_TARGETS_DEG)
                        + f' deg at vmax, z{THROW_ZONE_TCP * 1e3:g} at the first two, fine at the last; '
                        f'AccSet 100, {ramp:g}',
        'note_limits': f'joint 3: {math.degrees(speed):.1f} deg/s, {math.degrees(acceleration):.0f} deg/s^2, '
                       f'{math.degrees(jerk):.0f} deg/s^3 = TCP {TCP_MAX_SPEED:g} m/s (axis 3 allows '
                       f'{AXIS_MAX_SPEED_DEG_S[2]:g} deg/s), {TCP_MAX_ACCELERATION:g} m/s^2, '
                       f'{TCP_MAX_JERK * ramp / 100:.0f} m/s^3 at the TCP radius {radius * 1e3:.1f} mm',
        'note_limits_source': _LIMITS_SOURCE,
        'note_zone': f'z{THROW_ZONE_TCP * 1e3:g}: the next move starts from the current state when the TCP '
                     f'is within {THROW_ZONE_TCP * 1e3:g} mm ({math.degrees(THROW_ZONE_TCP / radius):.2f} deg) '
                     'of the target',
    })
    return t, q, meta


_LIMITS_SOURCE = ('ABB IRB 140 data sheet ROB0011EN: axis speeds, max TCP velocity 2.5 m/s, max TCP acceleration '
                  '20 m/s^2, 0-1 m/s in 0.15 s; jerk j = 4 * (1 m/s) / (0.15 s)^2 derived from the latter')


def _common_meta(name, observation, t, motion):
    return {
        'experiment': name,
        'source': SOURCE,
        'motion': motion,
        'start_video_s': f'{observation.start_video_s:.2f}',
        'motion_start_s': f'{LEAD_IN_S:.3f}',
        'finger_gap_source': f'q7 = {observation.finger_gap_mm:.2f} mm, Table {"5.1" if motion == "linear" else "5.2"}',
        'note_time': 'motion_start_s is the log time of the "Start" column (start_video_s, the video time at which '
                     'the motion starts); the thesis\'s observed times are relative to it',
        'note_sampling': f'positions only, {t.size} samples at irregular intervals, log-uniform in '
                         f'[{SAMPLE_INTERVAL_S[0]:g}, {SAMPLE_INTERVAL_S[1]:g}] s, numpy default_rng seed '
                         f'{_seed(name)}',
        'generator': 'slip-monitor make-experiments',
    }


def make_experiment(name, observations, robot):
    """(t (T,), q (T, 7) SI, meta dict) of one experiment, e.g. 'UD-5' or 'T-3'."""
    if name not in observations:
        raise ValueError(f'experiment {name!r} is not in the observations; expected one of {", ".join(observations)}')
    observation = observations[name]
    if observation.motion == 'linear':
        return make_linear(name, observation, robot)
    return make_throw(name, observation, robot)


def write_experiments(out_dir, robot, names=None, observations=None):
    """Write one CSV per experiment into out_dir; returns the paths written."""
    observations = load_observations() if observations is None else observations
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in names or list(observations):
        t, q, meta = make_experiment(name, observations, robot)
        path = out_dir / f'{name}.csv'
        write_joint_log(path, t, q, meta)
        paths.append(path)
    return paths
