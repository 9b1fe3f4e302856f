"""The thesis's observed slip (Tables 5.1, 5.2) and its prediction summaries (Tables 6.1, 6.2).

Reads data/observations.yaml and compares our predicted slip intervals with
the observations the way Tables 6.1 and 6.2 do. All times here are seconds
since the start of the motion (the tables' convention); a log's
``motion_start_s`` metadata maps them onto its own clock.
"""

import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from slip_monitor.share import share_path

MOTIONS = ('linear', 'throw')
# The loss is noted at the first video frame that shows it, at a sighting of
# the ball at the lowest point; the slip that caused it happened since the
# previous sighting, one up-down cycle earlier at most (about 0.5 s in the
# fast repetitions). A predicted slip inside this window is "slip at object loss".
OBJECT_LOSS_WINDOW_S = 0.5
# Words of Table 6.2's comments for a throw without predicted slip, by the peak
# friction-ellipsoid quality Q_i (3.22): at or above the first, "very close".
NEAR_LIMIT_QUALITY = ((0.9, 'Very close to limit'), (0.75, 'Close to limit'))


DATA_DIR = share_path('data')
EXPERIMENTS_DIR = DATA_DIR / 'experiments'  # the SYNTHETIC reconstructions, NAME.csv


def default_observations_path():
    """data/observations.yaml, installed or in the source tree."""
    return DATA_DIR / 'observations.yaml'


@dataclass(frozen=True)
class Observation:
    """One experiment's row of Table 5.1 or 5.2 and of Table 6.1 or 6.2.

    first_slide: (from, to) [s] or None; object_lost [s] or None (UD only);
    outcome: 'loss', 'small slip', ... (T only); thesis: the thesis's
    prediction summary as in the file.
    """

    name: str
    motion: str
    start_video_s: float
    finger_gap_mm: float
    first_slide: tuple = None
    object_lost: float = None
    outcome: str = None
    thesis: dict = field(default_factory=dict)

    @property
    def slip_observed(self):
        if self.motion == 'throw':
            return self.outcome is not None
        return self.first_slide is not None or self.object_lost is not None

    def observed_intervals(self):
        """[(start, end, label)] [s since motion start] of observed slip, for plots."""
        intervals = []
        if self.first_slide is not None:
            intervals.append((*self.first_slide, 'first slide (observed)'))
        if self.object_lost is not None:
            intervals.append((self.object_lost - OBJECT_LOSS_WINDOW_S, self.object_lost, 'object lost (observed)'))
        return intervals


def _number(path, name, key, value, allow_none=True):
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f'{path}: experiments.{name}.{key}={value!r}; expected a number')
    return float(value)


def load_observations(path=None):
    """{name: Observation} from an observations file, in file order (UD-1 ... T-8)."""
    path = Path(path) if path is not None else default_observations_path()
    try:
        document = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f'{path}: cannot read observations ({err})') from None
    if not isinstance(document, dict) or not isinstance(document.get('experiments'), dict):
        raise ValueError(f'{path}: expected an "experiments:" mapping')
    observations = {}
    for name, entry in document['experiments'].items():
        if not isinstance(entry, dict):
            raise ValueError(f'{path}: experiments.{name} is not a mapping')
        motion = entry.get('motion')
        if motion not in MOTIONS:
            raise ValueError(f'{path}: experiments.{name}.motion={motion!r}; expected one of {", ".join(MOTIONS)}')
        slide = entry.get('first_slide_s')
        if slide is not None:
            if not isinstance(slide, list) or len(slide) != 2:
                raise ValueError(f'{path}: experiments.{name}.first_slide_s={slide!r}; expected [from, to]')
            slide = tuple(_number(path, name, 'first_slide_s', x, allow_none=False) for x in slide)
        observations[name] = Observation(
            name=name, motion=motion,
            start_video_s=_number(path, name, 'start_video_s', entry.get('start_video_s'), allow_none=False),
            finger_gap_mm=_number(path, name, 'finger_gap_mm', entry.get('finger_gap_mm'), allow_none=False),
            first_slide=slide,
            object_lost=_number(path, name, 'object_lost_s', entry.get('object_lost_s')),
            outcome=entry.get('outcome'),
            thesis=dict(entry.get('thesis_prediction') or {}))
    return observations


def observations_or_default(path=None):
    """The observations in path; without one, data/observations.yaml if there is one (none outside the source tree)."""
    default = default_observations_path()
    return load_observations(path) if path else load_observations(default) if default.exists() else {}


def merge_intervals(intervals):
    """Union of (start, end) intervals, sorted; touching or overlapping ones become one."""
    merged = []
    for start, end in sorted(intervals):
        if merged and start <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], end))
        else:
            merged.append((start, end))
    return merged


