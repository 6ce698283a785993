"""Speed references ``w_des(t)`` with their analytic derivative ``wdot_des(t)``.

Every reference returns speed [rad/s] and acceleration [rad/s^2] for a time or
an array of times, so a planner-style preview (the acceleration ``t_adv``
ahead, used by the speed surface's ``preview`` advance) is exact.  Steps are
smoothed (a minimum-jerk blend): a raw step would turn the eq (22)
extrapolation's ``n^2/2`` term into a spike.
"""
from __future__ import annotations

import math

import numpy as np


def _smoothstep(u):
    """Minimum-jerk blend ``10u^3 - 15u^4 + 6u^5`` on [0, 1] and its derivative in u."""
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 * (10 - 15 * u + 6 * u * u), 30 * u * u * (1 - u) ** 2


class Reference:
    """Base class: ``sample(t) -> (w_des, wdot_des)``."""

    def sample(self, t):
        raise NotImplementedError

    def preview(self, t, offsets):
        """Desired acceleration [rad/s^2] at ``t + offsets`` [s]."""
        return self.sample(t + np.asarray(offsets, dtype=float))[1]


class Sine(Reference):
    """``mean + A*env(t)*sin(2*pi*f*t)``; the envelope rises smoothly over ``ramp_in`` s.

    The ramp-in avoids asking for the full ``J_e*A*2*pi*f`` torque step at t = 0.
    """

    def __init__(self, mean, amplitude, frequency, ramp_in=0.5):
        self.mean, self.amplitude, self.frequency = float(mean), float(amplitude), float(frequency)
        self.ramp_in = float(ramp_in)

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        omega = 2.0 * math.pi * self.frequency
        if self.ramp_in > 0.0:
            env, denv = _smoothstep(t / self.ramp_in)
            denv = denv / self.ramp_in
        else:
            env, denv = np.ones_like(t), np.zeros_like(t)
        s, c = np.sin(omega * t), np.cos(omega * t)
        speed = self.mean + self.amplitude * env * s
        accel = self.amplitude * (denv * s + env * omega * c)
        return speed, accel


class SmoothStep(Reference):
    """Step from ``initial`` to ``final`` at ``time``, blended over ``duration`` (min-jerk)."""

    def __init__(self, initial, final, time, duration=0.3):
        self.initial, self.final = float(initial), float(final)
        self.time, self.duration = float(time), float(duration)

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        if self.duration <= 0.0:
            return np.where(t >= self.time, self.final, self.initial), np.zeros_like(t)
        s, ds = _smoothstep((t - self.time) / self.duration)
        delta = self.final - self.initial
        return self.initial + delta * s, delta * ds / self.duration


class Table(Reference):
    """Piecewise-linear speed through ``(times, speeds)``; held before and after.

    A ramp is the two-point table.  Its corners are steps in acceleration.
    """

    def __init__(self, times, speeds):
        self.times = np.asarray(times, dtype=float)
        self.speeds = np.asarray(speeds, dtype=float)
        if self.times.ndim != 1 or self.times.size < 1 or self.times.shape != self.speeds.shape:
            raise ValueError("a table reference needs as many speeds as times, at least one")
        if np.any(np.diff(self.times) <= 0.0):
            raise ValueError("table reference times must be strictly increasing")
        slopes = np.diff(self.speeds) / np.diff(self.times) if self.times.size > 1 else np.zeros(0)
        self._slopes = np.concatenate([[0.0], slopes, [0.0]])

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        speed = np.interp(t, self.times, self.speeds)
        accel = self._slopes[np.searchsorted(self.times, t, side="right")]
        return speed, accel


class Constant(Reference):
    """A constant speed."""

    def __init__(self, speed):
        self.speed = float(speed)

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        return np.full_like(t, self.speed), np.zeros_like(t)
