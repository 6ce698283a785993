"""Closed-loop behaviour of the sliding controller in the offline simulator.

Each test states the number it expects and where it comes from: the surface
dynamics ``dS/dt = -lambda*S`` of the paper (eqs 8, 12), its delay argument
(section 4) and the experiment's claims (section 6).
"""

import math

import numpy as np
import pytest

from throttle_core import config as cfg
from throttle_core.adaptation import CtAdaptation
from throttle_core.metrics import convergence, decay_rate, tracking_error
from throttle_core.processors import build_engine, stepper_from
from throttle_core.simulator import load_scenario, simulate
from throttle_core import ops
from throttle_core.maps import EngineMaps
from throttle_core.ops import Table1D
from throttle_core.reference import Sine
from throttle_core.sensors import FirstOrderFilter
from throttle_core.surfaces import ManifoldMassSurface, SpeedSurface
from throttle_core.teststand import TestStandEngine
from throttle_core.units import rpm_to_rad_s

S1 = ("speed_surface/state", "s1_rad_s")


def _run(name, overrides=None, **kwargs):
    scenario = load_scenario(name, overrides=overrides)
    return scenario, simulate(scenario, **kwargs)


def test_s1_decays_at_lambda1():
    """No delay, no model error, 50 rpm initial error: S1 decays at lambda1 = 10 1/s.

    With a 1 ms sample the Euler-discretised surface gives ``S1[k+1] =
    (1 - lambda1*h)*S1[k]``, a rate ``-ln(1 - 0.01)/0.001 = 10.05`` 1/s; the
    manifold loop (80 1/s) follows within a few ms, so from 50 ms on the fit
    must give 10.05 within 10 %.
    """
    h, lam = 0.001, 10.0
    scenario, out = _run(
        "fig01_sim_sine_1hz",
        {
            "/**": {"sample_period_s": h},
            "engine_plant": {"initial_speed_rpm": 2950.0, "duration_s": 0.4, "substeps": 2},
            "speed_reference": {"profile": "constant", "mean_rpm": 3000.0},
            "speed_surface": {"lambda1": lam},
        },
    )
    rate = decay_rate(out.t, out[S1[0]][S1[1]], 0.05, 0.35)
    assert rate == pytest.approx(-math.log(1 - lam * h) / h, rel=0.10)


@pytest.mark.parametrize("form", ["plain", "modified"])
def test_s2_decays_at_lambda2(form):
    """Manifold loop alone, m_a 10 % above a fixed m_a_des: S2 decays at lambda2 = 80 1/s.

    Plain form (eq 13): ``dS2/dt = -lambda2*S2`` exactly, so with h = 1 ms the
    rate is ``-ln(1 - 0.08)/0.001 = 83.4`` 1/s.  Modified form (eq 18): the
    term ``-(mdot_ao(m_a) - mdot_ao(m_a_des))`` adds ``d(mdot_ao)/d(m_a)``
    (about 16 1/s at 3000 rpm, from the map) to the rate, the extra damping
    the paper argues for after eq (19).
    """
    h, lam = 0.001, 80.0
    scenario = load_scenario("fig01_sim_sine_1hz", overrides={"/**": {"sample_period_s": h}})
    p = scenario.params
    maps = cfg.load_maps(p["engine_plant"])
    plant = build_engine(p["engine_plant"], maps)
    plant.inertia = 1e3  # hold the speed: this is the manifold loop alone
    surface = ManifoldMassSurface(maps, lambda2=lam, sample_period=h, form=form)
    stepper = stepper_from(p["manifold_surface"])
    w = rpm_to_rad_s(3000.0)
    plant.reset(w)
    mass_des = plant.mass
    plant.mass = plant.mass * 1.10
    stepper.reset(plant.plate)
    s2 = []
    for _ in range(40):
        truth = plant.truth()
        out = surface.update(
            truth["air_mass_kg"], truth["speed_rad_s"], truth["pressure_pa"], mass_des, 0.18
        )
        s2.append(out["s2_kg"])
        plant.step(stepper.update(out["plate_des_rad"]))
    view = maps.on(plant.xp)
    slope = (view.flow_out(w, mass_des * 1.001) - view.flow_out(w, mass_des * 0.999)) / (
        0.002 * mass_des
    )
    extra = 0.0 if form == "plain" else slope
    expected = -math.log(1 - (lam + extra) * h) / h
    rate = decay_rate(np.arange(40) * h, np.array(s2), 0.002, 0.025)
    assert rate == pytest.approx(expected, rel=0.10)


