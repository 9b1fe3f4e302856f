"""planning.guard without ROS: what slip_guard_node does with a goal under each guard.on_unsafe.

The swings are test_planning's: over 1 s the grasp holds, over 0.45 s it
slips. Where and when the refusal says it slips is checked against the
batch model on the swing's closed form (analyze at 1 kHz), the retiming
against a finer check of the plan it writes.
"""

from dataclasses import replace

import numpy as np
import pytest
from scipy import stats
from model_cases import THESIS
from test_planning import COLUMN, G, lift_plan, NAMES, quintic, swing_plan, swing_samples

from slip_monitor.model import analyze
from slip_monitor.planning.check import check_plan
from slip_monitor.planning.guard import (check_joint_names, check_with_grip, decide_goal, GoalRefused, Refusal,
                                         unsafe_description, with_forecast)
from slip_monitor.model.uncertainty import CovarianceGroup, Uncertainty
from slip_monitor.planning.plan import make_plan
from slip_monitor.settings import GuardSettings, node_defaults

GAP = 0.0475
SAFE_S, UNSAFE_S = 1.0, 0.45
SETTINGS = replace(GuardSettings(**node_defaults('guard')), joint_names=tuple(NAMES))


def settings(**changes):
    return replace(SETTINGS, **changes)


def checked(duration, latest=None):
    return check_with_grip(swing_plan(duration), THESIS, SETTINGS, GAP, latest or {})


def test_a_safe_goal_is_forwarded_unchanged_whatever_on_unsafe_says():
    safe = checked(SAFE_S)
    assert unsafe_description(safe) == ''
    for on_unsafe in ('retime', 'reject', 'forward'):
        decision = decide_goal(safe, THESIS, settings(on_unsafe=on_unsafe))
        assert decision.retiming is None and not decision.alarm


def test_a_rejected_goal_says_when_where_and_how_badly_it_slips():
    with pytest.raises(GoalRefused) as refused:
        decide_goal(checked(UNSAFE_S), THESIS, settings(on_unsafe='reject'))
    reason = str(refused.value)
    assert refused.value.refusal is Refusal.INVALID_GOAL and '\n' not in reason
    t, q, qd, qdd = swing_samples(UNSAFE_S, GAP)
    reference = analyze(t, q, qd, qdd, THESIS)
    first = t[np.flatnonzero(reference.slip.any(axis=1))[0]]
    said = float(reason.split('slips at t = ')[1].split(' s')[0])
    assert said == pytest.approx(first, abs=1.5e-3)
    # The peak lies between the two points the reason names, and is as large as the model finds it.
    k, contact = np.unravel_index(np.argmax(reference.quality_contacts), reference.quality_contacts.shape)
    times = swing_plan(UNSAFE_S).time_from_start
    after = int(np.searchsorted(times, t[k]))
    assert f'Q_{contact + 1} = ' in reason and f'between points {after - 1} and {after}' in reason
    peak = float(reason.split(f'Q_{contact + 1} = ')[1].split(' ')[0])
    assert peak == pytest.approx(reference.quality_contacts[k, contact], rel=5e-3)
    assert reason.endswith('refused (guard.on_unsafe=reject)')


def test_forward_raises_the_alarm_and_forwards_the_goal_as_it_is():
    decision = decide_goal(checked(UNSAFE_S), THESIS, settings(on_unsafe='forward'))
    assert decision.alarm and decision.retiming is None and 'slips at t = ' in decision.reason


def test_retime_forwards_a_verified_retiming_that_holds_between_its_points():
    decision = decide_goal(checked(UNSAFE_S), THESIS, settings(on_unsafe='retime'))
    retiming = decision.retiming
    assert retiming.verified and not decision.alarm
    assert retiming.duration <= SETTINGS.max_slowdown * UNSAFE_S
    finer = check_plan(retiming.plan, THESIS, gap=GAP, target=SETTINGS.target, step=2.5e-4)
    assert finer.peak_quality <= SETTINGS.target
    np.testing.assert_allclose(retiming.plan.positions[[0, -1]], swing_plan(UNSAFE_S).positions[[0, -1]],
                               atol=1e-9)


def test_a_retiming_longer_than_max_slowdown_refuses_the_goal():
    slowest = decide_goal(checked(UNSAFE_S), THESIS, settings()).retiming.duration / UNSAFE_S
    with pytest.raises(GoalRefused, match=r'more than guard.max_slowdown=1 x the goal\'s 0.450 s'):
        decide_goal(checked(UNSAFE_S), THESIS, settings(max_slowdown=1.0))
    assert slowest > 1.0, 'the case must need a slowdown'


