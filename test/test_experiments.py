"""The SYNTHETIC experiment logs of data/experiments/ (thesis Ch. 5) and the thesis's observations.

Checks the files as the IRC5 would have written them, through the model's forward kinematics and
the joint-log reader, not through the generator's own helpers.
"""

import argparse
from pathlib import Path

import numpy as np
import pytest
from thesis_oracles import forward_kinematics

from slip_monitor.commands import make_experiments
from slip_monitor.experiments.observations import Observation, compare, load_observations
from slip_monitor.logs.joint_log import read_joint_log
from slip_monitor.model import load_params

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / 'data' / 'experiments'
UD = [f'UD-{n}' for n in range(1, 13)]
THROWS = [f'T-{n}' for n in range(1, 9)]
# Table 5.1 / 5.2: q7 [mm] of every experiment.
GAPS_MM = dict(zip(UD + THROWS, (48.75, 45.70, 45.70, 45.70, 45.70, 47.65, 47.65, 47.65, 47.65, 43.65, 43.65, 43.65,
                                 48.70, 48.70, 46.65, 46.65, 46.65, 44.65, 44.65, 44.65)))
# Logged degrees carry 1e-6 deg; through a 0.7 m arm that is below 1e-7 m.
POSE_TOL = 1e-6


@pytest.fixture(scope='module')
def robot():
    return load_params(ROOT / 'config' / 'irb140_pg70_ball.yaml').robot


@pytest.fixture(scope='module')
def logs():
    return {name: read_joint_log(EXPERIMENTS / f'{name}.csv') for name in UD + THROWS}