@pytest.mark.parametrize("name", ["fig01_sim_sine_1hz", "fig02_sim_step"])
def test_simulation_figures_track_within_a_few_rpm(name):
    """Figs. 1-2: no delay, no noise, no model error: RMS < 2 rpm, peak < 5 rpm.

    Without delay or noise the only residual is the 12 ms sampling of a loop
    whose reference moves at most 628 rpm/s (1 Hz sine of 100 rpm) or 590 rpm/s
    (the 300 rpm step over 0.3 s, peak 1.875*300/0.3): the speed surface's
    steady error for a reference rate r is of the order r*h^2*lambda1 ~ 1 rpm.
    """
    scenario, out = _run(name)
    err = tracking_error(out.t, out.speed, out.speed_des, scenario.settle_time)
    assert err["rms_rpm"] < 2.0
    assert err["peak_rpm"] < 5.0


def _sine_fit(t, x, f):
    basis = np.c_[np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t)]
    a, b, _ = np.linalg.lstsq(basis, x, rcond=None)[0]
    return math.hypot(a, b), math.atan2(b, a)


def test_delay_without_advance_lags_and_overshoots_advance_halves_error():
    """Figs. 3-4: the 70 ms delay gives the plain law lag and overshoot; the advance fixes both.

    A loop ``dS1/dt = -lambda1*S1(t - t_d)`` with lambda1*t_d = 0.7 rad is
    underdamped (phase margin 90 - 40 = 50 deg), so the 1 Hz response comes out
    amplified (overshoot) and late.  With the eq (22) advance the
    requirement is RMS at most half of the plain law's; the amplitude ratio
    must be back within 5 % of 1.
    """
    s3, plain = _run("fig03_sim_delay_no_advance")
    s4, advanced = _run("fig04_sim_delay_advance")
    m = plain.t >= 1.0
    amp_ref, ph_ref = _sine_fit(plain.t[m], plain.speed_des[m], 1.0)
    amp3, ph3 = _sine_fit(plain.t[m], plain.speed[m], 1.0)
    amp4, _ = _sine_fit(advanced.t[m], advanced.speed[m], 1.0)
    assert amp3 / amp_ref > 1.1  # overshoot
    assert ph_ref - ph3 > math.radians(2.0)  # lag: speed behind the reference
    assert amp4 / amp_ref == pytest.approx(1.0, abs=0.05)
    e3 = tracking_error(plain.t, plain.speed, plain.speed_des, 1.0)
    e4 = tracking_error(advanced.t, advanced.speed, advanced.speed_des, 1.0)
    assert e4["rms_rpm"] <= 0.5 * e3["rms_rpm"]


# Truth draws: C_t and MAX each 50 % low and 50 % high, and both high.
TRUTH_CT = np.array([0.5, 1.5, 1.0, 1.0, 1.5])
TRUTH_MAX = 0.18 * np.array([1.0, 1.0, 0.5, 1.5, 1.5])


@pytest.mark.parametrize("law", ["original", "modified"])
def test_adaptation_converges_and_stays_in_bounds(law):
    """Experiment conditions, 1 Hz sine, C_t or MAX 50 % off: the estimates converge.

    Convergence: inside a 10 % band of the truth by 4 s and for good, and the
    mean of the last 5 s within 3 % (the default gains give a time constant
    of about 0.5 s: ``1/(a1*T_L/J_e * T_L/(J_e*lambda1))``).  Both estimates stay
    inside their projection bounds [0.3, 2.0] x nominal at every sample.
    """
    scenario = load_scenario(
        "model_experiment_adapt_modified", overrides={"adaptation": {"ct.law": law, "max.law": law}}
    )
    out = simulate(
        scenario,
        n=TRUTH_CT.size,
        truth={"ct": TRUTH_CT, "max_flow": TRUTH_MAX},
        seeds=[7] * TRUTH_CT.size,
        record=("adaptation/estimates",),
    )
    t, last = out.t, out.t >= out.t[-1] - 5.0
    for i in range(TRUTH_CT.size):
        for name, truth, nominal in (
            ("ct_hat", TRUTH_CT[i], 1.0),
            ("max_hat_kg_s", TRUTH_MAX[i], 0.18),
        ):
            est = out["adaptation/estimates"][name][:, i]
            assert np.all(est >= 0.3 * nominal - 1e-12) and np.all(est <= 2.0 * nominal + 1e-12)
            assert convergence(t, est, truth, band=0.10)["time_s"] <= 4.0, (name, i)
            assert np.mean(est[last]) / truth == pytest.approx(1.0, abs=0.03), (name, i)


