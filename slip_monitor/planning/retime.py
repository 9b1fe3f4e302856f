"""Slip-safe retiming of a plan: uniform time scaling, and time-optimal retiming of the same path (toppra).

Uniform scaling runs the plan k times slower: q_d / k, q_dd / k^2. Gravity
does not scale, so no k helps when the plan's own poses at rest already
exceed the target.

Time-optimal retiming keeps the path and changes only the speed along it:
toppra (reachability analysis, Pham & Pham 2018) under the joint velocity
and acceleration limits and the grasp (:mod:`.grasp_constraint`). The plan
is cut at its stops (every joint at rest); each moving piece is
re-parameterised by its joint-space arc length and retimed from rest to
rest, the stops keep their durations.

The written plan is what the controller executes, so it is verified as
such: its points (positions, velocities, accelerations) are interpolated
per segment with the controller's quintic and the model is run on that
(:func:`slip_monitor.planning.check.check_plan`). toppra's path
acceleration jumps between grid intervals and at rest, and a quintic
overshoots at a jump, so it is averaged over time first
(:func:`smoothed_piece`); every segment where Q_i still exceeds the target
or a limit is broken is split (more points there), down to ``min_step``.
If that is not enough the retiming is repeated with the target and limits
tightened.
"""

from dataclasses import dataclass, replace
import logging
import math

import numpy as np

from slip_monitor.planning.check import (check_motion, check_target, DEFAULT_JOINTS, DEFAULT_STEP, plan_motion,
                                         PlanMotion)
from slip_monitor.planning.plan import evaluate_plan, make_plan, PlanError

# Speeds below this fraction of the plan's peak joint speed count as a stop: a smoothing spline
# through the samples of a stopped robot still creeps at up to about 1 % of the peak, and at a turn
# of the path the speed passes through zero between two samples.
STOP_FRACTION = 0.02
# A straight stretch shorter than this [rad, m] is no motion, only its pause.
STILL = 1e-9
# Relative size of velocity products that are round-off, not motion.
ROUND_OFF = 1e-12
# Each retried retiming tightens the target and the limits by this factor.
TIGHTEN = 0.99
RETRIES = 8
# Joint limits are checked on the written plan with this relative slack: toppra enforces them at its
# grid points, the quintic between them may exceed by a hair.
LIMIT_TOLERANCE = 0.01
# Split rounds of the written plan before tightening.
SPLIT_ROUNDS = 8
# A piece of the plan gets at least this many toppra grid intervals, however short.
MIN_PIECE_GRID = 50
# The smoothed time law is held on a grid this fine [s] (or finer), so its s_dd changes in small steps.
FINE_STEP = 2.5e-4
# Longest k tried by uniform scaling (a plan 1000 times slower is no longer a plan) and its precision.
K_MAX = 1000.0
K_TOLERANCE = 1e-4


@dataclass(frozen=True)
class JointLimits:
    """Symmetric limits of the model joints (the arm joints, then the finger gap).

    velocity (n,) [rad/s or m/s], acceleration (n,) [rad/s^2 or m/s^2], all > 0, n >= 2.
    """

    velocity: tuple
    acceleration: tuple

    def __post_init__(self):
        for name in ('velocity', 'acceleration'):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) < 2 or not all(math.isfinite(v) and v > 0 for v in values):
                raise ValueError(f'{name}_limits={list(values)!r}; expected values > 0, one per arm joint and the '
                                 'finger gap')
            object.__setattr__(self, name, values)
        if len(self.velocity) != len(self.acceleration):
            raise ValueError(f'velocity_limits has {len(self.velocity)} values, acceleration_limits '
                             f'{len(self.acceleration)}; expected one each per arm joint and the finger gap')

    def for_plan(self, plan, joints):
        """(n, 2) velocity and (n, 2) acceleration bounds in the plan's joint order."""
        order = (*joints.arm_joints, joints.gripper_joint)
        index = [order.index(name) for name in plan.joint_names]
        v, a = np.asarray(self.velocity)[index], np.asarray(self.acceleration)[index]
        return np.column_stack([-v, v]), np.column_stack([-a, a])


