"""Unit tests of the core pieces: filter, noise, stepper, delay line, references, adaptation."""

import math

import numpy as np
import pytest

from throttle_core import reference as ref
from throttle_core.actuator import StepLossMonitor, StepperThrottle
from throttle_core.adaptation import CtAdaptation, MaxAdaptation
from throttle_core.config import default_maps_file
from throttle_core.maps import EngineMaps
from throttle_core.plant import EnginePlant, LoadProfile
from throttle_core.sensors import (
    FaultInjector,
    FirstOrderFilter,
    SensorNoise,
    filter_coefficient,
    measure,
)
from throttle_core.surfaces import extrapolate_acceleration
from throttle_core.units import rpm_to_rad_s


def test_filter_coefficient_and_step_response():
    """a = exp(-h/tau) = 0.549 for h = 12 ms, tau = 20 ms; a unit step reaches 1 - a^k."""
    assert filter_coefficient(0.02, 0.012) == pytest.approx(math.exp(-0.6), rel=1e-12)
    f = FirstOrderFilter(0.02, 0.012)
    f.update(0.0)
    y = [float(f.update(1.0)) for _ in range(5)]
    a = math.exp(-0.6)
    np.testing.assert_allclose(y, [1 - a**k for k in range(1, 6)], rtol=1e-12)
    # its derivative (u - y)/tau equals the continuous filter's dy/dt
    assert float(f.derivative()) == pytest.approx((1 - y[-1]) / 0.02)


def test_noise_is_seeded_per_draw():
    """Draw i sees the same noise alone, in a batch, or as the one engine (floats)."""
    alone = SensorNoise({"speed": 1.0}, [5])
    batch = SensorNoise({"speed": 1.0}, [4, 5, 6])
    scalar = SensorNoise({"speed": 1.0}, 5)
    a = np.array([alone.sample()["speed"][0] for _ in range(2000)])
    np.testing.assert_array_equal(a, [scalar.sample()["speed"] for _ in range(2000)])
    b = np.array([batch.sample()["speed"] for _ in range(2000)])
    np.testing.assert_array_equal(a, b[:, 1])
    assert not np.allclose(b[:, 0], b[:, 1])
    assert np.std(a) == pytest.approx(1.0, rel=0.1)  # 2000 samples: std error 1.6 %


def test_stepper_rate_limit_and_quantisation():
    """900 deg/s at 12 ms is 10.8 deg (12 steps of 0.9 deg) a sample; targets round to a step."""
    s = StepperThrottle(angle_range=(0.0, math.radians(90.0)))
    s.reset(0.0)
    angles = [math.degrees(s.update(math.radians(40.0))) for _ in range(5)]
    np.testing.assert_allclose(angles, [10.8, 21.6, 32.4, 39.6, 39.6], atol=1e-9)
    s.update(math.radians(39.9))  # nearest step is 44 * 0.9 = 39.6
    assert math.degrees(s.angle) == pytest.approx(39.6)
    s.update(math.radians(40.1))  # nearest step is 45 * 0.9 = 40.5
    assert math.degrees(s.angle) == pytest.approx(40.5)


def test_stepper_goes_safe_on_nan_or_disable():
    """A NaN target or enabled=False moves the plate to the safe angle at the rate limit."""
    s = StepperThrottle(angle_range=(0.0, math.radians(90.0)), safe_angle=0.0)
    s.reset(math.radians(30.0))
    first = math.degrees(s.update(float("nan")))
    assert first == pytest.approx(30.0 - 10.8, abs=0.46)
    for _ in range(3):
        s.update(math.radians(60.0), enabled=False)
    assert s.angle == 0.0


def _monitored(min_rate_deg_s=450.0):
    """A 900 deg/s stepper of 0.9 deg steps over 0-90 deg with a monitor of 0.675 deg."""
    s = StepperThrottle(angle_range=(0.0, math.radians(90.0)))
    m = StepLossMonitor(s, math.radians(0.675), math.radians(min_rate_deg_s))
    return s, m


def _sample(s, m, target_deg, plate_deg):
    """One sample: read the plate, move towards the target; (slowed, command [deg])."""
    slowed = m.observe(math.radians(plate_deg))
    command = s.update(m.limit(math.radians(target_deg)))
    m.record(command)
    return slowed, math.degrees(command)