def test_modified_laws_beat_original_at_high_gain():
    """Both laws at 3x the default gains, 3 Hz, 50 % errors: the modified laws do better.

    Section 5.3 and Fig. 13: the modified laws are smoother, "especially for
    C_t".  The original C_t regressor ``wdot_des - lambda1*S1 + T_L/J_e`` swings
    by +/-100 % at 3 Hz (``A*Omega = 197 rad/s^2`` against ``T_L/J_e = 193``)
    and correlates with the 3 Hz part of S1; the modified one is constant.
    Measured (seed 1): C_t estimate standard deviation after 5 s, 0.55 % of
    truth against 0.81 %; tracking RMS 5.9 against 11.3 rpm.  The test asks
    for a smaller standard deviation and at most 70 % of the original's RMS.
    """
    results = {}
    for law in ("original", "modified"):
        scenario = load_scenario(
            "model_experiment_adapt_modified",
            overrides={
                "speed_reference": {"frequency_hz": 3.0},
                "adaptation": {
                    "ct.gain": 1.5e-3,
                    "max.gain": 7500.0,
                    "ct.law": law,
                    "max.law": law,
                },
            },
        )
        out = simulate(scenario)
        m = out.t >= 5.0
        results[law] = (
            np.std(out["adaptation/estimates"]["ct_hat"][m]) / 1.5,
            tracking_error(out.t, out.speed, out.speed_des, 5.0)["rms_rpm"],
        )
    assert results["modified"][0] < results["original"][0]
    assert results["modified"][1] <= 0.7 * results["original"][1]


ROBUST = cfg.config_dir() / "modes" / "robust.yaml"
SEEDS = (1, 2, 3, 4, 5)


def _teststand(name, robust=False, controller=None, seeds=SEEDS):
    """RMS and peak [rpm] after the settling time, per seed, on the test-stand engine."""
    rms, peak = [], []
    for seed in seeds:
        extra = [ROBUST] if robust else []
        sc = load_scenario(name, *extra, overrides={"engine_plant": {"seed": seed}})
        out = simulate(sc, controller=controller)
        err = tracking_error(out.t, out.speed, out.speed_des, sc.settle_time)
        rms.append(err["rms_rpm"])
        peak.append(err["peak_rpm"])
    return np.array(rms), np.array(peak)


@pytest.mark.parametrize("robust", [False, True])
def test_1hz_within_20_rpm_on_the_test_stand(robust):
    """Section 6: "tracking errors less than 20 rpm" -- at 1 Hz, on an engine the controller
    does not know (J 0.38 against 0.35 kg m^2, torque 6-13 % above its map, its own delays):
    the paper's controller with its modified adaptation keeps the peak error of a +/-100 rpm
    sine under 20 rpm on every seed (measured 9-11 rpm), and so do the robust additions
    (5.8-7.3)."""
    _, peak = _teststand("fig09_experiment_1hz", robust)
    assert np.all(peak < 20.0), peak


@pytest.mark.parametrize("name", ["fig10_experiment_2hz", "fig11_experiment_3hz"])
def test_robust_additions_at_2_and_3hz_on_the_test_stand(name):
    """2 and 3 Hz, +/-100 rpm on the test stand: the robust additions hold the RMS under 10 rpm.

    The paper's laws leave the inertia error uncorrected: an acceleration
    torque error of (0.38 - 0.35) * A * Omega, 0.03 * 10.5 * 18.8 = 5.9 N m at
    3 Hz, which the loop (lambda1 = 10 1/s behind a 50 ms delay) passes as
    12-14 rpm RMS (measured 11.4-12.0 at 2 Hz, 13.5-14.0 at 3 Hz over 5 seeds);
    the inertia and advance estimates and the direction-dependent advance
    remove most of it (measured 4.1-5.1 at 2 Hz and 4.5-5.2 at 3 Hz).  Asserted: robust RMS
    <= 10 rpm on every seed (the issue's 3 Hz target), the paper's RMS at least
    1.5 x the robust one on the median.
    """
    paper, _ = _teststand(name, False)
    robust, _ = _teststand(name, True)
    assert np.all(robust <= 10.0), robust
    assert np.median(paper) >= 1.5 * np.median(robust), (paper, robust)


