"""A grip controller acting on the monitor's grip advice, free of ROS and of wall time.

The monitor's advice is, for a position-controlled gripper holding a soft
object, the widest finger gap that keeps both Q_i at or below its target;
for a force-controlled one, the least grip force that does. The controller
turns it into a command for the gripper, a gap (:class:`GripController`) or
a force (:class:`ForceGripController`), by the same rules:

- it grips harder at once (at its rate limit) when the advice, plus a
  margin (``close_margin`` narrower, ``force_margin`` stronger), asks for
  more than its current target;
- it keeps that grip while the need lasts: as long as the advice stays
  within the hysteresis (``open_hysteresis``, ``force_hysteresis``) of the
  target, and for ``hold_time`` after the advice last came that close;
- then it eases to the advice, never below the nominal grip
  (``nominal_gap`` at most; the parameter file's grip force at least);
- it never commands beyond the gripper's limits (gap mode: a gap outside
  [min_gap, max_gap] or one whose grip force F_ob would exceed
  ``max_force``; force mode: a force above the gripper's
  ``gripper.grip_force.max_force``) and changes the command at most at
  ``speed`` [m/s] or ``force_rate`` [N/s];
- stale advice (none for ``advice_timeout``) holds the grip: the monitor
  sends no advice when no grip is enough, so silence is never a reason to
  ease off.

Both run one set of rules on a grip coordinate that grows as the grip
tightens: minus the gap, or the force. Times are the caller's (sample time
of the advice, or a fake clock in tests).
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
    max_force: float = setting('gap mode: largest grip force F_ob [N] the command may ask for; force mode: the '
                               'limit when the gripper states none (gripper.grip_force.max_force 0)',
                               0.0, 1e4, lo_open=True)
    speed: float = setting('fastest change of the commanded gap [m/s]', 0.0, 10.0, lo_open=True)
    close_margin: float = setting('gap [m] closed beyond the advised one, so the next advice finds margin',
                                  0.0, 0.1)
    open_hysteresis: float = setting('the advice must be this much [m] wider than the target before the hold '
                                     'time starts counting', 0.0, 0.1)
    force_margin: float = setting('force mode: force [N] added to the advised one, so the next advice finds '
                                  'margin', 0.0, 1e3)
    force_hysteresis: float = setting('force mode: the advice must be this much [N] below the target before the '
                                      'hold time starts counting', 0.0, 1e3)
    force_rate: float = setting('force mode: fastest change of the commanded force [N/s]', 0.0, 1e5, lo_open=True)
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


@dataclass(frozen=True)
class GripRange:
    """The rules' limits in the grip coordinate s (grows as the grip tightens).

    nominal: s held without need; highest: the tightest s advised or
    commanded; lowest: the loosest s commanded; margin, hysteresis: in s;
    rate: fastest change of the command [s per second].
    """

    nominal: float
    lowest: float
    highest: float
    margin: float
    hysteresis: float
    rate: float


class _GripRules:
    """The hysteresis rules on the grip coordinate s; subclasses map their command to s and back."""

    def __init__(self, settings, grip):
        self.settings, self._grip = settings, grip
        self._target = self._command = grip.nominal
        self._advice = None          # (t, advised s)
        self._need_at = None         # last time the advice was within the hysteresis of the target
        self._updated_at = None

    def _advise(self, t, grip):
        self._advice = (float(t), float(grip))

    def _update(self, t):
        g, t = self._grip, float(t)
        fresh = self._advice is not None and t - self._advice[0] <= self.settings.advice_timeout
        if not fresh:
            self._need_at = t if self._need_at is not None else None
        else:
            wanted = float(np.clip(self._advice[1] + g.margin, g.nominal, g.highest))
            if wanted > self._target:
                self._target = wanted
            if wanted > self._target - g.hysteresis:
                self._need_at = t
            elif self._need_at is None or t - self._need_at >= self.settings.hold_time:
                self._target = wanted
                self._need_at = None
        step = 0.0 if self._updated_at is None else g.rate * max(t - self._updated_at, 0.0)
        self._command = float(np.clip(self._command + np.clip(self._target - self._command, -step, step),
                                      g.lowest, g.highest))
        self._updated_at = t
        return self._command


class GripController(_GripRules):
    """Gap mode; feed it advice (the widest safe gap), ask it for the gap command.

    settings: GripSettings; force_at: gap [m] -> grip force F_ob [N] of the
    held object (the model's (4.3) in the node), used for the force limit.
    """

    def __init__(self, settings, force_at):
        self.floor = narrowest_gap(force_at, settings.min_gap, settings.max_gap, settings.max_force)
        if self.floor > settings.nominal_gap:
            raise ValueError(f'grip_controller.max_force={settings.max_force!r}; F_ob at nominal_gap '
                             f'{settings.nominal_gap!r} exceeds it')
        super().__init__(settings, GripRange(nominal=-settings.nominal_gap, lowest=-settings.max_gap,
                                             highest=-self.floor, margin=settings.close_margin,
                                             hysteresis=settings.open_hysteresis, rate=settings.speed))

    @property
    def target(self):
        """The gap [m] the command moves to."""
        return -self._target

    @property
    def command(self):
        """The last gap command [m]."""
        return -self._command

    def advise(self, t, gap):
        """The monitor's advice at time t [s]: the widest safe gap [m]."""
        self._advise(t, -gap)

    def update(self, t):
        """The gap command [m] at time t [s]; call it on each advice and periodically."""
        return -self._update(t)


class ForceGripController(_GripRules):
    """Force mode; feed it advice (the least safe grip force), ask it for the force command.

    settings: GripSettings; nominal_force: the grip force [N] held without
    need (gripper.grip_force.force); max_force: the gripper's limit [N]
    (gripper.grip_force.max_force; 0 = none stated, then
    grip_controller.max_force).
    """

    def __init__(self, settings, nominal_force, max_force):
        self.ceiling = float(max_force) if max_force > 0.0 else settings.max_force
        if not 0.0 <= nominal_force <= self.ceiling:
            raise ValueError(f'gripper.grip_force.force={nominal_force!r}; expected 0 <= force <= the force '
                             f'limit {self.ceiling!r} N')
        super().__init__(settings, GripRange(nominal=float(nominal_force), lowest=0.0, highest=self.ceiling,
                                             margin=settings.force_margin, hysteresis=settings.force_hysteresis,
                                             rate=settings.force_rate))

    @property
    def target(self):
        """The force [N] the command moves to."""
        return self._target

    @property
    def command(self):
        """The last force command [N]."""
        return self._command

    def advise(self, t, force):
        """The monitor's advice at time t [s]: the least safe grip force [N]."""
        self._advise(t, force)

    def update(self, t):
        """The force command [N] at time t [s]; call it on each advice and periodically."""
        return self._update(t)
