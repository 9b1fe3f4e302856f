"""Plans before the motion: controller interpolation, check_plan, grip needed, uniform scaling, toppra retiming.

The reference cases are worked by hand here, never read off the code:

A vertical rest-to-rest lift of the level gripper. The thesis's arm stands
on a lifting column (joint 1 prismatic along world z; the other joints at
the zero pose, q6 = -26 deg, so the closing axis is horizontal). Both
contacts carry half the object's weight and inertia as tangential force,
N_i = F_ob, no torsion, so with Q_i = (f_t / (mu N))^2 (3.22):

    Q_i = (m (g + a) / (2 mu F_ob))^2,  a the upward acceleration.

Q_i <= target (r = sqrt(target)) allows accelerating up at
a_u = 2 r mu F_ob / m - g and braking (accelerating down) at up to
a_d = 2 r mu F_ob / m + g. With target 1 that is the issue's
a* = 2 mu F_ob / m - g = 23.29 m/s^2 at q7 = 45.70 mm.

Time-optimal lift over L with |a| limits a_u (up) and a_d (down), rest to
rest, velocity limits inactive: bang-bang, accelerate at a_u to the peak
speed v, brake at a_d to rest. L = v^2 / (2 a_u) + v^2 / (2 a_d), so
v = sqrt(2 L a_u a_d / (a_u + a_d)) and T* = v / a_u + v / a_d =
sqrt(2 L (a_u + a_d) / (a_u a_d)).

A quintic rest-to-rest lift z = L (10 s^3 - 15 s^4 + 6 s^5), s = t / T0,
peaks at a = (10 / sqrt(3)) L / T0^2 upwards (s = 1/2 - sqrt(3)/6) and as
much downwards. Scaled k times slower its accelerations are a / k^2, so the
smallest safe k is sqrt(a_peak / a_u) when a_peak > a_u (braking binds only
if a_peak > a_d k^2, not the case here).
"""

import dataclasses
import math
import re

import numpy as np
import pytest

from model_cases import THESIS, with_robot
from slip_monitor.model import analyze
from slip_monitor.planning.check import check_plan, DEFAULT_JOINTS, grip_needed, plan_motion
from slip_monitor.planning.grasp_constraint import grasp_rows, path_wrench_coefficients
from slip_monitor.planning.plan import (evaluate_plan, interpolation_name, make_plan, PlanError, plan_grid,
                                        segment_kinds, with_start_state)
from slip_monitor.planning.retime import JointLimits, retime_plan, uniform_scaling

NAMES = [f'joint_{i}' for i in range(1, 7)]
LEVEL_Q6 = math.radians(-26.0)
GAP = 45.70e-3
G = 9.81
COLUMN = with_robot(THESIS, **{**{f.name: getattr(THESIS.robot, f.name) for f in dataclasses.fields(THESIS.robot)},
                               'joint_type': ('prismatic', *THESIS.robot.joint_type[1:])})
# Joint limits far above what the grasp allows, so only the grasp binds.
LOOSE = JointLimits([20.0] * 6 + [1.0], [500.0] * 6 + [10.0])


def grip_force(gap):
    """F_ob (4.3, 4.6) by numpy's polyval: the polynomial has no constant term."""
    return float(np.polyval([*THESIS.object.force_poly, 0.0], THESIS.object.diameter - gap))


def quintic(L, T0, t):
    """Rest-to-rest quintic z, z_d, z_dd over T0 at times t."""
    s = np.clip(t / T0, 0.0, 1.0)
    return (L * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5), L / T0 * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4),
            L / T0 ** 2 * (60 * s - 180 * s ** 2 + 120 * s ** 3))


def lift_plan(L, T0, points=6):
    """The lift as a plan: points on the quintic with positions, velocities, accelerations (joint 1)."""
    t = np.linspace(0.0, T0, points)
    z, zd, zdd = quintic(L, T0, t)
    pos, vel, acc = np.zeros((points, 6)), np.zeros((points, 6)), np.zeros((points, 6))
    pos[:, 0], vel[:, 0], acc[:, 0] = z, zd, zdd
    pos[:, 5] = LEVEL_Q6
    return make_plan(NAMES, t, pos, vel, acc)