@pytest.mark.parametrize("name", ["fig10_experiment_2hz", "fig11_experiment_3hz"])
def test_2_and_3hz_within_20_rpm_on_20_seeds_with_the_robust_additions(name):
    """Section 6's 20 rpm at 2 and 3 Hz +/-100 rpm, against the test stand, with the robust
    additions: every one of 20 seeds (sensor noise draws) under 20 rpm of peak after the 1 s
    settling time (measured 11.1-14.1 rpm at 2 Hz, 11.7-15.6 at 3 Hz; the paper's laws
    22-25 and 27-31 rpm, README)."""
    _, peak = _teststand(name, True, seeds=range(1, 21))
    assert np.all(peak < 20.0), peak


def _harmonic_fit(out, frequency, start):
    """A function giving the amplitudes of a signal's first two harmonics of ``frequency``
    from ``start`` [s] on."""
    t = out.t
    m = t >= start
    w = 2.0 * np.pi * frequency * t[m]
    basis = np.array([np.ones_like(w), np.sin(w), np.cos(w), np.sin(2 * w), np.cos(2 * w)]).T

    def fit(signal):
        c, *_ = np.linalg.lstsq(basis, np.asarray(signal, float)[m], rcond=None)
        return math.hypot(c[1], c[2]), math.hypot(c[3], c[4])

    return fit


def test_direction_dependent_advance_demands_the_larger_torque():
    """With ``air_path_lead`` L the map is asked for the air mass of the larger of the desired
    torques at ``t_adv + L/2`` and ``t_adv - L/2``; the published torque (what the engine is to
    make, the identification's and the adaptation's input) stays the single advance's.

    Preview ``wdot_des(t + s) = 1000*s`` rad/s^2 (a rising acceleration, jerk 1000 rad/s^3), at
    3000 rpm and S1 = 0: ``t_adv`` = 10 ms + 4*pi/314.16 + 18 ms = 68 ms, so the single advance
    reads 68 rad/s^2 and the demand the later of the two, 68 + 1000*0.01 = 78 rad/s^2 (L 20 ms):
    ``T = 0.35*a + 67.7``, 91.5 against 95.0 N m.  A falling acceleration takes the earlier one.
    """
    maps = EngineMaps.from_file(cfg.default_maps_file())
    w = rpm_to_rad_s(3000.0)
    offsets = [0.0, 0.24]
    for slope, demand_accel in ((1000.0, 78.0), (-1000.0, -58.0)):
        preview = Table1D(offsets, [slope * s for s in offsets])
        out = {}
        for lead in (0.0, 0.02):
            surface = SpeedSurface(maps, air_path_lead=lead, filter_reference=False)
            out[lead] = surface.update(w, w, 0.0, 1.0, preview=preview)
        single = 0.35 * (slope * 0.068) + 67.7
        assert out[0.0]["torque_des_nm"] == pytest.approx(single, rel=1e-9)
        assert out[0.02]["torque_des_nm"] == pytest.approx(single, rel=1e-9)
        demand = 0.35 * demand_accel + 67.7
        assert out[0.02]["mass_des_kg"] == pytest.approx(
            maps.on(ops.SCALAR).mass_for_torque(w, demand), rel=1e-9
        )
        assert out[0.02]["mass_des_kg"] > out[0.0]["mass_des_kg"]


