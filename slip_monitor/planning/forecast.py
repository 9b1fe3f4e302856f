"""The forecast of a running plan: the largest Q_i over the coming horizon, the time to a predicted slip, early grip.

While a plan executes, its time tau (now minus its start) says where the
arm is on it, so the model's answer for the next ``horizon`` seconds is
already known (:func:`slip_monitor.planning.check.check_plan`). The grip
advice is the gap the gripper must be at now so that, closing at
``gripper_speed``, it reaches every gap g*(t') the plan will need in time:

    r(tau) = min over t' in [tau, tau + H_a] of  g*(t') + v (t' - tau),

with g*(t') the widest gap keeping both Q_i <= target at t'
(:func:`~slip_monitor.planning.check.widest_gaps`) and H_a the horizon
plus the time to close from d_e to the tightest allowed gap. A
force-controlled gripper (grip source constant or measured) is advised in
force instead: the largest of the per-sample least forces F*(t')
(:func:`~slip_monitor.model.advice.least_force`) over [tau, tau + horizon],
with no gap (its force is set, not reached by closing). When the
measured joints leave the plan by more than ``tracking_tolerance`` the
forecast says so and carries the reactive estimate instead.
"""

from dataclasses import dataclass
import math

import numpy as np

from slip_monitor.model.advice import least_force
from slip_monitor.model.friction import grip_force
from slip_monitor.planning.check import analyze_motion, check_motion, DEFAULT_STEP, plan_motion, widest_gaps
from slip_monitor.planning.plan import evaluate_plan

# A change of the finger gap smaller than this does not re-run the plan's check [m].
GAP_CHANGE = 1e-6
# Per-sample widest gaps to this width [m]: well below a gripper's resolution, few bisection steps.
ADVICE_GAP_TOLERANCE = 1e-6
SOURCE_PLAN, SOURCE_REACTIVE = 'plan', 'reactive'


@dataclass(frozen=True)
class Forecast:
    """One forecast, at plan time tau [s since the plan's start].

    on_plan: the measured joints follow the plan; tracking_error: largest
    |q - q_plan| over the plan's joints [rad or m]; max_quality: largest Q_i
    over [tau, tau + horizon] (on the plan) or the reactive max(Q_1, Q_2);
    time_to_slip: [s] until the first predicted Q_i >= 1 (0 = slipping now,
    inf = none within the horizon, nan = unknown); alarm: slip within the
    horizon; advice_gap [m], advice_force [N]: the grip to be at now
    (advice_feasible False: even the tightest gap, or max_force, is not
    enough, advice_gap is then that gap; a force-controlled gripper's
    advice_gap is nan); source: 'plan' or 'reactive'.
    """

    plan_time: float
    on_plan: bool
    tracking_error: float
    max_quality: float
    time_to_slip: float
    alarm: bool
    advice_gap: float
    advice_force: float
    advice_feasible: bool
    source: str


class PlanForecaster:
    """Forecasts of one plan; built once per plan (it checks it and bisects the gaps it needs).

    plan: JointPlan; params: Params; joints: JointMap; gap: finger gap [m]
    when the plan has none; target, min_gap: as grip_needed; horizon [s];
    gripper_speed [m/s]; tracking_tolerance [rad or m]; hold, step: as
    check_plan; check: the plan's PlanCheck at that gap and step, if already
    made. A force-controlled gripper's forecaster keeps the model's run over
    the plan as ``result`` (GraspResult, direct mode; None otherwise).
    """

    def __init__(self, plan, params, joints, gap, target, min_gap, horizon, gripper_speed, tracking_tolerance,
                 hold=None, step=DEFAULT_STEP, check=None):
        self.plan, self.params, self.target = plan, params, target
        self.horizon, self.speed, self.tolerance = horizon, gripper_speed, tracking_tolerance
        self.min_gap = min_gap
        self.gap = gap
        if check is None:
            self.motion = plan_motion(plan, joints, gap, hold, step)
            self.check = check_motion(self.motion, params, target)
        else:
            self.motion, self.check = check.motion, check
        self.force_controlled = params.gripper.grip_force.force_controlled
        self.result = None
        if self.force_controlled:
            # The wrenches do not depend on the set force, so one run gives every sample's least force.
            self.result = analyze_motion(self.motion, params, mode='direct')
            lam = self.result.lam
            self.needed = np.array([least_force(lam[k:k + 1], params, target)[0] for k in range(len(lam))])
            self.advice_horizon = horizon
        else:
            self.needed, _ = widest_gaps(self.motion, params, target, min_gap, ADVICE_GAP_TOLERANCE)
            self.advice_horizon = horizon + (params.object.width_m - min_gap) / gripper_speed

    @property
    def duration(self):
        return self.plan.duration

    def set_gap(self, gap):
        """A new finger gap [m] (plans without a gripper joint): the check is re-run when it moved."""
        if self.motion.gap_in_plan or gap is None or abs(gap - self.gap) < GAP_CHANGE:
            return
        self.gap = gap
        self.check = check_motion(self.motion.with_gap(gap), self.params, self.target)

    def _window(self, start, length):
        t = self.motion.t
        return np.flatnonzero((t >= start) & (t <= start + length))

    def advice(self, tau):
        """(gap [m], force [N], feasible): the grip to be at now, at plan time tau (module doc)."""
        window = self._window(tau, self.advice_horizon)
        if not window.size:
            return math.nan, math.nan, False
        needed = self.needed[window]
        if self.force_controlled:
            return (math.nan, math.nan, False) if np.any(np.isnan(needed)) else (math.nan, float(np.max(needed)), True)
        if np.any(np.isnan(needed)):
            gap, feasible = self.min_gap, False
        else:
            ahead = np.maximum(self.motion.t[window] - tau, 0.0)
            gap, feasible = float(min(np.min(needed + self.speed * ahead), self.params.object.width_m)), True
        return gap, float(grip_force([gap], self.params)[0]), feasible

    def at(self, tau, measured, reactive=None):
        """Forecast at plan time tau [s] for measured joints (n,) in plan order (nan = not measured).

        reactive: (Q_1, Q_2, slip) of the reactive estimate, used when off the
        plan; None = none known.
        """
        planned = evaluate_plan(self.plan, [min(max(tau, 0.0), self.duration)])[0][0]
        deviation = np.abs(np.asarray(measured, dtype=float) - planned)
        error = float(np.nanmax(deviation)) if np.any(np.isfinite(deviation)) else math.nan
        gap, force, feasible = self.advice(tau)
        if not error <= self.tolerance:
            if reactive is None:
                return Forecast(tau, False, error, math.nan, math.nan, False, gap, force, feasible, SOURCE_REACTIVE)
            quality, slipping = float(max(reactive[0], reactive[1])), bool(reactive[2])
            return Forecast(tau, False, error, quality, 0.0 if slipping else math.nan, slipping, gap, force, feasible,
                            SOURCE_REACTIVE)
        window = self._window(tau, self.horizon)
        if not window.size:
            return Forecast(tau, True, error, math.nan, math.inf, False, gap, force, feasible, SOURCE_PLAN)
        quality = np.max(self.check.quality_contacts[window], axis=1)
        slips = np.flatnonzero(self.check.slip[window].any(axis=1))
        time_to_slip = max(float(self.motion.t[window[slips[0]]] - tau), 0.0) if slips.size else math.inf
        return Forecast(tau, True, error, float(np.max(quality)), time_to_slip, bool(slips.size), gap, force, feasible,
                        SOURCE_PLAN)
