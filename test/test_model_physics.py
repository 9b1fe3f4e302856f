"""The model against cases worked on paper (thesis 3.5-3.7, 4.3)."""

import numpy as np
import pytest
from model_cases import GAP, LEVEL_Q6, LIFT, THESIS
from scipy.integrate import quad

from slip_monitor.model import analyze
from slip_monitor.model.friction import object_force, pressure_coefficient, torsion_coefficient

M, MU, G = THESIS.object.mass, THESIS.friction.mu, 9.81
F_OB = object_force(GAP, THESIS.object.diameter, THESIS.object.force_poly)


def still(pose, samples=5):
    t = np.linspace(0.0, 0.04, samples)
    q = np.tile(np.asarray(pose, dtype=float), (samples, 1))
    return t, q, np.zeros_like(q), np.zeros_like(q)


def world_forces(result):
    """Contact forces (f_x, f_y, f_z) of lambda rotated into the world frame, (T, 2, 3)."""
    return np.einsum('tcij,tcj->tci', result.T_wc[:, :, :3, :3], result.lam[:, :, :3])


def test_grip_force_at_the_ud_gap():
    # (4.3) with dd = 52.7 - 45.7 = 7.0 mm, summed by hand:
    # 8.8273544e7 * 7e-3**4 - 2.8474703e6 * 7e-3**3 + 6.6616791e4 * 7e-3**2 + 151.30557 * 7e-3
    assert F_OB == pytest.approx(0.2119448 - 0.9766823 + 3.2642228 + 1.0591390, rel=1e-6)


def test_static_hold_level_gripper():
    result = analyze(*still([0, 0, 0, 0, 0, LEVEL_Q6, GAP]), THESIS)
    forces = world_forces(result)
    np.testing.assert_allclose(forces, np.broadcast_to([0, 0, M * G / 2], forces.shape), atol=1e-12)
    np.testing.assert_allclose(result.torsion, 0.0, atol=1e-12)
    np.testing.assert_allclose(result.normal_force, F_OB, atol=1e-12)
    np.testing.assert_allclose(result.quality_contacts, (M * G / (2 * MU * F_OB)) ** 2, rtol=1e-12)
    assert not result.slip.any() and result.regions == ()


def lift_motion(acceleration, duration=0.2, rate=1000.0, spin=0.0):
    """Joint 1 of LIFT raises the level gripper at constant acceleration; joint 2 spins it."""
    t = np.arange(0.0, duration, 1.0 / rate)
    q = np.zeros((t.size, 3))
    qd, qdd = np.zeros_like(q), np.zeros_like(q)
    q[:, 0], qd[:, 0], qdd[:, 0] = 0.5 * acceleration * t**2, acceleration * t, acceleration
    q[:, 1], qd[:, 1], qdd[:, 1] = 0.5 * spin * t**2, spin * t, spin
    q[:, 2] = GAP
    return t, q, qd, qdd


@pytest.mark.parametrize('mode', ['direct', 'reference'])
def test_constant_vertical_acceleration(mode):
    a = 12.0
    result = analyze(*lift_motion(a), LIFT, mode=mode)
    forces = world_forces(result)
    np.testing.assert_allclose(forces[..., 2], M * (G + a) / 2, rtol=1e-9)
    np.testing.assert_allclose(result.tangential_force, M * (G + a) / 2, rtol=1e-9)


def test_slip_exactly_above_the_threshold():
    # Both contacts slip when m (g + a) / 2 > mu F_ob: a* = 2 mu F_ob / m - g,
    # 23.29 m/s^2 at the UD-2..5 gap (the hand-worked number).
    threshold = 2 * MU * F_OB / M - G
    assert threshold == pytest.approx(23.29, abs=0.005)
    below = analyze(*lift_motion(threshold * (1 - 1e-6)), LIFT)
    above = analyze(*lift_motion(threshold * (1 + 1e-6)), LIFT)
    assert not below.slip.any()
    assert above.slip.all()
    assert [(r.contact, r.start, r.end) for r in above.regions] == [(1, 0.0, above.t[-1]), (2, 0.0, above.t[-1])]


