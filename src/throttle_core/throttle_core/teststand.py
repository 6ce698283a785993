"""The test-stand engine: a 3.8 L V6 on a dynamometer, built from physics, not from the maps.

The paper's experiments (Figs 9-14) ran on a real engine that the
controller's look-up tables only approximate.  This module is the plant for
those scenarios (``engine: teststand``).  It shares no table with the
controller: each part is its own physical form, with its own numbers, and
the controller is not told any of them.

* **Throttle**: isentropic flow through the plate's open area with choking
  (Heywood, "Internal Combustion Engine Fundamentals", 1988, sec. 7.6 and
  App. C): ``mdot = Cd*A(alpha)*p_a/sqrt(R*T_a)*Psi(p_m/p_a)``, ``Psi`` the
  compressible-orifice function, constant below the critical ratio 0.528;
  ``A(alpha) = pi*D^2/4*(1 - cos(alpha)/cos(alpha_0)) + A_leak`` (the plate's
  projected opening), bore 40 mm (sized so wide open passes about the 0.18
  kg/s the controller's ``MAX`` says), a bypass leak of 3 mm^2.  The
  controller's model is ``MAX*TC(alpha)*PRI(p_m/p_a)`` with Cho and Hedrick's
  forms.
* **Manifold**: 5.5 L (the controller assumes 5.0 L), filling and emptying
  with energy balance: the air enters at 298 K, heat goes to walls at 320 K
  (``hA`` = 15 W/K), so the manifold runs warmer than the controller's 300 K
  and its temperature moves with the flow (adiabatic filling).
* **Cylinders**: speed density with its own volumetric efficiency,
  ``eta_v = (0.70 + 0.20*x*exp(1 - x))*(1 - 0.04*(p_a/p_m - 1))``,
  ``x = N/4500 rpm`` (a peak near 4500 rpm, residual gas at part load;
  Heywood sec. 6.2), not the maps' curve.
* **Torque, event by event**: at each intake-valve closing (every 120 deg
  of crank for a V6) the trapped charge is ``eta_v*V_d/6*p_m/(R*T_m)``; it
  burns the fuel the injector gave it, which the ECU scheduled 480 deg of
  crank earlier (closed-valve port injection) from its air estimate
  ``fuel_delay`` seconds before that (``plant.fuel_delay_s``: the injector
  and ECU latency): a rising air charge runs lean for a moment (fuel-limited
  torque), a falling one rich (air-limited).  The work ``eta_i*Q_LHV*m_fuel``
  (``eta_i`` 0.36 at 3000 rpm, falling off speed and at part load; Q_LHV 44
  MJ/kg, AFR 14.7) acts over the 120 deg sector that starts 190 deg after
  intake-valve closing (mid power stroke), with the firing pulsation on
  top.  The air-to-torque delay thus arises from the cycle itself: about
  19 ms on the air path and 50 ms on the fuel path at 3000 rpm, against the
  controller's ``t_d = 10 ms + 4*pi/w`` (50 ms).  Pumping against an exhaust
  back pressure that rises with the flow, and friction from its own FMEP fit,
  ``(1.05 + 0.10*N + 0.06*N^2)`` bar, N in 1000 rpm (the maps use Heywood's
  eq. 13.15 coefficients).
* **Dynamometer**: the engine (0.16 kg m^2, crank and flywheel) coupled to
  the dynamometer's rotor by a shaft of 4000 N m/rad (damping ratio 0.1, a
  torsional mode near 30 Hz); the total inertia is ``plant.inertia_kg_m2``
  (the experiment scenarios use 0.38 kg m^2, the controller assumes 0.35).
  The absorber follows its torque set point (``load.*``) with a 40 ms lag, as
  an eddy-current absorber under its own load controller does.
* **Speed sensor**: a 60-tooth flywheel; the ECU times the last two teeth
  before each sample with a 2 MHz timer.  The teeth carry machining errors
  and each edge electrical jitter, sized so that the reading's spread is
  ``teststand.speed_noise_rpm`` peak (about 3 sigma) at 3000 rpm: the
  paper's "noise level of the speed sensor", 20 rpm.  The reading is the
  instantaneous speed over 12 deg, firing ripple and shaft mode included.
* **Pressure sensor**: the firing pulsation (``teststand.pressure_ripple_pct``,
  2 % of the pressure, at three times the crank frequency: sampled every
  12 ms, 150 Hz at 3000 rpm reads as 17 Hz) on top of the Gaussian noise; **temperature
  sensor**: a thermistor with a 1 s lag, so the gas-law air mass the
  controller computes is off while the manifold temperature moves.
* **Stepper**: asked to move faster than ``teststand.step_loss_rate_deg_s``
  in a sample, it loses half of the steps beyond that; the plate then lags
  the step count until it is driven against a stop, which re-homes it (a
  command of the closed stop always closes the plate: the driver overdrives
  into the stop).

``teststand.model_error_seed`` (not 0) scatters the volumetric efficiency
(2 % sigma), the friction (5 %) and the indicated efficiency (2 %), as
between two engines of one type.  :func:`model_error_report` measures, at the
operating points, how far the controller's tables and delay law are from
this engine.  One engine (Python floats) only: batches run one engine per
process (:mod:`benchmarks.robustness`).
"""

