"""The test-stand engine: its physics against hand calculations, its distance from the model."""

import math

import numpy as np
import pytest

from throttle_core.config import default_maps_file
from throttle_core.maps import EngineMaps
from throttle_core.plant import LoadProfile
from throttle_core.teststand import (
    CRITICAL_RATIO,
    EVENT,
    PSI_CHOKED,
    TestStandEngine,
    model_error_report,
    plate_demand,
    plate_trajectory,
)
from throttle_core.units import R_AIR, rad_s_to_rpm, rpm_to_rad_s

W3000 = rpm_to_rad_s(3000.0)
NO_NOISE = {"speed": 0.0, "pressure": 0.0, "temperature": 0.0, "flow_in": 0.0}


def _engine(**kw):
    engine = TestStandEngine(inertia=0.38, **kw)
    engine.reset(W3000)
    return engine


def test_isentropic_constants_and_choking():
    """gamma = 1.4: critical ratio (2/2.4)^3.5 = 0.5283, Psi* = sqrt(1.4)*(1/1.2)^3 = 0.6847;
    below the critical ratio the flow does not depend on the manifold pressure; at p_m = p_a it
    is zero (no pressure drop, only the bypass leak's... none either: Psi(1) = 0)."""
    assert CRITICAL_RATIO == pytest.approx(0.5283, abs=1e-4)
    assert PSI_CHOKED == pytest.approx(0.6847, abs=1e-4)
    e = _engine()
    plate = math.radians(37.0)
    assert e.throttle_flow(plate, 0.2 * 101325.0) == pytest.approx(
        e.throttle_flow(plate, 0.5 * 101325.0), rel=1e-12
    )
    assert e.throttle_flow(plate, 0.7 * 101325.0) < e.throttle_flow(plate, 0.5 * 101325.0)
    assert e.throttle_flow(plate, 101325.0) == 0.0
    # wide open and choked: Cd*A*p_a/sqrt(R*T_a)*Psi* with the 40 mm bore at 79.56 deg
    area = (
        0.25
        * math.pi
        * 0.04**2
        * (1 - math.cos(math.radians(79.56)) / math.cos(math.radians(0.926)))
    )
    expected = 0.75 * (area + 3e-6) * 101325.0 / math.sqrt(R_AIR * 298.0) * PSI_CHOKED
    assert e.throttle_flow(math.radians(79.56), 0.3 * 101325.0) == pytest.approx(expected, rel=1e-9)
    assert expected == pytest.approx(0.18, rel=0.05)  # sized to the controller's MAX


def test_starts_in_equilibrium_and_stays():
    """Reset at 3000 rpm against 67.7 N m: the mean torque balances load plus dyno friction
    (0.01 N m s/rad * 314 rad/s = 3.1 N m), throttle flow equals cylinder flow, and holding the
    plate 2 s keeps the mean speed within 10 rpm (the firing pulsation averages out)."""
    e = _engine()
    truth = e.truth()
    pressure, temp = truth["pressure_pa"], truth["temperature_k"]
    assert e.mean_torque(W3000, pressure, temp) == pytest.approx(67.7 + 0.01 * W3000, abs=0.05)
    assert truth["flow_in_kg_s"] == pytest.approx(truth["flow_out_kg_s"], rel=1e-6)
    plate = e.plate
    for _ in range(167):
        e.step(plate)
    assert rad_s_to_rpm(e.truth()["speed_rad_s"]) == pytest.approx(3000.0, abs=10.0)


def test_manifold_runs_warmer_than_the_air():
    """Air at 298 K into walls at 320 K with hA = 15 W/K: at 45 g/s the steady temperature is
    (mdot*cp*298 + 15*320)/(mdot*cp + 15), 305 K -- warmer than the controller's 300 K."""
    e = _engine()
    flow = 0.045
    cp = 1.4 * R_AIR / 0.4
    expected = (flow * cp * 298.0 + 15.0 * 320.0) / (flow * cp + 15.0)
    assert e.manifold_temperature(flow) == pytest.approx(expected, rel=1e-12)
    assert 303.0 < expected < 307.0