def test_step_loss_monitor_slows_the_stepper_a_step_per_loss():
    """Lost steps, read once the count has held two samples, take one step a sample off the
    rate: 12 steps (10.8 deg, 900 deg/s) -> 11 (9.9 deg, 825 deg/s)."""
    s, m = _monitored()
    s.reset(math.radians(18.0))
    for _ in range(3):  # at rest on the plate: the first reading takes the gap (0)
        assert _sample(s, m, 18.0, 18.0) == (False, pytest.approx(18.0))
    # a 10.8 deg move: the plate reads 1.8 deg short while the count moves, and while the
    # count has held only one sample: no reading
    assert _sample(s, m, 28.8, 18.0) == (False, pytest.approx(28.8))
    assert _sample(s, m, 28.8, 27.0) == (False, pytest.approx(28.8))
    # held for two samples: the gap moved 0 -> 1.8 deg, two steps were lost
    assert _sample(s, m, 28.8, 27.0) == (True, pytest.approx(28.8))
    assert m.steps == 11 and m.losses == 1
    assert math.degrees(m.rate) == pytest.approx(825.0)
    assert math.degrees(m.max_rate) == pytest.approx(900.0)
    # the gap that stays is no new loss; the next move is 9.9 deg at most
    assert _sample(s, m, 28.8, 27.0) == (False, pytest.approx(28.8))
    assert _sample(s, m, 50.0, 27.0)[1] == pytest.approx(28.8 + 9.9)
    # the way to the safe angle keeps the stepper's own 10.8 deg a sample
    assert s.steps_per_sample == 12
    assert math.degrees(s.update(float("nan"), enabled=False)) == pytest.approx(38.7 - 10.8)


def test_step_loss_monitor_never_moves_the_plate_and_stops_at_its_floor():
    """A hostile position reading (wide open, then shut, every sample) only slows the
    controller's moves, to the floor of 450 deg/s = 6 steps of 0.9 deg in 12 ms, and never
    moves a command past the controller's: held at 19.8 deg (22 steps) it stays there; asked
    for 40 (nearest step 39.6) it climbs 5.4 deg a sample and stops there."""
    s, m = _monitored(450.0)
    s.reset(math.radians(19.8))
    commands, slowed = [], 0
    for k in range(12):
        got, command = _sample(s, m, 19.8, 85.0 if k % 2 else 0.5)
        commands.append(command)
        slowed += got
    np.testing.assert_allclose(commands, 19.8, atol=1e-9)
    assert m.steps == 6 and slowed == 6 and m.losses > slowed
    assert math.degrees(m.rate) == pytest.approx(450.0)
    climb = [_sample(s, m, 40.0, 85.0)[1] for _ in range(5)]
    np.testing.assert_allclose(climb, [25.2, 30.6, 36.0, 39.6, 39.6], atol=1e-9)


def test_step_loss_monitor_takes_the_gap_at_a_stop_and_is_off_at_zero():
    """The driver re-homes the count at a stop: a gap read there is taken, not counted; with
    a tolerance of 0 the monitor reads nothing.  The plate reads the last command less the
    1.8 deg lost, until it reaches the closed stop."""
    s, m = _monitored()
    s.reset(math.radians(18.0))
    for _ in range(3):  # held, 1.8 deg short: the first reading is the reference
        assert _sample(s, m, 18.0, 16.2) == (False, pytest.approx(18.0))
    assert m.gap == pytest.approx(math.radians(1.8))
    # down to the closed stop: 18 -> 7.2 -> 0; the plate follows, re-homed at the stop
    assert _sample(s, m, 0.0, 16.2) == (False, pytest.approx(7.2))
    assert _sample(s, m, 0.0, 5.4) == (False, pytest.approx(0.0))
    assert _sample(s, m, 0.0, 0.0) == (False, pytest.approx(0.0))
    assert _sample(s, m, 0.0, 0.0) == (False, pytest.approx(0.0))
    assert m.gap == 0.0 and m.losses == 0 and m.steps == 12
    off = StepLossMonitor(s, 0.0, math.radians(450.0))
    assert not off.enabled
    off.record(0.0), off.record(0.0)
    assert off.observe(math.radians(45.0)) is False and off.losses == 0