def limits_up_down(target, gap=GAP):
    r = math.sqrt(target)
    capacity = 2 * r * THESIS.friction.mu * grip_force(gap) / THESIS.object.mass
    return capacity - G, capacity + G


# --- controller interpolation -------------------------------------------------------------------------------

def test_slip_acceleration_at_45_70_mm_is_the_issues_number():
    a_up, _ = limits_up_down(1.0)
    assert a_up == pytest.approx(23.29, abs=0.01)


def test_quintic_segments_reproduce_the_global_quintic():
    # A quintic is fixed by position, velocity and acceleration at both ends, so the controller's
    # per-segment quintics through points of one quintic are that quintic.
    plan = lift_plan(0.3, 0.5, points=4)
    t = np.linspace(0.0, 0.5, 251)
    q, qd, qdd = evaluate_plan(plan, t)
    z, zd, zdd = quintic(0.3, 0.5, t)
    np.testing.assert_allclose(q[:, 0], z, atol=1e-12)
    np.testing.assert_allclose(qd[:, 0], zd, atol=1e-10)
    np.testing.assert_allclose(qdd[:, 0], zdd, atol=1e-8)
    assert interpolation_name(plan) == 'quintic'


def test_cubic_and_linear_segments_meet_their_ends_and_derivatives():
    plan = make_plan(['a'], [0.0, 1.0, 3.0, 4.0], [[0.0], [1.0], [0.5], [2.0]],
                     velocities=[[0.0], [0.5], [-1.0], []])
    assert segment_kinds(plan).tolist() == ['cubic', 'cubic', 'linear']
    assert interpolation_name(plan) == 'mixed (cubic 2, linear 1)'
    q, qd, _ = evaluate_plan(plan, plan.time_from_start)
    np.testing.assert_allclose(q[:, 0], [0.0, 1.0, 0.5, 2.0], atol=1e-12)
    np.testing.assert_allclose(qd[:2, 0], [0.0, 0.5], atol=1e-12)
    # Velocity by central differences inside the second segment.
    t = np.array([1.7 - 1e-6, 1.7, 1.7 + 1e-6])
    q, qd, qdd = evaluate_plan(plan, t)
    assert qd[1, 0] == pytest.approx((q[2, 0] - q[0, 0]) / 2e-6, rel=1e-6)
    assert qdd[1, 0] == pytest.approx((qd[2, 0] - qd[0, 0]) / 2e-6, rel=1e-5)
    # The straight last segment: 1.5 rad over 1 s.
    assert evaluate_plan(plan, [3.5])[1][0, 0] == pytest.approx(1.5)


def test_positions_only_plan_uses_the_smoothing_spline_and_start_state_prepends_a_point():
    t = np.linspace(0.2, 1.0, 9)
    plan = make_plan(['a'], t, (t ** 2)[:, None])
    assert interpolation_name(plan) == 'smoothing spline'
    _, qd, qdd = evaluate_plan(plan, [0.6])
    assert qd[0, 0] == pytest.approx(1.2, rel=1e-3) and qdd[0, 0] == pytest.approx(2.0, rel=0.05)
    started = with_start_state(plan, [0.0])
    assert started.time_from_start[0] == 0.0 and started.n_points == plan.n_points + 1
    grid = plan_grid(started, 0.001)
    assert np.max(np.diff(grid)) <= 0.001 + 1e-12 and set(started.time_from_start) <= set(grid)


@pytest.mark.parametrize('kwargs, message', [
    (dict(time_from_start=[0.0, 0.2, 0.1]), "point 2: time_from_start=0.1 s is not after point 1's 0.2 s"),
    (dict(positions=[[0.0], [1.0, 2.0], [0.0]]), 'point 1: positions has 2 values for 1 joints'),
    (dict(positions=[[0.0], [math.nan], [0.0]]), 'point 1: positions[0]=nan; expected a finite number'),
    (dict(velocities=[[0.0], [], [0.0, 1.0]]), 'point 2: velocities has 2 values for 1 joints'),
    (dict(accelerations=[[0.0], [0.0], [0.0]]), 'point 0: accelerations without velocities'),
])
def test_bad_plans_name_the_point_and_field(kwargs, message):
    args = dict(joint_names=['a'], time_from_start=[0.0, 0.1, 0.2], positions=[[0.0], [1.0], [0.0]])
    args.update(kwargs)
    with pytest.raises(PlanError, match=re.escape(message)):
        make_plan(**args)


