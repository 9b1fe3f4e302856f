"""What the guard does with one plan, free of ROS: check it with the grip the gripper has now, then decide.

:func:`check_with_grip` and :func:`with_forecast` are the chain every
plan of ``slip_guard_node`` goes through (its ``~/plan`` topic and its
action alike): the plan from the joints' current positions, the check at
the current finger gap; then the forecaster that follows it while it runs,
and the grip it needs (a goal is forwarded before that second, slower part).

:func:`decide_goal` applies ``guard.on_unsafe`` to a checked goal of the
action: a safe goal (every Q_i within the target) is forwarded unchanged;
an unsafe one is retimed, refused, or forwarded with the alarm raised. A
refused goal raises :class:`GoalRefused`, whose message is the one line the
client gets as the result's ``error_string``.
"""

from dataclasses import dataclass, replace
from enum import Enum

import numpy as np

from slip_monitor.planning.assess import assess_plan, joint_map, retime_with_settings
from slip_monitor.planning.check import force_needed, grip_from_gaps, plan_motion, probability_target
from slip_monitor.planning.forecast import PlanForecaster
from slip_monitor.planning.plan import with_start_state


class Refusal(Enum):
    """Why a goal is refused, as FollowJointTrajectory's result codes name it."""

    INVALID_GOAL = 'invalid goal'
    INVALID_JOINTS = 'invalid joints'


class GoalRefused(ValueError):
    """A goal the guard does not forward; str() is the one-line reason, ``refusal`` its Refusal."""

    def __init__(self, reason, refusal=Refusal.INVALID_GOAL):
        super().__init__(reason)
        self.refusal = refusal


@dataclass(frozen=True)
class CheckedPlan:
    """A plan checked with the current grip.

    plan: the JointPlan as the controller runs it from the current joints;
    hold: {name: value} of the arm joints it omits; gap: finger gap [m];
    target: the Q_i target it is held to (guard.target, or the one
    guard.max_probability gives); assessment: PlanAssessment (check and
    grip; no scaling, no retiming); forecaster: its PlanForecaster (None and
    grip None until :func:`with_forecast`).
    """

    plan: object
    hold: dict
    gap: float
    target: float
    assessment: object
    forecaster: object


@dataclass(frozen=True)
class GoalDecision:
    """What to forward for a goal.

    retiming: None to forward the goal as it came, else the verified
    Retiming whose plan replaces the goal's trajectory; alarm: forwarded
    although it breaks the target (``on_unsafe: forward``); reason: one line
    for the log.
    """

    retiming: object
    alarm: bool
    reason: str


def check_with_grip(plan, params, settings, gap, latest, uncertainty=None):
    """CheckedPlan of a JointPlan, without its forecaster and grip (None: :func:`with_forecast` adds them).

    PlanError (a ValueError) naming what cannot be checked. settings:
    GuardSettings; gap: finger gap [m] when latest has none; latest: {joint
    name: position} last measured (the arm joints the plan omits are held
    there; the plan starts from them when its first point is later than 0;
    the gripper joint, when there, is the finger gap); uncertainty: the
    parameter file's Uncertainty, which settings.max_probability > 0 needs
    (ValueError without it).
    """
    gap = latest.get(settings.gripper_joint, gap)
    hold = {name: value for name, value in latest.items() if name in settings.joint_names}
    current = [latest.get(name) for name in plan.joint_names]
    if all(value is not None for value in current):
        plan = with_start_state(plan, current)
    target = settings.target
    if settings.max_probability > 0.0:
        if uncertainty is None:
            raise ValueError('guard.max_probability needs the parameter file\'s uncertainty section')
        target = probability_target(plan_motion(plan, joint_map(settings), gap, hold), params, uncertainty,
                                    settings.max_probability)
    assessment = assess_plan(plan, params, settings, gap=gap, target=target, scaling=False, retime=False, hold=hold,
                             grip=False)
    return CheckedPlan(plan, hold, gap, target, assessment, None)