def test_delay_line_shifts_torque_by_td():
    """With t_d = 8 ms + one cycle = 48 ms at 3000 rpm (4 samples), T_delayed[k] = T_now[k-4].

    The inertia is made large so the speed (and with it t_d) stays constant.
    """
    maps = EngineMaps.from_file(default_maps_file())
    plant = EnginePlant(maps, inertia=1e4, fuel_delay=0.008, delay_cycles=1.0)
    w = rpm_to_rad_s(3000.0)
    plant.reset(w)
    assert plant.delay(w) == pytest.approx(0.008 + 4 * math.pi / w)
    now, delayed = [], []
    for k in range(30):
        truth = plant.truth()
        now.append(truth["torque_now_nm"])
        delayed.append(truth["torque_delayed_nm"])
        plant.step(plant.plate + (math.radians(10.0) if k >= 5 else 0.0))
    now, delayed = np.array(now), np.array(delayed)
    assert np.ptp(now) > 20.0  # the plate step changed the torque
    np.testing.assert_allclose(delayed[4:], now[:-4], atol=0.05 * np.ptp(now))


@pytest.mark.parametrize(
    "reference",
    [
        ref.Sine(300.0, 10.0, 3.0, ramp_in=0.5),
        ref.SmoothStep(290.0, 330.0, 1.0, 0.3),
        ref.Table([0.0, 1.0, 2.0], [300.0, 320.0, 310.0]),
        ref.Constant(314.0),
    ],
)
def test_reference_acceleration_is_the_derivative(reference):
    """The analytic wdot_des equals the central difference of w_des (away from table corners)."""
    t = np.linspace(0.05, 2.95, 400)
    t = t[np.min(np.abs(t[:, None] - np.array([0.0, 1.0, 2.0])[None, :]), axis=1) > 1e-3]
    dt = 1e-6
    w_plus, _ = reference.sample(t + dt)
    w_minus, _ = reference.sample(t - dt)
    _, accel = reference.sample(t)
    np.testing.assert_allclose(accel, (w_plus - w_minus) / (2 * dt), rtol=1e-4, atol=1e-4)


def test_extrapolation_follows_eq_22():
    """Eq (22) is exact for a linear wdot_des; for a quadratic it misses by n/2 * (2nd difference).

    Eq (22) is the Taylor series with backward differences for the
    derivatives; Newton's backward formula, exact for a quadratic, has
    ``n(n+1)/2`` where the paper has ``n^2/2``.
    """
    h, n = 0.012, 5.8
    line = lambda t: 2.0 + 3.0 * t  # noqa: E731
    assert extrapolate_acceleration([line(0.0), line(-h), line(-2 * h)], n) == pytest.approx(
        line(n * h)
    )
    quad = lambda t: 2.0 + 3.0 * t - 40.0 * t * t  # noqa: E731
    second_difference = -40.0 * 2 * h * h
    history = [quad(0.0), quad(-h), quad(-2 * h)]
    assert extrapolate_acceleration(history, n) == pytest.approx(
        quad(n * h) - n / 2 * second_difference, rel=1e-12
    )


@pytest.mark.parametrize("law", ["original", "modified"])
def test_adaptation_signs_and_projection(law):
    """S1 > 0 (engine stronger than modelled) raises Ct_hat; S2 > 0 raises MAX_hat; bounds hold.

    Huge gains and a wrong-signed push for 1000 samples end at the projection
    bounds, never beyond them; a NaN input leaves the estimate unchanged.
    """
    ct = CtAdaptation(law=law, gain=5e-4)
    mx = MaxAdaptation(law=law, gain=2500.0)
    assert ct.update(5.0, 67.7) > 1.0
    assert mx.update(1e-4, 0.045) > 0.18
    big_ct, big_max = CtAdaptation(law=law, gain=1.0), MaxAdaptation(law=law, gain=1e7)
    for _ in range(1000):
        big_ct.update(-1e3, 67.7)
        big_max.update(1e-2, 0.045)
    assert big_ct.value == pytest.approx(0.3)
    assert big_max.value == pytest.approx(2.0 * 0.18)
    before = big_ct.value
    big_ct.update(float("nan"), 67.7)
    assert big_ct.value == before
    held = CtAdaptation(law=law, gain=5e-4)
    assert held.update(5.0, 67.7, hold=True) == 1.0


# ------------------------------------------------------------- reference guard
RPM = math.pi / 30.0  # rad/s per rpm


def _guard(**kw):
    limits = dict(
        min_speed=600 * RPM,
        max_speed=6000 * RPM,
        max_accel=4000 * RPM,
        max_jerk=1e5 * RPM,
        sample_period=0.012,
    )
    limits.update(kw)
    return ref.ReferenceGuard(**limits)