def test_unknown_joint_is_refused_with_its_name():
    plan = make_plan(NAMES[:5] + ['wrist'], [0.0, 1.0], np.zeros((2, 6)))
    with pytest.raises(PlanError, match=r"joint_names\[5\]='wrist' is not a monitored joint"):
        check_plan(plan, THESIS, gap=GAP)


# --- check, grip needed, scaling, retiming on the lift ------------------------------------------------------

def test_check_plan_peak_of_the_lift_by_hand():
    L, T0, target = 0.3, 0.5, 0.5
    check = check_plan(lift_plan(L, T0), COLUMN, gap=GAP, target=target)
    a_peak = 10 / math.sqrt(3) * L / T0 ** 2
    expected = (THESIS.object.mass * (G + a_peak) / (2 * THESIS.friction.mu * grip_force(GAP))) ** 2
    assert check.peak_quality == pytest.approx(expected, rel=1e-5)
    assert check.peak_time == pytest.approx(T0 * (0.5 - math.sqrt(3) / 6), abs=1e-3)
    assert check.verdict == 'ok' and check.first_slip is None
    assert check.margin == pytest.approx(target - expected, abs=1e-5)


def test_uniform_scaling_k_by_hand():
    L, T0, target = 0.3, 0.3, 0.5
    a_peak = 10 / math.sqrt(3) * L / T0 ** 2
    a_up, a_down = limits_up_down(target)
    assert a_up < a_peak < a_down
    scaling = uniform_scaling(plan_motion(lift_plan(L, T0), gap=GAP), COLUMN, target)
    assert scaling.k == pytest.approx(math.sqrt(a_peak / a_up), rel=1e-3)
    assert scaling.duration == pytest.approx(scaling.k * T0)


def test_no_k_helps_when_gravity_alone_exceeds_the_target():
    # A gap of 51 mm squeezes so little that holding still already exceeds Q_i = 0.5.
    at_rest = (THESIS.object.mass * G / (2 * THESIS.friction.mu * grip_force(0.051))) ** 2
    assert at_rest > 0.5
    scaling = uniform_scaling(plan_motion(lift_plan(0.3, 0.3), gap=0.051), COLUMN, 0.5)
    assert not scaling.feasible and 'gravity alone' in scaling.reason


def test_toppra_lift_is_within_one_percent_of_the_closed_form_and_holds_as_executed():
    L, target = 0.3, 0.5
    a_up, a_down = limits_up_down(target)
    optimal = math.sqrt(2 * L * (a_up + a_down) / (a_up * a_down))
    # The bang-bang law's acceleration averaged over `smoothing` s (a convolution) lasts that much longer.
    smoothing = 0.02
    retimed = retime_plan(lift_plan(L, 0.6), COLUMN, LOOSE, target=target, gap=GAP, smoothing=smoothing)
    assert retimed.verified, retimed.reason
    assert retimed.duration == pytest.approx(optimal + smoothing, rel=0.01)
    # Independently of the retiming's own check: the written points, interpolated as the controller does, at 4 kHz.
    written = retimed.plan
    t = np.arange(0.0, written.duration, 2.5e-4)
    q, qd, qdd = (DEFAULT_JOINTS.model_joints(written, v, GAP, derivative=k)
                  for k, v in enumerate(evaluate_plan(written, t)))
    result = analyze(t, q, qd, qdd, COLUMN)
    assert np.max(result.quality_contacts) <= target
    assert np.max(np.abs(qd)) <= 20.0 and np.max(np.abs(qdd)) <= 500.0 * 1.01
    np.testing.assert_allclose(written.velocities[[0, -1]], 0.0, atol=1e-9)
    np.testing.assert_allclose(written.positions[-1, 0], L, atol=1e-6)