@pytest.mark.parametrize('mode', ['direct', 'reference'])
def test_spin_about_the_normal_gives_torsion(mode):
    # Angular acceleration about the closing axis: the ball's inertia about its
    # squeezed axis is 2/5 m x_e^2 (3.25); each contact carries half the torque.
    spin = 30.0
    result = analyze(*lift_motion(0.0, spin=spin), LIFT, mode=mode)
    x_e = THESIS.object.diameter / 2
    np.testing.assert_allclose(np.abs(result.torsion), 0.4 * M * x_e**2 * spin / 2, rtol=1e-9)
    # The normals are opposite, so turning the ball one way takes opposite local torsions.
    np.testing.assert_allclose(result.torsion[:, 0], -result.torsion[:, 1], rtol=1e-9)


def test_pressure_coefficients_by_quadrature():
    def radial(m, k):
        return quad(lambda rho: rho**m * (1 - rho**k) ** (1 / k), 0, 1)[0]

    for k in (1.0, 2.0, 4.0, 7.5):
        c_k = 1 / (2 * radial(1, k))  # the patch's pressure integrates to N (3.19)
        assert pressure_coefficient(k) == pytest.approx(c_k, rel=1e-10)
        assert torsion_coefficient(k) == pytest.approx(2 * c_k * radial(2, k), rel=1e-10)
    assert pressure_coefficient(4.0) == pytest.approx(1.1441, abs=5e-5)      # Xydas and Kao
    assert torsion_coefficient(4.0) == pytest.approx(0.635, abs=5e-4)        # (3.21)
    assert torsion_coefficient(4.0) == pytest.approx(1.1441 * np.pi / (4 * np.sqrt(2)), rel=1e-4)


def test_gap_at_or_above_the_diameter_is_a_lost_grasp():
    pose = [0, 0, 0, 0, 0, LEVEL_Q6, THESIS.object.diameter]
    result = analyze(*still(pose), THESIS)
    assert result.grasp_lost.all()
    assert np.isinf(result.quality_contacts).all() and result.slip.all()
    np.testing.assert_array_equal(result.quality, 0.0)
    wider = analyze(*still(pose[:-1] + [0.06]), THESIS)
    assert wider.grasp_lost.all() and np.all(wider.grip_force == 0.0)


def test_grasp_quality_7_1():
    result = analyze(*still([0, 0, 0, 0, 0, LEVEL_Q6, GAP]), THESIS)
    q_i = (M * G / (2 * MU * F_OB)) ** 2
    np.testing.assert_allclose(result.quality, (1 - q_i) ** 2 * F_OB, rtol=1e-12)


def test_bad_motion_arrays_are_refused():
    t, q, qd, qdd = still([0, 0, 0, 0, 0, 0, GAP])
    with pytest.raises(ValueError, match='qd.shape'):
        analyze(t, q, qd[:, :6], qdd, THESIS)
    with pytest.raises(ValueError, match='strictly increasing'):
        analyze(t[::-1], q, qd, qdd, THESIS)
    q[2, 3] = np.nan
    with pytest.raises(ValueError, match='non-finite'):
        analyze(t, q, qd, qdd, THESIS)
    with pytest.raises(ValueError, match="mode='fast'"):
        analyze(t, q, qd, qdd, THESIS, mode='fast')


def test_wrench_on_object_matches_the_matrix_form_2_18():
    from thesis_oracles import body_inertia, object_wrench, world_inertia

    from slip_monitor.model.dynamics import inertia_constants, object_wrenches
    from slip_monitor.model.rotations import quat_to_rot

    rng = np.random.default_rng(12)
    n = 50
    eps = rng.normal(size=(n, 4))
    R_wo = quat_to_rot(eps / np.linalg.norm(eps, axis=1, keepdims=True))
    gap = rng.uniform(0.040, 0.052, n)
    nu, nu_dot = rng.normal(size=(n, 6)), rng.normal(size=(n, 6))
    inertia = world_inertia(R_wo, body_inertia(gap, THESIS.object.diameter, M))
    expected = object_wrench(nu, nu_dot, M, inertia, THESIS.robot.gravity)
    got = object_wrenches(R_wo, nu, nu_dot, gap, inertia_constants(THESIS.object), M, np.asarray(THESIS.robot.gravity))
    np.testing.assert_allclose(got, expected, atol=1e-12)
