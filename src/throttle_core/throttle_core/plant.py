"""Engine and dynamometer plant: paper eqs (1)-(4), (24) and (27).

States: engine speed ``w`` [rad/s] and manifold air mass ``m_a`` [kg]; the
throttle plate angle ``alpha`` [rad] follows the commanded angle at the
stepper's slew rate.  The net torque reaches the crankshaft after a
speed-dependent delay ``t_d(w) = t_fuel + cycles * 4*pi/w`` (one engine cycle is
``4*pi/w``: 40 ms at 3000 rpm), eq (24).

One model signature, :meth:`EnginePlant.dynamics`, and one fixed-step RK4
integrator on a finer step than the 12 ms control period.  Every state is an
array of shape ``(n,)``, one entry per Monte-Carlo draw; the scalar case is
``n = 1``, so the batch and the single run are the same code.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .maps import EngineMaps


@dataclass(frozen=True)
class LoadProfile:
    """Dynamometer load ``T_L(t, w)`` [N m]: constant, steps, and a speed-dependent part.

    ``T_L = torque + sum(step_torques[t >= step_times]) + speed_coefficient * (w - speed_ref)``.
    The paper's dynamometer holds a constant 67.7 N m.
    """

    torque: float = 67.7
    step_times: tuple = ()
    step_torques: tuple = ()
    speed_coefficient: float = 0.0
    speed_ref: float = 0.0

    def __post_init__(self):
        if len(self.step_times) != len(self.step_torques):
            raise ValueError("load steps need as many torques as times")

    def __call__(self, t, speed):
        extra = sum(dt for ts, dt in zip(self.step_times, self.step_torques) if t >= ts)
        return self.torque + extra + self.speed_coefficient * (np.asarray(speed) - self.speed_ref)


def samples_in(duration: float, sample_period: float) -> int:
    """Samples of a run of ``duration`` s: ``t_k = k*h`` for every ``t_k < duration``."""
    return int(math.ceil(duration / sample_period - 1e-9))


def cycle_delay(speed, fuel_delay, cycles, max_delay=0.3):
    """Throttle-to-torque delay ``t_fuel + cycles*4*pi/w`` [s], capped at ``max_delay``."""
    speed = np.maximum(np.asarray(speed, dtype=float), 1.0)
    return np.minimum(fuel_delay + cycles * 4.0 * math.pi / speed, max_delay)


class EnginePlant:
    """The engine on its dynamometer, integrated with RK4 on ``substeps`` per sample.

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
    plate_range : (float, float), rad
    n : int
        Number of parallel plants (draws).
    """

    MAX_DELAY = 0.3

    def __init__(self, maps: EngineMaps, *, ct=1.0, max_flow=0.18, inertia=0.35,
                 fuel_delay=0.0, delay_cycles=0.0, temperature=300.0,
                 load: LoadProfile | None = None, sample_period=0.012, substeps=6,
                 plate_rate=math.radians(900.0), plate_range=None, n=1):
        self.maps = maps
        self.n = int(n)
        shape = (self.n,)
        self.ct = np.broadcast_to(np.asarray(ct, dtype=float), shape).copy()
        self.max_flow = np.broadcast_to(np.asarray(max_flow, dtype=float), shape).copy()
        self.inertia = np.broadcast_to(np.asarray(inertia, dtype=float), shape).copy()
        self.fuel_delay = np.broadcast_to(np.asarray(fuel_delay, dtype=float), shape).copy()
        self.delay_cycles = np.broadcast_to(np.asarray(delay_cycles, dtype=float), shape).copy()
        self.temperature = float(temperature)
        self.load = load if load is not None else LoadProfile()
        self.sample_period = float(sample_period)
        self.substeps = int(substeps)
        self.dt = self.sample_period / self.substeps
        self.plate_rate = float(plate_rate)
        lo, hi = plate_range if plate_range is not None else (maps.tc_angle[0], maps.tc_angle[-1])
        self.plate_range = (float(lo), float(hi))
        # Torque history for the delay line: one column per draw, one row per sub-step.
        self._hist_len = int(math.ceil(self.MAX_DELAY / self.dt)) + 3
        self._hist = np.zeros((self._hist_len, self.n))
        self._head = 0
        self._cols = np.arange(self.n)
        self.t = 0.0
        self.speed = np.zeros(shape)
        self.mass = np.zeros(shape)
        self.plate = np.full(shape, self.plate_range[0])

    # -------------------------------------------------------------- model
    def pressure(self, mass):
        """Manifold pressure [Pa] from air mass (eq 2)."""
        return self.maps.pressure(mass, self.temperature)

    def net_torque(self, speed, mass):
        """Net torque produced now, ``C_t * T'_net(w, m_a)`` [N m] (eq 27), before the delay."""
        return self.ct * self.maps.torque(speed, mass)

    def flow_in(self, plate, mass):
        """Throttle air flow [kg/s] (eq 4)."""
        return self.maps.flow_in(self.max_flow, plate, self.pressure(mass))

    def delay(self, speed):
        """Throttle-to-torque delay ``t_d(w)`` [s]."""
        return cycle_delay(speed, self.fuel_delay, self.delay_cycles, self.MAX_DELAY)

    def dynamics(self, t, x, u):
        """State derivative ``dx/dt`` (eqs 1, 3, 24).

        Parameters
        ----------
        t : float, s
        x : (2, n) array; ``x[0]`` speed [rad/s], ``x[1]`` air mass [kg]
        u : (3, n) array; plate angle [rad], delayed net torque [N m], load torque [N m]
            A NaN delayed torque means the delay is shorter than the step: the
            torque of the state ``x`` itself acts (no delay).
        """
        speed, mass = x
        plate, torque_delayed, load = u
        undelayed = np.isnan(torque_delayed)
        torque = (np.where(undelayed, self.net_torque(speed, mass), torque_delayed)
                  if undelayed.any() else torque_delayed)
        dspeed = (torque - load) / self.inertia
        dmass = self.flow_in(plate, mass) - self.maps.flow_out(speed, mass)
        return np.stack([dspeed, dmass])

    # --------------------------------------------------------- delay line
    def _delayed_torque(self, ahead=0.0):
        """Net torque produced at ``t + ahead - t_d`` (interpolated in the history).

        NaN where that instant is not in the past yet (a delay shorter than
        ``ahead``): the torque then acts without delay.
        """
        steps = (self.delay(self.speed) - ahead) / self.dt
        future = steps < 0.0
        steps = np.maximum(steps, 0.0)
        whole = np.floor(steps).astype(int)
        frac = steps - whole
        a = self._hist[(self._head - whole) % self._hist_len, self._cols]
        b = self._hist[(self._head - whole - 1) % self._hist_len, self._cols]
        return np.where(future, np.nan, (1.0 - frac) * a + frac * b)

    def _push_torque(self):
        self._head = (self._head + 1) % self._hist_len
        self._hist[self._head] = self.net_torque(self.speed, self.mass)

    # ------------------------------------------------------------- run
    def steady_state(self, speed, load_torque):
        """Air mass [kg] and plate angle [rad] holding ``speed`` against ``load_torque``."""
        speed = np.broadcast_to(np.asarray(speed, dtype=float), (self.n,))
        mass, plate = self.maps.steady_state(speed, load_torque, self.max_flow,
                                             self.temperature, self.ct)
        return mass, np.clip(plate, *self.plate_range)

    def reset(self, speed, t=0.0):
        """Start in equilibrium at ``speed`` [rad/s] against the load at time ``t``."""
        self.t = float(t)
        self.speed = np.broadcast_to(np.asarray(speed, dtype=float), (self.n,)).copy()
        self.mass, self.plate = self.steady_state(self.speed, self.load(self.t, self.speed))
        self._hist[:] = self.net_torque(self.speed, self.mass)

    def step(self, plate_command):
        """Advance one sample period holding ``plate_command`` [rad] (zero-order hold)."""
        command = np.clip(np.asarray(plate_command, dtype=float), *self.plate_range)
        max_move = self.plate_rate * self.dt
        dt = self.dt
        for _ in range(self.substeps):
            self.plate = self.plate + np.clip(command - self.plate, -max_move, max_move)
            # The delayed torque is held over the step at its mid-step value
            # (midpoint rule): holding the start value would add dt/2 of delay.
            u = np.stack([self.plate, self._delayed_torque(dt / 2), self.load(self.t, self.speed)])
            x = np.stack([self.speed, self.mass])
            k1 = self.dynamics(self.t, x, u)
            k2 = self.dynamics(self.t + dt / 2, x + dt / 2 * k1, u)
            k3 = self.dynamics(self.t + dt / 2, x + dt / 2 * k2, u)
            k4 = self.dynamics(self.t + dt, x + dt * k3, u)
            x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            # A dynamometer-held engine does not run backwards; the manifold never empties.
            self.speed = np.maximum(x[0], 0.0)
            self.mass = np.clip(x[1], 1e-6, None)
            self.t += dt
            self._push_torque()

    def truth(self) -> dict:
        """Noise-free signals at the current instant (ground truth, SI)."""
        pressure = self.pressure(self.mass)
        return {
            "speed": self.speed.copy(),
            "air_mass": self.mass.copy(),
            "pressure": pressure,
            "plate": self.plate.copy(),
            "torque_delayed": np.where(np.isnan(d := self._delayed_torque()),
                                       self.net_torque(self.speed, self.mass), d),
            "torque_now": self.net_torque(self.speed, self.mass),
            "load": np.broadcast_to(self.load(self.t, self.speed), (self.n,)).astype(float),
            "flow_in": self.flow_in(self.plate, self.mass),
            "flow_out": self.maps.flow_out(self.speed, self.mass),
            "delay": self.delay(self.speed),
        }
