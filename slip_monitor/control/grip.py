"""A grip controller acting on the monitor's grip advice, free of ROS and of wall time.

The monitor's advice is the widest finger gap that keeps both Q_i at or
below its target. The controller turns it into a gap command for the
gripper:

- it closes at once (at its speed limit) when the advised gap, less
  ``close_margin``, is narrower than its current target;
- it keeps that grip while the need lasts: as long as the advice stays
  within ``open_hysteresis`` of the target, and for ``hold_time`` after the
  advice last came that close;
- then it opens to the advised gap, at most to ``nominal_gap``;
- it never commands a gap outside [min_gap, max_gap], nor one whose grip
  force F_ob would exceed ``max_force``, and changes the command at most at
  ``speed``;
- stale advice (none for ``advice_timeout``) holds the grip: the monitor
  sends no advice when no gap is enough, so silence is never a reason to open.

Times are the caller's (sample time of the advice, or a fake clock in tests).
"""

from dataclasses import dataclass

import numpy as np

from slip_monitor.settings import _validate, node_defaults, setting

# Resolution of the search for the narrowest gap within the force limit [m].
GAP_RESOLUTION = 1e-7


@dataclass(frozen=True)
class GripSettings:
    """The ``grip_controller`` section of config/nodes.yaml."""

    nominal_gap: float = setting('finger gap [m] held when no advice asks for more grip', 0.0, 1.0, lo_open=True)
    min_gap: float = setting('narrowest gap [m] ever commanded', 0.0, 1.0)
    max_gap: float = setting('widest gap [m] ever commanded', 0.0, 1.0, lo_open=True)
    max_force: float = setting('largest grip force F_ob [N] the command may ask for', 0.0, 1e4, lo_open=True)
    speed: float = setting('fastest change of the commanded gap [m/s]', 0.0, 10.0, lo_open=True)
    close_margin: float = setting('gap [m] closed beyond the advised one, so the next advice finds margin',
                                  0.0, 0.1)
    open_hysteresis: float = setting('the advice must be this much [m] wider than the target before the hold '
                                     'time starts counting', 0.0, 0.1)
    hold_time: float = setting('time [s] the grip is kept after the need was last seen', 0.0, 600.0)
    advice_timeout: float = setting('advice older than this [s] is stale: the grip is held', 0.0, 600.0,
                                    lo_open=True)
    period: float = setting('node only: timer period [s] of the command updates between advice messages',
                            0.0, 10.0, lo_open=True)
    gripper_joint: str = setting('joint name of the finger gap in the advice and the command')

    def __post_init__(self):
        _validate(self, 'grip_controller')
        if not self.min_gap <= self.nominal_gap <= self.max_gap:
            raise ValueError(f'grip_controller.nominal_gap={self.nominal_gap!r}; expected min_gap '
                             f'{self.min_gap!r} <= nominal_gap <= max_gap {self.max_gap!r}')

    @classmethod
    def defaults(cls):
        """The package's defaults from config/nodes.yaml."""
        return cls(**node_defaults('grip_controller'))


def narrowest_gap(force_at, min_gap, max_gap, max_force):
    """Smallest gap in [min_gap, max_gap] whose force_at(gap) [N] stays <= max_force (force falls as gap grows)."""
    if force_at(min_gap) <= max_force:
        return min_gap
    low, high = min_gap, max_gap
    while high - low > GAP_RESOLUTION:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if force_at(middle) > max_force else (low, middle)
    return high


class GripController:
    """State of the controller; feed it advice, ask it for the command.

    settings: GripSettings; force_at: gap [m] -> grip force F_ob [N] of the
    held object (the model's (4.3) in the node), used for the force limit.
    """

    def __init__(self, settings, force_at):
        self.settings = settings
        self.floor = narrowest_gap(force_at, settings.min_gap, settings.max_gap, settings.max_force)
        if self.floor > settings.nominal_gap:
            raise ValueError(f'grip_controller.max_force={settings.max_force!r}; F_ob at nominal_gap '
                             f'{settings.nominal_gap!r} exceeds it')
        self.target = settings.nominal_gap
        self.command = settings.nominal_gap
        self._advice = None          # (t, widest safe gap)
        self._need_at = None         # last time the advice was within open_hysteresis of the target
        self._updated_at = None

    def advise(self, t, gap):
        """The monitor's advice at time t [s]: the widest safe gap [m]."""
        self._advice = (float(t), float(gap))

    def update(self, t):
        """The gap command [m] at time t [s]; call it on each advice and periodically."""
        s = self.settings
        t = float(t)
        fresh = self._advice is not None and t - self._advice[0] <= s.advice_timeout
        if not fresh:
            self._need_at = t if self._need_at is not None else None
        else:
            wanted = float(np.clip(self._advice[1] - s.close_margin, self.floor, s.nominal_gap))
            if wanted < self.target:
                self.target = wanted
            if wanted < self.target + s.open_hysteresis:
                self._need_at = t
            elif self._need_at is None or t - self._need_at >= s.hold_time:
                self.target = wanted
                self._need_at = None
        step = 0.0 if self._updated_at is None else s.speed * max(t - self._updated_at, 0.0)
        self.command = float(np.clip(self.command + np.clip(self.target - self.command, -step, step),
                                     self.floor, s.max_gap))
        self._updated_at = t
        return self.command
