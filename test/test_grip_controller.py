"""Grip controller logic (slip_monitor.control.grip) on a fake clock: limits, hysteresis, hold time, both modes."""

from dataclasses import replace

import pytest

from slip_monitor.control.grip import ForceGripController, GripController, GripSettings, narrowest_gap

SETTINGS = GripSettings(nominal_gap=0.048, min_gap=0.035, max_gap=0.068, max_force=10.0, speed=0.05,
                        close_margin=0.0005, open_hysteresis=0.0005, force_margin=1.0, force_hysteresis=2.0,
                        force_rate=100.0, hold_time=1.0, advice_timeout=0.2, period=0.01, gripper_joint='gap')
# Force mode: a gripper set to 10 N that can push 60 N.
NOMINAL_FORCE, GRIPPER_LIMIT = 10.0, 60.0


def linear_force(gap):
    """A hand-made object: 1000 N/m of squeeze below 50 mm."""
    return 1000.0 * max(0.05 - gap, 0.0)


class FakeClock:
    def __init__(self, controller):
        self.t, self.controller = 0.0, controller
        controller.update(self.t)

    def run(self, seconds, advice=None, dt=0.01):
        """Advance in steps of dt, advising the gap at each step when given; returns the last command."""
        for _ in range(int(round(seconds / dt))):
            self.t += dt
            if advice is not None:
                self.controller.advise(self.t, advice)
            command = self.controller.update(self.t)
        return command


def test_force_limit_gives_the_narrowest_gap():
    # 10 N at 1000 N/m below 50 mm: 40 mm, above min_gap 35 mm.
    assert narrowest_gap(linear_force, 0.035, 0.068, 10.0) == pytest.approx(0.040, abs=2e-7)
    assert narrowest_gap(linear_force, 0.035, 0.068, 100.0) == 0.035


def test_no_advice_holds_the_nominal_gap():
    controller = GripController(SETTINGS, linear_force)
    assert FakeClock(controller).run(2.0) == SETTINGS.nominal_gap


def test_closes_at_its_speed_to_the_advice_less_the_margin():
    controller = GripController(SETTINGS, linear_force)
    clock = FakeClock(controller)
    first = clock.run(0.01, advice=0.045)
    assert first == pytest.approx(0.048 - 0.05 * 0.01)
    # 3.5 mm at 50 mm/s: 70 ms.
    assert clock.run(0.05, advice=0.045) == pytest.approx(0.048 - 0.05 * 0.06)
    assert clock.run(0.05, advice=0.045) == pytest.approx(0.0445)


def test_never_past_the_force_limit_or_the_stroke():
    controller = GripController(SETTINGS, linear_force)
    assert FakeClock(controller).run(1.0, advice=0.030) == pytest.approx(0.040, abs=2e-7)
    wide = replace(SETTINGS, nominal_gap=0.068)
    controller = GripController(wide, lambda gap: 0.0)
    assert FakeClock(controller).run(1.0, advice=0.020) == 0.035


def test_hysteresis_keeps_the_grip_and_the_hold_time_counts_from_the_last_need():
    controller = GripController(SETTINGS, linear_force)
    clock = FakeClock(controller)
    clock.run(0.2, advice=0.045)                         # target 44.5 mm
    # Within the 0.5 mm hysteresis: still needed, for as long as it lasts.
    assert clock.run(3.0, advice=0.0454) == pytest.approx(0.0445)
    # Wide advice: held for hold_time after the last need ...
    assert clock.run(0.99, advice=0.050) == pytest.approx(0.0445)
    # ... then opened at the speed limit, to the nominal gap at most.
    assert clock.run(0.03, advice=0.050) == pytest.approx(0.0445 + 0.05 * 0.02, abs=1e-9)
    assert clock.run(1.0, advice=0.050) == pytest.approx(SETTINGS.nominal_gap)