def test_lift_bound_by_the_joint_acceleration_limit_starts_and_stops_without_a_jump():
    # The limit (4 m/s^2) binds before the grasp does (a_u = 23 m/s^2 at Q_i = 1): bang-bang at +-a over L takes
    # 2 sqrt(L / a), plus the smoothing. A controller starting at full acceleration from rest overshoots the
    # limit between the first points (a quintic from a = 0 to a); the smoothed law ramps from rest instead.
    L, a, smoothing = 0.3, 4.0, 0.02
    limits = JointLimits([20.0] * 6 + [1.0], [a] + [500.0] * 5 + [10.0])
    retimed = retime_plan(lift_plan(L, 0.6), COLUMN, limits, target=1.0 - 1e-9, gap=GAP, smoothing=smoothing)
    assert retimed.verified, retimed.reason
    assert retimed.duration == pytest.approx(2 * math.sqrt(L / a) + smoothing, rel=0.01)
    written = retimed.plan
    np.testing.assert_allclose(written.accelerations[[0, -1], 0], 0.0, atol=0.01 * a)
    _, zd, zdd = evaluate_plan(written, np.arange(0.0, written.duration, 2.5e-4))
    assert np.max(np.abs(zdd[:, 0])) <= a * 1.01
    # The acceleration ramps over the smoothing time: a tenth of it in, it is still about a fifth of the limit.
    early = zdd[:, 0][:int(0.1 * smoothing / 2.5e-4)]
    assert np.max(np.abs(early)) <= 0.25 * a


def test_grasp_constraint_is_affine_in_path_acceleration_and_speed_squared_with_the_active_normal_bound():
    # A 6-joint pose moving on a curved path: the object pushes on one finger, so a normal bound is active.
    rng = np.random.default_rng(3)
    q = np.tile([0.3, 0.2, -0.4, 0.5, 0.6, LEVEL_Q6 + 0.3, GAP], (5, 1)) + 0.1 * rng.standard_normal((5, 7))
    q[:, -1] = GAP
    dq, ddq = rng.standard_normal((2, 5, 7))
    dq[:, -1] = ddq[:, -1] = 0.0
    a, b, c, grip, scale = path_wrench_coefficients(q, dq, ddq, THESIS)
    u, x = 3.0 * rng.standard_normal(5), 4.0 * rng.random(5)
    direct = analyze(np.arange(5.0), q, dq * np.sqrt(x)[:, None], dq * u[:, None] + ddq * x[:, None], THESIS)
    v = a * u[:, None] + b * x[:, None] + c
    np.testing.assert_allclose(v[:, [0, 1, 2]], direct.lam[:, 0, 1:], atol=1e-9)
    np.testing.assert_allclose(v[:, [3, 4, 5]], direct.lam[:, 1, 1:], atol=1e-9)
    d = v[:, 6]
    assert np.any(np.abs(d) > 1e-3)
    np.testing.assert_allclose(direct.normal_force[:, 0], grip + 2 * np.maximum(d, 0), atol=1e-9)
    np.testing.assert_allclose(direct.normal_force[:, 1], grip + 2 * np.maximum(-d, 0), atol=1e-9)
    # The polygon rows are inside the ellipse: any v meeting F v <= g has Q_i <= target.
    F, g = grasp_rows(grip[:1], scale, THESIS, 0.5, 16, np.zeros(1))
    samples = rng.standard_normal((20000, 7)) * [1, 1, 0.003, 1, 1, 0.003, 0]
    inside = np.all(samples @ F[0].T <= g[0], axis=1)
    assert inside.sum() > 100
    s = samples[inside]
    n = grip[0]
    m_max = scale * n ** (1 + THESIS.friction.contact_radius_gamma)
    for i in range(2):
        f_t = np.hypot(s[:, 3 * i], s[:, 3 * i + 1])
        assert np.max((f_t / (THESIS.friction.mu * n)) ** 2 + (s[:, 3 * i + 2] / m_max) ** 2) <= 0.5


# --- a 6-joint plan on the thesis's arm --------------------------------------------------------------------

SWING = np.array([0.8, 0.5, -0.6, 1.0, 0.9, 1.2])