@dataclass(frozen=True)
class UniformScaling:
    """Smallest k >= 1 with max Q_i <= target: feasible, k (nan if none), duration [s], max_quality, reason."""

    feasible: bool
    k: float
    duration: float
    max_quality: float
    reason: str


def scaled(motion, k):
    """The motion k times slower: t k, q_d / k, q_dd / k^2."""
    return PlanMotion(motion.t * k, motion.q, motion.qd / k, motion.qdd / k ** 2, motion.interpolation,
                      motion.gap_in_plan)


def uniform_scaling(motion, params, target, limits=None, mode=None):
    """Smallest k >= 1 with max Q_i <= target when the motion runs k times slower (and within the limits).

    :param motion: PlanMotion; :param params: Params; :param target: 0 < target < 1.
    :param limits: JointLimits the scaled motion must also respect, or None.
    :return: :class:`UniformScaling`. Q_i is not monotone in k (a deceleration
        may cancel gravity), so k is the first feasible one on a geometric
        scan (steps of 2 %) refined by bisection to K_TOLERANCE.
    """
    target = check_target(target)
    duration = float(motion.t[-1] - motion.t[0])
    k_limits = 1.0
    if limits is not None:
        k_limits = max(1.0, float(np.max(np.abs(motion.qd) / np.asarray(limits.velocity))),
                       float(np.sqrt(np.max(np.abs(motion.qdd) / np.asarray(limits.acceleration)))))

    def peak(k):
        return check_motion(scaled(motion, k), params, target, mode).peak_quality

    at_rest = check_motion(PlanMotion(motion.t, motion.q, 0 * motion.qd, 0 * motion.qdd, motion.interpolation,
                                      motion.gap_in_plan), params, target, mode)
    if at_rest.peak_quality > target:
        return UniformScaling(False, math.nan, math.inf, at_rest.peak_quality,
                              f'no k suffices: at rest (gravity alone) Q_i = {at_rest.peak_quality:.3g} > {target:g} '
                              f'at t = {at_rest.peak_time:.3f} s')
    first = peak(k_limits)
    if first <= target:
        reason = 'the plan as it is meets the target' if k_limits == 1.0 else 'the joint limits set k'
        return UniformScaling(True, k_limits, k_limits * duration, first, reason)
    lo, hi = k_limits, k_limits
    while True:
        hi = lo * 1.02
        if hi > K_MAX:
            return UniformScaling(False, math.nan, math.inf, first, f'no k <= {K_MAX:g} meets the target')
        top = peak(hi)
        if top <= target:
            break
        lo = hi
    while hi - lo > K_TOLERANCE * hi:
        mid = 0.5 * (lo + hi)
        top_mid = peak(mid)
        lo, hi, top = (lo, mid, top_mid) if top_mid <= target else (mid, hi, top)
    return UniformScaling(True, hi, hi * duration, top, f'{hi:.4g} times slower')


@dataclass(frozen=True)
class Retiming:
    """The answer of :func:`retime_plan`.

    plan: the written JointPlan (positions, velocities, accelerations);
    duration [s]; check: PlanCheck of the written plan as the controller
    interpolates it (quintic); max_quality there; target; verified: Q_i and the limits hold on it;
    tightened: the factor the target and limits were finally scaled by (1 =
    none); points: written points; reason.
    """

    plan: object
    duration: float
    check: object
    max_quality: float
    target: float
    verified: bool
    tightened: float
    points: int
    reason: str

    @classmethod
    def none_found(cls, target, tightened, reason):
        """The answer when no slip-safe time law exists: no plan, NaN duration and quality."""
        return cls(plan=None, duration=math.nan, check=None, max_quality=math.nan, target=target, verified=False,
                   tightened=tightened, points=0, reason=reason)


class NoTimeLaw(ValueError):
    """toppra finds no slip-safe speed along the path (or it does not move); the message says where."""


