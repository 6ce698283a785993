"""Sensors and filters: sampling noise, first-order filters, air mass from the gas law.

The paper samples every 12 ms, filters the engine speed and the desired air
mass with first-order filters of time constant 0.02 s (section 6), and gets the
manifold air mass from the measured pressure and temperature through the ideal
gas law (footnote 1).  It calls 20 rpm "the noise level of the speed sensor";
reading that as a +/-3 sigma band gives the default speed noise sigma of 7 rpm.
"""
from __future__ import annotations

import math

import numpy as np


def filter_coefficient(time_constant, sample_period):
    """Pole ``a = exp(-h/tau)`` of the sampled first-order filter (0.549 for 12 ms, 20 ms)."""
    if time_constant <= 0.0:
        return 0.0
    return math.exp(-sample_period / time_constant)


class FirstOrderFilter:
    """Sampled first-order low-pass ``y[k] = a*y[k-1] + (1-a)*u[k]``, ``a = exp(-h/tau)``.

    It starts at its first input (no start-up transient).  ``tau = 0`` passes
    the input through.  :meth:`derivative` is the continuous filter's own
    derivative ``(u - y)/tau``, the smooth estimate of ``d/dt`` the paper's
    filtered ``m_a_des`` allows; for a pass-through filter it is the backward
    difference ``(u[k] - u[k-1])/h``.
    """

    def __init__(self, time_constant, sample_period):
        self.time_constant = float(time_constant)
        self.sample_period = float(sample_period)
        self.a = filter_coefficient(self.time_constant, sample_period)
        self.value = None
        self._previous = None

    def reset(self, value=None):
        self.value = None if value is None else np.array(value, dtype=float)
        self._previous = self.value

    def update(self, u):
        u = np.asarray(u, dtype=float)
        self._previous = self.value
        self.value = u.copy() if self.value is None else self.a * self.value + (1.0 - self.a) * u
        self._input = u
        return self.value

    def derivative(self):
        """``(u - y)/tau`` of the last update (backward difference if ``tau = 0``)."""
        if self.value is None:
            return 0.0
        if self.time_constant <= 0.0:
            if self._previous is None:
                return np.zeros_like(self.value)
            return (self.value - self._previous) / self.sample_period
        return (self._input - self.value) / self.time_constant


class SensorNoise:
    """Seeded Gaussian noise, one independent stream per draw.

    Each draw ``i`` has its own generator seeded from ``SeedSequence(seed).spawn``
    and draws blocks of ``block`` samples per channel, so draw ``i`` sees the
    same noise whether it runs alone or in a batch of any size.

    Parameters
    ----------
    sigmas : dict of channel name -> float or (n,) array
        Standard deviation per channel in the channel's SI unit.
    seeds : int or sequence of int
        One seed per draw (an int seeds a single draw).
    """

    BLOCK = 1024

    def __init__(self, sigmas: dict, seeds):
        seeds = [int(seeds)] if np.isscalar(seeds) else [int(s) for s in seeds]
        self.n = len(seeds)
        self.channels = tuple(sorted(sigmas))
        self.sigmas = {c: np.broadcast_to(np.asarray(sigmas[c], dtype=float), (self.n,))
                       for c in self.channels}
        self._rngs = [np.random.default_rng(s) for s in seeds]
        self._block = None
        self._index = self.BLOCK

    def _refill(self):
        shape = (self.BLOCK, len(self.channels))
        self._block = np.stack([rng.standard_normal(shape) for rng in self._rngs], axis=-1)
        self._index = 0

    def sample(self) -> dict:
        """One sample of noise per channel: dict name -> (n,) array."""
        if self._index >= self.BLOCK:
            self._refill()
        row = self._block[self._index]
        self._index += 1
        return {c: self.sigmas[c] * row[i] for i, c in enumerate(self.channels)}


def measure(truth: dict, noise: dict, temperature: float) -> dict:
    """Sensor readings from the plant's true signals plus noise (SI).

    Channels: ``speed`` [rad/s], ``pressure`` [Pa], ``temperature`` [K],
    ``flow_in`` (throttle-body air flow) [kg/s], ``plate`` (throttle position) [rad].
    """
    zero = np.zeros_like(truth["speed"])
    return {
        "speed": truth["speed"] + noise.get("speed", zero),
        "pressure": truth["pressure"] + noise.get("pressure", zero),
        "temperature": temperature + noise.get("temperature", zero),
        "flow_in": truth["flow_in"] + noise.get("flow_in", zero),
        "plate": truth["plate"].copy(),
    }