def make(*argv):
    parser = argparse.ArgumentParser(prog='slip-monitor')
    make_experiments.register(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(['make-experiments', *map(str, argv)])
    return args.func(args)


def test_regenerating_gives_identical_bytes(tmp_path):
    names = ['UD-1', 'UD-8', 'T-2', 'T-6', 'T-7']
    assert make('--out', tmp_path, '--only', *names) == 0
    for name in names:
        assert (tmp_path / f'{name}.csv').read_bytes() == (EXPERIMENTS / f'{name}.csv').read_bytes(), name


def test_every_log_is_labelled_synthetic_and_matches_its_table(logs):
    for name, log in logs.items():
        assert 'SYNTHETIC' in log.meta['source'], name
        assert log.meta['experiment'] == name
        assert log.meta['motion'] == ('linear' if name.startswith('UD') else 'throw')
        assert float(log.meta['motion_start_s']) >= 0.0
        assert np.allclose(log.q[:, 6], GAPS_MM[name] * 1e-3, atol=1e-9), name
    assert logs['UD-5'].meta['start_video_s'] == '14.21'
    assert logs['T-1'].meta['start_video_s'] == '44.81'


def test_sample_intervals_are_the_irc5s(logs):
    for name, log in logs.items():
        steps = np.diff(log.t)
        assert steps.min() >= 0.01 - 1e-9 and steps.max() <= 0.16 + 1e-9, name
        # Irregular, not a fixed period.
        assert steps.std() > 0.01, name


def test_linear_logs_keep_the_gripper_level_and_move_along_world_z_only(logs, robot):
    for name in UD:
        frames = forward_kinematics(logs[name].q, robot)
        R_w7, tcp = frames[:, -1, :3, :3], frames[:, 6, :3, 3]
        closing, approach = R_w7[:, :, 2], -R_w7[:, :, 1]
        assert np.max(np.abs(closing[:, 2])) < POSE_TOL, name
        assert np.max(np.abs(approach - approach[0])) < POSE_TOL, name
        assert np.allclose(approach[0], [1.0, 0.0, 0.0], atol=POSE_TOL)
        assert np.max(np.abs(tcp[:, :2] - tcp[0, :2])) < POSE_TOL, name
        height = tcp[:, 2] - tcp[0, 2]
        # About ten down-and-up strokes: count the visits to the bottom.
        assert height.min() < -0.1 and abs(height[-1]) < POSE_TOL, name
        bottoms = np.sum(np.diff((height < height.min() / 2).astype(int)) == 1)
        assert 8 <= bottoms <= 12, (name, bottoms)


def test_linear_strokes_get_faster(logs, robot):
    frames = forward_kinematics(logs['UD-3'].q, robot)
    t, low = logs['UD-3'].t, frames[:, 6, 2, 3] < frames[0, 6, 2, 3] - 0.075
    entries = t[1:][np.diff(low.astype(int)) == 1]
    periods = np.diff(entries)
    assert np.all(np.diff(periods) < 0.05) and periods[-1] < periods[0] / 2


def test_ud_logs_share_one_program_and_last_as_long_as_the_thesiss_timeline(logs, robot):
    # What the README says of the UD reconstructions, read from the files: one program for all twelve
    # (so q7 is all that differs), and a motion that ends just after Table 5.1's last slide (12.35 s).
    assert len({logs[name].meta['note_program'] for name in UD}) == 1
    for name in UD:
        log = logs[name]
        frames = forward_kinematics(log.q, robot)
        moving = np.abs(frames[:, 6, 2, 3] - frames[0, 6, 2, 3]) > POSE_TOL
        start = float(log.meta['motion_start_s'])
        # The logger sees the motion's start and end one sample late at most (0.16 s).
        first, last = log.t[moving][0] - start, log.t[moving][-1] - start
        assert 0.0 <= first <= 0.16 and 12.35 - 0.16 <= last <= 12.35 + 0.16, (name, first, last)


def test_throw_logs_move_joint_3_alone_from_0_to_minus_90(logs):
    for name in THROWS:
        q = logs[name].q
        others = np.delete(q, 2, axis=1)
        assert np.all(others == others[0]), name
        q3 = np.degrees(q[:, 2])
        assert q3[0] == 0.0 and q3[-1] == pytest.approx(-90.0, abs=1e-6), name
        assert np.all(np.diff(q3) <= 1e-9), name
        assert np.degrees(q[0, 5]) == pytest.approx(-26.0)


def test_accset_ramp_slows_the_throws(logs):
    def motion_time(name):
        q3 = np.degrees(logs[name].q[:, 2])
        moving = (q3 < -0.01) & (q3 > -89.99)
        return logs[name].t[moving][-1] - logs[name].t[moving][0]
    assert motion_time('T-6') > motion_time('T-7') > motion_time('T-8')


def test_observations_transcribe_the_tables():
    observations = load_observations()
    assert list(observations) == UD + THROWS
    for name, gap in GAPS_MM.items():
        assert observations[name].finger_gap_mm == gap
    ud5 = observations['UD-5']
    assert (ud5.start_video_s, ud5.first_slide, ud5.object_lost) == (14.21, (10.85, 11.41), 11.98)
    assert ud5.thesis['first_slip_s'] == 11.23 and ud5.thesis['slip_within_observed'] is True
    assert observations['UD-4'].object_lost is None and observations['UD-4'].thesis['first_slip_s'] is None
    assert observations['UD-8'].first_slide == (10.25, 12.08)
    assert observations['T-7'].outcome == 'medium slip' and observations['T-7'].thesis['slip_predicted'] is False
    assert observations['T-3'].start_video_s == 10.01


def ud(first_slide=(10.0, 11.0), object_lost=12.0):
    return Observation(name='UD-x', motion='linear', start_video_s=0.0, finger_gap_mm=45.7,
                       first_slide=first_slide, object_lost=object_lost)


def test_comparison_follows_table_6_1():
    # A prediction at 10.5 s lies in the observed 10-11 s, another just before the loss at 12 s.
    c = compare(ud(), [(10.5, 10.6), (11.8, 11.9)], 1.2)
    assert (c.first_slip, c.within_observed, c.at_object_loss, c.comment) == \
        (10.5, True, True, 'Predicted within observed')
    # Two predictions before 10 s, none after: inside (9.9-10.2 reaches it), but nothing at the loss.
    c = compare(ud(), [(4.0, 4.1), (9.9, 10.2)], 1.1)
    assert (c.within_observed, c.at_object_loss, c.comment) == (True, False, '2 predictions before observed')
    assert compare(ud(), [], 0.5).comment == 'Observed, but not predicted'
    assert compare(ud(None, None), [(3.0, 3.1)], 1.0).comment == 'Predicted, but not observed'
    assert compare(ud(None, None), [], 0.2).comment == 'No prediction, no observation'
    # Contact 1 and 2 slip together: one prediction, not two.
    assert len(compare(ud(), [(10.5, 10.6), (10.5, 10.6)], 1.2).predicted) == 1


def test_comparison_follows_table_6_2():
    throw = Observation(name='T-x', motion='throw', start_video_s=0.0, finger_gap_mm=46.65, outcome='loss')
    assert compare(throw, [(0.9, 1.0)], 1.3).comment == 'Single prediction'
    assert compare(throw, [], 0.95).comment.startswith('Very close to limit')
    assert compare(throw, [], 0.8).comment.startswith('Close to limit')
    assert compare(throw, [], 0.3).comment.startswith('Not close to limit')