def test_torque_answers_the_air_one_event_path_later():
    """A plate step at 3000 rpm: the torque the crank sees starts to rise only after the charge
    trapped at the next intake-valve closing reaches its power stroke, 190 deg after IVC, and
    the fuel for it was scheduled 480 deg before IVC from an air estimate 10 ms old.  The first
    rise must come no earlier than 190 deg of crank (10.6 ms at 3000 rpm) after the step, and the
    full torque (fuel caught up) not before 480 + 190 deg + 10 ms = 47 ms."""
    e = _engine(substeps=24)  # 0.5 ms substeps resolve the event timing
    base = e.truth()["torque_delayed_nm"]
    plate = e.plate
    times, torques = [], []
    for k in range(12):
        e.step(plate + math.radians(5.0) if k >= 1 else plate)
        times.append((k + 1) * 0.012)
        torques.append(e.truth()["torque_delayed_nm"] - base)
    torques = np.array(torques)
    step_t = 0.012
    first = times[int(np.argmax(torques > 1.0))] - step_t
    assert first >= math.radians(190.0) / W3000 - 1e-9
    settled = torques[-1]
    assert settled > 5.0
    reached = times[int(np.argmax(torques > 0.9 * settled))] - step_t
    assert reached >= (math.radians(670.0) / W3000 + 0.01) - 0.012


def test_speed_sensor_noise_is_the_papers_20_rpm():
    """The tooth-timing reading at a steady 3000 rpm: spread sized so its peak (about 3 sigma)
    is teststand.speed_noise_rpm = 20 rpm; measured over 2000 samples: sigma 5-8 rpm and peak
    15-30 rpm.  With the noise set to 0 only the 2 MHz timer's quantum remains: 12 deg at 3000
    rpm take 0.667 ms, 1333 ticks, so the reading is within 3000/1333 = 2.3 rpm."""
    e = _engine()
    errors = []
    for _ in range(2000):
        e.step(e.plate)
        reading = e.measure(e.truth(), NO_NOISE)["speed_rad_s"]
        errors.append(rad_s_to_rpm(reading - e.state[1]))
    errors = np.array(errors)
    assert 5.0 < errors.std() < 8.0 and 15.0 < np.abs(errors).max() < 30.0
    quiet = _engine(speed_noise_rpm=0.0)
    for _ in range(50):
        quiet.step(quiet.plate)
        reading = quiet.measure(quiet.truth(), NO_NOISE)["speed_rad_s"]
        assert abs(rad_s_to_rpm(reading - quiet.state[1])) <= 2.3


def test_the_pressure_reading_pulsates_at_three_times_the_crank_frequency_aliased():
    """teststand.pressure_ripple_pct 2: the reading is the pressure times ``1 + 0.02*sin(3*angle)``
    (three intake events a revolution for a V6).  At a steady 3000 rpm, sampled every 12 ms at
    phases that do not repeat, the relative error's peak is 2 % and its spread that of a sine,
    0.02/sqrt(2) = 1.41 %; 150 Hz sampled at 83.33 Hz reads as |150 - 2*83.33| = 16.7 Hz, where
    its spectrum peaks.  With 0 % the reading is the pressure."""
    e = _engine()
    rel = []
    for _ in range(2000):
        e.step(e.plate)
        truth = e.truth()
        rel.append(e.measure(truth, NO_NOISE)["pressure_pa"] / truth["pressure_pa"] - 1.0)
    rel = np.array(rel)
    assert np.abs(rel).max() == pytest.approx(0.02, rel=0.01)
    assert rel.std() == pytest.approx(0.02 / math.sqrt(2.0), rel=0.05)
    spectrum = np.abs(np.fft.rfft(rel))
    freqs = np.fft.rfftfreq(rel.size, 0.012)
    assert freqs[np.argmax(spectrum)] == pytest.approx(abs(150.0 - 2.0 / 0.012), abs=0.5)
    quiet = _engine(pressure_ripple=0.0)
    for _ in range(50):
        quiet.step(quiet.plate)
        truth = quiet.truth()
        assert quiet.measure(truth, NO_NOISE)["pressure_pa"] == truth["pressure_pa"]