def swing_plan(T0, points=5):
    """Every arm joint on its own rest-to-rest quintic (amplitudes SWING), points carrying p, v, a."""
    t = np.linspace(0.0, T0, points)
    z, zd, zdd = quintic(1.0, T0, t)
    pos = z[:, None] * SWING + np.r_[0, 0, 0, 0, 0, LEVEL_Q6]
    return make_plan(NAMES, t, pos, zd[:, None] * SWING, zdd[:, None] * SWING)


def swing_samples(T0, gap, rate=1000.0):
    """The same motion in closed form, sampled at `rate`: t, q, qd, qdd (T, 7)."""
    t = np.arange(0.0, T0 + 0.5 / rate, 1.0 / rate)
    z, zd, zdd = quintic(1.0, T0, t)
    q = np.c_[z[:, None] * SWING + np.r_[0, 0, 0, 0, 0, LEVEL_Q6], np.full(t.size, gap)]
    return t, q, np.c_[zd[:, None] * SWING, 0 * t], np.c_[zdd[:, None] * SWING, 0 * t]


def test_first_slip_matches_analyze_at_1_khz_within_one_sample():
    T0, gap = 0.45, 0.0475
    t, q, qd, qdd = swing_samples(T0, gap)
    reference = analyze(t, q, qd, qdd, THESIS)
    slipping = np.flatnonzero(reference.slip.any(axis=1))
    assert slipping.size, 'the case must slip'
    check = check_plan(swing_plan(T0), THESIS, gap=gap)
    assert check.verdict == 'slip'
    assert abs(check.first_slip - t[slipping[0]]) <= 1e-3
    assert check.peak_quality == pytest.approx(np.max(reference.quality_contacts), rel=1e-3)


def test_grip_needed_meets_the_target_exactly_and_a_wider_gap_does_not():
    T0, target = 0.9, 0.5
    grip = grip_needed(plan_motion(swing_plan(T0), gap=GAP), THESIS, target)
    assert grip.feasible, grip.reason
    t, q, qd, qdd = swing_samples(T0, grip.gap)
    assert np.max(analyze(t, q, qd, qdd, THESIS).quality_contacts) == pytest.approx(target, abs=1e-3)
    wider = swing_samples(T0, grip.gap + 1e-4)
    assert np.max(analyze(*wider, THESIS).quality_contacts) > target
    assert grip.grip_force == pytest.approx(grip_force(grip.gap), rel=1e-9)


def test_grip_not_reachable_names_the_reason():
    grip = grip_needed(plan_motion(swing_plan(0.3), gap=GAP), THESIS, 0.5, min_gap=0.045)
    assert not grip.feasible and math.isnan(grip.gap)
    assert grip.reason.startswith('not reachable: even the tightest allowed gap 0.045 m leaves Q_i')


# --- the forecast of a running plan -------------------------------------------------------------------------

def test_forecast_window_and_early_advice_on_the_lift_by_hand():
    from scipy.optimize import brentq

    from slip_monitor.planning.forecast import PlanForecaster
    L, T0, target, horizon, speed, min_gap = 0.3, 0.25, 0.5, 0.1, 0.05, 0.03
    plan = lift_plan(L, T0)
    forecaster = PlanForecaster(plan, COLUMN, DEFAULT_JOINTS, GAP, target, min_gap, horizon, speed, 1e-3)
    mu, m = THESIS.friction.mu, THESIS.object.mass
    t = np.arange(0.0, T0 + 1e-9, 1e-3)
    accel = quintic(L, T0, t)[2]
    quality = (m * (G + accel) / (2 * mu * grip_force(GAP))) ** 2
    assert quality.max() > 1.0
    # Widest gap at each instant: F_ob(gap) = m (g + a) / (2 sqrt(target) mu), F_ob falling as the gap opens.
    needed = np.array([brentq(lambda g, f=f: grip_force(g) - f, min_gap, THESIS.object.diameter - 1e-9)
                       for f in m * np.abs(G + accel) / (2 * math.sqrt(target) * mu)])
    for tau in (0.0, 0.03, 0.06, 0.12):
        on = DEFAULT_JOINTS.model_joints(plan, evaluate_plan(plan, [tau])[0], GAP)[0, :6]
        forecast = forecaster.at(tau, on)
        window = (t >= tau - 1e-12) & (t <= tau + horizon + 1e-12)
        assert forecast.on_plan and forecast.source == 'plan'
        assert forecast.max_quality == pytest.approx(quality[window].max(), rel=1e-4)
        slipping = t[window][quality[window] >= 1.0]
        expected_slip = slipping[0] - tau if slipping.size else math.inf
        assert forecast.time_to_slip == pytest.approx(expected_slip, abs=1.5e-3)
        assert forecast.alarm == math.isfinite(expected_slip)
        ahead = t >= tau - 1e-12
        expected_gap = np.min(needed[ahead] + speed * (t[ahead] - tau))
        assert forecast.advice_feasible and forecast.advice_gap == pytest.approx(expected_gap, abs=2e-6)
    off = forecaster.at(0.05, np.zeros(6) + 0.1, reactive=(0.3, 0.7, False))
    assert not off.on_plan and off.source == 'reactive' and off.max_quality == 0.7 and not off.alarm


