"""The MuJoCo cell against hand-worked statics and against the model (slip_monitor.sim)."""

from dataclasses import replace
import math

import numpy as np
import pytest

from slip_monitor.model import analyze, load_params
from slip_monitor.model.params import default_params_path
from slip_monitor.sim.cell import Cell
from slip_monitor.sim.motion import palm_poses, simulate
from slip_monitor.sim.settings import CellSettings
from slip_monitor.experiments.synthetic import UpDownMotion, updown_chirp

PARAMS = load_params(default_params_path())
SETTINGS = CellSettings.defaults()
LEVEL = np.radians([0.0, 0.0, 0.0, 0.0, 0.0, -26.0])   # q6 reads -26 deg with the gripper level (3.8.2)


def hand_grip_force(gap):
    """F_ob(d_e - q7) of (4.3) by numpy's polyval, not the model's Horner loop."""
    return float(np.polyval(list(PARAMS.object.force_poly) + [0.0], PARAMS.object.diameter - gap))


def level_cell(gap, settings=SETTINGS):
    pose = palm_poses(np.append(LEVEL, gap)[None], PARAMS)[0]
    return Cell(PARAMS, settings, pose, gap), pose


def test_static_hold():
    gap = 0.04765
    cell, pose = level_cell(gap)
    # Level: the closing axis is horizontal, so gravity loads the pads tangentially only.
    assert abs(pose[2, 1]) < 1e-12
    run = simulate(cell, np.repeat(pose[None], int(round(2.0 / SETTINGS.timestep)) + 1, axis=0))
    assert run.t[-1] == pytest.approx(2.0)
    forces = cell.contact_wrenches()
    np.testing.assert_allclose(forces[:, 0], hand_grip_force(gap), rtol=1e-6)
    np.testing.assert_allclose(forces[:, 1], 0.5 * PARAMS.object.mass * 9.81, rtol=1e-6)
    assert not run.sliding.any() and run.first_slide is None
    assert run.slip_distance.max() < 1e-8
    # The contact softness is calibrated so that the pads sit at the commanded gap.
    assert abs(run.pad_gap[-1] - gap) < 1e-7


def test_gripper_follows_the_gap_at_its_speed():
    cell, pose = level_cell(0.0457)
    steps = 800   # the pads settle within about 0.2 s of the gap's end
    run = simulate(cell, np.repeat(pose[None], steps + 1, axis=0), gap_command=np.full(steps + 1, 0.0447))
    # 1 mm at 0.05 m/s: 20 ms, 40 steps of 0.5 ms.
    np.testing.assert_allclose(np.diff(run.gap[:40]), -SETTINGS.gripper_speed * SETTINGS.timestep, rtol=1e-9)
    assert run.gap[-1] == pytest.approx(0.0447)
    assert abs(run.pad_gap[-1] - 0.0447) < 1e-7
    assert not run.sliding.any()


def test_gripper_force_limit_stops_the_gap():
    weak = replace(SETTINGS, gripper_force=3.0)
    cell, pose = level_cell(0.0477, weak)
    cell.command_gap(0.040)
    for _ in range(400):
        cell.step(pose)
    assert cell.pad_force() == pytest.approx(3.0, rel=1e-4) and cell.pad_force() <= 3.0
    # A command's own limit counts below the gripper's, never above it.
    cell.command_gap(0.040, max_force=2.5)
    for _ in range(400):
        cell.step(pose)
    assert cell.pad_force() == pytest.approx(2.5, rel=1e-4) and cell.pad_force() <= 2.5
    cell.command_gap(0.040, max_force=10.0)
    for _ in range(400):
        cell.step(pose)
    assert cell.pad_force() == pytest.approx(3.0, rel=1e-4)


@pytest.mark.parametrize('key, value, words', [
    ('timestep', 0.0, 'cell.timestep=0.0; expected 0 < timestep <= 0.01'),
    ('noslip_iterations', 2.5, 'cell.noslip_iterations=2.5; expected an integer'),
    ('min_gap', 0.07, 'cell.min_gap=0.07; expected min_gap < cell.max_gap=0.068'),
])
def test_bad_settings_are_named(key, value, words):
    with pytest.raises(ValueError, match=words.replace('(', r'\(')):
        replace(SETTINGS, **{key: value})


@pytest.mark.parametrize('gap', [0.04570, 0.04765, 0.04875])
def test_slide_onset_matches_the_model_on_a_vertical_sine(gap):
    """Cell vs model: 0.1 m sine of the level gripper, 0.5 -> 3 Hz over 12 s; onsets within 2 ms."""
    h = SETTINGS.timestep
    motion = UpDownMotion(amplitude=0.2, f_start=0.5, f_end=3.0, oscillation=12.0, sample_period=h,
                          finger_gap=gap)
    t, q = updown_chirp(motion, PARAMS.robot)
    qd = np.gradient(q, h, axis=0)
    model = analyze(t, q, qd, np.gradient(qd, h, axis=0), PARAMS)
    assert model.slip.any(), 'the motion must make the model predict slip'
    predicted = t[np.argmax(model.slip.any(axis=1))]
    cell, _ = level_cell(gap)
    run = simulate(cell, palm_poses(q, PARAMS), until=predicted + 0.01)
    assert run.first_slide is not None
    print(f'q7 = {gap * 1e3:.2f} mm: model first Q_i >= 1 at {predicted:.4f} s, cell slides at '
          f'{run.first_slide:.4f} s, palm tracking error before it {run.tracking_error[run.t < predicted].max():.2e} m')
    assert abs(run.first_slide - predicted) <= 2e-3, (run.first_slide, predicted)
    before = run.t < predicted - 0.01
    assert run.tracking_error[before].max() < 5e-5
    assert math.isfinite(run.slip_distance[-1])