def test_direction_dependent_advance_takes_out_the_second_harmonic():
    """The test stand's torque follows a rising charge on the fuel path and a falling one on the
    air path (``min(fuel, air/AFR)``), about 31 ms apart at 3000 rpm (``python -m
    throttle_core.teststand``: 50.6 against 18.9 ms).  The minimum of two copies of a sine
    ``delta`` apart has a second harmonic of ``(4/(3*pi))*sin(Omega*delta/2)`` of its swing:
    at 3 Hz, ``0.424 * sin(18.85 * 0.0155) * 73 N m = 9.0 N m``; measured 10.9 N m in the engine's
    torque with one advance (the map's curvature adds to it), asserted within 0.8-1.5 x of the
    estimate.  With ``air_path_lead_s`` 25 ms (the robust mode's is 20) the demand is the larger of
    the two: the torque's second harmonic falls to half (measured 5.4 N m) and the speed
    error's from 7.1 to 3.5 rpm (seed 1); asserted at most 0.6 x each."""
    torque, speed = {}, {}
    for lead in (0.0, 0.025):
        sc = load_scenario(
            "fig11_experiment_3hz",
            ROBUST,
            overrides={"speed_surface": {"robust.air_path_lead_s": lead}},
        )
        out = simulate(sc)
        fit = _harmonic_fit(out, 3.0, 3.0)
        swing, torque[lead] = fit(out["engine/ground_truth"]["torque_delayed_nm"])
        speed[lead] = fit((out.speed - out.speed_des) * 60.0 / (2.0 * np.pi))[1]
        if lead == 0.0:
            estimate = 4.0 / (3.0 * math.pi) * math.sin(2 * math.pi * 3.0 * 0.0155) * swing
            assert 0.8 * estimate <= torque[lead] <= 1.5 * estimate, (torque, estimate)
    assert torque[0.025] <= 0.6 * torque[0.0], torque
    assert speed[0.025] <= 0.6 * speed[0.0], speed


def _delay_loop(true_delay, seconds=10.0):
    """The speed surface against an engine that is a pure delay and the inertia: ``J*dw/dt =
    T_des(t - true_delay) - T_L`` (J, T_L the surface's 0.35 kg m^2 and 67.7 N m; the speed
    through the sensor's 20 ms filter), a 3 Hz +/-100 rpm sine; the advance estimate on
    (``gamma_t`` 1), the inertia estimate off.  Returns the advance offsets, one per sample."""
    maps = EngineMaps.from_file(cfg.default_maps_file())
    h = 0.012
    # the Euler step below puts the torque of sample k into the speed of sample k+1: one more
    # sample between the demand and the acceleration the surface sees, its ``t_lag``
    surface = SpeedSurface(maps, advance="extrapolate", advance_gain=1.0, ident_lag=h)
    sine = Sine(rpm_to_rad_s(3000.0), rpm_to_rad_s(100.0), 3.0, 0.5)
    speed_filter = FirstOrderFilter(0.02, h)
    whole, frac = divmod(true_delay / h, 1.0)
    whole = int(whole)
    torques = [67.7] * (whole + 2)
    w = rpm_to_rad_s(3000.0)
    offsets = []
    for k in range(int(seconds / h)):
        w_des, a_des = sine.sample(k * h)
        out = surface.update(speed_filter.update(w), w_des, a_des, 1.0)
        torques.append(float(out["torque_des_nm"]))
        late = (1.0 - frac) * torques[-1 - whole] + frac * torques[-2 - whole]
        w += h * (late - 67.7) / 0.35
        offsets.append(float(surface.advance_offset))
    return offsets


def test_advance_estimate_finds_the_loop_delay():
    """The advance estimate settles on the loop's delay: against an engine whose torque comes
    ``t_adv + d`` after the demand, the offset goes to ``d``.  At 3000 rpm the modelled
    ``t_adv`` is 10 ms + 4*pi/314.16 + 18 ms = 68 ms; engines of 58, 68 and 78 ms.  Asserted:
    the mean offset of the last 3 s within 1.5 ms of -10, 0 and +10 ms (measured -10.0, +0.1,
    +9.8), and it stays within 1.5 ms of its mean there (the equation error is noise-free
    here; it wanders by +/-0.6 ms)."""
    for d in (-0.01, 0.0, 0.01):
        tail = np.array(_delay_loop(0.068 + d)[-250:])
        assert abs(tail.mean() - d) <= 0.0015, (d, tail.mean())
        assert np.ptp(tail) <= 0.003, (d, tail.min(), tail.max())