from __future__ import annotations

import bisect
import math
from collections import deque

import numpy as np

from . import ops
from .config import default_maps_file
from .maps import EngineMaps
from .plant import DelayLine, LoadProfile, rk4_step
from .report import table
from .sensors import measure as gaussian_measure
from .units import P_STANDARD, R_AIR, deg_to_rad, rad_s_to_rpm, rpm_to_rad_s
from .schemas import SAMPLE_PERIOD_S

GAMMA = 1.4
CV = R_AIR / (GAMMA - 1.0)
CP = GAMMA * CV
#: Critical pressure ratio of isentropic flow, (2/(g+1))^(g/(g-1)) = 0.528.
CRITICAL_RATIO = (2.0 / (GAMMA + 1.0)) ** (GAMMA / (GAMMA - 1.0))
#: Psi at and below the critical ratio: sqrt(g)*(2/(g+1))^((g+1)/(2(g-1))) = 0.685.
PSI_CHOKED = math.sqrt(GAMMA) * (2.0 / (GAMMA + 1.0)) ** ((GAMMA + 1.0) / (2.0 * (GAMMA - 1.0)))

EVENT = 4.0 * math.pi / 6.0  # crank angle between intake-valve closings of a V6 [rad]
INJECTION_LEAD = deg_to_rad(480.0)  # injection scheduled this long before IVC
TORQUE_OFFSET = deg_to_rad(190.0)  # an event's torque sector starts this long after IVC
TOOTH = 2.0 * math.pi / 60.0  # 60-tooth flywheel
TIMER_S = 0.5e-6  # 2 MHz capture timer


class TestStandSpec:
    """The test stand's physical constants (SI); see the module docstring for the sources."""

    __test__ = False  # not a pytest test class

    def __init__(self, scatter_seed: int = 0):
        self.p_ambient = P_STANDARD
        self.t_ambient = 298.0
        self.t_wall = 320.0
        self.heat_transfer_w_k = 15.0
        self.bore = 0.040
        self.closed = deg_to_rad(0.926)
        self.discharge = 0.75
        self.leak_area = 3.0e-6
        self.volume = 5.5e-3
        self.displacement = 3.8e-3
        self.q_lhv = 44.0e6
        self.afr = 14.7
        self.back_pressure_pa = 8000.0  # exhaust back pressure at 0.1 kg/s (quadratic in flow)
        self.engine_inertia = 0.16
        self.shaft_stiffness = 4000.0
        self.shaft_damping_ratio = 0.1
        self.absorber_lag_s = 0.04
        self.dyno_viscous = 0.01
        self.torque_ripple = 0.8
        self.pressure_ripple = 0.02
        self.temperature_sensor_lag_s = 1.0
        self.eta_v_scale = 1.0
        self.friction_scale = 1.0
        self.eta_i_scale = 1.0
        if scatter_seed:
            rng = np.random.default_rng(scatter_seed)
            self.eta_v_scale = float(1.0 + 0.02 * rng.standard_normal())
            self.friction_scale = float(1.0 + 0.05 * rng.standard_normal())
            self.eta_i_scale = float(1.0 + 0.02 * rng.standard_normal())