def _overlaps(intervals, lo, hi):
    return any(start <= hi and end >= lo for start, end in intervals)


@dataclass(frozen=True)
class Comparison:
    """Our prediction for one experiment against its observation (a row of Table 6.1 / 6.2).

    predicted: merged slip intervals [s since motion start]; first_slip [s] or
    None; within_observed / at_object_loss: True, False or None where the
    observation has no such event; peak_quality: the largest Q_i; comment:
    in the words of the thesis's tables.
    """

    observation: Observation
    predicted: tuple
    first_slip: float
    within_observed: bool
    at_object_loss: bool
    peak_quality: float
    comment: str


def _linear_comment(observation, predicted, first):
    if not predicted:
        return 'Observed, but not predicted' if observation.slip_observed else 'No prediction, no observation'
    if not observation.slip_observed:
        return 'Predicted, but not observed'
    if observation.first_slide is None:
        return 'Predicted; only the loss observed'
    lo, hi = observation.first_slide
    if lo <= first <= hi:
        return 'Predicted within observed'
    if first > hi:
        return 'First prediction after observed'
    before = sum(1 for start, _ in predicted if start < lo)
    return f'{before} prediction{"s" if before > 1 else ""} before observed'


def _throw_comment(predicted, peak_quality):
    if predicted:
        return 'Single prediction' if len(predicted) == 1 else f'{len(predicted)} predictions'
    for threshold, words in NEAR_LIMIT_QUALITY:
        if peak_quality >= threshold:
            return f'{words} (peak Q_i {peak_quality:.2f})'
    return f'Not close to limit (peak Q_i {peak_quality:.2f})'


def compare(observation, intervals, peak_quality):
    """Compare predicted slip intervals [(start, end)] [s since motion start] with an observation."""
    predicted = tuple(merge_intervals(intervals))
    first = predicted[0][0] if predicted else None
    within = at_loss = None
    if observation.first_slide is not None:
        within = _overlaps(predicted, *observation.first_slide)
    if observation.object_lost is not None:
        at_loss = _overlaps(predicted, observation.object_lost - OBJECT_LOSS_WINDOW_S, observation.object_lost)
    if observation.motion == 'linear':
        comment = _linear_comment(observation, predicted, first)
    else:
        comment = _throw_comment(predicted, peak_quality)
    return Comparison(observation=observation, predicted=predicted, first_slip=first, within_observed=within,
                      at_object_loss=at_loss, peak_quality=peak_quality, comment=comment)


def _yes_no(value):
    return '-' if value is None else ('Yes' if value else 'No')


def _seconds(value):
    return '-' if value is None else f'{value:.2f}'


def linear_table(comparisons):
    """Markdown rows comparing Table 6.1 with ours."""
    lines = ['| # | q7 [mm] | observed first slide | observed loss | first slip (ours) | first slip (thesis) '
             '| within observed (ours / thesis) | at object loss (ours / thesis) | comment (ours) '
             '| comment (thesis) |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for c in comparisons:
        o, th = c.observation, c.observation.thesis
        slide = '-' if o.first_slide is None else f'{o.first_slide[0]:.2f} → {o.first_slide[1]:.2f}'
        lines.append(f'| {o.name} | {o.finger_gap_mm:.2f} | {slide} | {_seconds(o.object_lost)} '
                     f'| {_seconds(c.first_slip)} | {_seconds(th.get("first_slip_s"))} '
                     f'| {_yes_no(c.within_observed)} / {_yes_no(th.get("slip_within_observed"))} '
                     f'| {_yes_no(c.at_object_loss)} / {_yes_no(th.get("slip_at_object_loss"))} '
                     f'| {c.comment} | {th.get("comment") or "-"} |')
    return lines


def throw_table(comparisons):
    """Markdown rows comparing Table 6.2 with ours."""
    lines = ['| # | q7 [mm] | observed | slip predicted (ours / thesis) | first slip (ours) | peak Q_i (ours) '
             '| comment (ours) | comment (thesis) |',
             '|---|---|---|---|---|---|---|---|']
    for c in comparisons:
        o, th = c.observation, c.observation.thesis
        lines.append(f'| {o.name} | {o.finger_gap_mm:.2f} | {o.outcome or "-"} '
                     f'| {_yes_no(bool(c.predicted))} / {_yes_no(th.get("slip_predicted"))} '
                     f'| {_seconds(c.first_slip)} | {c.peak_quality:.2f} | {c.comment} | {th.get("comment") or "-"} |')
    return lines
