"""Scoring the monitor against the cell: a set of motions, the cell's slides against the predicted slip; no ROS.

Each motion runs through the cell (ground truth: when the ball slides) and,
sample by sample at the joint-state rate, through the monitor's online
model (slip_monitor.model.online.OnlineGrasp, the code slip_monitor_node
runs). Per motion: the onset error (first predicted slip - first slide),
precision (the share of predicted slip time within ``tolerance`` of a
slide), recall (the share of sliding time within ``tolerance`` of a
prediction) and false alarms (predicted regions with no slide within
``tolerance``) per minute. A ball that leaves the pads ends its motion's
scoring there: the model assumes a ball between the fingers.
"""

from dataclasses import dataclass
import math

import numpy as np

from slip_monitor.experiments.synthetic import UpDownMotion, updown_chirp
from slip_monitor.live.samples import Sample
from slip_monitor.model.online import OnlineGrasp
from slip_monitor.sim.cell import Cell
from slip_monitor.sim.motion import palm_poses, simulate
from slip_monitor.sim.shake import grasp_shake, Shake
from slip_monitor.units import NS_PER_S

LEVEL_DEG = (0.0, 0.0, 0.0, 0.0, 0.0, -26.0)     # the level gripper (q6 reads -26 deg at its zero)
NOMINAL_GAP = 0.04765
# Six-joint move: from the level pose by these joint offsets [rad] and back.
SIX_JOINT_MOVE = (0.5, 0.3, -0.3, 0.6, 0.4, 0.8)


def _quintic(s):
    """Rest-to-rest time scaling 10 s^3 - 15 s^4 + 6 s^5 on s in [0, 1]."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def _rested(t, q_move, rest):
    """Joint motion with `rest` seconds still before and after."""
    h = t[1] - t[0]
    pad = int(round(rest / h))
    q = np.concatenate([np.repeat(q_move[:1], pad, axis=0), q_move, np.repeat(q_move[-1:], pad, axis=0)])
    return h * np.arange(len(q)), q


def six_joint_move(duration, h, gap=NOMINAL_GAP, rest=0.5):
    """All six joints from the level pose by SIX_JOINT_MOVE and back, each leg rest-to-rest in duration/2 s."""
    t = np.arange(0.0, duration + 0.5 * h, h)
    leg = np.where(t < 0.5 * duration, _quintic(2.0 * t / duration), _quintic(2.0 - 2.0 * t / duration))
    q = np.radians(LEVEL_DEG)[None] + leg[:, None] * np.array(SIX_JOINT_MOVE)[None]
    t, q = _rested(t, q, rest)
    return t, np.column_stack([q, np.full(len(t), gap)])


def twist(frequency, amplitude, h, gap=NOMINAL_GAP, cycles=4, rest=0.5):
    """Joint 6 turned back and forth (amplitude [rad]) about the flange axis, ramped in and out over a cycle."""
    duration = cycles / frequency
    t = np.arange(0.0, duration + 0.5 * h, h)
    envelope = _quintic(t * frequency) * _quintic((duration - t) * frequency)
    q = np.repeat(np.radians(LEVEL_DEG)[None], len(t), axis=0)
    q[:, 5] += amplitude * envelope * np.sin(2.0 * np.pi * frequency * t)
    t, q = _rested(t, q, rest)
    return t, np.column_stack([q, np.full(len(t), gap)])


def throw(duration, h, gap=NOMINAL_GAP, rest=0.5):
    """Joints 2 and 3 swing the gripper forward and stop (rest to rest in duration s): a throw's acceleration."""
    t = np.arange(0.0, duration + 0.5 * h, h)
    q = np.repeat(np.radians(LEVEL_DEG)[None], len(t), axis=0)
    s = _quintic(t / duration)
    q[:, 1] += 0.6 * s
    q[:, 2] -= 0.4 * s
    q[:, 4] -= 0.2 * s        # joint 5 takes back part of the tilt
    t, q = _rested(t, q, rest)
    return t, np.column_stack([q, np.full(len(t), gap)])


def motions(h):
    """The scored motions: {name: (t (T,), q (T, 7))} on the cell's step h [s]."""
    chosen = {}
    for gap in (0.04570, 0.04765, 0.04875):
        spec = UpDownMotion(amplitude=0.2, f_start=0.5, f_end=3.0, oscillation=12.0, sample_period=h,
                            finger_gap=gap)
        chosen[f'up-down sine {gap * 1e3:.2f} mm'] = updown_chirp(spec)
    for duration in (3.0, 1.6, 1.0):
        chosen[f'six-joint move {duration:g} s'] = six_joint_move(duration, h)
    for frequency in (1.0, 2.0):
        chosen[f'twist {frequency:g} Hz'] = twist(frequency, 0.8, h)
    for duration in (0.8, 0.5):
        chosen[f'throw {duration:g} s'] = throw(duration, h)
    return chosen


def preset_motions(params, home, h):
    """A preset's scored motions on any arm: {name: (t (T,), q (T, n + 1))} on the cell's step h [s].

    home (n,): the arm's joints [rad] at rest; the gap is the object's width
    (a force-controlled gripper closes on it whatever the command). Held
    still, then horizontal shakes across the closing axis
    (slip_monitor.sim.shake) at two strengths for each of two frequencies.
    """
    gap = params.object.width_m
    chosen = {}
    for frequency, amplitudes in ((1.5, (0.02, 0.06)), (2.5, (0.01, 0.03))):
        for amplitude in amplitudes:
            shake = Shake(frequency=frequency, amplitude=amplitude, gap=gap)
            chosen[f'shake {frequency:g} Hz {amplitude * 1e3:g} mm'] = grasp_shake(params, home, shake, h)
    t = np.arange(0.0, 3.0 + 0.5 * h, h)
    chosen['held still 3 s'] = t, np.repeat(np.append(home, gap)[None], len(t), axis=0)
    return chosen