def test_stale_advice_holds_the_grip():
    controller = GripController(SETTINGS, linear_force)
    clock = FakeClock(controller)
    clock.run(0.2, advice=0.045)
    # The monitor falls silent (no gap suffices, or it stopped): never a reason to open.
    assert clock.run(5.0) == pytest.approx(0.0445)
    # Fresh wide advice then waits the hold time again.
    assert clock.run(0.5, advice=0.050) == pytest.approx(0.0445)


@pytest.mark.parametrize('change, words', [
    (dict(speed=0.0), 'grip_controller.speed=0.0; expected 0 < speed <= 10'),
    (dict(nominal_gap=0.07), 'grip_controller.nominal_gap=0.07; expected min_gap'),
    (dict(hold_time=-1.0), 'grip_controller.hold_time=-1.0; expected 0 <= hold_time <= 600'),
])
def test_bad_settings_are_named(change, words):
    with pytest.raises(ValueError, match=words):
        replace(SETTINGS, **change)


def test_a_force_limit_below_the_nominal_grip_is_refused():
    with pytest.raises(ValueError, match='grip_controller.max_force=1.0'):
        GripController(replace(SETTINGS, max_force=1.0), linear_force)


def test_package_defaults_are_valid():
    assert GripSettings.defaults().nominal_gap == pytest.approx(0.04765)


def force_clock():
    return FakeClock(ForceGripController(SETTINGS, NOMINAL_FORCE, GRIPPER_LIMIT))


def test_force_mode_holds_the_nominal_force_without_advice():
    assert force_clock().run(2.0) == NOMINAL_FORCE


def test_force_mode_raises_at_its_rate_to_the_advice_plus_the_margin():
    clock = force_clock()
    # Advice 25 N + 1 N margin = 26 N; from 10 N at 100 N/s: 1 N per 10 ms step, there after 160 ms.
    assert clock.run(0.01, advice=25.0) == pytest.approx(11.0)
    assert clock.run(0.10, advice=25.0) == pytest.approx(21.0)
    assert clock.run(0.10, advice=25.0) == pytest.approx(26.0)
    # Weak advice never takes it below the nominal force, however long it lasts.
    assert force_clock().run(3.0, advice=2.0) == NOMINAL_FORCE


def test_force_mode_never_past_the_gripper_limit():
    assert force_clock().run(2.0, advice=100.0) == pytest.approx(GRIPPER_LIMIT)
    # A gripper that states no limit (0) gets grip_controller.max_force.
    unlimited = FakeClock(ForceGripController(SETTINGS, NOMINAL_FORCE, 0.0))
    assert unlimited.run(2.0, advice=100.0) == pytest.approx(SETTINGS.max_force)


def test_force_mode_hysteresis_and_hold_time_as_in_gap_mode():
    clock = force_clock()
    clock.run(0.3, advice=25.0)                          # target 26 N
    # 1.5 N less is within the 2 N hysteresis: still needed, for as long as it lasts.
    assert clock.run(3.0, advice=23.5) == pytest.approx(26.0)
    # Weak advice: held for hold_time after the last need ...
    assert clock.run(0.99, advice=12.0) == pytest.approx(26.0)
    # ... then eased at the rate limit to the advice plus the margin (13 N).
    assert clock.run(0.03, advice=12.0) == pytest.approx(26.0 - 100.0 * 0.02)
    assert clock.run(1.0, advice=12.0) == pytest.approx(13.0)


def test_force_mode_holds_on_stale_advice():
    clock = force_clock()
    clock.run(0.3, advice=25.0)
    assert clock.run(5.0) == pytest.approx(26.0)
    assert clock.run(0.5, advice=5.0) == pytest.approx(26.0)


def test_a_nominal_force_beyond_the_limit_is_refused():
    with pytest.raises(ValueError, match='gripper.grip_force.force=70.0'):
        ForceGripController(SETTINGS, 70.0, GRIPPER_LIMIT)
