"""Engine and dynamometer plant on the engine maps: paper eqs (1)-(4), (24) and (27).

States: engine speed ``w`` [rad/s] and manifold air mass ``m_a`` [kg]; the
throttle plate angle ``alpha`` [rad] follows the commanded angle at the
stepper's slew rate.  The net torque reaches the crankshaft after a
speed-dependent delay ``t_d(w) = t_fuel + cycles * 4*pi/w`` (one engine cycle is
``4*pi/w``: 40 ms at 3000 rpm), eq (24).

One model signature, :meth:`EnginePlant.dynamics`, and one fixed-step RK4
integrator (:func:`rk4_step`) on a finer step than the 12 ms control period.
The same code runs on Python floats (one engine, the node graph) or on arrays
of draws (batches), through the backend ``xp`` of :mod:`throttle_core.ops`.

This is the controller's own model (same maps, same delay law).  The
test-stand engine of :mod:`throttle_core.teststand` is the one that is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import ops
from .maps import EngineMaps
from .sensors import measure
from .schemas import SAMPLE_PERIOD_S

#: Longest throttle-to-torque delay the delay line holds [s].
MAX_DELAY = 0.3


@dataclass(frozen=True)
class LoadProfile:
    """Dynamometer load ``T_L(t, w)`` [N m]: constant, steps, a speed-dependent part, a fade.

    ``T_L = (torque + sum(step_torques[t >= step_times]) + speed_coefficient*(w - speed_ref))
    * min(1, w / fade_speed)``.  The paper's dynamometer holds a constant
    67.7 N m.  An absorber loads only a turning shaft: below ``fade_speed``
    [rad/s] the load fades linearly to zero at standstill, so a stalled engine is
    not driven backwards and can be brought up again.
    """

    torque: float = 67.7
    step_times: tuple = ()
    step_torques: tuple = ()
    speed_coefficient: float = 0.0
    speed_ref: float = 0.0
    fade_speed: float = 31.4

    def __post_init__(self):
        if len(self.step_times) != len(self.step_torques):
            raise ValueError("load steps need as many torques as times")

    def __call__(self, t, speed, xp=ops.SCALAR):
        """Load torque [N m] at time ``t`` [s] and speed ``speed`` [rad/s]."""
        extra = 0.0
        for ts, dt in zip(self.step_times, self.step_torques):
            if t >= ts:
                extra += dt
        load = self.torque + extra + self.speed_coefficient * (speed - self.speed_ref)
        if self.fade_speed > 0.0:
            load = load * xp.clip(speed / self.fade_speed, 0.0, 1.0)
        return load


def samples_in(duration: float, sample_period: float) -> int:
    """Samples of a run of ``duration`` s: ``t_k = k*h`` for every ``t_k < duration``."""
    return int(math.ceil(duration / sample_period - 1e-9))


def cycle_delay(speed, fuel_delay, cycles, xp=ops.SCALAR, max_delay=MAX_DELAY):
    """Throttle-to-torque delay ``t_fuel + cycles*4*pi/w`` [s], capped at ``max_delay``."""
    return xp.minimum(fuel_delay + cycles * 4.0 * math.pi / xp.maximum(speed, 1.0), max_delay)


def rk4_step(dynamics, t, x, u, dt):
    """One classical Runge-Kutta step of ``dx/dt = dynamics(t, x, u)``, ``u`` held.

    ``x`` is a tuple of states (floats or arrays); so is the result.
    """
    k1 = dynamics(t, x, u)
    k2 = dynamics(t + dt / 2, tuple(a + dt / 2 * b for a, b in zip(x, k1)), u)
    k3 = dynamics(t + dt / 2, tuple(a + dt / 2 * b for a, b in zip(x, k2)), u)
    k4 = dynamics(t + dt, tuple(a + dt * b for a, b in zip(x, k3)), u)
    return tuple(
        a + dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)
    )


class DelayLine:
    """Net torque history for the throttle-to-torque delay, one slot per integration step."""

    def __init__(self, xp, dt: float, value=0.0):
        self.xp = xp
        self.dt = dt
        self.length = int(math.ceil(MAX_DELAY / dt)) + 3
        self.ring = xp.ring(self.length, value)
        self.head = 0

    def fill(self, value):
        """Every slot set to ``value`` (a start in equilibrium)."""
        self.xp.ring_fill(self.ring, value)

    def push(self, value):
        """Append the torque of the newest integration step."""
        self.head += 1
        self.xp.ring_set(self.ring, self.head, value)

    def at(self, delay):
        """Torque produced ``delay`` s before the newest slot (interpolated); NaN for ``delay < 0``.

        NaN marks an instant that is not in the past yet (a delay shorter than
        what is asked for): the caller then uses the undelayed torque.
        """
        xp = self.xp
        steps = delay / self.dt
        future = steps < 0.0
        steps = xp.maximum(steps, 0.0)
        whole = xp.floor(steps)
        frac = steps - whole
        a = xp.ring_get(self.ring, self.head - whole)
        b = xp.ring_get(self.ring, self.head - whole - 1)
        return xp.where(future, math.nan, (1.0 - frac) * a + frac * b)


class EnginePlant:
    """The engine on its dynamometer, on the controller's maps, RK4 on ``substeps`` per sample.

    Parameters
    ----------
    maps : EngineMaps
    ct : float or (n,) array, 1
        True torque constant ``C_t`` (eq 27).
    max_flow : float or (n,) array, kg/s
        True ``MAX`` of the throttle body (eq 4).
    inertia : float or (n,) array, kg m^2
        Engine plus dynamometer inertia ``J_e``.
    fuel_delay, delay_cycles : float or (n,) array
        ``t_d(w) = fuel_delay + delay_cycles * 4*pi/w`` [s]; zero both for no delay.
    temperature : float, K
        Manifold air temperature ``T_m``, constant.
    load : LoadProfile
    sample_period : float, s
    substeps : int
        Integration steps per sample period.
    plate_rate : float, rad/s
        Slew rate of the plate towards its command (the stepper's 900 deg/s).
    plate_range : (float, float), rad; default the ``TC`` table's range
    n : int or None
        None: one engine on Python floats; else ``n`` parallel draws (numpy).
    """

    def __init__(
        self,
        maps: EngineMaps,
        *,
        ct=1.0,
        max_flow=0.18,
        inertia=0.35,
        fuel_delay=0.0,
        delay_cycles=0.0,
        temperature=300.0,
        load: LoadProfile | None = None,
        sample_period=SAMPLE_PERIOD_S,
        substeps=6,
        plate_rate=math.radians(900.0),
        plate_range=None,
        n=None,
    ):
        xp = self.xp = ops.backend(n)
        self.maps = maps
        self.m = maps.on(xp)
        self.ct = xp.full(ct)
        self.max_flow = xp.full(max_flow)
        self.inertia = xp.full(inertia)
        self.fuel_delay = xp.full(fuel_delay)
        self.delay_cycles = xp.full(delay_cycles)
        self.temperature = float(temperature)
        self.load = load if load is not None else LoadProfile()
        self.sample_period = float(sample_period)
        self.substeps = int(substeps)
        self.dt = self.sample_period / self.substeps
        self.plate_rate = float(plate_rate)
        lo, hi = plate_range if plate_range is not None else (maps.tc_angle[0], maps.tc_angle[-1])
        self.plate_range = (float(lo), float(hi))
        self.history = DelayLine(xp, self.dt)
        self.t = 0.0
        self.speed = xp.full(0.0)
        self.mass = xp.full(0.0)
        self.plate = xp.full(self.plate_range[0])

    # -------------------------------------------------------------- model
    def pressure(self, mass):
        """Manifold pressure [Pa] from air mass (eq 2)."""
        return self.m.pressure(mass, self.temperature)

    def net_torque(self, speed, mass):
        """Net torque produced now, ``C_t * T'_net(w, m_a)`` [N m] (eq 27), before the delay."""
        return self.ct * self.m.torque(speed, mass)

    def flow_in(self, plate, mass):
        """Throttle air flow [kg/s] (eq 4)."""
        return self.m.flow_in(self.max_flow, plate, self.pressure(mass))

    def delay(self, speed):
        """Throttle-to-torque delay ``t_d(w)`` [s]."""
        return cycle_delay(speed, self.fuel_delay, self.delay_cycles, self.xp)

    def dynamics(self, t, x, u):
        """State derivative ``dx/dt`` (eqs 1, 3, 24).

        Parameters
        ----------
        t : float, s
        x : (speed [rad/s], air mass [kg])
        u : (plate angle [rad], delayed net torque [N m], load torque [N m])
            A NaN delayed torque means the delay is shorter than the step: the
            torque of the state ``x`` itself acts (no delay).
        """
        xp = self.xp
        speed, mass = x
        plate, torque_delayed, load = u
        torque = xp.where(xp.isfinite(torque_delayed), torque_delayed, self.net_torque(speed, mass))
        dspeed = (torque - load) / self.inertia
        dmass = self.flow_in(plate, mass) - self.m.flow_out(speed, mass)
        return dspeed, dmass

    # ------------------------------------------------------------- run
    def steady_state(self, speed, load_torque):
        """Air mass [kg] and plate angle [rad] holding ``speed`` against ``load_torque``."""
        mass, plate = self.m.steady_state(
            speed, load_torque, self.max_flow, self.temperature, self.ct
        )
        return mass, self.xp.clip(plate, *self.plate_range)

    def reset(self, speed, t=0.0):
        """Start in equilibrium at ``speed`` [rad/s] against the load at time ``t``."""
        xp = self.xp
        self.t = float(t)
        self.speed = xp.full(speed)
        self.mass, self.plate = self.steady_state(self.speed, self.load(self.t, self.speed, xp))
        self.history.fill(self.net_torque(self.speed, self.mass))

    def step(self, plate_command):
        """Advance one sample period holding ``plate_command`` [rad] (zero-order hold)."""
        xp = self.xp
        command = xp.clip(plate_command, *self.plate_range)
        max_move = self.plate_rate * self.dt
        dt = self.dt
        for _ in range(self.substeps):
            self.plate = self.plate + xp.clip(command - self.plate, -max_move, max_move)
            # The delayed torque is held over the step at its mid-step value
            # (midpoint rule): holding the start value would add dt/2 of delay.
            delayed = self.history.at(self.delay(self.speed) - dt / 2)
            u = (self.plate, delayed, self.load(self.t, self.speed, xp))
            speed, mass = rk4_step(self.dynamics, self.t, (self.speed, self.mass), u, dt)
            # A dynamometer-held engine does not run backwards; the manifold never empties.
            self.speed = xp.maximum(speed, 0.0)
            self.mass = xp.maximum(mass, 1e-6)
            self.t += dt
            self.history.push(self.net_torque(self.speed, self.mass))

    def measure(self, truth: dict, noise: dict) -> dict:
        """Sensor readings: the truth plus Gaussian noise (:func:`.sensors.measure`)."""
        return measure(truth, noise, self.xp)

    def truth(self) -> dict:
        """Noise-free signals at the current instant, named as on ``engine/ground_truth``."""
        xp = self.xp
        now = self.net_torque(self.speed, self.mass)
        delayed = self.history.at(self.delay(self.speed))
        return {
            "speed_rad_s": self.speed,
            "air_mass_kg": self.mass,
            "pressure_pa": self.pressure(self.mass),
            "temperature_k": xp.full(self.temperature),
            "plate_rad": self.plate,
            "torque_delayed_nm": xp.where(xp.isfinite(delayed), delayed, now),
            "torque_now_nm": now,
            "load_nm": xp.full(self.load(self.t, self.speed, xp)),
            "flow_in_kg_s": self.flow_in(self.plate, self.mass),
            "flow_out_kg_s": self.m.flow_out(self.speed, self.mass),
            "delay_s": self.delay(self.speed),
        }