@pytest.mark.parametrize(
    "reference",
    [
        ref.Sine(3000 * RPM, 100 * RPM, 3.0, ramp_in=0.5),
        ref.Sine(3000 * RPM, 50 * RPM, 5.0, 0.5),
        ref.SmoothStep(2850 * RPM, 3150 * RPM, 1.0, 0.3),
    ],
)
def test_guard_passes_the_papers_references_unchanged(reference):
    """References inside the limits come out bit for bit, preview included.

    3 Hz +/-100 rpm: peak acceleration A*w = 1885 rpm/s < 4000, jerk A*w^2 =
    35,500 rpm/s^2 < 1e5; 5 Hz +/-50 rpm: 1571 rpm/s, 49,300 rpm/s^2; the
    0.3 s minimum-jerk step of 300 rpm: 1875 rpm/s, 19,200 rpm/s^2.
    """
    guard = _guard()
    offsets = np.arange(21) * 0.012
    for k in range(400):
        t = k * 0.012
        w, a = reference.sample(t + offsets)
        out = guard.apply(float(w[0]), float(a[0]), w.tolist(), a.tolist())
        assert out[0] == w[0] and out[1] == a[0] and not out[3]
        assert out[2] == a.tolist()


def test_guard_governs_a_planner_step_to_8000_rpm():
    """A request stepping 3000 -> 8000 rpm is followed only to max_speed, at max_accel, smoothly.

    6000 rpm is reached no sooner than (6000 - 3000)/4000 = 0.75 s, never
    exceeded, and the acceleration never changes by more than max_jerk*h =
    1200 rpm/s in a sample.
    """
    guard = _guard()
    speeds, accels = [], []
    for k in range(250):
        w_req = 3000 * RPM if k < 10 else 8000 * RPM
        w, a, _, limited = guard.apply(w_req, 0.0)
        speeds.append(w / RPM)
        accels.append(a / RPM)
        assert limited == (k >= 10)
    speeds, accels = np.array(speeds), np.array(accels)
    assert speeds.max() <= 6000.0 + 1e-9
    assert np.abs(accels).max() <= 4000.0 + 1e-6
    assert np.abs(np.diff(accels)).max() <= 1e5 * 0.012 + 1e-6
    first = int(np.argmax(speeds >= 5999.0))
    assert (first - 10) * 0.012 >= 0.75
    assert speeds[-1] == pytest.approx(6000.0, abs=1.0)


def test_guard_returns_to_pass_through_after_a_violation():
    """After a refused step the guard meets the request again and passes it on unchanged."""
    guard = _guard()
    for k in range(200):
        w, _, _, limited = guard.apply((3000 if k < 5 else 3300) * RPM, 0.0)
    assert not limited and w == 3300 * RPM


def test_load_fades_to_zero_at_standstill():
    """The absorber loads a turning shaft only: full 67.7 N m above 300 rpm, half at 150, 0 at 0."""
    load = LoadProfile(torque=67.7, fade_speed=300 * RPM)
    assert load(0.0, 3000 * RPM) == pytest.approx(67.7)
    assert load(0.0, 150 * RPM) == pytest.approx(67.7 / 2)
    assert load(0.0, 0.0) == 0.0


def test_speed_sensor_reads_no_negative_speed():
    """A stalled engine with noise reads 0, not a negative (invalid) speed."""
    truth = {
        "speed_rad_s": 0.0,
        "pressure_pa": 50e3,
        "temperature_k": 300.0,
        "flow_in_kg_s": 0.0,
        "plate_rad": 0.02,
    }
    assert measure(truth, {"speed": -3.0})["speed_rad_s"] == 0.0


def test_fault_injector_window():
    """A fault acts in [start, start + duration) only; NaN speed, 3 bar, silence, repeated stamp."""
    meas = {"speed_rad_s": 314.0, "pressure_pa": 5e4}
    for kind, check in (
        ("nan_speed", lambda m, a: math.isnan(m["speed_rad_s"]) and a == "publish"),
        ("pressure_out_of_range", lambda m, a: m["pressure_pa"] == 3e5),
        ("stale_sensors", lambda m, a: a == "silent"),
        ("out_of_order_stamps", lambda m, a: a == "repeat_stamp"),
    ):
        faults = FaultInjector(kind, start=1.0, duration=0.5)
        assert faults.apply(0.99, meas) == (meas, "publish")
        assert check(*faults.apply(1.0, meas))
        assert faults.apply(1.5, meas) == (meas, "publish")
