"""The exact soft-finger limit surface against a brute-force integration over the contact disc."""

import numpy as np
import pytest

from slip_monitor.model.friction import (friction_quality, limit_surface_curve, limit_surface_quality, limit_table,
                                         power_law_pressure)

# A Cartesian grid over the unit disc: cell centres inside it, each of area CELL^2.
CELLS = 240
CELL = 2.0 / CELLS
_axis = -1.0 + CELL * (np.arange(CELLS) + 0.5)
_X, _Y = (grid.ravel() for grid in np.meshgrid(_axis, _axis))
INSIDE = np.hypot(_X, _Y) < 1.0
X, Y = _X[INSIDE], _Y[INSIDE]


def brute_force_limit(pressure):
    """Limit points (f_t / mu N, m_n / m_n,max) of sliding about spin centres on a grid, and of pure translation.

    Every cell pushes back with mu p dA against its own velocity; the spin
    centre (cx, cy) is searched on a square grid (inside and outside the
    patch, up to 30 a away) and the translation direction on a circle. The
    force's size and the moment about the patch centre, summed over the cells.
    """
    p = pressure(np.hypot(X, Y))
    load, moment_max = p.sum(), (p * np.hypot(X, Y)).sum()
    points = []
    spans = np.concatenate([np.linspace(-2.0, 2.0, 17), [-30.0, -8.0, -4.0, 4.0, 8.0, 30.0]])
    for cx in spans:
        for cy in spans:
            # Velocity of spin about (cx, cy): z x (r - centre); friction opposes it.
            vx, vy = -(Y - cy), X - cx
            speed = np.hypot(vx, vy)
            fx, fy = -(p * vx / speed).sum(), -(p * vy / speed).sum()
            moment = -(p * (X * vy - Y * vx) / speed).sum()
            points.append((np.hypot(fx, fy) / load, abs(moment) / moment_max))
    for direction in np.linspace(0.0, np.pi, 7):
        f = np.array([np.cos(direction), np.sin(direction)]) * load
        points.append((np.hypot(*f) / load, 0.0))
    return np.array(points)


PROFILES = {'k=2 (Hertz)': power_law_pressure(2.0), 'k=4 (the thesis)': power_law_pressure(4.0),
            'parabolic': lambda rho: np.clip(1.0 - rho**2, 0.0, None)}


@pytest.mark.parametrize('name', PROFILES)
def test_every_brute_force_limit_point_has_q_one(name):
    pressure = PROFILES[name]
    points = brute_force_limit(pressure)
    table = limit_table(*limit_surface_curve(pressure))
    quality = friction_quality(points[:, 0], points[:, 1], 1.0, 1.0, limit=table)
    np.testing.assert_allclose(quality, 1.0, atol=4e-3)
    # The ellipsoid is the same on the axes and optimistic in between.
    ellipsoid = friction_quality(points[:, 0], points[:, 1], 1.0, 1.0)
    assert np.all(ellipsoid <= quality + 1e-12)


@pytest.mark.parametrize('k, worst, at', [(4.0, 0.876, 0.71), (2.0, 0.884, 0.71)])
def test_the_ellipsoid_worst_optimism(k, worst, at):
    points = brute_force_limit(power_law_pressure(k))
    ellipsoid = points[:, 0] ** 2 + points[:, 1] ** 2
    j = np.argmin(ellipsoid)
    assert ellipsoid[j] == pytest.approx(worst, abs=3e-3)
    assert points[j, 0] == pytest.approx(at, abs=0.03)
    # The model's table: the same worst point, where the ellipsoid's Q_i = worst is the limit.
    translation, torsion = limit_surface_curve(power_law_pressure(k))
    assert np.min(translation**2 + torsion**2) == pytest.approx(worst, abs=2e-3)


def test_pure_translation_and_torsion_keep_the_ellipsoid_q():
    f_t = np.array([0.3, 0.9, 0.0, 0.0, 1.2])
    m_n = np.array([0.0, 0.0, 0.5, -0.8, 0.0])
    ellipsoid = friction_quality(f_t, m_n, 1.0, 1.0)
    np.testing.assert_allclose(limit_surface_quality(f_t, m_n, 1.0, 1.0, 4.0), ellipsoid, rtol=1e-12)
    np.testing.assert_allclose(ellipsoid, f_t**2 + m_n**2, rtol=1e-15)
    # Radial scaling: twice the friction use is four times Q_i, in every direction.
    u, w = np.array([0.5, 0.2]), np.array([0.3, 0.4])
    np.testing.assert_allclose(limit_surface_quality(2 * u, 2 * w, 1.0, 1.0, 4.0),
                               4 * limit_surface_quality(u, w, 1.0, 1.0, 4.0), rtol=1e-12)