def with_forecast(checked, params, settings):
    """The CheckedPlan with its PlanForecaster and the grip it needs (the slow part: after the decision)."""
    forecaster = PlanForecaster(checked.plan, params, joint_map(settings), checked.gap, checked.target,
                                settings.min_gap, settings.forecast_horizon, settings.gripper_speed,
                                settings.tracking_tolerance, hold=checked.hold, check=checked.assessment.check)
    # The forecast bisects every sample's widest gap; the plan's grip is the narrowest of them. A force-controlled
    # gripper's is the least force over the whole plan, from the forecaster's run of the model.
    if forecaster.force_controlled:
        grip = force_needed(forecaster.motion, params, checked.target, result=forecaster.result)
    else:
        grip = grip_from_gaps(forecaster.motion, forecaster.needed, params, checked.target, settings.min_gap)
    return replace(checked, assessment=replace(checked.assessment, grip=grip), forecaster=forecaster)


def check_joint_names(names, settings):
    """GoalRefused (INVALID_JOINTS) unless names are distinct arm joints or the gripper joint of settings."""
    known = set(settings.joint_names) | ({settings.gripper_joint} - {''})
    unknown = [name for name in names if name not in known]
    if unknown or len(set(names)) != len(names) or not names:
        raise GoalRefused(f'joint_names={list(names)}; expected distinct names among {sorted(known)}',
                          Refusal.INVALID_JOINTS)


def unsafe_description(checked):
    """Where and how badly the checked plan breaks the target, in one line ('' when it does not)."""
    check = checked.assessment.check
    if check.verdict == 'ok':
        return ''
    times = checked.plan.time_from_start
    after = int(np.clip(np.searchsorted(times, check.peak_time), 1, times.size - 1))
    where = (f'Q_{check.peak_contact} = {check.peak_quality:.3g} at t = {check.peak_time:.3f} s '
             f'(between points {after - 1} and {after})')
    if check.first_slip is None:
        return f'over the target: {where}, target {check.target:g}, at finger gap {checked.gap * 1e3:.2f} mm'
    return (f'slips at t = {check.first_slip:.3f} s: peak {where}, target {check.target:g}, '
            f'at finger gap {checked.gap * 1e3:.2f} mm')


def decide_goal(checked, params, settings):
    """GoalDecision for a checked goal under settings.on_unsafe; GoalRefused when it is not forwarded.

    A retiming that fails, is not verified, or takes more than
    settings.max_slowdown times the goal's duration refuses the goal.
    """
    unsafe = unsafe_description(checked)
    if not unsafe:
        return GoalDecision(None, False, f'safe: peak Q_i {checked.assessment.check.peak_quality:.3g}')
    if settings.on_unsafe == 'forward':
        return GoalDecision(None, True, f'forwarded as it is (guard.on_unsafe=forward): {unsafe}')
    if settings.on_unsafe == 'reject':
        raise GoalRefused(f'{unsafe}; refused (guard.on_unsafe=reject)')
    try:
        retiming = retime_with_settings(checked.plan, params, settings, checked.gap, checked.target, checked.hold)
    except ValueError as err:
        raise GoalRefused(f'{unsafe}; cannot retime it: {err}') from None
    if retiming.plan is None or not retiming.verified:
        raise GoalRefused(f'{unsafe}; no slip-safe retiming: {retiming.reason}')
    duration = checked.plan.duration
    if retiming.duration > settings.max_slowdown * duration:
        raise GoalRefused(f'{unsafe}; the slip-safe retiming takes {retiming.duration:.3f} s, more than '
                          f'guard.max_slowdown={settings.max_slowdown:g} x the goal\'s {duration:.3f} s')
    return GoalDecision(retiming, False, f'retimed from {duration:.3f} s to {retiming.duration:.3f} s '
                                         f'(peak Q_i {retiming.max_quality:.3g}): {unsafe}')