def test_stepper_loses_steps_beyond_its_pull_out_rate_and_rehomes_on_the_stop():
    """Pull-out 720 deg/s: a 10.8 deg move in 12 ms asks 900 deg/s, 2.16 deg beyond the 8.64 deg
    it can make; half of that, floored to whole 0.9 deg steps (0.9 deg), is lost.  Commanded to
    the closed stop (a move that loses steps too), the driver overdrives into it: the plate
    closes and the count re-homes, the loss is gone (never a plate left open)."""
    e = _engine()
    start = e._last_command
    e.step(start + math.radians(10.8))
    assert math.degrees(e.lost) == pytest.approx(0.9, abs=1e-9)
    assert math.degrees(e.plate) == pytest.approx(math.degrees(start) + 10.8 - 0.9, abs=1e-6)
    for _ in range(10):
        e.step(e.plate_range[0])
    assert e.lost == 0.0 and e.plate == pytest.approx(e.plate_range[0], abs=1e-12)
    e.step(e.plate_range[0] + math.radians(5.0))
    assert e.lost == 0.0


def test_model_error_report_shows_how_wrong_the_controller_is():
    """The controller's torque map under-reads this engine by 2-14 % at 2000-4000 rpm and
    41-81 kPa; its throttle model is within 12 %; its delay law (10 ms + one cycle, 50 ms at
    3000 rpm) is within 2 % of the fuel path and 2.5-3 x the air path (19 ms at 3000 rpm)."""
    rows = model_error_report(EngineMaps.from_file(default_maps_file()), _engine())
    torque = [r["error_pct"] for r in rows if r["what"] == "net torque"]
    flow = [r["error_pct"] for r in rows if r["what"] == "throttle flow"]
    fuel = [r["error_pct"] for r in rows if r["what"] == "delay, fuel path"]
    air = [r for r in rows if r["what"] == "delay, air path"]
    assert len(torque) == 9 and all(-14.0 < e < 0.0 for e in torque)
    assert all(abs(e) < 12.0 for e in flow)
    assert all(abs(e) < 2.0 for e in fuel)
    at3000 = next(r for r in air if r["point"] == "3000 rpm")
    # air path at 3000 rpm: (190 + 60 + 90) deg of crank at 18 deg/ms
    assert at3000["test_stand"] == pytest.approx(340.0 / 18.0, rel=1e-3)
    assert at3000["model"] == pytest.approx(50.0, rel=1e-6)


def test_scales_follow_ct_and_max():
    """plant.ct scales every torque (indicated, pumping, friction) and plant.max_kg_s the
    throttle flow: 1.5 x each, exactly, at any state."""
    a, b = _engine(), TestStandEngine(inertia=0.38, ct=1.5, max_flow=0.27)
    p, t = 45000.0, 305.0
    assert b.mean_torque(W3000, p, t) == pytest.approx(1.5 * a.mean_torque(W3000, p, t), rel=1e-12)
    plate = math.radians(30.0)
    assert b.throttle_flow(plate, p) == pytest.approx(1.5 * a.throttle_flow(plate, p), rel=1e-12)


def test_one_engine_only_and_inertia_must_hold_the_dyno():
    """Batches are refused with the reason; an inertia below the engine's own 0.16 kg m^2 plus
    a dynamometer is refused."""
    with pytest.raises(ValueError, match="one engine"):
        TestStandEngine(n=4)
    with pytest.raises(ValueError, match="must exceed"):
        TestStandEngine(inertia=0.1)


