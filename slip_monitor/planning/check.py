"""Check a plan before it runs: Q_i over time, the first predicted slip, and the grip it needs.

The model (:func:`slip_monitor.model.analyze`) needs q, q_d, q_dd; a plan
gives them exactly, ahead of time (:mod:`slip_monitor.planning.plan`).
:func:`check_plan` runs the model on a grid no coarser than ``step``
(1 ms) that also holds every point of the plan, where the controller's
accelerations may jump. :func:`grip_needed` finds the widest finger gap,
the gentlest grip F_ob (4.3), that keeps every Q_i (3.22) at or below a
target over the whole plan, by bisection on the full model: the contact
geometry and the object's inertia change with the gap, so each trial gap
reruns the model rather than holding the contact wrenches fixed.
"""

from dataclasses import dataclass
import math

import numpy as np

from slip_monitor.logs.motion_log import BAG_GRIPPER_JOINT, BAG_JOINT_NAMES
from slip_monitor.model import analyze
from slip_monitor.model.advice import least_force
from slip_monitor.model.params import with_grip_force
from slip_monitor.model.probability import SlipProbability, quality_target
from slip_monitor.planning.plan import evaluate_plan, interpolation_name, JointMap, plan_grid, PlanError

# The monitor's joint names (config/nodes.yaml), the default mapping of a plan's joints.
DEFAULT_JOINTS = JointMap(BAG_JOINT_NAMES, BAG_GRIPPER_JOINT)
# Model grid [s]: the thesis's 1 kHz (simulation.step), fine enough for every acceleration peak of a
# quintic segment; the plan's own points are added to it.
DEFAULT_STEP = 1e-3
# Bisection on the finger gap stops when the bracket is this narrow [m], far below what a gripper
# resolves (the PG 70 positions to 10 um); Q_i moves by about 1e-5 over it.
GAP_TOLERANCE = 1e-8
# grip_needed bisects every this many samples first; the full set is then evaluated once at that answer.
GRIP_STRIDE = 8
VERDICT_OK, VERDICT_OVER, VERDICT_SLIP = 'ok', 'over target', 'slip'
# Adaptive check: the model every COARSE_STEP [s] and at the plan's points, then at `step` inside every
# interval with an end above REFINE_BAND times Q_i = 1 or the target, or within PEAK_BAND of the
# coarse peak. Over 5 ms a quintic segment's acceleration, and with it Q_i, changes far less than that.
COARSE_STEP = 0.005
REFINE_BAND = 0.9
PEAK_BAND = 0.02