@dataclass(frozen=True)
class RetimingProblem:
    """What one toppra retiming of a plan's path needs.

    t (T,) [s], values (T, n), rates (T, n): the plan sampled (plan joint
    order); plan: the JointPlan; joints: JointMap; gap [m], hold: as
    check_plan; params: Params; target: every Q_i <= target; velocity,
    acceleration (n,): the plan joints' limits; grid_points: toppra grid over
    the whole plan; sides: friction polygon sides; smoothing [s]: see
    :func:`smoothed_piece`.
    """

    t: np.ndarray
    values: np.ndarray
    rates: np.ndarray
    plan: object
    joints: object
    gap: object
    hold: object
    params: object
    target: float
    velocity: np.ndarray
    acceleration: np.ndarray
    grid_points: int
    sides: int
    smoothing: float

    def tightened(self, factor):
        """The same problem with the target and the limits scaled by factor (< 1: stricter)."""
        return replace(self, target=self.target * factor, velocity=self.velocity * factor,
                       acceleration=self.acceleration * factor)


@dataclass(frozen=True)
class _Piece:
    """One moving stretch of the plan: its arc-length path and toppra's time law over it."""

    path: object
    gridpoints: np.ndarray
    times: np.ndarray   # at the grid points, from the piece's start [s]
    sd: np.ndarray      # s_d at the grid points
    sdd: np.ndarray     # s_dd on each grid interval

    @property
    def duration(self):
        return float(self.times[-1])

    def speed(self, t):
        """Path coordinate s, s_d and s_dd (T,) each at times t (T,) from the piece's start."""
        i = np.clip(np.searchsorted(self.times, t, side='right') - 1, 0, self.sdd.size - 1)
        tau = np.clip(t - self.times[i], 0.0, None)
        s = np.clip(self.gridpoints[i] + self.sd[i] * tau + 0.5 * self.sdd[i] * tau ** 2, self.gridpoints[0],
                    self.gridpoints[-1])
        return s, np.clip(self.sd[i] + self.sdd[i] * tau, 0.0, None), self.sdd[i]

    def sample(self, t):
        """Path values, velocities, accelerations (T, n) at times t (T,) from the piece's start."""
        s, sd, sdd = self.speed(t)
        dq, ddq = self.path(s, 1), self.path(s, 2)
        return self.path(s), dq * sd[:, None], dq * sdd[:, None] + ddq * (sd ** 2)[:, None]


@dataclass(frozen=True)
class Stretch:
    """One rest-to-rest stretch of the plan: samples start..end, a stop [s] before it, straight or the plan's path."""

    start: int
    end: int
    stop_before: float
    straight: bool


def _reverses(qd, a, b, peak):
    """Whether the joint velocity turns back anywhere in samples a..b-1 (a cusp of the path).

    Round-off around an exact rest (velocities of 1e-17) is no turn.
    """
    return bool(np.any(np.einsum('ij,ij->i', qd[a:b - 1], qd[a + 1:b]) < -ROUND_OFF * peak ** 2))


def motion_pieces(t, qd_plan):
    """The plan cut at its stops into rest-to-rest :class:`Stretch` es (empty when it does not move).

    A stop is a run of samples where every joint is slower than
    STOP_FRACTION of the plan's peak speed: a dwell, or a turn of the path.
    There the direction of motion is ill-defined (a smoothing spline creeps
    about, a turn is a cusp of the path) and no speed profile follows it
    smoothly along the arc length, so a stop inside the plan becomes the
    straight joint-space line between its ends, retimed on its own, and its
    duration is kept as a pause before it. The path deviates from the plan
    by the little it creeps there. The slow ends of the plan belong to the
    first and last stretch unless they turn back.
    """
    speed = np.max(np.abs(qd_plan), axis=1)
    slow = speed <= STOP_FRACTION * max(float(speed.max()), np.finfo(float).tiny)
    if slow.all():
        return []
    edges = np.flatnonzero(np.diff(np.r_[0, slow.astype(int), 0]))
    stretches, cursor = [], 0
    for a, b in zip(edges[::2], edges[1::2]):
        end_of_plan = a == 0 or b == t.size
        if end_of_plan and not _reverses(qd_plan, a, b, speed.max()):
            continue
        if a > cursor:
            stretches.append(Stretch(cursor, int(a), 0.0, False))
        stretches.append(Stretch(int(a), int(b - 1), 0.0 if end_of_plan else float(t[b - 1] - t[a]), True))
        cursor = int(b - 1)
    if cursor < t.size - 1:
        stretches.append(Stretch(cursor, t.size - 1, 0.0, False))
    return stretches


