"""Unit tests of the core pieces: filter, noise, stepper, delay line, references, adaptation."""
import math

import numpy as np
import pytest

from throttle_core import reference as ref
from throttle_core.actuator import StepperThrottle
from throttle_core.adaptation import CtAdaptation, MaxAdaptation
from throttle_core.config import default_maps_file
from throttle_core.maps import EngineMaps
from throttle_core.plant import EnginePlant
from throttle_core.sensors import FirstOrderFilter, SensorNoise, filter_coefficient
from throttle_core.surfaces import extrapolate_acceleration
from throttle_core.units import rpm_to_rad_s


def test_filter_coefficient_and_step_response():
    """a = exp(-h/tau) = 0.549 for h = 12 ms, tau = 20 ms; a unit step reaches 1 - a^k."""
    assert filter_coefficient(0.02, 0.012) == pytest.approx(math.exp(-0.6), rel=1e-12)
    f = FirstOrderFilter(0.02, 0.012)
    f.update(0.0)
    y = [float(f.update(1.0)) for _ in range(5)]
    a = math.exp(-0.6)
    np.testing.assert_allclose(y, [1 - a ** k for k in range(1, 6)], rtol=1e-12)
    # its derivative (u - y)/tau equals the continuous filter's dy/dt
    assert float(f.derivative()) == pytest.approx((1 - y[-1]) / 0.02)


def test_noise_is_seeded_per_draw():
    """Draw i sees the same noise alone or in a batch; other seeds give other noise."""
    alone = SensorNoise({"speed": 1.0}, [5])
    batch = SensorNoise({"speed": 1.0}, [4, 5, 6])
    a = np.array([alone.sample()["speed"][0] for _ in range(2000)])
    b = np.array([batch.sample()["speed"] for _ in range(2000)])
    np.testing.assert_array_equal(a, b[:, 1])
    assert not np.allclose(b[:, 0], b[:, 1])
    assert np.std(a) == pytest.approx(1.0, rel=0.1)   # 2000 samples: std error 1.6 %


def test_stepper_rate_limit_and_quantisation():
    """900 deg/s at 12 ms is 10.8 deg (12 steps of 0.9 deg) a sample; targets round to a step."""
    s = StepperThrottle(angle_range=(0.0, math.radians(90.0)))
    s.reset(0.0)
    angles = [math.degrees(float(s.update(math.radians(40.0))[0])) for _ in range(5)]
    np.testing.assert_allclose(angles, [10.8, 21.6, 32.4, 39.6, 39.6], atol=1e-9)
    s.update(math.radians(39.9))                   # nearest step is 44 * 0.9 = 39.6
    assert math.degrees(float(s.angle[0])) == pytest.approx(39.6)
    s.update(math.radians(40.1))                   # nearest step is 45 * 0.9 = 40.5
    assert math.degrees(float(s.angle[0])) == pytest.approx(40.5)


def test_stepper_goes_safe_on_nan_or_disable():
    """A NaN target or enabled=False moves the plate to the safe angle at the rate limit."""
    s = StepperThrottle(angle_range=(0.0, math.radians(90.0)), safe_angle=0.0)
    s.reset(math.radians(30.0))
    first = math.degrees(float(s.update(float("nan"))[0]))
    assert first == pytest.approx(30.0 - 10.8, abs=0.46)
    for _ in range(3):
        s.update(math.radians(60.0), enabled=False)
    assert float(s.angle[0]) == 0.0


def test_delay_line_shifts_torque_by_td():
    """With t_d = 8 ms + one cycle = 48 ms at 3000 rpm (4 samples), T_delayed[k] = T_now[k-4].

    The inertia is made large so the speed (and with it t_d) stays constant.
    """
    maps = EngineMaps.from_file(default_maps_file())
    plant = EnginePlant(maps, inertia=1e4, fuel_delay=0.008, delay_cycles=1.0)
    w = rpm_to_rad_s(3000.0)
    plant.reset(w)
    assert float(plant.delay(w)[0]) == pytest.approx(0.008 + 4 * math.pi / w)
    now, delayed = [], []
    for k in range(30):
        truth = plant.truth()
        now.append(truth["torque_now"][0])
        delayed.append(truth["torque_delayed"][0])
        plant.step(plant.plate + (math.radians(10.0) if k >= 5 else 0.0))
    now, delayed = np.array(now), np.array(delayed)
    assert np.ptp(now) > 20.0                       # the plate step changed the torque
    np.testing.assert_allclose(delayed[4:], now[:-4], atol=0.05 * np.ptp(now))


@pytest.mark.parametrize("reference", [
    ref.Sine(300.0, 10.0, 3.0, ramp_in=0.5), ref.SmoothStep(290.0, 330.0, 1.0, 0.3),
    ref.Table([0.0, 1.0, 2.0], [300.0, 320.0, 310.0]), ref.Constant(314.0)])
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
    assert extrapolate_acceleration([line(0.0), line(-h), line(-2 * h)], n) == pytest.approx(line(n * h))
    quad = lambda t: 2.0 + 3.0 * t - 40.0 * t * t  # noqa: E731
    second_difference = -40.0 * 2 * h * h
    history = [quad(0.0), quad(-h), quad(-2 * h)]
    assert extrapolate_acceleration(history, n) == pytest.approx(
        quad(n * h) - n / 2 * second_difference, rel=1e-12)


@pytest.mark.parametrize("law", ["original", "modified"])
def test_adaptation_signs_and_projection(law):
    """S1 > 0 (engine stronger than modelled) raises Ct_hat; S2 > 0 raises MAX_hat; bounds hold.

    Huge gains and a wrong-signed push for 1000 samples end at the projection
    bounds, never beyond them; a NaN input leaves the estimate unchanged.
    """
    ct = CtAdaptation(law=law, gain=5e-4)
    mx = MaxAdaptation(law=law, gain=2500.0)
    assert ct.update(5.0, 67.7)[0] > 1.0
    assert mx.update(1e-4, 0.045)[0] > 0.18
    big_ct, big_max = CtAdaptation(law=law, gain=1.0), MaxAdaptation(law=law, gain=1e7)
    for _ in range(1000):
        big_ct.update(-1e3, 67.7)
        big_max.update(1e-2, 0.045)
    assert big_ct.value[0] == pytest.approx(0.3)
    assert big_max.value[0] == pytest.approx(2.0 * 0.18)
    before = big_ct.value.copy()
    big_ct.update(float("nan"), 67.7)
    np.testing.assert_array_equal(big_ct.value, before)
    held = CtAdaptation(law=law, gain=5e-4)
    assert held.update(5.0, 67.7, hold=True)[0] == 1.0