class TestStandEngine:
    """The V6 on its dynamometer (module docstring); the plant's interface of ``EnginePlant``.

    Parameters (SI) as :class:`throttle_core.plant.EnginePlant`'s, read as
    the test stand's truth: ``ct`` scales its torque, ``max_flow`` its
    throttle flow (relative to 0.18 kg/s), ``inertia`` is engine plus
    dynamometer, ``fuel_delay`` the ECU's fuel latency; ``delay_cycles`` has
    no meaning here (the delay comes from the cycle) and must be left at its
    default.  Beside them: ``speed_noise_rpm``, ``step_loss_rate`` [rad/s],
    ``scatter_seed`` and ``seed`` (the sensors' random edges).
    """

    __test__ = False  # not a pytest test class

    def __init__(
        self,
        *,
        ct=1.0,
        max_flow=0.18,
        inertia=0.38,
        fuel_delay=0.01,
        delay_cycles=1.0,
        load: LoadProfile | None = None,
        sample_period=SAMPLE_PERIOD_S,
        substeps=6,
        plate_rate=math.radians(900.0),
        plate_range=(math.radians(0.926), math.radians(79.56)),
        speed_noise_rpm=20.0,
        step_loss_rate=math.radians(720.0),
        pressure_ripple=0.02,
        scatter_seed=0,
        seed=1,
        n=None,
    ):
        if n is not None:
            raise ValueError("the test-stand engine simulates one engine (n=None)")
        self.xp = ops.SCALAR
        self.spec = s = TestStandSpec(scatter_seed)
        s.pressure_ripple = float(pressure_ripple)
        self.ct = float(ct)
        self.flow_scale = float(max_flow) / 0.18
        self.inertia = float(inertia)
        if self.inertia <= s.engine_inertia + 0.01:
            raise ValueError(
                f"test stand inertia {self.inertia} kg m^2 must exceed the engine's own "
                f"{s.engine_inertia} kg m^2 by the dynamometer's"
            )
        self.dyno_inertia = self.inertia - s.engine_inertia
        reduced = s.engine_inertia * self.dyno_inertia / self.inertia
        self.shaft_damping = 2.0 * s.shaft_damping_ratio * math.sqrt(s.shaft_stiffness * reduced)
        self.fuel_delay = float(fuel_delay)
        self.load = load if load is not None else LoadProfile()
        self.sample_period = float(sample_period)
        self.substeps = int(substeps)
        self.dt = self.sample_period / self.substeps
        self.plate_rate = float(plate_rate)
        self.plate_range = (float(plate_range[0]), float(plate_range[1]))
        self.step_loss_rate = float(step_loss_rate)
        self.step_rad = math.radians(0.9)
        # speed sensor: a tooth pattern of this flywheel, edge jitter per reading
        rpm_sigma = float(speed_noise_rpm) / 3.0
        rel = rpm_sigma / 3000.0 / math.sqrt(2.0)  # half from the teeth, half from the edges
        flywheel = np.random.default_rng(9173 + int(scatter_seed))
        self.tooth_error = (flywheel.standard_normal(60) * rel * 2.0 * TOOTH / 2.0).tolist()
        self.edge_sigma_s = rel * (2.0 * TOOTH / rpm_to_rad_s(3000.0)) / math.sqrt(2.0)
        self._edges = np.random.default_rng(int(seed) + 7_000_003)
        self._edge_noise: list = []
        self.history = DelayLine(self.xp, self.dt)
        self.t = 0.0
        self.plate = self.plate_range[0]
        self.lost = 0.0
        self._last_command = None
        self.state = (0.0, 0.0, 0.0, 0.0, 0.0, 300.0, 0.0)
        self.temperature_sensor = 300.0
        self.fuel: deque = deque()  # (IVC angle, fuel mass) scheduled
        self.sectors: list = []  # [(start angle, indicated torque)] in crank order
        self.next_ivc = 0.0
        self.next_injection = 0.0
        self._crank: deque = deque(maxlen=64)  # (t, crank angle) of the last substeps

    @classmethod
    def from_params(cls, p: dict, **kwargs):
        """From ``engine_plant`` parameters and the plant's common keyword arguments."""
        return cls(
            speed_noise_rpm=p["teststand.speed_noise_rpm"],
            step_loss_rate=deg_to_rad(p["teststand.step_loss_rate_deg_s"]),
            pressure_ripple=0.01 * p["teststand.pressure_ripple_pct"],
            scatter_seed=p["teststand.model_error_seed"],
            seed=p["seed"],
            **kwargs,
        )

    # ------------------------------------------------------------ physics
    def open_area(self, plate):
        """Throttle open area [m^2]: the plate's projected opening plus the bypass leak."""
        s = self.spec
        plate = min(max(plate, s.closed), 0.5 * math.pi)
        area = 0.25 * math.pi * s.bore**2 * (1.0 - math.cos(plate) / math.cos(s.closed))
        return area + s.leak_area

    def throttle_flow(self, plate, pressure):
        """Isentropic flow through the throttle [kg/s], choked below the critical ratio."""
        s = self.spec
        r = min(max(pressure / s.p_ambient, 0.0), 1.0)
        if r <= CRITICAL_RATIO:
            psi = PSI_CHOKED
        else:
            flow = r ** (2.0 / GAMMA) - r ** ((GAMMA + 1.0) / GAMMA)
            psi = math.sqrt(max(2.0 * GAMMA / (GAMMA - 1.0) * flow, 0.0))
        return (
            self.flow_scale
            * s.discharge
            * self.open_area(plate)
            * s.p_ambient
            / math.sqrt(R_AIR * s.t_ambient)
            * psi
        )

    def volumetric_efficiency(self, speed, pressure):
        """``eta_v``: a peak near 4500 rpm, less at part load (residual gas)."""
        x = max(speed, 0.0) / rpm_to_rad_s(4500.0)
        part = 1.0 - 0.04 * (self.spec.p_ambient / max(pressure, 1000.0) - 1.0)
        return self.spec.eta_v_scale * (0.70 + 0.20 * x * math.exp(1.0 - x)) * part

    def charge(self, speed, pressure, temperature):
        """Air trapped in one cylinder at intake-valve closing [kg]."""
        eta = self.volumetric_efficiency(speed, pressure)
        return eta * self.spec.displacement / 6.0 * pressure / (R_AIR * temperature)

    def cylinder_flow(self, speed, pressure, temperature):
        """Mean air flow into the cylinders [kg/s]: one charge per 120 deg of crank."""
        return self.charge(speed, pressure, temperature) * max(speed, 0.0) / EVENT

    def indicated_efficiency(self, speed, pressure):
        """``eta_i``: 0.36 at 3000 rpm and full load, less off that speed and at part load."""
        n = rad_s_to_rpm(max(speed, 0.0))
        part = 1.0 - 0.06 * (1.0 - min(pressure / self.spec.p_ambient, 1.0))
        return self.spec.eta_i_scale * 0.36 * (1.0 - 0.08 * ((n - 3000.0) / 3000.0) ** 2) * part

    def event_torque(self, speed, pressure, fuel, air):
        """Mean indicated torque of one combustion over its 120 deg sector [N m]."""
        burned = min(fuel, air / self.spec.afr)
        work = self.indicated_efficiency(speed, pressure) * self.spec.q_lhv * burned
        return self.ct * work / EVENT

    def losses(self, speed, pressure, flow):
        """Pumping plus friction torque [N m] (both scale with ``ct``, as the torque does)."""
        s = self.spec
        back = s.p_ambient + s.back_pressure_pa * (flow / 0.1) ** 2
        pumping = (back - pressure) * s.displacement / (4.0 * math.pi)
        n = rad_s_to_rpm(max(speed, 0.0)) / 1000.0
        fmep = s.friction_scale * (1.05 + 0.10 * n + 0.06 * n * n) * 1e5
        friction = fmep * s.displacement / (4.0 * math.pi) * min(speed / 10.0, 1.0)
        return self.ct * (pumping + friction)

    def mean_torque(self, speed, pressure, temperature):
        """Net torque of the present manifold state in steady state (fuel matched) [N m]."""
        air = self.charge(speed, pressure, temperature)
        flow = air * speed / EVENT
        return self.event_torque(speed, pressure, air / self.spec.afr, air) - self.losses(
            speed, pressure, flow
        )

    def manifold_temperature(self, flow):
        """Steady manifold temperature [K] for a through-flow ``flow`` [kg/s]."""
        s = self.spec
        # mdot*cp*(T_a - T) + hA*(T_wall - T) = 0
        return (flow * CP * s.t_ambient + s.heat_transfer_w_k * s.t_wall) / (
            flow * CP + s.heat_transfer_w_k
        )

    def _sector_torque(self, angle):
        i = bisect.bisect_right(self._starts, angle) - 1
        if i < 0:
            return self.sectors[0][1]
        start, torque = self.sectors[i]
        phase = (angle - start) / EVENT
        return torque * (1.0 + self.spec.torque_ripple * math.sin(2.0 * math.pi * phase))

    def dynamics(self, t, x, u):
        """``dx/dt``, ``x = (crank angle, w_engine, w_dyno, shaft twist, m_a, T_m, T_absorber)``.

        ``u = (plate angle, absorber set point)``.
        """
        s = self.spec
        angle, w_e, w_d, twist, mass, temp, absorber = x
        plate, setpoint = u
        mass = max(mass, 1e-7)
        pressure = mass * R_AIR * temp / s.volume
        flow_in = self.throttle_flow(plate, pressure)
        flow_out = self.cylinder_flow(w_e, pressure, temp)
        torque = self._sector_torque(angle) - self.losses(w_e, pressure, flow_out)
        shaft = s.shaft_stiffness * twist + self.shaft_damping * (w_e - w_d)
        dmass = flow_in - flow_out
        # energy: d(m cv T)/dt = mdot_in cp T_a - mdot_out cp T + hA (T_wall - T)
        heat = s.heat_transfer_w_k * (s.t_wall - temp)
        dtemp = (flow_in * CP * s.t_ambient - flow_out * CP * temp + heat - CV * temp * dmass) / (
            mass * CV
        )
        return (
            w_e,
            (torque - shaft) / s.engine_inertia,
            (shaft - absorber - s.dyno_viscous * w_d) / self.dyno_inertia,
            w_e - w_d,
            dmass,
            dtemp,
            (setpoint - absorber) / s.absorber_lag_s,
        )

    # ------------------------------------------------------------- run
    def equilibrium(self, speed, load_torque):
        """(pressure, temperature, plate) holding ``speed`` [rad/s] against ``load_torque``."""
        temp = 305.0
        need = load_torque + self.spec.dyno_viscous * speed
        for _ in range(30):
            pressure = _bisect(
                lambda p: self.mean_torque(speed, p, temp),
                1000.0,
                self.spec.p_ambient * 0.999,
                need,
                iterations=60,
            )
            flow = self.cylinder_flow(speed, pressure, temp)
            new = self.manifold_temperature(flow)
            if abs(new - temp) < 1e-9:
                break
            temp = new
        plate = _bisect(
            lambda a: self.throttle_flow(a, pressure), *self.plate_range, flow, iterations=60
        )
        return pressure, temp, plate

    def full_load_torque(self, speed):
        """Net torque [N m] at ``speed`` [rad/s] with the plate at its widest, in steady state.

        The manifold pressure where the throttle's flow equals the cylinders' (bisection), at
        the temperature that flow gives: the most the engine can hold at that speed, whatever
        a controller does.
        """
        plate = self.plate_range[1]
        temp = 305.0
        for _ in range(30):
            # the cylinders' flow less the throttle's rises with the pressure: zero where they meet
            pressure = _bisect(
                lambda p: self.cylinder_flow(speed, p, temp) - self.throttle_flow(plate, p),
                1000.0,
                self.spec.p_ambient,
                0.0,
                iterations=60,
            )
            new = self.manifold_temperature(self.cylinder_flow(speed, pressure, temp))
            if abs(new - temp) < 1e-9:
                break
            temp = new
        return self.mean_torque(speed, pressure, temp)

    def reset(self, speed, t=0.0):
        """Start in equilibrium at ``speed`` [rad/s] against the load at time ``t``."""
        s = self.spec
        self.t = float(t)
        speed = float(speed)
        load = float(self.load(self.t, speed))
        pressure, temp, plate = self.equilibrium(speed, load)
        mass = pressure * s.volume / (R_AIR * temp)
        shaft = load + s.dyno_viscous * speed
        self.state = (0.0, speed, speed, shaft / s.shaft_stiffness, mass, temp, load)
        self.temperature_sensor = temp
        self.plate = plate
        self.lost = 0.0
        self._last_command = plate
        air = self.charge(speed, pressure, temp)
        fuel = air / s.afr
        self.history.fill(fuel)
        indicated = self.event_torque(speed, pressure, fuel, air)
        # the sectors of the events already trapped, and the fuel already scheduled
        first_ivc = EVENT
        self.sectors = [(first_ivc + TORQUE_OFFSET - k * EVENT, indicated) for k in range(4, 0, -1)]
        self._starts = [a for a, _ in self.sectors]
        self.fuel = deque((first_ivc + k * EVENT, fuel) for k in range(4))
        self.next_ivc = first_ivc
        self.next_injection = first_ivc + 4 * EVENT - INJECTION_LEAD
        self._crank.clear()
        self._crank.append((self.t - EVENT / max(speed, 1.0), -EVENT))
        self._crank.append((self.t, 0.0))

    def _events(self):
        """Injections and intake-valve closings the crank passed in the last step."""
        s = self.spec
        angle, w_e, _, _, mass, temp, _ = self.state
        pressure = mass * R_AIR * temp / s.volume
        while angle >= self.next_injection:
            ivc = self.next_injection + INJECTION_LEAD
            self.fuel.append((ivc, self.history.at(self.fuel_delay)))
            self.next_injection += EVENT
        while angle >= self.next_ivc:
            ivc, fuel = self.fuel.popleft() if self.fuel else (self.next_ivc, 0.0)
            air = self.charge(w_e, pressure, temp)
            self.sectors.append((ivc + TORQUE_OFFSET, self.event_torque(w_e, pressure, fuel, air)))
            if len(self.sectors) > 6:
                del self.sectors[0]
            self._starts = [a for a, _ in self.sectors]
            self.next_ivc += EVENT

    def _move_plate(self, command):
        """The stepper's way to ``command``: steps lost beyond the pull-out rate; stops re-home."""
        lo, hi = self.plate_range
        command = min(max(command, lo), hi)
        move = command - self._last_command
        limit = self.step_loss_rate * self.sample_period
        if abs(move) > limit:
            lost = 0.5 * (abs(move) - limit)
            lost = math.floor(lost / self.step_rad) * self.step_rad
            self.lost += math.copysign(lost, move)
        self._last_command = command
        if command <= lo + 1e-9:
            # asked for the closed stop, the driver overdrives into it: whatever steps were lost,
            # the plate closes and the count re-homes (a plate left open by lost steps would
            # otherwise stay open while the count says closed)
            self.lost = 0.0
        target = command - self.lost
        if target < lo:  # driven against the closed stop: the count re-homes there
            self.lost = command - lo
            target = lo
        elif target > hi:
            self.lost = command - hi
            target = hi
        return target

    def step(self, plate_command):
        """Advance one sample period holding ``plate_command`` [rad]."""
        s = self.spec
        target = self._move_plate(float(plate_command))
        max_move = self.plate_rate * self.dt
        dt = self.dt
        a = math.exp(-dt / s.temperature_sensor_lag_s)
        for _ in range(self.substeps):
            self.plate += min(max(target - self.plate, -max_move), max_move)
            setpoint = float(self.load(self.t, self.state[2]))
            self.state = rk4_step(self.dynamics, self.t, self.state, (self.plate, setpoint), dt)
            angle, w_e, w_d, twist, mass, temp, absorber = self.state
            w_e, w_d, mass = max(w_e, 0.0), max(w_d, 0.0), max(mass, 1e-7)
            self.state = (angle, w_e, w_d, twist, mass, temp, absorber)
            self.t += dt
            pressure = mass * R_AIR * temp / s.volume
            # what the ECU's fuel calculation sees: its speed-density charge estimate
            self.history.push(self.charge(w_e, pressure, temp) / s.afr)
            self.temperature_sensor = a * self.temperature_sensor + (1.0 - a) * temp
            self._crank.append((self.t, angle))
            self._events()

    # ------------------------------------------------------------ signals
    def pressure(self):
        """Manifold pressure [Pa] now."""
        _, _, _, _, mass, temp, _ = self.state
        return mass * R_AIR * temp / self.spec.volume

    def mean_speed(self):
        """The crank's mean speed over the last firing interval (120 deg) [rad/s].

        The speed a mean-value engine model (and the controller's) describes:
        the instantaneous flywheel speed carries the firing pulsation on top,
        a few rpm at 150 Hz, which the speed sensor reads and no throttle can
        take out.
        """
        t_now, angle = self._crank[-1]
        for t_then, then in reversed(self._crank):
            if angle - then >= EVENT:
                break
        else:
            return self.state[1]
        # the time the crank was EVENT before now, between the two substeps around it
        i = [c for c in self._crank].index((t_then, then))
        t_next, next_angle = self._crank[i + 1]
        frac = (angle - EVENT - then) / max(next_angle - then, 1e-12)
        t_at = t_then + frac * (t_next - t_then)
        return EVENT / max(t_now - t_at, 1e-9)

    def truth(self) -> dict:
        """Noise-free signals now, named as on ``engine/ground_truth``.

        ``speed_rad_s`` is the crank's mean speed over the last firing interval
        (:meth:`mean_speed`); the sensor reads the instantaneous speed.
        """
        angle, _, _, _, mass, temp, absorber = self.state
        w_e = self.mean_speed()
        pressure = self.pressure()
        flow_out = self.cylinder_flow(w_e, pressure, temp)
        losses = self.losses(w_e, pressure, flow_out)
        active = self.sectors[bisect.bisect_right(self._starts, angle) - 1][1]
        return {
            "speed_rad_s": w_e,
            "air_mass_kg": mass,
            "pressure_pa": pressure,
            "temperature_k": temp,
            "plate_rad": self.plate,
            "torque_delayed_nm": active - losses,
            "torque_now_nm": self.mean_torque(w_e, pressure, temp),
            "load_nm": absorber,
            "flow_in_kg_s": self.throttle_flow(self.plate, pressure),
            "flow_out_kg_s": flow_out,
            "delay_s": self.fuel_delay
            + (INJECTION_LEAD + TORQUE_OFFSET + 0.5 * EVENT) / max(w_e, 1.0),
        }

    def measure(self, truth: dict, noise: dict) -> dict:
        """What the test stand's sensors read: teeth for speed, ripple, a slow thermistor."""
        angle, w_e, *_ = self.state
        values = gaussian_measure(truth, noise)
        # speed: the last two teeth before now, timed with the capture timer
        tooth = int(angle // TOOTH)
        span = 2.0 * TOOTH + self.tooth_error[tooth % 60] - self.tooth_error[(tooth - 2) % 60]
        if not self._edge_noise:
            self._edge_noise = (self._edges.standard_normal(1024) * self.edge_sigma_s).tolist()
        jitter = self._edge_noise.pop() - (self._edge_noise.pop() if self._edge_noise else 0.0)
        if w_e > 1.0:
            elapsed = span / w_e + jitter
            ticks = max(round(elapsed / TIMER_S), 1)
            speed = 2.0 * TOOTH / (ticks * TIMER_S)
        else:
            speed = 0.0
        values["speed_rad_s"] = max(speed + noise.get("speed", 0.0), 0.0)
        ripple = self.spec.pressure_ripple * truth["pressure_pa"] * math.sin(3.0 * angle)
        values["pressure_pa"] = max(values["pressure_pa"] + ripple, 0.0)
        values["temperature_k"] = self.temperature_sensor + noise.get("temperature", 0.0)
        return values


# ------------------------------------------------------------ model error report
OPERATING_POINTS_RPM = (2000.0, 3000.0, 4000.0)


def model_error_report(maps: EngineMaps, engine: TestStandEngine, plate_deg=(20.0, 37.0, 60.0)):
    """How wrong the controller's model is about this engine, at the operating points.

    Rows: the torque map against the test stand's steady torque (same
    speed and manifold pressure, the controller's air mass from its 300 K
    gas law), the throttle flow ``MAX*TC*PRI`` against the isentropic flow
    (at 0.45 and 0.9 of ambient), and the controller's delay ``t_d(w)``
    against the test stand's air path (IVC to mid-sector) and fuel path.
    """
    view = maps.on(ops.SCALAR)
    rows = []
    for rpm in OPERATING_POINTS_RPM:
        w = rpm_to_rad_s(rpm)
        for ratio in (0.4, 0.6, 0.8):
            p = ratio * engine.spec.p_ambient
            temp = engine.manifold_temperature(engine.cylinder_flow(w, p, 300.0))
            mass = maps.air_mass(p, 300.0)
            model = view.torque(w, mass)
            true = engine.mean_torque(w, p, temp)
            rows.append(
                {
                    "what": "net torque",
                    "point": f"{rpm:.0f} rpm, {p / 1e3:.0f} kPa",
                    "model": model,
                    "test_stand": true,
                    "unit": "N m",
                    "error_pct": 100.0 * (model - true) / true,
                }
            )
    for deg in plate_deg:
        for ratio in (0.45, 0.9):
            p = ratio * engine.spec.p_ambient
            model = view.flow_in(0.18, deg_to_rad(deg), p)
            true = engine.throttle_flow(deg_to_rad(deg), p)
            rows.append(
                {
                    "what": "throttle flow",
                    "point": f"{deg:.0f} deg, p/pa {ratio:.2f}",
                    "model": model * 1e3,
                    "test_stand": true * 1e3,
                    "unit": "g/s",
                    "error_pct": 100.0 * (model - true) / true,
                }
            )
    for rpm in OPERATING_POINTS_RPM:
        w = rpm_to_rad_s(rpm)
        model = 0.01 + 4.0 * math.pi / w
        air = (TORQUE_OFFSET + 0.5 * EVENT + 0.5 * math.pi) / w
        fuel = engine.fuel_delay + (INJECTION_LEAD + TORQUE_OFFSET + 0.5 * EVENT) / w
        for what, true in (("delay, air path", air), ("delay, fuel path", fuel)):
            rows.append(
                {
                    "what": what,
                    "point": f"{rpm:.0f} rpm",
                    "model": model * 1e3,
                    "test_stand": true * 1e3,
                    "unit": "ms",
                    "error_pct": 100.0 * (model - true) / true,
                }
            )
    return rows


def _bisect(f, lo, hi, target, iterations=50):
    """``x`` in [lo, hi] with ``f(x) = target``, ``f`` increasing (the nearer end if outside)."""
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if f(mid) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


#: The sine references of the paper's claim (1-3 Hz, +/-100 rpm) and of #13's 4-5 Hz (+/-50).
SINES = ((1.0, 100.0), (2.0, 100.0), (3.0, 100.0), (4.0, 50.0), (5.0, 50.0))


def plate_trajectory(engine: TestStandEngine, freq_hz, amplitude_rpm, speed_rpm=3000.0, points=360):
    """The plate this engine needs to follow ``speed_rpm + amplitude_rpm*sin(2 pi f t)`` exactly:
    ``(times [s], plates [rad])`` over one period.

    Inverse dynamics, quasi-steady and isothermal: the torque the speed asks for,
    ``J*dw/dt + T_L + c*w`` (engine and dynamometer as one rigid inertia), gives the
    manifold pressure whose steady torque it is (:meth:`TestStandEngine.mean_torque`,
    bisection); the throttle must pass the cylinders' flow plus what fills the
    manifold, ``V/(R T) dp/dt``, which gives the plate
    (:meth:`TestStandEngine.throttle_flow`, bisection; the open plate where that is not
    enough, flagged by :func:`plate_demand`).  The cycle's delay only shifts this plate
    in time, so its rates hold whatever the delay, and no controller can follow the sine
    with less plate travel.
    """
    omega_ref = 2.0 * math.pi * freq_hz
    w0, amp = rpm_to_rad_s(speed_rpm), rpm_to_rad_s(amplitude_rpm)
    load = float(engine.load(0.0, w0))
    _, temp, _ = engine.equilibrium(w0, load)
    s = engine.spec
    step = 1.0 / freq_hz / points
    times = [k * step for k in range(points)]
    speeds = [w0 + amp * math.sin(omega_ref * t) for t in times]
    pressures = []
    for t, w in zip(times, speeds):
        need = engine.inertia * amp * omega_ref * math.cos(omega_ref * t) + load
        need += s.dyno_viscous * w
        pressures.append(
            _bisect(lambda p, w=w: engine.mean_torque(w, p, temp), 1000.0, s.p_ambient, need)
        )
    lo, hi = engine.plate_range
    plates = []
    for k, (w, p) in enumerate(zip(speeds, pressures)):
        dp = (pressures[(k + 1) % points] - pressures[k - 1]) / (2.0 * step)
        flow = engine.cylinder_flow(w, p, temp) + s.volume / (R_AIR * temp) * dp
        plate = _bisect(lambda a, p=p: engine.throttle_flow(a, p), lo, hi, flow)
        plates.append(hi + 1.0 if flow > engine.throttle_flow(hi, p) else plate)
    return times, plates


def plate_demand(engine: TestStandEngine, freq_hz, amplitude_rpm, **kwargs) -> dict:
    """What :func:`plate_trajectory` asks of the stepper: the plate's range [deg], its largest
    rate [deg/s] and largest move in one 12 ms sample [deg], and whether the flow needed
    exceeds the open plate's (``beyond_open``)."""
    times, plates = plate_trajectory(engine, freq_hz, amplitude_rpm, **kwargs)
    hi = engine.plate_range[1]
    beyond = any(p > hi for p in plates)
    plates = [min(p, hi) for p in plates]
    n, step = len(plates), times[1] - times[0]
    rates = [(plates[(k + 1) % n] - plates[k - 1]) / (2.0 * step) for k in range(n)]
    per_sample = round(SAMPLE_PERIOD_S / step)
    moves = [abs(plates[(k + per_sample) % n] - plates[k]) for k in range(n)]
    return {
        "sine": f"{freq_hz:g} Hz +/-{amplitude_rpm:g} rpm",
        "plate_min_deg": math.degrees(min(plates)),
        "plate_max_deg": math.degrees(max(plates)),
        "rate_deg_s": math.degrees(max(abs(r) for r in rates)),
        "move_deg": math.degrees(max(moves)),
        "beyond_open": "yes" if beyond else "no",
    }


def plate_demand_report(engine: TestStandEngine, sines=SINES) -> list:
    """:func:`plate_demand` for each sine, beside the stepper's pull-out rate."""
    rows = []
    for freq, amp in sines:
        row = plate_demand(engine, freq, amp)
        row["of_pull_out_pct"] = 100.0 * math.radians(row["rate_deg_s"]) / engine.step_loss_rate
        rows.append(row)
    return rows


def main(argv=None) -> int:
    """``python -m throttle_core.teststand``: print the model error report."""
    maps = EngineMaps.from_file(default_maps_file())
    engine = TestStandEngine(inertia=0.38)
    rows = model_error_report(maps, engine)
    print(
        table(
            rows,
            [
                ("what", "quantity"),
                ("point", "operating point"),
                ("model", "controller's model"),
                ("test_stand", "test stand"),
                ("unit", "unit"),
                ("error_pct", "model error [%]"),
            ],
        )
    )
    print()
    pull_out = math.degrees(engine.step_loss_rate)
    print("The plate a perfect track needs about 3000 rpm (inverse dynamics over one period,")
    print(
        f"quasi-steady, isothermal), against the stepper's pull-out rate ({pull_out:.0f} deg/s, "
        f"{pull_out * SAMPLE_PERIOD_S:.2f} deg a sample):"
    )
    print(
        table(
            plate_demand_report(engine),
            [
                ("sine", "reference"),
                ("plate_min_deg", "plate from [deg]"),
                ("plate_max_deg", "to [deg]"),
                ("rate_deg_s", "fastest [deg/s]"),
                ("move_deg", "most in 12 ms [deg]"),
                ("of_pull_out_pct", "of pull-out [%]"),
                ("beyond_open", "beyond the open plate"),
            ],
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
