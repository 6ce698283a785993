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
    return u**3 * (10 - 15 * u + 6 * u * u), 30 * u * u * (1 - u) ** 2


class Reference:
    """Base class: ``sample(t) -> (w_des, wdot_des)``."""

    def sample(self, t):
        """Speed [rad/s] and acceleration [rad/s^2] at ``t`` [s]."""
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
        """Speed [rad/s] and acceleration [rad/s^2] at ``t`` [s]."""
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
        """Speed [rad/s] and acceleration [rad/s^2] at ``t`` [s]."""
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
        """Speed [rad/s] and acceleration [rad/s^2] at ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        speed = np.interp(t, self.times, self.speeds)
        accel = self._slopes[np.searchsorted(self.times, t, side="right")]
        return speed, accel


class Constant(Reference):
    """A constant speed."""

    def __init__(self, speed):
        self.speed = float(speed)

    def sample(self, t):
        """Speed [rad/s] and acceleration [rad/s^2] at ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        return np.full_like(t, self.speed), np.zeros_like(t)


class ReferenceGuard:
    """Bounds, acceleration and jerk limits on a speed reference that arrives from outside.

    A reference that respects the limits passes unchanged (the paper's
    references do).  One that does not (a speed beyond ``[min_speed,
    max_speed]``, an acceleration beyond ``max_accel``, a jerk beyond
    ``max_jerk``, a speed step its acceleration does not explain) is not
    followed: the guard's own trajectory approaches the clamped request with
    at most ``max_accel`` and ``max_jerk``, and :meth:`apply` reports it as
    limited until the two meet again.  The preview is the guard's trajectory
    too, so the time advance never reads an acceleration the guard will not
    allow.

    Parameters (SI)
    ---------------
    min_speed, max_speed : float, rad/s
    max_accel : float, rad/s^2
    max_jerk : float, rad/s^3
    sample_period : float, s
    time_constant : float, s; how fast the guard's trajectory closes on the request
    tolerance : float, rad/s; speed mismatch below which the two count as equal
    """

    def __init__(
        self,
        *,
        min_speed,
        max_speed,
        max_accel,
        max_jerk,
        sample_period,
        time_constant=0.1,
        tolerance=0.1,
    ):
        if not 0.0 <= min_speed < max_speed:
            raise ValueError("reference limits need 0 <= min_speed < max_speed")
        self.min_speed, self.max_speed = float(min_speed), float(max_speed)
        self.max_accel, self.max_jerk = float(max_accel), float(max_jerk)
        self.h = float(sample_period)
        self.time_constant = float(time_constant)
        self.tolerance = float(tolerance)
        self.state: tuple | None = None  # (speed, accel) of the guard
        self.last_request: tuple | None = None
        self.locked = False
        self.limited_samples = 0

    def _feasible_step(self, w0, a0, w1, a1, dt=None) -> bool:
        """From (w0, a0) to (w1, a1) in ``dt`` (one sample) within every limit."""
        dt = self.h if dt is None else dt
        return (
            self.min_speed <= w1 <= self.max_speed
            and abs(a1) <= self.max_accel
            and abs(a1 - a0) <= self.max_jerk * dt * (1.0 + 1e-9) + 1e-9
            and abs(w1 - w0 - 0.5 * dt * (a0 + a1)) <= self.tolerance
        )

    def _govern(self, w, a, w_req, a_req):
        """One sample of the guard's trajectory towards the (clamped) request."""
        w_req = min(max(w_req, self.min_speed), self.max_speed)
        a_req = min(max(a_req, -self.max_accel), self.max_accel)
        error = w_req - w
        wanted = a_req + error / self.time_constant
        # no faster than the jerk limit can take the acceleration away again (no overshoot)
        brake = math.sqrt(2.0 * self.max_jerk * abs(error))
        wanted = min(max(wanted, -brake), brake) if error != 0.0 else a_req
        wanted = min(max(wanted, -self.max_accel), self.max_accel)
        step = self.max_jerk * self.h
        a_new = a + min(max(wanted - a, -step), step)
        w_new = w + 0.5 * self.h * (a + a_new)
        return w_new, a_new

    def apply(self, speed, accel, preview_speeds=None, preview_accels=None, dt=None):
        """Guard one sample of the reference.

        Parameters
        ----------
        speed, accel : the request now [rad/s, rad/s^2]
        dt : time since the previous request [s] (default one sample period; in real time
            the stamps' own spacing)
        preview_speeds, preview_accels : the request at the preview points
            (every sample period from now, point 0 = now), or None

        Returns
        -------
        (speed, accel, preview accelerations or None, limited: bool)
        """
        speed, accel = float(speed), float(accel)
        if self.state is None:
            w0 = min(max(speed, self.min_speed), self.max_speed)
            a0 = min(max(accel, -self.max_accel), self.max_accel)
            self.locked = w0 == speed and a0 == accel
            self.state = (w0, a0)
        elif self.locked and self._feasible_step(*self.last_request, speed, accel, dt):
            self.state = (speed, accel)
        else:
            self.locked = False
            self.state = self._govern(*self.state, speed, accel)
            if (
                abs(self.state[0] - speed) <= self.tolerance
                and abs(self.state[1] - accel) <= self.max_jerk * self.h
                and self.min_speed <= speed <= self.max_speed
                and abs(accel) <= self.max_accel
            ):
                self.state, self.locked = (speed, accel), True
        self.last_request = (speed, accel)
        limited = not self.locked
        self.limited_samples += limited
        if preview_speeds is None:
            return self.state[0], self.state[1], None, limited
        return self.state[0], self.state[1], self._preview(preview_speeds, preview_accels), limited

    def _preview(self, speeds, accels):
        """The guard's accelerations at the preview points (the request's where it is feasible)."""
        w, a = self.state
        out = [a]
        feasible = self.locked
        for i in range(1, len(speeds)):
            if feasible and self._feasible_step(speeds[i - 1], accels[i - 1], speeds[i], accels[i]):
                w, a = speeds[i], accels[i]
            else:
                feasible = False
                w, a = self._govern(w, a, speeds[i], accels[i])
            out.append(a)
        return out
