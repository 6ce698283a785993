"""Stepper-motor throttle actuator: 900 deg/s, 0.9 deg steps (paper section 6).

The stepper holds an integer step count from the plate's closed stop; each
12 ms sample it moves at most ``max_rate*h`` (10.8 deg, 12 steps) towards the
step nearest the desired angle.  :meth:`StepperThrottle.update` with
``enabled=False`` drives it towards the safe position at the same rate.
"""
from __future__ import annotations

import math

import numpy as np


class StepperThrottle:
    """Rate-limited, quantised throttle plate command.

    Parameters
    ----------
    step : float, rad; one motor step (0.9 deg)
    max_rate : float, rad/s (900 deg/s)
    sample_period : float, s
    angle_range : (float, float), rad; plate stops
    safe_angle : float, rad; where the plate goes on a fault (closed / idle)
    n : int; draws
    """

    def __init__(self, *, step=math.radians(0.9), max_rate=math.radians(900.0),
                 sample_period=0.012, angle_range=(math.radians(0.926), math.radians(79.56)),
                 safe_angle=None, n=1):
        self.step = float(step)
        self.min_angle, self.max_angle = (float(a) for a in angle_range)
        if not self.max_angle > self.min_angle:
            raise ValueError("stepper angle range must be increasing")
        self.max_steps = int(math.floor((self.max_angle - self.min_angle) / self.step + 1e-9))
        self.steps_per_sample = max(1, int(math.floor(max_rate * sample_period / self.step + 1e-9)))
        safe = self.min_angle if safe_angle is None else float(safe_angle)
        self.safe_steps = self._to_steps(safe)
        self.position = np.full(n, self.safe_steps, dtype=int)

    def _to_steps(self, angle):
        steps = np.rint((np.asarray(angle, dtype=float) - self.min_angle) / self.step)
        return np.clip(np.nan_to_num(steps, nan=0.0), 0, self.max_steps).astype(int)

    @property
    def angle(self):
        """Commanded plate angle [rad]."""
        return self.min_angle + self.position * self.step

    @property
    def safe_angle(self):
        return self.min_angle + self.safe_steps * self.step

    def reset(self, angle=None):
        """Place the stepper at ``angle`` (the safe position if None) without moving limits."""
        target = self.safe_steps if angle is None else self._to_steps(angle)
        self.position = np.broadcast_to(target, self.position.shape).astype(int).copy()

    def update(self, angle_des, enabled=True):
        """Move towards ``angle_des`` (or the safe angle if not enabled); return the angle [rad].

        A non-finite ``angle_des`` is treated as a fault: the stepper heads for
        the safe position.
        """
        angle_des = np.broadcast_to(np.asarray(angle_des, dtype=float), self.position.shape)
        target = np.where(np.isfinite(angle_des) & bool(enabled),
                          self._to_steps(angle_des), self.safe_steps)
        move = np.clip(target - self.position, -self.steps_per_sample, self.steps_per_sample)
        self.position = self.position + move
        return self.angle