@dataclass(frozen=True)
class PlanMotion:
    """Model joints of a plan on its grid: t (T,) [s from the plan's start]; q, qd, qdd (T, 7).

    interpolation: how the plan was evaluated (plan.interpolation_name);
    gap_in_plan: the finger gap came from the plan's gripper joint.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    interpolation: str
    gap_in_plan: bool

    def with_gap(self, gap):
        """The same arm motion with a constant finger gap (scalar or (T,)) [m]."""
        q = self.q.copy()
        q[:, -1] = gap
        qd, qdd = self.qd.copy(), self.qdd.copy()
        qd[:, -1] = qdd[:, -1] = 0.0
        return PlanMotion(self.t, q, qd, qdd, self.interpolation, False)

    def subset(self, index):
        return PlanMotion(self.t[index], self.q[index], self.qd[index], self.qdd[index], self.interpolation,
                          self.gap_in_plan)


def plan_motion(plan, joints=DEFAULT_JOINTS, gap=None, hold=None, step=DEFAULT_STEP, times=None):
    """Sample a plan for the model: :class:`PlanMotion` on plan_grid(plan, step), or at times (T,) [s].

    joints: JointMap; gap: finger gap [m] used when the plan has no gripper
    joint (PlanError if needed and missing); hold: {name: value} of arm
    joints the plan leaves out.
    """
    joints.columns(plan, hold)
    in_plan = joints.has_gap(plan)
    if not in_plan and gap is None:
        raise PlanError(f'joint_names lacks the gripper joint {joints.gripper_joint!r} and no finger gap is given')
    if gap is not None and not (math.isfinite(gap) and gap > 0):
        raise ValueError(f'gap={gap!r}; expected a finger gap > 0 [m]')
    t = plan_grid(plan, step) if times is None else np.asarray(times, dtype=float)
    values = evaluate_plan(plan, t)
    q, qd, qdd = (joints.model_joints(plan, v, gap, hold, derivative=k) for k, v in enumerate(values))
    return PlanMotion(t, q, qd, qdd, interpolation_name(plan), in_plan)


def analyze_motion(motion, params, mode=None):
    """GraspResult of the model over a PlanMotion."""
    return analyze(motion.t, motion.q, motion.qd, motion.qdd, params, mode=mode)


@dataclass(frozen=True)
class PlanCheck:
    """The answer of :func:`check_plan`.

    t (T,) [s from the plan's start]; quality_contacts (T, 2) Q_i;
    quality (T,) Q (7.1); slip (T, 2) Q_i >= 1 or the grasp lost;
    interpolation: how the plan was evaluated; first_slip: time of the first Q_i >= 1 [s] or None;
    peak_quality, peak_time [s], peak_contact (1 or 2): the largest Q_i;
    target; margin = target - peak_quality; verdict: 'ok' (peak <= target),
    'over target' (target < peak < 1) or 'slip'; motion: the PlanMotion.
    """

    t: np.ndarray
    quality_contacts: np.ndarray
    quality: np.ndarray
    slip: np.ndarray
    interpolation: str
    first_slip: object
    peak_quality: float
    peak_time: float
    peak_contact: int
    target: float
    margin: float
    verdict: str
    motion: PlanMotion


def probability_target(motion, params, uncertainty, max_probability, mode=None):
    """The Q_i target that keeps P(slip) <= max_probability (slip_monitor.model.probability) over a PlanMotion.

    quality_target at the widest spread sigma_h of the motion's model run: sigma_h moves little with
    speed and grip, so the retimed or re-gripped motion is held to the same Q_i target. Refused
    (ValueError) without a known uncertainty, or when no Q_i > 0 meets it.
    """
    if not uncertainty.known:
        raise ValueError('a probability target needs the parameter file\'s uncertainty section '
                         '(slip-monitor calibrate writes it); this file has none')
    result = analyze_motion(motion, params, mode)
    spread = float(SlipProbability(params, uncertainty)(result)[2].max())
    target = quality_target(max_probability, spread)
    if not 0.0 < target < 1.0:
        raise ValueError(f'max_probability={max_probability:g} at spread {spread:.3g} gives Q_i target {target:g}; '
                         'expected 0 < target < 1')
    return target


def check_target(target):
    if isinstance(target, bool) or not isinstance(target, (int, float)) or not 0.0 < target < 1.0:
        raise ValueError(f'target={target!r}; expected 0 < target < 1 (Q_i = 1 is slip)')
    return float(target)


def _summary(motion, quality, grasp_quality, slip, target):
    k, i = np.unravel_index(int(np.argmax(quality)), quality.shape)
    slipping = np.flatnonzero(slip.any(axis=1))
    peak = float(quality[k, i])
    verdict = VERDICT_SLIP if slipping.size else VERDICT_OVER if peak > target else VERDICT_OK
    return PlanCheck(t=motion.t, quality_contacts=quality, quality=grasp_quality, slip=slip,
                     interpolation=motion.interpolation,
                     first_slip=float(motion.t[slipping[0]]) if slipping.size else None,
                     peak_quality=peak, peak_time=float(motion.t[k]), peak_contact=int(i) + 1, target=target,
                     margin=target - peak, verdict=verdict, motion=motion)


def check_motion(motion, params, target, mode=None):
    """:class:`PlanCheck` of a PlanMotion already sampled."""
    target = check_target(target)
    result = analyze_motion(motion, params, mode)
    return _summary(motion, result.quality_contacts, result.quality, result.slip, target)


def _merged(first, second):
    """Two PlanMotions' samples in time order, and the order that sorts their concatenation."""
    order = np.argsort(np.r_[first.t, second.t], kind='stable')
    joined = [np.concatenate([a, b])[order] for a, b in zip((first.t, first.q, first.qd, first.qdd),
                                                             (second.t, second.q, second.qd, second.qdd))]
    return PlanMotion(*joined, first.interpolation, first.gap_in_plan), order


def check_adaptive(plan, params, target, joints=DEFAULT_JOINTS, gap=None, hold=None, step=DEFAULT_STEP):
    """:func:`check_plan` on a coarse grid refined to ``step`` only where it matters (direct mode).

    The model runs every COARSE_STEP and at every point of the plan (where
    its accelerations may jump); inside a segment the controller's
    polynomials change smoothly over that span. Every coarse interval with
    an end near a level that decides the answer (Q_i = 1, the target: within
    REFINE_BAND; the coarse peak: within PEAK_BAND) is filled in at
    ``step``, so the first slip, the peak and the verdict are those of the
    full grid.
    """
    target = check_target(target)
    coarse = plan_motion(plan, joints, gap, hold, max(COARSE_STEP, step))
    result = analyze_motion(coarse, params, mode='direct')
    worst = np.max(result.quality_contacts, axis=1)
    ends = np.maximum(worst[:-1], worst[1:])
    hot = np.flatnonzero((ends >= REFINE_BAND * target) | (ends >= (1.0 - PEAK_BAND) * worst.max()))
    a, b = coarse.t[hot], coarse.t[hot + 1]
    n = np.ceil((b - a) / step - 1e-9).astype(int)
    inner = np.concatenate([a[k] + (b[k] - a[k]) * np.arange(1, n[k]) / n[k] for k in range(hot.size)] or [[]])
    if not inner.size:
        return _summary(coarse, result.quality_contacts, result.quality, result.slip, target)
    fine = plan_motion(plan, joints, gap, hold, times=inner)
    extra = analyze_motion(fine, params, mode='direct')
    motion, order = _merged(coarse, fine)
    return _summary(motion, *(np.concatenate([x, y])[order] for x, y in (
        (result.quality_contacts, extra.quality_contacts), (result.quality, extra.quality), (result.slip, extra.slip))),
        target)


def check_plan(plan, params, gap=None, target=0.5, joints=DEFAULT_JOINTS, hold=None, step=DEFAULT_STEP, mode=None):
    """Predict slip over a plan: Q_i and Q over time, first slip, peak Q_i and when, margin, verdict.

    :param plan: JointPlan (times from its start).
    :param params: model Params.
    :param gap: finger gap [m] when the plan has no gripper joint.
    :param target: Q_i margin, 0 < target < 1.
    :param joints: JointMap of the plan's names to the model's q1..q7.
    :param hold: {name: value} of arm joints the plan leaves out.
    :param step: model grid [s]; every plan point is on it too.
    :param mode: object motion, default params.simulation.mode; 'direct'
        is evaluated on the adaptive grid of :func:`check_adaptive`.
    :return: :class:`PlanCheck`.
    """
    if (params.simulation.mode if mode is None else mode) == 'direct':
        return check_adaptive(plan, params, target, joints, gap, hold, step)
    motion = plan_motion(plan, joints, gap, hold, step)
    return check_motion(motion, params, target, mode)


@dataclass(frozen=True)
class GripNeeded:
    """The answer of :func:`grip_needed`.

    feasible: some gap in [min_gap, d_e) meets the target; gap [m] the
    widest such gap (nan if none); grip_force: F_ob there [N];
    max_quality: the largest Q_i over the plan there; reason: one line;
    evaluations: model samples evaluated (the cost).
    """

    feasible: bool
    gap: float
    grip_force: float
    max_quality: float
    reason: str
    evaluations: int


def _worst(motion, gaps, params):
    result = analyze_motion(motion.with_gap(gaps), params, mode='direct')
    return np.max(result.quality_contacts, axis=1), result


def _check_min_gap(min_gap, params):
    diameter = params.object.width_m
    min_gap = diameter / 2.0 if min_gap is None else float(min_gap)
    if not 0.0 < min_gap < diameter:
        raise ValueError(f'min_gap={min_gap!r}; expected 0 < min_gap < d_e = {diameter:g} m')
    return min_gap


def widest_gaps(motion, params, target=0.5, min_gap=None, tolerance=GAP_TOLERANCE, prune=False, max_gap=None):
    """Per sample the widest finger gap g*(t) in [min_gap, max_gap) with both Q_i <= target, by bisection.

    max_gap: a gap known to exceed the target at every sample [m], default d_e.

    :return: (g* (T,) [m], nan where even min_gap exceeds the target; model
        samples evaluated). All samples are bisected at once, each with its
        own bracket. prune: only min_t g*(t) is wanted; a sample whose feasible
        end already lies above the narrowest infeasible end of any other
        cannot be the minimum and drops out (its g* is then only a lower
        bound), so after a few steps only the demanding samples are evaluated.
        Q_i rises as the gap opens (F_ob falls); object motion 'direct'.
    """
    target = check_target(target)
    min_gap = _check_min_gap(min_gap, params)
    worst, _ = _worst(motion, min_gap, params)
    evaluations = worst.size
    reachable = worst <= target
    lo = np.where(reachable, min_gap, np.nan)
    hi = np.full(worst.size, params.object.width_m if max_gap is None else float(max_gap))
    live = np.flatnonzero(reachable)
    while live.size:
        if prune:
            live = live[lo[live] < hi[reachable].min()]
        live = live[hi[live] - lo[live] > tolerance]
        if not live.size:
            break
        mid = 0.5 * (lo[live] + hi[live])
        worst, _ = _worst(motion.subset(live), mid, params)
        evaluations += live.size
        ok = worst <= target
        lo[live[ok]] = mid[ok]
        hi[live[~ok]] = mid[~ok]
    return lo, evaluations


def grip_needed(motion, params, target=0.5, min_gap=None, tolerance=GAP_TOLERANCE):
    """Widest constant finger gap with max Q_i <= target over the whole motion: min_t g*(t) (:func:`widest_gaps`).

    :param motion: PlanMotion (its own gap, if any, is replaced).
    :param params: Params; the object's d_e bounds the gap from above.
    :param target: 0 < target < 1.
    :param min_gap: tightest gap the gripper allows [m] (default d_e / 2).
    :param tolerance: bracket width that ends the bisection [m].
    :return: :class:`GripNeeded`. A force-controlled gripper (grip source
        constant or measured) gets :func:`force_needed` instead.
    """
    if params.gripper.grip_force.force_controlled:
        return force_needed(motion, params, target)
    min_gap = _check_min_gap(min_gap, params)
    # Every GRIP_STRIDE-th sample first: its answer bounds the full one from above. Only the samples
    # that exceed the target at that gap can need a tighter one.
    gaps, evaluations = widest_gaps(motion.subset(np.arange(0, motion.t.size, GRIP_STRIDE)), params, target, min_gap,
                                    tolerance, prune=True)
    if not np.any(np.isnan(gaps)):
        bound = float(np.min(gaps))
        worst, _ = _worst(motion, bound, params)
        evaluations += worst.size
        tighter = np.flatnonzero(worst > target)
        if tighter.size:
            gaps, more = widest_gaps(motion.subset(tighter), params, target, min_gap, tolerance, prune=True,
                                     max_gap=bound)
            evaluations += more
    return grip_from_gaps(motion, gaps, params, target, min_gap, evaluations)


def force_needed(motion, params, target=0.5, result=None):
    """Least constant grip force with max Q_i <= target over the whole motion, for a force-controlled gripper.

    The QP's wrenches (3.15) do not depend on the grip force, so one model
    run at the motion's own gap gives them all (result: that run, direct
    mode, when the caller has it), and the force follows by bisection
    (advice.least_force), bounded by gripper.grip_force.max_force.
    :return: :class:`GripNeeded` with gap the motion's (first) gap.
    """
    target = check_target(target)
    result = analyze_motion(motion, params, mode='direct') if result is None else result
    force, reason = least_force(result.lam, params, target)
    gap = float(motion.q[0, -1])
    if math.isnan(force):
        return GripNeeded(False, gap, math.nan, float(np.max(result.quality_contacts)), reason, motion.t.size)
    held = with_grip_force(params, source='constant', force=force)
    worst = analyze_motion(motion, held, mode='direct').quality_contacts
    return GripNeeded(True, gap, float(force), float(np.max(worst)), reason + ' over the plan', 2 * motion.t.size)


def grip_from_gaps(motion, gaps, params, target, min_gap, evaluations=0):
    """:class:`GripNeeded` from per-sample widest gaps (:func:`widest_gaps`, nan = not reachable) of a motion."""
    if np.any(np.isnan(gaps)):
        worst, _ = _worst(motion, min_gap, params)
        k = int(np.argmax(worst))
        return GripNeeded(False, math.nan, math.nan, float(worst[k]),
                          f'not reachable: even the tightest allowed gap {min_gap:g} m leaves Q_i = '
                          f'{float(worst[k]):.3g} > {target:g} at t = {motion.t[k]:.3f} s', evaluations)
    gap = float(np.min(gaps))
    worst, result = _worst(motion, gap, params)
    return GripNeeded(True, gap, float(result.grip_force[0]), float(np.max(worst)),
                      f'widest gap with max Q_i <= {target:g} over the plan', evaluations + worst.size)
