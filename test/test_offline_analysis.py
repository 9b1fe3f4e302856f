"""``slip-monitor analyze / evaluate / animate``: a log with a known slip, the reports, plots, bad input.

The known-slip log is made here: the level gripper's joints from a least-squares inverse
kinematics written in this file on the model's forward kinematics, for a vertical acceleration
profile whose slip window follows from the threshold a* = 2 mu F_ob / m - g worked below; its twin
at a narrower gap holds. The window is read back from the JSON, from the plot's artists and from
the PNG's pixels, and evaluate's table is checked against the answers worked by hand.
The commands are driven through their own argparse registration, errors handled as cli.main does.
"""

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy.optimize import least_squares
from thesis_oracles import forward_kinematics

from slip_monitor.commands import analyze, animate, evaluate
from slip_monitor.logs.joint_log import write_joint_log
from slip_monitor.model import load_params

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / 'data' / 'experiments'
CONFIG = ROOT / 'config' / 'irb140_pg70_ball.yaml'

# The thesis's parameters (4.4-4.7) at q7 = 45.70 mm: dd = 7.00 mm and
# F_ob = p4 dd^4 + p3 dd^3 + p2 dd^2 + p1 dd
#      = 0.21195 - 0.97664 + 3.26422 + 1.05914 = 3.5587 N,
# so the grasp holds up to a* = 2 * 0.373 * 3.5587 / 0.0802 - 9.81 = 23.29 m/s^2 upwards.
GAP = 45.70e-3
A_STAR = 23.29
# At q7 = 43.65 mm: dd = 9.05 mm, F_ob = 0.59214 - 2.11060 + 5.45608 + 1.36932 = 5.3069 N and
# a* = 2 * 0.373 * 5.3069 / 0.0802 - 9.81 = 39.55 m/s^2: the same motion never slips.
HOLD_GAP = 43.65e-3
A_STAR_HOLD = 39.55
# At +30 m/s^2 each finger carries m (a + g) / 2 = 0.0802 * 39.81 / 2 = 1.5964 N tangentially and no
# torsion, so Q_i = (f_t / (mu F_ob))^2 (3.22): (1.5964 / (0.373 * 3.5587))^2 = 1.4464 slipping,
# (1.5964 / (0.373 * 5.3069))^2 = 0.6504 holding.
WINDOW_Q = {'known-slip': 1.4464, 'known-hold': 0.6504}
# Vertical acceleration profile [s, m/s^2]: down at -5, up at +30 (above a*) for the slip
# window, then -5 to a stop back at the start: +30 for 0.1 s turns -1.5 m/s into +1.5 m/s.
PROFILE = ((0.5, 0.0), (0.3, -5.0), (0.1, 30.0), (0.3, -5.0), (0.5, 0.0))
SLIP_WINDOW = (0.8, 0.9)
DURATION = 1.7
STEP = 0.01
# What an observer of the known-slip motion might have reported, around the window: the prediction
# lies inside it, as Table 6.1's "Predicted within observed".
OBSERVATIONS = """
experiments:
  known-slip: {motion: linear, start_video_s: 0.0, finger_gap_mm: 45.70, first_slide_s: [0.75, 0.95]}
  known-hold: {motion: linear, start_video_s: 0.0, finger_gap_mm: 43.65}
"""


def run(command, *argv):
    """(exit code) of ``slip-monitor COMMAND ...``, errors to stderr as cli.main does."""
    parser = argparse.ArgumentParser(prog='slip-monitor')
    subparsers = parser.add_subparsers(dest='command', required=True)
    for module in (analyze, animate, evaluate):
        module.register(subparsers)
    args = parser.parse_args([command, *map(str, argv)])
    try:
        return args.func(args)
    except (ValueError, OSError) as err:
        print(f'slip-monitor {args.command}: {err}', file=sys.stderr)
        return 2


def height_profile(t):
    """TCP height [m] under PROFILE, integrated piece by piece."""
    z = np.zeros_like(t)
    t0, z0, v0 = 0.0, 0.0, 0.0
    for duration, a in PROFILE:
        inside = (t >= t0 - 1e-12) & (t <= t0 + duration + 1e-12)
        tau = t[inside] - t0
        z[inside] = z0 + v0 * tau + 0.5 * a * tau ** 2
        z0, v0, t0 = z0 + v0 * duration + 0.5 * a * duration ** 2, v0 + a * duration, t0 + duration
    return z