def test_advance_estimate_follows_the_test_stands_fuel_latency():
    """On the test stand the ECU's fuel latency moves the fuel path only (``plant.fuel_delay_s``
    10 ms nominal), so the mean of the two torque paths, where the fundamental's phase is, moves
    half as far: about +5 ms for latency 20 ms and -5 ms for 0.  The robust mode's advance
    estimate (3 Hz, seed 1) settles at +4.5 and -4.0 ms of the nominal's (measured: mean offsets
    of the last 5 s); asserted 3-7 ms each way.  With it the delay +10 ms cell keeps its peak
    under 20 rpm on seeds 1-3 (measured 14.1, 15.1, 13.8 rpm; with the estimate off
    22.4-23.6) and halves the RMS on the median (measured 5.8 against 10.5 rpm)."""

    def run(latency, gain, seed=1):
        sc = load_scenario(
            "fig11_experiment_3hz",
            ROBUST,
            overrides={
                "engine_plant": {"plant.fuel_delay_s": latency, "seed": seed, "duration_s": 15.0},
                "speed_surface": {"robust.advance_gain": gain},
                "analysis": {"settle_time_s": 5.0},
            },
        )
        out = simulate(sc)
        m = out.t >= 10.0
        offset = np.mean(out["speed_surface/state"]["advance_s"][m])
        err = tracking_error(out.t, out.speed, out.speed_des, 5.0)
        return offset, err["rms_rpm"], err["peak_rpm"]

    nominal = run(0.01, 1.0)[0]
    assert 0.003 <= run(0.02, 1.0)[0] - nominal <= 0.007
    assert 0.003 <= nominal - run(0.0, 1.0)[0] <= 0.007
    on = [run(0.02, 1.0, seed) for seed in (1, 2, 3)]
    off = [run(0.02, 0.0, seed) for seed in (1, 2, 3)]
    assert all(peak < 20.0 for _, _, peak in on), on
    assert np.median([r for _, r, _ in on]) <= 0.7 * np.median([r for _, r, _ in off]), (on, off)


def test_step_loss_monitor_holds_j_plus_30_at_3hz_for_a_minute():
    """J_e 30 % high (0.455 kg m^2), 3 Hz +/-100 rpm, 60 s, seed 4 (the worst of 1-4).  The
    torque the sine asks for takes the plate at up to the stepper's 900 deg/s (12 steps of 0.9
    deg a sample), beyond the test stand's pull-out of 720 (8.64 deg a sample): a 12-step move
    loses floor(0.5 * (10.8 - 8.64) / 0.9) = 1 step, an 11-step one floor(0.63 / 0.9) = 0.
    Without the monitor the lost steps pile up (measured: the plate 27.8 deg below the count in
    the last 5 s, the MAX estimate halved to take them up, a 66.1 rpm peak); with it the first
    loss takes the stepper to 825 deg/s, after which none is lost (measured: 1.8 deg, peak 16.6
    rpm).  Asserted: peak under 20 rpm and at most 3 steps of gap with it; without, a gap of
    15 deg or more and twice the peak; the actuator's diagnostics name the rate."""
    out, cores = {}, {}
    for tolerance in (0.675, 0.0):
        sc = load_scenario(
            "fig11_experiment_3hz",
            ROBUST,
            overrides={
                "engine_plant": {"plant.inertia_kg_m2": 0.455, "seed": 4, "duration_s": 60.0},
                "manifold_surface": {"step_loss.tolerance_deg": tolerance},
                "analysis": {"settle_time_s": 5.0},
            },
        )
        run = simulate(sc, configure=lambda c, t=tolerance: cores.__setitem__(t, c))
        truth = run["engine/ground_truth"]
        last = run.t >= 55.0
        gap = np.degrees(np.mean(truth["command_rad"][last] - truth["plate_rad"][last]))
        peak = tracking_error(run.t, run.speed, run.speed_des, 5.0)["peak_rpm"]
        out[tolerance] = (peak, gap)
    (peak_on, gap_on), (peak_off, gap_off) = out[0.675], out[0.0]
    assert peak_on < 20.0 and gap_on <= 3 * 0.9, out
    assert gap_off >= 15.0 and peak_off >= 2.0 * peak_on, out
    actuator = cores[0.675]["manifold_surface"]
    assert math.degrees(actuator.step_loss.rate) == pytest.approx(825.0)
    assert "stepper slowed to 825 deg/s" in actuator.health.message, actuator.health.message
    assert cores[0.0]["manifold_surface"].step_loss.steps == 12