def test_the_grip_is_the_measured_gap_and_the_plan_starts_where_the_joints_are():
    plan = swing_plan(SAFE_S)
    later = make_plan(NAMES, plan.time_from_start[1:], plan.positions[1:], plan.velocities[1:],
                      plan.accelerations[1:])
    here = dict(zip(NAMES, plan.positions[0]), **{SETTINGS.gripper_joint: 0.046})
    found = check_with_grip(later, THESIS, SETTINGS, GAP, here)
    assert found.gap == 0.046 and found.plan.n_points == plan.n_points
    np.testing.assert_allclose(found.plan.positions[0], plan.positions[0])
    assert found.plan.time_from_start[0] == 0.0


@pytest.mark.parametrize('names', [['joint_1', 'elbow'], ['joint_1', 'joint_1'], []])
def test_unknown_repeated_or_no_joints_are_invalid_joints(names):
    with pytest.raises(GoalRefused) as refused:
        check_joint_names(names, SETTINGS)
    assert refused.value.refusal is Refusal.INVALID_JOINTS


def test_arm_joints_in_any_order_and_the_gripper_joint_are_known():
    check_joint_names(list(reversed(NAMES)) + [SETTINGS.gripper_joint], SETTINGS)


def test_a_probability_target_holds_the_goal_to_the_q_i_of_that_p_slip():
    # With mu alone uncertain (sigma), Q_i >= 1 <=> mu' <= mu sqrt(Q_i): P(slip) = Phi((mu sqrt(Q_i) - mu) / sigma),
    # so P(slip) <= p <=> Q_i <= (1 + z_p sigma / mu)^2. Sigma puts that between the swing's Q_i at rest and
    # guard.target, so the goal must be retimed slower than guard.target alone would.
    p, mu = 1e-3, THESIS.friction.mu
    at_rest = checked(UNSAFE_S).assessment.check.quality_contacts[0].max()
    wanted = 0.5 * (at_rest + SETTINGS.target)
    sigma = mu * (1.0 - np.sqrt(wanted)) / -stats.norm.ppf(p)
    uncertainty = Uncertainty((CovarianceGroup('friction', ('friction.mu',), (mu,), (sigma ** 2,), 'least_squares',
                                               12, 'SYNTHETIC test', '2026-12-22'),))
    chance = settings(max_probability=p, on_unsafe='retime')
    held = check_with_grip(swing_plan(UNSAFE_S), THESIS, chance, GAP, {}, uncertainty)
    assert held.target == pytest.approx(wanted, rel=1e-9)
    retiming = decide_goal(held, THESIS, chance).retiming
    by_target = decide_goal(checked(UNSAFE_S), THESIS, settings(on_unsafe='retime')).retiming
    assert retiming.verified and retiming.duration > by_target.duration
    finer = check_plan(retiming.plan, THESIS, gap=GAP, target=wanted, step=2.5e-4)
    assert stats.norm.cdf((mu * np.sqrt(finer.peak_quality) - mu) / sigma) <= p * (1 + 1e-6)
    with pytest.raises(ValueError, match='uncertainty section'):
        check_with_grip(swing_plan(UNSAFE_S), THESIS, chance, GAP, {})


def test_a_force_controlled_gripper_needs_the_least_force_of_the_whole_plan_and_no_gap():
    # The lift held by a set force: F* = m |g + a| / (2 mu sqrt(target)) at each instant (test_planning), the
    # plan's grip the largest of them; its advice message carries that force and no position.
    import math

    from msg_bridge.grasp_outputs import grip_message
    from slip_monitor.model.params import GripForceParams
    L, T0 = 0.3, 0.25
    column = replace(COLUMN, gripper=replace(COLUMN.gripper, grip_force=GripForceParams(source='constant', force=0.01)))
    held = with_forecast(check_with_grip(lift_plan(L, T0), column, SETTINGS, GAP, {}), column, SETTINGS)
    t = np.arange(0.0, T0 + 1e-9, 1e-4)
    mu, m = column.friction.mu, column.object.mass
    least = m * np.abs(G + quintic(L, T0, t)[2]) / (2 * mu * math.sqrt(SETTINGS.target))
    grip = held.assessment.grip
    assert held.forecaster.force_controlled and grip.feasible
    assert grip.grip_force == pytest.approx(least.max(), rel=1e-3) and grip.max_quality <= SETTINGS.target + 1e-6
    message = grip_message(0, 'finger', math.nan, grip.grip_force, 'plan')
    assert list(message.position) == [] and list(message.effort) == [grip.grip_force]
    assert message.header.frame_id == 'plan'