@pytest.fixture(scope='module')
def known_dir(tmp_path_factory):
    """A folder of NAME.csv logs of PROFILE (known-slip at GAP, known-hold at HOLD_GAP) and their observations."""
    robot = load_params(CONFIG).robot
    level = np.array([0.0, 0.0, 0.0, 0.0, 0.0, math.radians(-26.0), GAP])
    start = forward_kinematics(level[None], robot)[0]
    t = np.round(np.arange(0.0, DURATION + STEP / 2, STEP), 6)
    q = np.tile(level, (t.size, 1))
    guess = np.zeros(3)

    def pose_error(x, dz):
        qk = level.copy()
        qk[[1, 2, 4]] = x
        frame = forward_kinematics(qk[None], robot)[0]
        return np.concatenate([frame[6, :3, 3] - start[6, :3, 3] - [0.0, 0.0, dz],
                               (frame[-1, :3, :3] - start[-1, :3, :3]).ravel()])

    for k, dz in enumerate(height_profile(t)):
        guess = least_squares(pose_error, guess, args=(dz,), xtol=1e-15, ftol=1e-15, gtol=1e-15).x
        q[k, [1, 2, 4]] = guess
    folder = tmp_path_factory.mktemp('known')
    for name, gap in (('known-slip', GAP), ('known-hold', HOLD_GAP)):
        # The finger gap moves the fingers along the closing axis only: the arm joints stay the same.
        q[:, 6] = gap
        write_joint_log(folder / f'{name}.csv', t, q, {'experiment': name, 'motion': 'linear', 'motion_start_s': '0.0'},
                        decimals=8)
    (folder / 'observations.yaml').write_text(OBSERVATIONS)
    return folder


@pytest.fixture(scope='module')
def known_slip_log(known_dir):
    return known_dir / 'known-slip.csv'


