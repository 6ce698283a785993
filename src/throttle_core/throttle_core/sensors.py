"""Sensors and filters: sampling noise, first-order filters, validity, injected sensor faults.

The paper samples every 12 ms, filters the engine speed and the desired air
mass with first-order filters of time constant 0.02 s (section 6), and gets the
manifold air mass from the measured pressure and temperature through the ideal
gas law (footnote 1).  It calls 20 rpm "the noise level of the speed sensor";
reading that as a +/-3 sigma band gives the default speed noise sigma of 7 rpm.
"""

from __future__ import annotations

import math

import numpy as np

from . import ops
from .schemas import FAULT_KINDS

#: Physical range of each measurement; outside it a sample is invalid (SI units).
LIMITS = {
    "speed_rad_s": (0.0, 1500.0),
    "pressure_pa": (0.0, 2.0e5),
    "temperature_k": (200.0, 400.0),
    "plate_rad": (-0.1, 1.7),
}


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
    difference ``(u[k] - u[k-1])/h``.  Works on floats and on arrays alike.
    """

    def __init__(self, time_constant, sample_period):
        self.time_constant = float(time_constant)
        self.sample_period = float(sample_period)
        self.a = filter_coefficient(self.time_constant, sample_period)
        self.value = None
        self._previous = None
        self._input = None

    def reset(self, value=None):
        """Forget the state; the next input (or ``value``) starts the filter."""
        self.value = value
        self._previous = value

    def update(self, u):
        """Filter one sample; return the output."""
        self._previous = self.value
        self.value = u if self.value is None else self.a * self.value + (1.0 - self.a) * u
        self._input = u
        return self.value

    def derivative(self):
        """``(u - y)/tau`` of the last update (backward difference if ``tau = 0``)."""
        if self.value is None:
            return 0.0
        if self.time_constant <= 0.0:
            if self._previous is None:
                return 0.0 * self.value
            return (self.value - self._previous) / self.sample_period
        return (self._input - self.value) / self.time_constant


class SensorNoise:
    """Seeded Gaussian noise, one independent stream per draw.

    Each draw ``i`` has its own generator seeded with its seed and draws blocks
    of ``BLOCK`` samples per channel, so draw ``i`` sees the same noise whether it
    runs alone or in a batch of any size.

    Parameters
    ----------
    sigmas : dict of channel name -> float or (n,) array
        Standard deviation per channel in the channel's SI unit.
    seeds : int (one engine, floats out) or sequence of int (one per draw, arrays out)
    """

    BLOCK = 1024

    def __init__(self, sigmas: dict, seeds):
        self.scalar = np.isscalar(seeds)
        seeds = [int(seeds)] if self.scalar else [int(s) for s in seeds]
        self.n = len(seeds)
        self.channels = tuple(sorted(sigmas))
        self.sigmas = {
            c: np.broadcast_to(np.asarray(sigmas[c], dtype=float), (self.n,)) for c in self.channels
        }
        self._rngs = [np.random.default_rng(s) for s in seeds]
        self._block = None
        self._rows = None
        self._index = self.BLOCK

    def _refill(self):
        shape = (self.BLOCK, len(self.channels))
        self._block = np.stack([rng.standard_normal(shape) for rng in self._rngs], axis=-1)
        if self.scalar:
            scaled = self._block[:, :, 0] * np.array([self.sigmas[c][0] for c in self.channels])
            self._rows = scaled.tolist()
        self._index = 0

    def sample(self) -> dict:
        """One sample of noise per channel: float (one engine) or (n,) array per channel."""
        if self._index >= self.BLOCK:
            self._refill()
        i = self._index
        self._index += 1
        if self.scalar:
            return dict(zip(self.channels, self._rows[i]))
        row = self._block[i]
        return {c: self.sigmas[c] * row[j] for j, c in enumerate(self.channels)}


def measure(truth: dict, noise: dict, xp=ops.SCALAR) -> dict:
    """Sensor readings from the plant's true signals plus noise (SI), named as the topics are.

    Channels: ``speed_rad_s`` (a speed sensor reads no negative speed),
    ``pressure_pa`` (nor an absolute-pressure sensor a negative pressure),
    ``temperature_k``, ``flow_in_kg_s`` (throttle-body air flow), ``plate_rad``
    (throttle position).
    """
    return {
        "speed_rad_s": xp.maximum(truth["speed_rad_s"] + noise.get("speed", 0.0), 0.0),
        "pressure_pa": xp.maximum(truth["pressure_pa"] + noise.get("pressure", 0.0), 0.0),
        "temperature_k": truth["temperature_k"] + noise.get("temperature", 0.0),
        "flow_in_kg_s": truth["flow_in_kg_s"] + noise.get("flow_in", 0.0),
        "plate_rad": truth["plate_rad"],
    }


def invalid_reason(values: dict) -> str | None:
    """Why a set of measurements (floats) is unusable, or None (checks :data:`LIMITS`)."""
    for name, value in values.items():
        lo, hi = LIMITS[name]
        if not math.isfinite(value):
            return f"{name} is not finite ({value})"
        if not lo <= value <= hi:
            return f"{name} {value:.6g} outside [{lo:g}, {hi:g}]"
    return None


def valid_mask(values: dict, xp):
    """Per draw: every measurement finite and inside :data:`LIMITS` (both backends)."""
    ok = True
    for name, value in values.items():
        lo, hi = LIMITS[name]
        ok = ok & xp.isfinite(value) & (value >= lo) & (value <= hi)
    return ok


class FaultInjector:
    """A sensor fault active in ``[start, start + duration)`` of run time.

    ``apply(t, measurements)`` returns the measurements as the faulty sensors
    report them and what the sensors do with the sample: ``"publish"``,
    ``"silent"`` (stale sensors: nothing goes out) or ``"repeat_stamp"``
    (out-of-order stamps: the previous sample's stamp is reused).
    """

    def __init__(self, kind="none", start=1.0, duration=0.5):
        if kind not in FAULT_KINDS:
            raise ValueError(f"fault kind must be one of {FAULT_KINDS}, got {kind!r}")
        self.kind, self.start, self.duration = kind, float(start), float(duration)

    def active(self, t: float) -> bool:
        """The fault acts at run time ``t`` [s]."""
        return self.kind != "none" and self.start <= t < self.start + self.duration

    def apply(self, t: float, meas: dict) -> tuple[dict, str]:
        """The measurements at run time ``t`` as the faulty sensors give them, and the action."""
        if not self.active(t):
            return meas, "publish"
        if self.kind == "nan_speed":
            return {**meas, "speed_rad_s": meas["speed_rad_s"] * math.nan}, "publish"
        if self.kind == "pressure_out_of_range":
            return {**meas, "pressure_pa": meas["pressure_pa"] * 0.0 + 3.0e5}, "publish"
        if self.kind == "stale_sensors":
            return meas, "silent"
        return meas, "repeat_stamp"