def test_load_steps_reach_the_crank_through_the_absorber_lag():
    """The absorber follows a +20 N m set-point step with its 40 ms lag: after 40 ms about
    1 - 1/e = 63 % of the step (within the 2 ms integration step)."""
    e = TestStandEngine(inertia=0.38, load=LoadProfile(step_times=(0.0,), step_torques=(20.0,)))
    e.reset(W3000)
    e.state = (*e.state[:6], 67.7)  # the absorber starts at the old set point
    plate = e.plate
    for _ in range(round(0.036 / 0.012)):
        e.step(plate)
    absorber = e.state[6]
    assert (absorber - 67.7) / 20.0 == pytest.approx(1.0 - math.exp(-0.036 / 0.04), abs=0.03)
    assert EVENT == pytest.approx(2.0 * math.pi / 3.0)


def test_the_plate_a_perfect_track_needs_holds_the_inertia_torque_at_its_peak():
    """:func:`plate_trajectory` against :meth:`TestStandEngine.equilibrium`, a separate bisection
    with its own temperature iteration.  At t = 0 of ``w0 + a*sin(W t)`` the speed is ``w0`` and
    the acceleration its largest, ``a*W``: the engine must hold ``T_L + J*a*W`` at ``w0``, which
    is the equilibrium plate for that load.  At 0.25 Hz +/-20 rpm that is 1.25 N m above the
    67.7 N m load, and the manifold's filling term (time constant ~ 4 pi V/(eta V_d w) = 77 ms,
    W*tau = 0.12) is negligible there, so the two agree to 0.01 deg (measured 0.003); half a
    period later the same holds for ``T_L - J*a*W``."""
    engine = TestStandEngine(inertia=0.38)
    w0 = rpm_to_rad_s(3000.0)
    load = float(engine.load(0.0, w0))
    freq, amp = 0.25, 20.0
    times, plates = plate_trajectory(engine, freq, amp)
    torque = 0.38 * rpm_to_rad_s(amp) * 2.0 * math.pi * freq
    assert torque == pytest.approx(1.25, abs=0.01)
    half = len(times) // 2
    assert times[half] == pytest.approx(0.5 / freq)
    for k, need in ((0, load + torque), (half, load - torque)):
        want = engine.equilibrium(w0, need)[2]
        assert math.degrees(abs(plates[k] - want)) < 0.01, (k, plates[k], want)


def test_a_perfect_5hz_track_needs_most_of_the_steppers_pull_out_rate():
    """What the README's known limit rests on: a 5 Hz +/-50 rpm sine asks the plate to swing
    about 13-50 deg at up to ~580 deg/s, 80 % of the test stand's 720 deg/s pull-out, with no
    controller's correction on top; 3 Hz +/-100 rpm needs under half of it (~275 deg/s).  The
    torque swing J*a*W is 62.5 N m at 5 Hz +/-50 rpm against 75.0 N m at 3 Hz +/-100 rpm, yet the
    plate must move faster at 5 Hz: the rate grows with W times the swing, and the swing with the
    manifold's filling (W*tau 2.4 against 1.5) and the flow's flattening at small angles."""
    engine = TestStandEngine(inertia=0.38)
    pull_out = math.degrees(engine.step_loss_rate)
    assert pull_out == pytest.approx(720.0)
    fast = plate_demand(engine, 5.0, 50.0)
    slow = plate_demand(engine, 3.0, 100.0)
    assert fast["beyond_open"] == slow["beyond_open"] == "no"
    assert 0.75 * pull_out < fast["rate_deg_s"] < pull_out
    assert fast["move_deg"] < pull_out * 0.012  # 8.64 deg a sample
    assert slow["rate_deg_s"] < 0.5 * pull_out
    # a linear system's rate is proportional to the amplitude: small sines at 3 Hz
    small = [plate_demand(engine, 3.0, a)["rate_deg_s"] for a in (5.0, 10.0)]
    assert small[1] / small[0] == pytest.approx(2.0, rel=0.02)
