"""The actuator's supervisor and the throttle driver's gate, without ROS."""

import math

import pytest

from throttle_core.actuator import ActuatorSupervisor, ThrottleDriver

H = 12_000_000
DEG = math.pi / 180.0
CLOSED, OPEN = 0.926 * DEG, 79.56 * DEG
STEP = 10.8 * DEG  # 900 deg/s for 12 ms


def test_supervisor_arms_enables_trips_and_needs_an_explicit_rearm():
    """armed -> enabled on the first valid sample (bumpless flag); an invalid sample trips and
    latches; valid samples then do not re-enable it; arm() clears it and returns the reason."""
    sup = ActuatorSupervisor()
    assert sup.sample(True) == (False, False)  # disabled: not tracking
    sup.arm()
    assert sup.sample(True) == (True, True)  # enabled now, start bumpless
    assert sup.sample(True) == (True, False)
    assert sup.sample(False) == (False, False)
    assert sup.state == "tripped" and sup.trips == 1
    assert sup.sample(True) == (False, False)
    assert sup.arm() == "non-finite or out-of-range input"
    assert sup.sample(True) == (True, True)


def test_supervisor_hold_resumes_on_a_valid_sample_and_an_invalid_one_trips():
    """hold() only from tracking; the next valid sample enables again with the bumpless flag; an
    invalid sample while held is a latched trip (a hold never hides a bad input)."""
    sup = ActuatorSupervisor()
    assert not sup.hold("stale")  # not tracking: nothing to hold
    sup.arm()
    sup.sample(True)
    assert sup.hold("stale input") and sup.state == "held" and not sup.enabled
    assert not sup.hold("stale input")  # already held: counted once
    assert sup.sample(True) == (True, True) and sup.holds == 1 and sup.trips == 0
    sup.hold("stale input")
    assert sup.sample(False) == (False, False)
    assert sup.state == "tripped" and sup.trips == 1
    assert sup.sample(True) == (False, False)


def _driver():
    driver = ThrottleDriver(
        closed=CLOSED,
        plate_range=(CLOSED, OPEN),
        max_move=STEP,
        period_ns=H,
        timeout_ns=3 * H,
        future_ns=H,
    )
    driver.start(37 * DEG, 0)
    return driver


def test_driver_takes_genuine_commands():
    """Commands stamped with their sample, moving at most one stepper move, are applied."""
    driver = _driver()
    for k in range(1, 6):
        assert driver.offer(k * H, (37 + k) * DEG, k * H) is None
        assert driver.tick(k * H) == pytest.approx((37 + k) * DEG)
    assert not driver.limp_home and driver.accepted == 5


@pytest.mark.parametrize(
    "stamp, value, why",
    [
        (3600 * 10**9, 40 * DEG, "stamp in the future"),
        (H - 4 * H, 38 * DEG, "stamp too old"),
        (H, 79.0 * DEG, "faster than the stepper can move"),
        (H, math.nan, "not finite"),
        (H, 95 * DEG, "outside the plate stops"),
    ],
)
def test_driver_refuses_implausible_commands(stamp, value, why):
    """A future stamp (an hour ahead: 79.6 deg held open before), an old stamp, a jump the
    stepper cannot make, NaN or a value past the stops: refused, counted, not applied."""
    driver = _driver()
    assert driver.offer(stamp, value, H) == why
    assert driver.rejected[why] == 1
    assert driver.tick(H) == pytest.approx(37 * DEG)


def test_driver_springs_closed_without_valid_commands_and_recovers():
    """With a 3-period timeout, two ticks in a row without a valid command: limp-home (closed).
    The last command was taken at the tick after it arrived (here: arrived at H, taken at H),
    so the plate closes 2 periods after the tick that took it, within 3 periods of its arrival
    (a lost actuator is caught within 36 ms); the first missed tick holds the plate.  A valid
    command afterwards is taken (1.5 stepper moves per period since the last)."""
    driver = _driver()
    driver.offer(H, 37 * DEG, H)
    assert driver.tick(H) == pytest.approx(37 * DEG)
    assert driver.tick(2 * H) == pytest.approx(37 * DEG) and not driver.limp_home
    assert driver.tick(3 * H) == CLOSED and driver.limp_home
    assert driver.tick(4 * H) == CLOSED and driver.limp_home
    assert driver.offer(6 * H, 30 * DEG, 6 * H) is None
    assert driver.tick(6 * H) == pytest.approx(30 * DEG) and not driver.limp_home
    # counted: one time closed, for the two ticks at 3H and 4H
    assert (driver.limp_events, driver.limp_ticks) == (1, 2)
    # a command two periods late (arrives for the tick at 9H, none at 7H and 8H): one more
    # time closed, for one period (the tick at 8H), then followed again
    assert driver.tick(7 * H) == pytest.approx(30 * DEG)
    assert driver.tick(8 * H) == CLOSED
    assert driver.offer(9 * H, 30 * DEG, 9 * H) is None
    assert driver.tick(9 * H) == pytest.approx(30 * DEG)
    assert (driver.limp_events, driver.limp_ticks) == (2, 3)


def test_driver_latch_holds_the_plate_closed_until_cleared():
    """A second command publisher latches limp-home: valid commands are taken but not applied."""
    driver = _driver()
    driver.latch("2 publishers on throttle/command")
    driver.offer(H, 37 * DEG, H)
    assert driver.tick(H) == CLOSED and driver.limp_home
    driver.clear()
    driver.offer(2 * H, 37 * DEG, 2 * H)
    assert driver.tick(2 * H) == pytest.approx(37 * DEG)


def test_a_repeated_or_older_command_is_not_taken_twice():
    """Only commands newer than the last one are taken (a replay changes nothing)."""
    driver = _driver()
    assert driver.offer(2 * H, 38 * DEG, 2 * H) is None
    assert driver.offer(2 * H, 39 * DEG, 2 * H) == "stamp not newer than the last command"
    assert driver.offer(H, 39 * DEG, 2 * H) == "stamp not newer than the last command"
