"""Rigid objects held off their centre of mass, force-controlled grip, fixed pads: by hand and by oracles."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from model_cases import GAP, LIFT, THESIS, smooth_motion, with_section
from scipy.integrate import quad

from slip_monitor.model import analyze, params_from_dict
from slip_monitor.model.advice import grip_advice
from slip_monitor.model.params import GripForceParams, ObjectParams

G = 9.81
MASS, LEVER, FORCE = 0.5, 0.04, 20.0
BOX = ObjectParams(mass=MASS, inertia='box', size=(0.06, 0.05, 0.2))


def grasp(params, obj=BOX, force=FORCE, **friction):
    """params holding obj with a constant grip force [N] (and friction changes)."""
    params = dataclasses.replace(params, object=obj,
                                 gripper=dataclasses.replace(params.gripper, grip_force=GripForceParams(
                                     source='constant', force=force)))
    return with_section(params, 'friction', **friction) if friction else params


def lift(acceleration, samples=50, rate=1000.0):
    """LIFT's level gripper raised at constant acceleration [m/s^2] (0: held still)."""
    t = np.arange(samples) / rate
    q = np.zeros((samples, 3))
    qd, qdd = np.zeros_like(q), np.zeros_like(q)
    q[:, 0], qd[:, 0], qdd[:, 0] = 0.5 * acceleration * t**2, acceleration * t, acceleration
    q[:, 2] = GAP
    return t, q, qd, qdd


def horizontal_lever(params):
    """The grasp-frame offset of length LEVER that is horizontal and across the closing axis, at LIFT's pose."""
    R_wo = analyze(*lift(0.0, samples=2), params).motion.R_wo[0]
    for axis in (0, 2):   # grasp x or z: whichever lies level
        if abs(R_wo[2, axis]) < 1e-12:
            return tuple(LEVER * np.eye(3)[axis])
    raise AssertionError(f'no level grasp axis across the closing axis: {R_wo}')


def torsion_coefficient_by_quadrature(k):
    """m_n,max / (mu a N) of (3.20) for p ~ (1 - rho^k)^(1/k), by numerical quadrature."""
    profile = lambda rho: (1 - rho**k) ** (1 / k)   # noqa: E731
    return quad(lambda rho: rho**2 * profile(rho), 0, 1)[0] / quad(lambda rho: rho * profile(rho), 0, 1)[0]


@pytest.mark.parametrize('acceleration', [0.0, G])
def test_off_centre_box_statics_by_hand(acceleration):
    params = grasp(LIFT)
    offset = horizontal_lever(params)
    params = dataclasses.replace(params, object=dataclasses.replace(BOX, com_offset=offset))
    result = analyze(*lift(acceleration), params)
    load = MASS * (G + acceleration)     # 1 g upwards doubles what the contacts carry
    # Each contact carries half the weight and half the weight's moment m g d about the closing axis.
    np.testing.assert_allclose(result.tangential_force, load / 2, rtol=1e-9)
    np.testing.assert_allclose(np.abs(result.torsion), load * LEVER / 2, rtol=1e-9)
    np.testing.assert_allclose(result.normal_force, FORCE, atol=1e-9)
    # (3.22) by hand: f_t,max = mu N; m_n,max = kappa mu a N with a = c N^gamma (3.18).
    mu, c, gamma = THESIS.friction.mu, THESIS.friction.contact_radius_c, THESIS.friction.contact_radius_gamma
    m_n_max = torsion_coefficient_by_quadrature(4.0) * mu * c * FORCE**gamma * FORCE
    expected = (load / 2 / (mu * FORCE)) ** 2 + (load * LEVER / 2 / m_n_max) ** 2
    np.testing.assert_allclose(result.quality_contacts, expected, rtol=1e-9)
    # The same box with its CoM at the grasp centre: no torsion at all.
    centred = analyze(*lift(acceleration), grasp(LIFT))
    np.testing.assert_allclose(centred.torsion, 0.0, atol=1e-12)


def test_constant_grip_is_the_normal_force_at_any_gap():
    params = grasp(LIFT)
    for gap in (0.01, 0.03, 0.049):
        t, q, qd, qdd = lift(3.0)
        q[:, 2] = gap
        result = analyze(t, q, qd, qdd, params)
        np.testing.assert_array_equal(result.grip_force, FORCE)
        np.testing.assert_allclose(result.normal_force, FORCE + result.lam[:, :, 0], rtol=1e-15)
    q[:, 2] = BOX.size[1]   # open to the box's width: nothing squeezed, whatever the set force
    assert analyze(t, q, qd, qdd, params).grasp_lost.all()