def band_times(png, duration, band='predicted'):
    """(start, end) [s] of each predicted (green) or observed (red) band in an analysis plot, from its pixels alone.

    The axes' left and right spines are the columns most full of black; the time axis runs from 0 at
    the one to ``duration`` at the other. Bands are read along a row just above the bottom spine,
    below every curve (the axes keep a margin under the lowest value). Over white, a translucent green
    band lifts green above blue and a red one red above blue, where they overlap too.
    """
    rgb = np.asarray(Image.open(png).convert('RGB')).astype(int)
    black = rgb.max(axis=2) < 60
    columns = np.flatnonzero(black.sum(axis=0) > 0.8 * black.sum(axis=0).max())
    rows = np.flatnonzero(black.sum(axis=1) > 0.8 * black.sum(axis=1).max())
    left, right, bottom = columns[0], columns[-1], rows[-1]
    line = rgb[bottom - 4, left + 2:right - 1]
    tinted = line[:, 1 if band == 'predicted' else 0] > line[:, 2] + 20
    edges = np.flatnonzero(np.diff(np.concatenate([[0], tinted.astype(int), [0]])))
    to_time = duration / (right - left)
    return [((a + 2) * to_time, (b + 2) * to_time) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def test_analyze_finds_exactly_the_known_slip_window(known_slip_log, tmp_path, capsys):
    out = tmp_path / 'result.json'
    assert run('analyze', known_slip_log, '--json', out) == 0
    assert 'first slip: 0.8' in capsys.readouterr().out
    result = json.loads(out.read_text())
    regions = result['result']['regions']
    assert sorted(r['contact'] for r in regions) == [1, 2]
    for region in regions:
        # One log sample either side: the spline blurs the acceleration's steps over one interval.
        assert region['start'] == pytest.approx(SLIP_WINDOW[0], abs=STEP)
        assert region['end'] == pytest.approx(SLIP_WINDOW[1], abs=STEP)
    lam = np.array(result['result']['lam'])
    t = np.array(result['result']['t'])
    inside = (t > SLIP_WINDOW[0] + 2 * STEP) & (t < SLIP_WINDOW[1] - 2 * STEP)
    # The level gripper's world z is each contact's y axis (H_c1, H_c2 of 3.8.2), and each finger
    # carries half of m (a + g): |f_y| = 0.0802 * 39.81 / 2 = 1.5964 N.
    assert np.allclose(np.abs(lam[inside, :, 1]), 0.0802 * (30.0 + 9.81) / 2, rtol=0.02)
    assert result['tolerance_pct'] == 0.002


def test_json_shows_the_known_window_and_its_comparison(known_dir, tmp_path):
    out = tmp_path / 'result.json'
    assert run('analyze', known_dir / 'known-slip.csv', '--observations', known_dir / 'observations.yaml',
               '--json', out) == 0
    document = json.loads(out.read_text())
    t = np.array(document['result']['t'])
    slip = np.array(document['result']['slip'])
    assert document['first_slip_s'] == pytest.approx(SLIP_WINDOW[0], abs=STEP)
    # Every grid point well inside the window slips at both contacts, none well outside it does.
    inside = (t > SLIP_WINDOW[0] + STEP) & (t < SLIP_WINDOW[1] - STEP)
    outside = (t < SLIP_WINDOW[0] - STEP) | (t > SLIP_WINDOW[1] + STEP)
    assert slip[inside].all() and not slip[outside].any()
    # Away from the window's edges, where the spline's rounding of the acceleration steps has settled.
    settled = (t > SLIP_WINDOW[0] + 2 * STEP) & (t < SLIP_WINDOW[1] - 2 * STEP)
    assert np.allclose(np.array(document['result']['quality_contacts'])[settled], WINDOW_Q['known-slip'], rtol=0.02)
    comparison = document['comparison']
    (start, end), = comparison['predicted_since_start_s']
    assert (start, end) == (pytest.approx(SLIP_WINDOW[0], abs=STEP), pytest.approx(SLIP_WINDOW[1], abs=STEP))
    assert comparison['slip_within_observed'] is True and comparison['slip_at_object_loss'] is None
    assert comparison['comment'] == 'Predicted within observed'


def test_plot_shows_the_known_window_in_its_pixels(known_slip_log, tmp_path):
    png = tmp_path / 'known.png'
    assert run('analyze', known_slip_log, '--plot', png) == 0
    (start, end), = band_times(png, DURATION)
    # One log step of spline blur either side (as in the JSON), and a pixel (1.8 ms) of reading.
    assert start == pytest.approx(SLIP_WINDOW[0], abs=STEP + 0.002)
    assert end == pytest.approx(SLIP_WINDOW[1], abs=STEP + 0.002)


def span_of(patch):
    """(x_min, x_max) of a drawn band in data units: axvspan gives a Rectangle (matplotlib >= 3.9) or a Polygon."""
    x = patch.get_patch_transform().transform(patch.get_path().vertices)[:, 0]
    return float(x.min()), float(x.max())


def test_plot_artists_are_the_predicted_and_observed_windows(known_dir):
    from matplotlib.colors import same_color

    from slip_monitor.experiments.observations import load_observations
    from slip_monitor.logs.motion_log import read_motion_log
    from slip_monitor.report.log_analysis import analyze_log, comparison_for
    from slip_monitor.report.plots import analysis_figure

    analysis = analyze_log(read_motion_log(known_dir / 'known-slip.csv'), load_params(CONFIG))
    comparison = comparison_for(analysis, load_observations(known_dir / 'observations.yaml'))
    axis, = analysis_figure(analysis, comparison).axes
    bands = {colour: [span_of(p) for p in axis.patches if same_color(p.get_facecolor()[:3], colour)]
             for colour in ('tab:green', 'tab:red')}
    (start, end), = bands['tab:green']
    assert (start, end) == (pytest.approx(SLIP_WINDOW[0], abs=STEP), pytest.approx(SLIP_WINDOW[1], abs=STEP))
    assert bands['tab:red'] == [pytest.approx((0.75, 0.95))]


def test_evaluate_gives_the_known_answers(known_dir, tmp_path, capsys):
    md, plots = tmp_path / 'evaluate.md', tmp_path / 'plots'
    assert run('evaluate', '--experiments', known_dir, '--observations', known_dir / 'observations.yaml',
               '--out', md, '--plot-dir', plots) == 0
    rows = {row.split('|')[1].strip(): [cell.strip() for cell in row.split('|')[2:-1]]
            for row in md.read_text().splitlines() if row.startswith('| known-')}
    # Columns of Table 6.1: q7, observed slide, observed loss, first slip (ours, thesis), within observed,
    # at object loss, comment (ours, thesis).
    slipping, holding = rows['known-slip'], rows['known-hold']
    # The table rounds to 0.01 s.
    assert float(slipping[3]) == pytest.approx(SLIP_WINDOW[0], abs=STEP + 0.005)
    assert slipping[5:7] == ['Yes / -', '- / -'] and slipping[7] == 'Predicted within observed'
    assert holding[3] == '-' and holding[7] == 'No prediction, no observation'
    (start, end), = band_times(plots / 'known-slip.png', DURATION)
    assert start == pytest.approx(SLIP_WINDOW[0], abs=STEP + 0.002)
    assert end == pytest.approx(SLIP_WINDOW[1], abs=STEP + 0.002)
    (start, end), = band_times(plots / 'known-slip.png', DURATION, 'observed')
    assert (start, end) == (pytest.approx(0.75, abs=0.002), pytest.approx(0.95, abs=0.002))
    assert band_times(plots / 'known-hold.png', DURATION) == []


def test_the_holding_log_has_the_worked_quality_and_no_slip(known_dir, tmp_path):
    out = tmp_path / 'hold.json'
    assert run('analyze', known_dir / 'known-hold.csv', '--json', out) == 0
    document = json.loads(out.read_text())
    assert document['result']['regions'] == [] and document['first_slip_s'] is None
    t, quality = np.array(document['result']['t']), np.array(document['result']['quality_contacts'])
    settled = (t > SLIP_WINDOW[0] + 2 * STEP) & (t < SLIP_WINDOW[1] - 2 * STEP)
    assert np.allclose(quality[settled], WINDOW_Q['known-hold'], rtol=0.02)
    # The spline rounds the acceleration's steps with an overshoot (up to 0.78 here), still below 1.
    assert np.max(quality) < 1.0


def test_threshold_is_the_thesis_number():
    p = load_params(CONFIG)
    for gap, a_star in ((GAP, A_STAR), (HOLD_GAP, A_STAR_HOLD)):
        f_ob = np.polyval(list(p.object.force_poly) + [0.0], p.object.diameter - gap)
        assert 2 * p.friction.mu * f_ob / p.object.mass - 9.81 == pytest.approx(a_star, abs=0.01)


def test_analyze_reports_and_plots_an_experiment(tmp_path, capsys):
    png = tmp_path / 'ud7.png'
    assert run('analyze', EXPERIMENTS / 'UD-7.csv', '--plot', png) == 0
    out = capsys.readouterr().out
    assert 'splines at 0.002 %' in out and 'observed (thesis Table 5.1' in out
    with Image.open(png) as image:
        assert image.format == 'PNG' and image.size == (1200, 500)


def test_throw_gets_the_throw_tolerance_unless_overridden(capsys):
    assert run('analyze', EXPERIMENTS / 'T-8.csv') == 0
    assert 'splines at 0.0005 %' in capsys.readouterr().out
    assert run('analyze', EXPERIMENTS / 'T-8.csv', '--tolerance-pct', '0.01') == 0
    assert 'splines at 0.01 %' in capsys.readouterr().out


def test_evaluate_runs_all_twenty_and_writes_the_tables(tmp_path, capsys):
    md = tmp_path / 'evaluate.md'
    assert run('evaluate', '--out', md) == 0
    text = md.read_text()
    rows = [line for line in text.splitlines() if line.startswith('| UD-') or line.startswith('| T-')]
    assert [row.split('|')[1].strip() for row in rows] == [f'UD-{n}' for n in range(1, 13)] + \
        [f'T-{n}' for n in range(1, 9)]
    assert 'SYNTHETIC' in text and 'Table 6.1' in text and 'Table 6.2' in text
    # The thesis's own columns ride along: UD-5's first slip 11.23 s, T-8 "Very close to limit".
    ud5 = next(row for row in rows if row.startswith('| UD-5 '))
    assert '| 11.23 |' in ud5
    assert 'Very close to limit |' in next(row for row in rows if row.startswith('| T-8 '))
    assert text.strip() in capsys.readouterr().out
    # What the README says of the reconstructions: the UD logs share one program, so whether slip is
    # predicted follows q7 alone; at 45.70 mm (UD-2 ... UD-5) it is not, hence the demo plays UD-7.
    predicted = {}
    for row in rows[:12]:
        cells = [cell.strip() for cell in row.split('|')[1:-1]]
        predicted.setdefault(cells[1], set()).add(cells[4] != '-')
    assert all(len(answers) == 1 for answers in predicted.values()), predicted
    assert predicted['45.70'] == {False} and predicted['47.65'] == {True}


def test_animate_writes_a_gif_of_the_requested_size(tmp_path):
    gif = tmp_path / 'throw.gif'
    assert run('animate', EXPERIMENTS / 'T-5.csv', '--out', gif, '--fps', '5', '--start', '0.0',
               '--duration', '0.6', '--size', '160x120') == 0
    with Image.open(gif) as image:
        assert image.format == 'GIF' and image.size == (160, 120)
        assert image.n_frames == 4


def test_animate_refuses_unknown_formats(tmp_path, capsys):
    assert run('animate', EXPERIMENTS / 'T-5.csv', '--out', tmp_path / 'x.avi', '--duration', '0.1') == 2
    assert 'x.avi' in capsys.readouterr().err


GOOD_HEADER = 't_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,q7_mm'


def good_rows(n=12):
    return [f'{0.05 * k:.2f},0,0,{-k:.1f},0,0,-26,45.7' for k in range(n)]


@pytest.mark.parametrize('header, rows, line, words', [
    ('t_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q7_mm', good_rows(), 2, "missing column 'q6'"),
    (GOOD_HEADER, good_rows()[:4] + ['0.20,0,0,x,0,0,-26,45.7'] + good_rows()[5:], 7, "'x' is not a number"),
    (GOOD_HEADER, good_rows()[:5] + ['0.10,0,0,-5,0,0,-26,45.7'] + good_rows()[6:], 8, 'does not increase'),
    ('t_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,q7_inch', good_rows(), 2, "unknown unit 'inch'"),
])
def test_bad_logs_get_one_line_naming_file_and_line(tmp_path, capsys, header, rows, line, words):
    path = tmp_path / 'bad.csv'
    path.write_text('\n'.join(['# a bad log', header] + rows) + '\n')
    assert run('analyze', path) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f'{path}:{line}:' in err and words in err


def test_missing_log_is_an_error_not_a_traceback(tmp_path, capsys):
    assert run('analyze', tmp_path / 'nothing.csv') == 2
    assert 'nothing.csv' in capsys.readouterr().err


def csv_as_bag(csv, bag, storage, with_gripper=True):
    from slip_monitor.logs.bag import write_joint_bag
    from slip_monitor.logs.joint_log import read_joint_log
    log = read_joint_log(csv)
    names = [f'joint_{i}' for i in range(1, 7)] + (['gripper_finger_gap'] if with_gripper else [])
    write_joint_bag(bag, np.round(log.t * 1e9).astype(np.int64) + 5_000_000_000, names, log.q[:, :len(names)],
                    storage=storage)
    return bag


def first_slip_line(capsys):
    return next(line for line in capsys.readouterr().out.splitlines() if line.startswith('first slip'))


@pytest.mark.parametrize('storage, suffix', [('mcap', '.mcap'), ('sqlite3', '.db3')])
def test_a_bag_analyses_like_its_csv(tmp_path, capsys, storage, suffix):
    csv = EXPERIMENTS / 'T-2.csv'
    assert run('analyze', csv) == 0
    expected = first_slip_line(capsys)
    folder = csv_as_bag(csv, tmp_path / 'bag', storage, with_gripper=(storage == 'mcap'))
    gap = [] if storage == 'mcap' else ['--finger-gap-mm', '48.70']
    # A bag carries no metadata: the experiment gives the motion kind, the start comes by option.
    for path in (folder, folder / f'bag{suffix}'):
        assert run('analyze', path, '--experiment', 'T-2', '--motion-start', '1.0', *gap) == 0
        assert first_slip_line(capsys) == expected


def test_a_bag_without_the_topic_names_the_bag(tmp_path, capsys):
    folder = csv_as_bag(EXPERIMENTS / 'T-2.csv', tmp_path / 'bag', 'mcap')
    assert run('analyze', folder, '--topic', '/elsewhere') == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(folder) in err and '/elsewhere' in err