def _bands(frequency, seconds=2.0, amplitude_rpm=100.0):
    """The speed surface's reference band, sample by sample, for the paper's sine (0.5 s
    ramp-in) of ``frequency`` about 3000 rpm."""
    surface = SpeedSurface(EngineMaps.from_file(cfg.default_maps_file()))
    sine = Sine(rpm_to_rad_s(3000.0), rpm_to_rad_s(amplitude_rpm), frequency, 0.5)
    h = surface.sample_period
    return [surface._reference_band(float(sine.sample(k * h)[1])) for k in range(int(seconds / h))]


def test_reference_band_waits_for_a_settled_estimate():
    """The band changes only after 0.25 s (21 samples) on the other side of 4.5 Hz.

    Over the first period the 1 s means of ``jerk^2`` and ``accel^2`` are short sums that
    flicker across the limit: a 5 Hz sine's estimate dips below 4.5 Hz for single samples while
    its ramp-in runs (7 samples between 0.13 and 0.42 s), which with no wait let the inertia
    estimate learn there, where its phase misleads.  Asserted: 5 Hz is never ``slow`` and is
    ``fast`` within 1 s; 3 Hz is never ``fast`` and is ``slow`` within 1 s; nothing changes
    before 21 samples have been seen.
    """
    fast = _bands(5.0, amplitude_rpm=50.0)
    slow = _bands(3.0)
    assert "slow" not in fast and fast.index("fast") <= 83, fast
    assert "fast" not in slow and slow.index("slow") <= 83, slow
    assert set(fast[:21]) == {"unknown"} and set(slow[:21]) == {"unknown"}


def test_5hz_keeps_the_model_inertia_and_drops_the_lead():
    """5 Hz +/-50 rpm on the test stand with the robust additions: above the 4.5 Hz band the
    inertia estimate never learns, so ``J_hat/Ct_hat`` stays the model's 0.35 kg m^2 to
    rounding, and the air-path lead is dropped once the band turns ``fast`` (within 1 s), so
    the peak after 5 s is that of ``air_path_lead_s: 0`` within 0.5 rpm + 5 % (the two runs
    differ in their first second only; measured 28.3 against 26.8 rpm)."""
    peaks = {}
    for lead in (0.02, 0.0):
        sc = load_scenario(
            "fig11_experiment_3hz",
            ROBUST,
            overrides={
                "speed_reference": {"frequency_hz": 5.0, "amplitude_rpm": 50.0},
                "engine_plant": {"duration_s": 10.0},
                "speed_surface": {"robust.air_path_lead_s": lead},
            },
        )
        out = simulate(sc)
        # the surface of sample k used the estimate of sample k-1
        ratio = (
            out["speed_surface/state"]["inertia_hat_kg_m2"][1:]
            / out["adaptation/estimates"]["ct_hat"][:-1]
        )
        np.testing.assert_allclose(ratio, 0.35, rtol=1e-9)
        peaks[lead] = tracking_error(out.t, out.speed, out.speed_des, 5.0)["peak_rpm"]
    assert abs(peaks[0.02] - peaks[0.0]) <= 0.5 + 0.05 * peaks[0.0], peaks


def test_sliding_beats_the_fair_pi_at_3hz():
    """3 Hz on the test stand: the sliding controller (robust additions) has at most a third of
    the RMS of the fair PI -- static-map feedforward of the reference's inertia and load torque
    through a 90 ms advance, anti-windup, gains from tools/calibrate_teststand.py -- side by side
    on the same seeds (measured 4.5-5.2 against 29.4 rpm).  The PI's crossover is held to a few
    rad/s by the delay, below 3 Hz = 18.8 rad/s, so it follows on the feedforward alone, open
    loop on a wrong model."""
    sliding, _ = _teststand("fig11_experiment_3hz", True, seeds=(1, 2, 3))
    pi, _ = _teststand("fig11_experiment_3hz", False, controller="pi", seeds=(1, 2, 3))
    assert np.all(sliding * 3.0 <= pi), (sliding, pi)


def test_batch_equals_single_runs():
    """A batch of draws gives, draw by draw, the same signals as each draw run alone."""
    scenario = load_scenario(
        "model_experiment_3hz", overrides={"engine_plant": {"duration_s": 1.0}}
    )
    truth = {"ct": np.array([0.8, 1.2]), "max_flow": np.array([0.2, 0.16])}
    batch = simulate(scenario, n=2, truth=truth, seeds=[3, 9])
    for i, seed in enumerate((3, 9)):
        single = simulate(
            scenario, n=1, truth={k: v[i : i + 1] for k, v in truth.items()}, seeds=[seed]
        )
        for topic, name in (
            ("engine/ground_truth", "speed_rad_s"),
            ("throttle/command", "plate_rad"),
            S1,
            ("manifold_surface/state", "s2_kg"),
        ):
            np.testing.assert_allclose(
                batch[topic][name][:, i], single[topic][name][:, 0], rtol=0, atol=1e-12
            )