def intervals(t, flags):
    """Runs of True in flags (T,) as [(start, end)] of t [s]."""
    flags = np.asarray(flags, dtype=bool)
    edges = np.diff(np.concatenate([[0], flags.astype(int), [0]]))
    return [(float(t[a]), float(t[b - 1])) for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1))]


def _dilate(flags, samples):
    if samples <= 0:
        return flags
    return np.convolve(flags.astype(float), np.ones(2 * samples + 1), mode='same') > 0.0


@dataclass(frozen=True)
class MotionScore:
    """One motion's score; times [s] of motion time, None where undefined (no slide, no prediction).

    peak_quality: the largest Q_i the monitor estimated (inf once the grasp is lost).
    """

    name: str
    duration: float
    first_slide: object
    first_predicted: object
    onset_error: object
    precision: object
    recall: object
    false_alarms: int
    slides: int
    predictions: int
    lost_at: object
    peak_quality: float = math.nan


def score_flags(name, t, sliding, predicted, tolerance, lost_at=None, peak_quality=math.nan):
    """MotionScore from the cell's sliding flags and the predicted slip flags, both (T,) on grid t (T,)."""
    step = t[1] - t[0]
    near = int(round(tolerance / step))
    sliding, predicted = np.asarray(sliding, bool), np.asarray(predicted, bool)
    near_slide, near_prediction = _dilate(sliding, near), _dilate(predicted, near)
    slides, predictions = intervals(t, sliding), intervals(t, predicted)
    false_alarms = sum(not near_slide[(t >= a) & (t <= b)].any() for a, b in predictions)
    first_slide = slides[0][0] if slides else None
    first_predicted = predictions[0][0] if predictions else None
    return MotionScore(
        name=name, duration=float(t[-1] - t[0]), first_slide=first_slide, first_predicted=first_predicted,
        onset_error=None if first_slide is None or first_predicted is None else first_predicted - first_slide,
        precision=float((predicted & near_slide).sum() / predicted.sum()) if predicted.any() else None,
        recall=float((sliding & near_prediction).sum() / sliding.sum()) if sliding.any() else None,
        false_alarms=int(false_alarms), slides=len(slides), predictions=len(predictions), lost_at=lost_at,
        peak_quality=peak_quality)


def score_motion(name, t, q, params, settings, sample_period, tolerance):
    """Run one motion (t (T,), q (T, n) on the cell's step, the gap last) through the cell and the online monitor.

    The monitor reads the arm's joints with the cell's finger gap, as the
    cell would publish them.
    """
    cell = Cell(params, settings, palm_poses(q[:1], params)[0], q[0, -1])
    run = simulate(cell, palm_poses(q, params))
    stride = int(round(sample_period / settings.timestep))
    grid = np.arange(0, len(run.t), stride)
    lost = np.flatnonzero(run.slip_distance > settings.pad_half_size)
    end = len(grid) if not lost.size else int(np.searchsorted(grid, lost[0]))
    online = OnlineGrasp(params)
    predicted = np.zeros(len(grid), dtype=bool)
    peak = 0.0
    index = {}
    for k, sample in enumerate(grid[:end]):
        # The cell's gap, as it would publish it. (A measured grip would ride on the Sample too; the cell's
        # pads push with grip_force.force here, the set force the model takes when no reading comes.)
        joints = np.append(q[sample + 1, :-1], run.gap[sample])
        step = online.push(Sample(stamp_ns=int(round(run.t[sample] * NS_PER_S)), q=joints, grasp=''))
        index[int(round(run.t[sample] * NS_PER_S))] = k
        if step.result is not None:
            # The prediction describes its stamp's sample (the newest minus estimation.delay).
            predicted[index.get(step.stamp_ns, k)] = bool(step.result.slip[0].any())
            peak = max(peak, float(step.result.quality_contacts[0].max()))
    sliding = np.array([run.sliding[grid[k]:grid[k] + stride].any() for k in range(end)], dtype=bool)
    lost_at = float(run.t[lost[0]]) if lost.size else None
    return score_flags(name, run.t[grid[:end]], sliding, predicted[:end], tolerance, lost_at, peak)


def overall(scores):
    """Totals over MotionScores: mean |onset error|, pooled precision and recall inputs, false alarms per minute."""
    errors = [abs(s.onset_error) for s in scores if s.onset_error is not None]
    minutes = sum(s.duration for s in scores) / 60.0
    precisions = [s.precision for s in scores if s.precision is not None]
    recalls = [s.recall for s in scores if s.recall is not None]
    return dict(mean_abs_onset_error=float(np.mean(errors)) if errors else math.nan,
                max_abs_onset_error=float(np.max(errors)) if errors else math.nan,
                mean_precision=float(np.mean(precisions)) if precisions else math.nan,
                mean_recall=float(np.mean(recalls)) if recalls else math.nan,
                false_alarms_per_minute=sum(s.false_alarms for s in scores) / minutes)