def test_fixed_pad_keeps_its_radius():
    params = grasp(LIFT, patch='fixed', pad_radius=0.008)
    result = analyze(*lift(0.0), params)
    mu = THESIS.friction.mu
    np.testing.assert_allclose(result.m_n_max, torsion_coefficient_by_quadrature(4.0) * mu * 0.008 * FORCE,
                               rtol=1e-9)


def test_measured_grip_per_sample():
    params = dataclasses.replace(grasp(LIFT), gripper=dataclasses.replace(
        LIFT.gripper, grip_force=GripForceParams(source='measured', force=FORCE)))
    t, q, qd, qdd = lift(0.0, samples=4)
    readings = np.array([5.0, np.nan, 30.0, 12.0])
    for mode in ('direct', 'reference'):
        result = analyze(t, q, qd, qdd, params, mode=mode, measured_grip=readings)
        np.testing.assert_array_equal(result.grip_force, [5.0, FORCE, 30.0, 12.0])
    with pytest.raises(ValueError, match='measured_grip has 2 values; expected 4'):
        analyze(t, q, qd, qdd, params, measured_grip=readings[:2])


def test_force_advice_by_hand():
    # Level static hold: Q_i = (m g / (2 mu F))^2 <= target gives F = m g / (2 mu sqrt(target)).
    params, target = grasp(LIFT), 0.25
    lam = analyze(*lift(0.0, samples=2), params).lam[0]
    advice = grip_advice(lam, params, target)
    assert np.isnan(advice.gap) and advice.feasible
    assert advice.grip_force == pytest.approx(MASS * G / (2 * THESIS.friction.mu * np.sqrt(target)), rel=2e-4)
    assert max(advice.quality_contacts) <= target
    limited = dataclasses.replace(params, gripper=dataclasses.replace(params.gripper, grip_force=GripForceParams(
        source='constant', force=5.0, max_force=6.0)))
    refused = grip_advice(lam, limited, target)
    assert not refused.feasible and 'max_force=6 N' in refused.reason


# --- dynamics against an oracle: finite differences of the CoM's path, Euler with the full tensor ----------

TENSOR = (4.0e-3, 3.0e-3, 2.5e-3, 4.0e-4, -3.0e-4, 2.0e-4)   # about the CoM, grasp frame [kg m^2]


def full_tensor():
    xx, yy, zz, xy, xz, yz = TENSOR
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def oracle_wrench(t, T_wc, offset, gravity):
    """w = (m (a - g), I alpha + omega x I omega) (3.11) from the contact frames alone, by central differences.

    The CoM: the contacts' midpoint plus R offset, R = (y x z, y, z) with
    y = -x_1 (the closing axis) and z = z_1 (the approach); omega from R's
    derivative, alpha and a from second differences. Returns the wrench
    (T - 4, 6) at samples 2 .. T - 3.
    """
    y, z = -T_wc[:, 0, :3, 0], T_wc[:, 0, :3, 2]
    R = np.stack([np.cross(y, z), y, z], axis=-1)
    p = 0.5 * (T_wc[:, 0, :3, 3] + T_wc[:, 1, :3, 3]) + R @ offset
    h = t[1] - t[0]
    R_dot = (R[2:] - R[:-2]) / (2 * h)
    W = R_dot @ np.swapaxes(R[1:-1], 1, 2)
    omega = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=-1)
    alpha = (omega[2:] - omega[:-2]) / (2 * h)
    a = (p[:-2] - 2 * p[1:-1] + p[2:]) / h**2
    inertia = R[2:-2] @ full_tensor() @ np.swapaxes(R[2:-2], 1, 2)
    omega = omega[1:-1]
    torque = (np.einsum('tij,tj->ti', inertia, alpha)
              + np.cross(omega, np.einsum('tij,tj->ti', inertia, omega)))
    return np.concatenate([MASS * (a[1:-1] - gravity), torque], axis=1)


