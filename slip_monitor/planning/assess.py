"""Everything the package says about one plan, with the guard's settings: one call for the CLI and the node."""

from dataclasses import dataclass

from slip_monitor.planning.check import check_motion, grip_needed, plan_motion
from slip_monitor.planning.plan import JointMap
from slip_monitor.planning.retime import JointLimits, retime_plan, uniform_scaling


@dataclass(frozen=True)
class PlanAssessment:
    """What :func:`assess_plan` found.

    check (PlanCheck), grip (GripNeeded), scaling (UniformScaling or None),
    retiming (Retiming or None); gap: the finger gap used when the plan has
    none [m]; force_controlled: the grip needed is a force (the gripper's
    grip source is constant or measured), not a gap.
    """

    check: object
    grip: object
    scaling: object
    retiming: object
    gap: float
    force_controlled: bool = False


def joint_map(settings):
    """JointMap of GuardSettings."""
    return JointMap(tuple(settings.joint_names), settings.gripper_joint)


def assess_plan(plan, params, settings, gap=None, target=None, scaling=True, retime=True, hold=None, grip=True):
    """Check the plan, find the grip it needs, and optionally scale and retime it.

    settings: GuardSettings; gap, target: overrides of settings.finger_gap
    and settings.target; hold: {name: value} of arm joints the plan omits;
    grip False leaves the grip needed (None) to the caller.
    """
    gap = settings.finger_gap if gap is None else gap
    target = settings.target if target is None else target
    joints = joint_map(settings)
    motion = plan_motion(plan, joints, gap, hold)
    check = check_motion(motion, params, target)
    grip = grip_needed(motion, params, target, settings.min_gap) if grip else None
    scaled = uniform_scaling(motion, params, target, joint_limits(settings)) if scaling else None
    retimed = retime_with_settings(plan, params, settings, gap, target, hold) if retime else None
    return PlanAssessment(check, grip, scaled, retimed, gap, params.gripper.grip_force.force_controlled)


def joint_limits(settings):
    """JointLimits of GuardSettings: one per arm joint and the finger gap; ValueError naming the key otherwise."""
    expected = len(settings.joint_names) + 1
    for key in ('velocity_limits', 'acceleration_limits'):
        values = getattr(settings, key)
        if len(values) != expected:
            raise ValueError(f'guard.{key} has {len(values)} values; expected {expected}: one per arm joint '
                             f'({", ".join(settings.joint_names)}) and the finger gap')
    return JointLimits(settings.velocity_limits, settings.acceleration_limits)


def retime_with_settings(plan, params, settings, gap, target, hold=None):
    """retime_plan with the limits, grid, spacing, polygons and smoothing of GuardSettings."""
    limits = joint_limits(settings)
    return retime_plan(plan, params, limits, target, joint_map(settings), gap, hold, settings.grid_points,
                       settings.output_step, settings.min_step, settings.polygon_sides, settings.smoothing)


def _ms(t):
    return 'none' if t is None else f'{t:.3f} s'


def report_lines(assessment):
    """Human-readable lines: verdict, first slip, peak Q_i, grip needed, k, retimed duration."""
    check, grip = assessment.check, assessment.grip
    lines = [f'verdict: {check.verdict} (target Q_i <= {check.target:g}; plan evaluated as {check.interpolation}, '
             f'{check.t[-1] - check.t[0]:.3f} s)',
             f'first slip: {_ms(check.first_slip)}',
             f'peak Q_{check.peak_contact} = {check.peak_quality:.4g} at {check.peak_time:.3f} s '
             f'(margin {check.margin:+.4g})']
    if grip.feasible and assessment.force_controlled:
        lines.append(f'grip needed: force {grip.grip_force:.3f} N (max Q_i {grip.max_quality:.4g} there)')
    elif grip.feasible:
        lines.append(f'grip needed: gap {grip.gap * 1e3:.3f} mm, F_ob = {grip.grip_force:.3f} N '
                     f'(max Q_i {grip.max_quality:.4g} there)')
    else:
        lines.append(f'grip needed: {grip.reason}')
    if assessment.scaling is not None:
        scaling = assessment.scaling
        lines.append(f'uniform scaling: k = {scaling.k:.4g}, {scaling.duration:.3f} s' if scaling.feasible
                     else f'uniform scaling: {scaling.reason}')
    if assessment.retiming is not None:
        retiming = assessment.retiming
        if retiming.plan is None:
            lines.append(f'retimed: {retiming.reason}')
        else:
            held = 'verified' if retiming.verified else 'NOT verified'
            lines.append(f'retimed: {retiming.duration:.3f} s, {retiming.points} points, max Q_i '
                         f'{retiming.max_quality:.4g} as the controller interpolates it ({held}); {retiming.reason}')
    return lines
