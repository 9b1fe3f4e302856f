"""Plan files (the ros2 topic echo layout, CSV logs) and `slip-monitor check-plan` end to end."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from slip_monitor.cli import main
from slip_monitor.logs.plan_file import read_plan, write_plan
from slip_monitor.planning.plan import make_plan, PlanError

DATA = Path(__file__).resolve().parents[1] / 'data'
NAMES = [f'joint_{i}' for i in range(1, 7)]
LEVEL_Q6 = math.radians(-26.0)



def _block(key, values, indent):
    return f'{indent}{key}:' + ('\n' + '\n'.join(f'{indent}- {v}' for v in values) if values else ' []')


def _echo_point(positions, sec, nanosec):
    """One point as `ros2 topic echo` prints it: block lists, empty ones as []."""
    return '\n'.join(['- ' + _block('positions', positions, '  ').lstrip(), _block('velocities', [0.0] * 6, '  '),
                      '  accelerations: []', '  effort: []',
                      f'  time_from_start:\n    sec: {sec}\n    nanosec: {nanosec}'])


# As `ros2 topic echo --once /joint_trajectory` prints a two-point JointTrajectory, trailing --- included.
ECHO = '\n'.join(['header:\n  stamp:\n    sec: 12\n    nanosec: 500000000\n  frame_id: base_link',
                  _block('joint_names', NAMES, ''), 'points:',
                  _echo_point([0.0, 0.0, 0.0, 0.0, 0.0, -0.4537856], 0, 0),
                  _echo_point([0.2, 0.1, 0.0, 0.0, 0.0, -0.4537856], 1, 250000000), '---', ''])


def test_reads_the_echo_layout_with_its_trailing_separator(tmp_path):
    path = tmp_path / 'plan.yaml'
    path.write_text(ECHO)
    plan = read_plan(path)
    assert plan.joint_names == tuple(NAMES) and plan.stamp_ns == 12_500_000_000 and plan.frame_id == 'base_link'
    np.testing.assert_allclose(plan.time_from_start, [0.0, 1.25])
    assert plan.has_velocities.all() and not plan.has_accelerations.any()
    assert plan.positions[1, 0] == 0.2


def test_write_then_read_round_trips(tmp_path):
    t = np.array([0.0, 0.123456789, 1.0])
    plan = make_plan(['a', 'b'], t, [[0.0, 1.0], [0.5, 1.5], [1.0, 2.0]], [[0, 0], [], [0, 0]], [[0, 0], [], [0, 0]])
    write_plan(tmp_path / 'out.yaml', plan)
    back = read_plan(tmp_path / 'out.yaml')
    np.testing.assert_allclose(back.time_from_start, t, atol=1e-9)
    np.testing.assert_array_equal(back.positions, plan.positions)
    assert back.has_velocities.tolist() == [True, False, True]
    document = yaml.safe_load((tmp_path / 'out.yaml').read_text())
    assert document['points'][1]['time_from_start'] == {'sec': 0, 'nanosec': 123456789}


@pytest.mark.parametrize('edit, message', [
    (lambda d: d['points'][1]['time_from_start'].update(sec=0, nanosec=0),
     "point 1: time_from_start=0.0 s is not after point 0's 0.0 s"),
    (lambda d: d['points'][1]['positions'].pop(), 'point 1: positions has 5 values for 6 joints'),
    (lambda d: d['points'][0]['velocities'].__setitem__(2, float('nan')),
     'point 0: velocities[2]=nan; expected a finite number'),
    (lambda d: d['points'][0]['velocities'].__setitem__(2, 'fast'), "point 0: velocities[2]='fast'; expected a number"),
    (lambda d: d['points'][1]['time_from_start'].update(nanosec=2_000_000_000),
     'point 1: time_from_start.nanosec=2000000000; expected 0 <= nanosec < 1000000000'),
    (lambda d: d['points'][1].pop('time_from_start'), 'point 1: time_from_start is missing'),
])
def test_bad_plan_files_get_one_line_naming_point_and_field(tmp_path, edit, message):
    document = yaml.safe_load(ECHO.replace('---\n', ''))
    edit(document)
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(PlanError) as err:
        read_plan(path)
    assert str(err.value) == f'{path}: {message}'


def test_csv_log_is_a_positions_only_plan():
    plan = read_plan(DATA / 'experiments' / 'UD-7.csv')
    assert plan.joint_names[-1] == 'gripper_finger_gap' and not plan.has_velocities.any()
    assert plan.time_from_start[0] == 0.0


def _lift(tmp_path, duration):
    """A 6-joint rest-to-rest swing of joint 2 and 3 as a quintic plan file."""
    t = np.linspace(0.0, duration, 5)
    s = t / duration
    z = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
    zd = (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / duration
    zdd = (60 * s - 180 * s ** 2 + 120 * s ** 3) / duration ** 2
    swing = np.array([0.0, 0.6, -0.6, 0.0, 0.0, 0.0])
    plan = make_plan(NAMES, t, z[:, None] * swing + [0, 0, 0, 0, 0, LEVEL_Q6], zd[:, None] * swing,
                     zdd[:, None] * swing)
    path = tmp_path / f'swing_{duration:g}.yaml'
    write_plan(path, plan)
    return path


def test_cli_checks_retimes_and_plots(tmp_path, capsys):
    plan = _lift(tmp_path, 0.18)
    out, png = tmp_path / 'safe.yaml', tmp_path / 'q.png'
    assert main(['check-plan', str(plan), '--gap', '0.0457', '--retime', str(out), '--plot', str(png)]) == 0
    text = capsys.readouterr().out
    assert 'verdict: slip' in text and 'first slip: 0.' in text and 'grip needed: gap' in text
    assert 'uniform scaling: k = ' in text and 'retimed: ' in text and '(verified)' in text
    safe = read_plan(out)
    assert safe.has_accelerations.all() and png.stat().st_size > 0
    assert main(['check-plan', str(out), '--gap', '0.0457']) == 0
    assert 'verdict: ok' in capsys.readouterr().out
    # --fail-on-slip: 1 for the slipping plan, 0 for the retimed one.
    assert main(['check-plan', str(plan), '--gap', '0.0457', '--fail-on-slip']) == 1
    assert main(['check-plan', str(out), '--gap', '0.0457', '--fail-on-slip']) == 0


def test_cli_bad_plan_exits_2_with_one_line(tmp_path, capsys):
    path = tmp_path / 'bad.yaml'
    path.write_text(ECHO.replace('- joint_6', '- wrist'))
    assert main(['check-plan', str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "slip-monitor check-plan: joint_names[5]='wrist' is not a monitored joint (arm: joint_1, " \
                  "joint_2, joint_3, joint_4, joint_5, joint_6; gripper: gripper_finger_gap)"