def test_a_force_controlled_gripper_is_advised_the_largest_least_force_ahead_by_hand():
    # The same lift held by a set force F: N_i = F (the closing axis is horizontal, lambda_n = 0), so
    # Q_i = (m (g + a) / (2 mu F))^2 and the least force at an instant is F* = m |g + a| / (2 mu sqrt(target)).
    from slip_monitor.model.params import GripForceParams
    from slip_monitor.planning.forecast import PlanForecaster
    L, T0, target, horizon = 0.3, 0.25, 0.5, 0.1
    column = dataclasses.replace(COLUMN, gripper=dataclasses.replace(
        COLUMN.gripper, grip_force=GripForceParams(source='constant', force=5.0)))
    plan = lift_plan(L, T0)
    forecaster = PlanForecaster(plan, column, DEFAULT_JOINTS, GAP, target, 0.03, horizon, 0.05, 1e-3)
    mu, m = THESIS.friction.mu, THESIS.object.mass
    t = np.arange(0.0, T0 + 1e-9, 1e-3)
    least = m * np.abs(G + quintic(L, T0, t)[2]) / (2 * mu * math.sqrt(target))
    for tau in (0.0, 0.03, 0.06, 0.12, 0.2):
        on = DEFAULT_JOINTS.model_joints(plan, evaluate_plan(plan, [tau])[0], GAP)[0, :6]
        forecast = forecaster.at(tau, on)
        window = (t >= tau - 1e-12) & (t <= tau + horizon + 1e-12)
        assert forecast.advice_feasible and math.isnan(forecast.advice_gap)
        assert forecast.advice_force == pytest.approx(least[window].max(), rel=1e-4)
    capped = dataclasses.replace(column, gripper=dataclasses.replace(
        column.gripper, grip_force=GripForceParams(source='constant', force=0.01, max_force=0.5 * least.max())))
    # The window at tau = 0 holds the acceleration's peak (t = 0.053 s), where F* is largest.
    refused = PlanForecaster(plan, capped, DEFAULT_JOINTS, GAP, target, 0.03, horizon, 0.05, 1e-3).at(
        0.0, DEFAULT_JOINTS.model_joints(plan, evaluate_plan(plan, [0.0])[0], GAP)[0, :6])
    assert not refused.advice_feasible and math.isnan(refused.advice_force)


def test_adaptive_grid_gives_the_full_grids_answer():
    from slip_monitor.planning.check import check_motion
    for T0, gap in ((0.45, 0.0475), (0.9, GAP)):
        plan = swing_plan(T0)
        adaptive = check_plan(plan, THESIS, gap=gap)
        full = check_motion(plan_motion(plan, gap=gap), THESIS, 0.5)
        assert adaptive.t.size < full.t.size and adaptive.verdict == full.verdict
        assert adaptive.peak_quality == pytest.approx(full.peak_quality, rel=1e-3)
        assert abs(adaptive.peak_time - full.peak_time) <= 1e-3
        assert (adaptive.first_slip is None) == (full.first_slip is None)
        if full.first_slip is not None:
            assert abs(adaptive.first_slip - full.first_slip) <= 1e-3