def test_scale_invariant_ct_rate_is_the_paper_rate_times_the_squared_ratio():
    """``ct.scale_invariant`` multiplies eq (39)'s rate by ``(Ct_hat/Ct_nominal)^2``: at
    ``Ct_hat`` 0.5 one sample moves the estimate a quarter as far as the paper's law, at the
    nominal 1.0 exactly as far; the paper's step is ``h*beta1*S1/Ct_hat`` with ``beta1 =
    a1*T_L/J_e`` (5e-4 * 67.7 / 0.35 = 0.0967), 0.012 * 0.0967 * 1 / 0.5 = 2.32e-3."""
    steps = {}
    for invariant in (False, True):
        for start in (0.5, 1.0):
            est = CtAdaptation(law="modified", scale_invariant=invariant)
            est.reset(start)
            steps[(invariant, start)] = est.update(1.0, 67.7) - start
    paper = 0.012 * 5e-4 * 67.7 / 0.35 / 0.5
    assert steps[(False, 0.5)] == pytest.approx(paper, rel=1e-12)
    assert steps[(True, 0.5)] == pytest.approx(0.25 * paper, rel=1e-12)
    assert steps[(True, 1.0)] == pytest.approx(steps[(False, 1.0)], rel=1e-12)


@pytest.mark.parametrize("robust", [False, True])
def test_ct_50_percent_low_at_1hz_on_the_test_stand(robust):
    """C_t 50 % low on the test stand, 1 Hz +/-100 rpm, 20 s: with the scale-invariant rate
    (``config/modes/robust.yaml``) the peak error after 5 s stays under 20 rpm, with the robust
    additions and with the paper's speed law alike (measured 6.4-8.1 rpm over seeds 1-3 with
    the robust additions).  Without it the estimate's loop runs at ``sqrt(beta1*T_L/J)/Ct_hat``,
    twice the nominal 4.2 rad/s, and with the inertia estimate beside it rings up within 20 s
    (measured 330-348 rpm over seeds 1-3): asserted at least 3 x the error with the option."""
    peaks = {}
    for invariant in (False, True):
        extra = [ROBUST] if robust else []
        overrides = {
            "engine_plant": {"plant.ct": 0.5, "duration_s": 20.0},
            "speed_reference": {"frequency_hz": 1.0},
            "adaptation": {"ct.scale_invariant": invariant},
        }
        sc = load_scenario("fig11_experiment_3hz", *extra, overrides=overrides)
        out = simulate(sc)
        peaks[invariant] = tracking_error(out.t, out.speed, out.speed_des, 5.0)["peak_rpm"]
    assert peaks[True] < 20.0, peaks
    if robust:
        assert peaks[False] >= 3.0 * peaks[True], peaks


def test_full_load_torque_bounds_what_any_controller_can_follow():
    """The test stand's full-load torque at 3000 rpm against the sine's torque demand.

    Demand at 3 Hz +/-100 rpm: ``J*A*Omega + T_L + c*w`` = 0.38 * 10.47 * 18.85 + 67.7 +
    0.01 * 314.2 = 145.8 N m.  The engine's net torque (work and losses both scale with C_t)
    is linear in C_t: 50 % low gives half the nominal 254 N m, 127 N m, below the demand, so
    that robustness cell is out of any controller's reach; at 2 Hz (120.8 N m) it is not.
    """
    w = rpm_to_rad_s(3000.0)
    nominal = TestStandEngine().full_load_torque(w)
    low = TestStandEngine(ct=0.5).full_load_torque(w)
    assert low == pytest.approx(0.5 * nominal, rel=1e-9)
    demand = {f: 0.38 * rpm_to_rad_s(100.0) * 2 * np.pi * f + 67.7 + 0.01 * w for f in (2, 3)}
    assert demand[3] == pytest.approx(145.8, abs=0.1)
    assert demand[2] < low < demand[3] < nominal