@pytest.mark.parametrize('mode', ['direct', 'reference'])
def test_rigid_object_dynamics_against_finite_differences(mode):
    offset = np.array([0.03, -0.01, 0.04])
    obj = ObjectParams(mass=MASS, inertia='tensor', tensor=TENSOR, width=0.05, com_offset=tuple(offset))
    params = grasp(THESIS, obj=obj)
    t, q, qd, qdd = smooth_motion(duration=1.0, rate=1000.0, amplitudes=(1.2, 1.0, -1.1, 1.5, 1.3, 1.8))
    t, q, qd, qdd = t[300:700], q[300:700], qd[300:700], qdd[300:700]   # the fast middle of the motion
    result = analyze(t, q, qd, qdd, params, mode=mode)
    expected = oracle_wrench(t, result.T_wc, offset, np.asarray(THESIS.robot.gravity))
    got = result.wrench[2:-2]
    scale = np.abs(expected).max(axis=0)
    assert np.abs(got - expected).max(axis=0) == pytest.approx(0.0, abs=1e-5 * scale.max())
    np.testing.assert_allclose(got[:, 3:], expected[:, 3:], atol=2e-5 * scale[3:].max())
    # The CoM is where the offset puts it, and the lever arm makes its acceleration differ from the centre's.
    centre = analyze(t, q, qd, qdd, grasp(THESIS, obj=dataclasses.replace(obj, com_offset=(0.0, 0.0, 0.0))))
    assert np.abs(result.wrench[:, :3] - centre.wrench[:, :3]).max() > 100 * 1e-5 * scale.max()


def test_params_from_a_preset_shaped_tree():
    raw = {'robot': {'joint_type': list(LIFT.robot.joint_type), 'a': list(LIFT.robot.a),
                     'alpha_deg': np.rad2deg(LIFT.robot.alpha).tolist(), 'd': list(LIFT.robot.d),
                     'theta_offset_deg': [0.0] * 3, 'joint_scale': list(LIFT.robot.joint_scale)},
           'gripper': {'grip_force': {'source': 'constant', 'force': FORCE}},
           'object': {'mass': MASS, 'inertia': 'box', 'size': list(BOX.size)},
           'friction': {'mu': THESIS.friction.mu, 'patch': 'fixed', 'pad_radius': 0.01}}
    params = params_from_dict(raw)
    assert params.gripper.grip_force.force == FORCE and params.object.width_m == 0.05
    assert analyze(*lift(0.0), params).normal_force.min() == pytest.approx(FORCE)


def test_the_exact_limit_in_the_model():
    params = grasp(LIFT, limit='limit_surface')
    offset = horizontal_lever(params)
    params = dataclasses.replace(params, object=dataclasses.replace(BOX, com_offset=offset))
    result = analyze(*lift(0.0), params)
    ellipsoid = analyze(*lift(0.0), with_section(params, 'friction', limit='ellipsoid'))
    u = result.tangential_force / result.f_t_max
    w = result.torsion / result.m_n_max
    np.testing.assert_allclose(ellipsoid.quality_contacts, u**2 + w**2, rtol=1e-12)
    # Combined load: the exact limit is nearer than the ellipsoid says.
    assert np.all(result.quality_contacts > 1.02 * ellipsoid.quality_contacts)


def test_force_needed_over_a_plan_by_hand():
    from slip_monitor.commands.check_plan import with_force
    from slip_monitor.planning.assess import PlanAssessment, report_lines
    from slip_monitor.planning.check import PlanMotion, force_needed, grip_needed

    # Raised at 3 m/s^2 then held: the lift is the worst, f_t = m (g + a) / 2 per contact, no torsion.
    t, q, qd, qdd = lift(3.0)
    qdd[25:] = 0.0
    motion = PlanMotion(t, q, qd, qdd, 'test', True)
    params, target = grasp(LIFT), 0.5
    grip = grip_needed(motion, params, target)
    assert grip == force_needed(motion, params, target) and grip.feasible and grip.gap == GAP
    assert grip.grip_force == pytest.approx(MASS * (G + 3.0) / (2 * THESIS.friction.mu * np.sqrt(target)), rel=2e-4)
    assert grip.max_quality <= target
    assert with_force(params, 33.0).gripper.grip_force.force == 33.0
    with pytest.raises(ValueError, match='--force needs gripper.grip_force.source constant or measured'):
        with_force(THESIS, 33.0)
    check = SimpleNamespace(verdict='ok', target=target, interpolation='test', t=t, first_slip=None, peak_contact=1,
                            peak_quality=0.1, peak_time=0.0, margin=0.4)
    lines = report_lines(PlanAssessment(check=check, grip=grip, scaling=None, retiming=None, gap=GAP,
                                        force_controlled=True))
    assert f'grip needed: force {grip.grip_force:.3f} N' in lines[-1]