def _arc_length_path(q):
    import toppra
    step = np.linalg.norm(np.diff(q, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(step)]
    keep = np.r_[True, np.diff(s) > 1e-9 * max(s[-1], 1e-12)]
    return toppra.SplineInterpolator(s[keep], q[keep])


def _toppra_speed(path, constraints, grid_points):
    """(gridpoints (S,), s_d (S,)) of toppra's time-optimal parameterisation, or None when infeasible."""
    from toppra.algorithm import TOPPRA
    # An infeasible piece is an answer here (a reason string), not a warning on the console.
    logging.getLogger('toppra').setLevel(logging.ERROR)
    gridpoints = np.linspace(path.path_interval[0], path.path_interval[1], grid_points + 1)
    algorithm = TOPPRA(constraints, path, gridpoints=gridpoints, solver_wrapper='seidel')
    _, sd, _ = algorithm.compute_parameterization(0.0, 0.0)
    if sd is None or np.any(~np.isfinite(sd)):
        return None
    return gridpoints, np.clip(sd, 0.0, None)


def smoothed_piece(piece, smoothing, step=FINE_STEP):
    """The piece's time law with s_dd averaged over `smoothing` seconds (a triangular kernel in time), as a _Piece.

    toppra's s_dd is constant per grid interval and jumps between them, and
    at both ends, from rest to full acceleration; a controller's quintic
    through points of such a law overshoots at every jump (by a third of an
    acceleration limit at a start from rest). Averaging s_dd over time turns
    each jump into a ramp, the starts and stops too, and keeps |s_dd| within
    the largest in the window. A convolution keeps the integrals of s_dd
    and s_d, so the piece still goes from rest to rest over the same path
    length, `smoothing` seconds longer. The law is held on a grid of `step`,
    or of MIN_PIECE_GRID intervals when the piece is shorter.
    """
    n = max(int(math.ceil(piece.duration / step)), MIN_PIECE_GRID)
    dt = piece.duration / n
    _, sd, _ = piece.speed(dt * np.arange(n + 1))
    width = max(int(round(0.5 * smoothing / dt)), 1)
    box = np.full(width, 1.0 / width)
    sdd = np.convolve(np.convolve(np.diff(sd) / dt, box), box)
    sd = np.clip(np.r_[0.0, np.cumsum(sdd) * dt], 0.0, None)
    sd[-1] = 0.0  # the sum of s_dd is zero up to round-off
    # s is the exact integral of the piecewise-constant s_dd; round-off in its end is taken out by scaling.
    travelled = np.r_[0.0, np.cumsum(0.5 * (sd[1:] + sd[:-1]) * dt)]
    scale = (piece.gridpoints[-1] - piece.gridpoints[0]) / travelled[-1]
    sd = sd * scale
    return _Piece(piece.path, piece.gridpoints[0] + scale * travelled, dt * np.arange(sd.size), sd,
                  np.diff(sd) / dt)


def _piece(path, gridpoints, sd):
    ds = np.diff(gridpoints)
    dt = 2.0 * ds / np.maximum(sd[:-1] + sd[1:], np.finfo(float).tiny)
    # The piecewise-constant s_dd that carries s_d^2 exactly from grid point to grid point.
    return _Piece(path, gridpoints, np.r_[0.0, np.cumsum(dt)], sd, (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds))


def time_law(problem):
    """[(stop before [s], _Piece), ...] of a RetimingProblem; NoTimeLaw saying where toppra finds none.

    PlanError when the plan does not start and end at rest.
    """
    # toppra imports matplotlib (about a second): only when a plan is retimed, not for every check.
    import toppra.constraint as tc

    from slip_monitor.planning.grasp_constraint import BRANCH_PUSH_1, BRANCH_PUSH_2, D_COLUMN, GraspConstraint
    t, values, rates, plan = problem.t, problem.values, problem.rates, problem.plan
    params, target, sides = problem.params, problem.target, problem.sides
    pieces = motion_pieces(t, rates)
    if not pieces:
        raise NoTimeLaw('the plan does not move')
    peak = np.max(np.abs(rates))
    for k, name in ((0, 'starts'), (-1, 'ends')):
        if np.max(np.abs(rates[k])) > STOP_FRACTION * peak:
            raise PlanError(f'point {0 if k == 0 else plan.n_points - 1}: velocities are not zero; retiming needs '
                            f'a plan that {name} at rest')

    def to_model(v, derivative):
        return problem.joints.model_joints(plan, v, problem.gap, problem.hold, derivative)

    moving = sum(t[p.end] - t[p.start] for p in pieces)
    law, stop = [], 0.0
    for piece in pieces:
        start, end = piece.start, piece.end
        stop += piece.stop_before
        ends = values[[start, end]] if piece.straight else values[start:end + 1]
        if piece.straight and np.linalg.norm(ends[-1] - ends[0]) <= STILL:
            continue
        path = _arc_length_path(ends)
        n_grid = max(int(round(problem.grid_points * (t[end] - t[start]) / moving)), MIN_PIECE_GRID)
        limits_rows = [tc.JointVelocityConstraint(problem.velocity),
                       tc.JointAccelerationConstraint(problem.acceleration,
                                                      discretization_scheme=tc.DiscretizationType.Interpolation)]
        grasp = GraspConstraint(to_model, params, target, sides)
        found = _toppra_speed(path, limits_rows + [grasp], n_grid)
        if found is None:
            raise NoTimeLaw(f'toppra found no slip-safe speed along the path from t = {t[start]:.3f} s to '
                            f'{t[end]:.3f} s (even at rest some Q_i > {target:.3g}, or the limits conflict)')
        gridpoints, sd = found
        # Second pass: where the object pushes on one finger, that finger's normal bound is active and its
        # extra squeeze counts; the first pass's speeds stay feasible, so this is never slower.
        a, b, c = grasp.coefficients
        u = np.r_[np.diff(sd ** 2) / (2.0 * np.diff(gridpoints)), 0.0]
        d = a[:, D_COLUMN] * u + b[:, D_COLUMN] * sd ** 2 + c[:, D_COLUMN]
        branch = np.where(d > 0, BRANCH_PUSH_1, np.where(d < 0, BRANCH_PUSH_2, 0))
        refined = _toppra_speed(path, limits_rows + [GraspConstraint(to_model, params, target, sides, branch)],
                                n_grid)
        fastest = _piece(path, gridpoints, sd)
        if refined is not None:
            second = _piece(path, *refined)
            fastest = second if second.duration <= fastest.duration else fastest
        law.append((stop, smoothed_piece(fastest, problem.smoothing)))
        stop = 0.0
    return law


class _RetimedLaw:
    """The retimed plan as a function of time: moving pieces joined by the plan's stops."""

    def __init__(self, law, first_values):
        self.segments = []
        offset = 0.0
        for stop, piece in law:
            offset += stop
            self.segments.append((offset, piece))
            offset += piece.duration
        self.duration = offset
        self.first_values = first_values

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        q = np.tile(self.first_values, (t.size, 1))
        qd, qdd = np.zeros_like(q), np.zeros_like(q)
        for start, piece in self.segments:
            later = t >= start
            inside = later & (t <= start + piece.duration)
            hold = later & ~inside
            if inside.any():
                q[inside], qd[inside], qdd[inside] = piece.sample(t[inside] - start)
            if hold.any():
                q[hold] = piece.path(piece.gridpoints[-1:])[0]
                qd[hold] = qdd[hold] = 0.0
        return q, qd, qdd


def _write(plan, law, times):
    q, qd, qdd = law(times)
    return make_plan(plan.joint_names, times, q, qd, qdd, stamp_ns=plan.stamp_ns, frame_id=plan.frame_id)


def _violations(check, motion, limits_model, target):
    """Sample mask (T,) where the written plan breaks the target or a limit."""
    velocity, acceleration = (np.asarray(v) for v in limits_model)
    over = np.max(check.quality_contacts, axis=1) > target
    over |= np.any(np.abs(motion.qd) > velocity * (1 + LIMIT_TOLERANCE), axis=1)
    over |= np.any(np.abs(motion.qdd) > acceleration * (1 + LIMIT_TOLERANCE), axis=1)
    return over


def retime_plan(plan, params, limits, target=0.5, joints=None, gap=None, hold=None, grid_points=500,
                output_step=0.01, min_step=0.001, sides=16, smoothing=0.02, step=DEFAULT_STEP):
    """Time-optimal slip-safe retiming of the plan's path, verified as the controller will execute it.

    :param plan: JointPlan, at rest at both ends.
    :param params: Params.
    :param limits: JointLimits of the seven model joints.
    :param target: every Q_i <= target, 0 < target < 1.
    :param joints, gap, hold, step: as :func:`check_plan`.
    :param grid_points: toppra grid over the whole plan (shared by its pieces).
    :param output_step: spacing of the written points [s], split down to min_step where needed.
    :param sides: sides of the inscribed friction polygons (multiple of 4).
    :param smoothing: [s] toppra's path acceleration is averaged over this long in time (:func:`smoothed_piece`).
    :return: :class:`Retiming`; ``plan`` None with the reason when none holds.
    """
    joints = joints or DEFAULT_JOINTS
    target = check_target(target)
    if not (0 < min_step <= output_step):
        raise ValueError(f'min_step={min_step!r}, output_step={output_step!r}; expected 0 < min_step <= output_step')
    motion = plan_motion(plan, joints, gap, hold, step)
    values, rates, _ = evaluate_plan(plan, motion.t)
    vlim, alim = limits.for_plan(plan, joints)
    problem = RetimingProblem(t=motion.t, values=values, rates=rates, plan=plan, joints=joints, gap=gap, hold=hold,
                              params=params, target=target, velocity=vlim, acceleration=alim,
                              grid_points=grid_points, sides=sides, smoothing=smoothing)
    limits_model = (limits.velocity, limits.acceleration)
    factor = 1.0
    for _ in range(RETRIES):
        try:
            law = _RetimedLaw(time_law(problem.tightened(factor)), values[0])
        except NoTimeLaw as err:
            return Retiming.none_found(target, factor, str(err))
        n = max(int(math.ceil(law.duration / output_step)), 1)
        times = law.duration * np.arange(n + 1) / n
        for _ in range(SPLIT_ROUNDS):
            written = _write(plan, law, times)
            # Between the written points too: the controller's quintic is what the grasp will feel.
            written_motion = plan_motion(written, joints, gap, hold, min(step, 0.5 * float(np.min(np.diff(times)))))
            check = check_motion(written_motion, params, target)
            bad = _violations(check, written_motion, limits_model, target)
            if not bad.any():
                return Retiming(plan=written, duration=law.duration, check=check, max_quality=check.peak_quality,
                                target=target, verified=True, tightened=factor, points=times.size,
                                reason=f'time-optimal under the limits and Q_i <= {target * factor:.4g} '
                                f'(toppra, {sides}-gon friction polygons, smoothed over {smoothing:g} s), '
                                f'written every {output_step:g} s, split to {float(np.min(np.diff(times))):.2g} s '
                                'where needed')
            segment = np.clip(np.searchsorted(times, written_motion.t[bad], side='right') - 1, 0, times.size - 2)
            segment = np.unique(segment)
            long_enough = segment[np.diff(times)[segment] > 2 * min_step]
            if long_enough.size == 0:
                break
            times = np.sort(np.r_[times, 0.5 * (times[long_enough] + times[long_enough + 1])])
        factor *= TIGHTEN
    return Retiming(plan=written, duration=law.duration, check=check, max_quality=check.peak_quality, target=target,
                    verified=False, tightened=factor, points=times.size,
                    reason=f'the written plan still breaks the target or a limit after {RETRIES} tightenings '
                    f'(max Q_i = {check.peak_quality:.3g})')
