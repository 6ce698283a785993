"""PI speed controller with anti-windup: the baseline a user would pick instead.

``alpha = alpha_ff(w_des) + Kp*e + Ki*integral(e)``, ``e = w_des - w_f``, on the
same filtered speed and through the same stepper as the sliding controller.
``alpha_ff`` is optional: the static-map feedforward, the plate angle whose
steady-state torque is ``T_L + J_e*wdot_des`` at ``w_des`` (eqs 1, 3 with the
manifold in equilibrium): the nominal load plus the reference's inertia
torque, through the engine's static maps, with no delay compensation.  Anti-windup by conditional integration: the integrator stops
while the output is saturated and the error would drive it further.

Gains are tuned by ``tools/tune_pi_baseline.py`` (a grid search on the
experiment scenarios, minimising the worst RMS error over 1-3 Hz), see the
docs; the result is in ``config/defaults.yaml``.
"""
from __future__ import annotations

import numpy as np

from .maps import EngineMaps


class PISpeedController:
    """PI(+feedforward) from speed error to plate angle.

    Parameters
    ----------
    maps : EngineMaps
    kp : float, rad per rad/s
    ki : float, rad per rad
    sample_period : float, s
    feedforward : bool
    load_torque, max_flow, temperature, inertia : nominal model for the feedforward
        [N m, kg/s, K, kg m^2]
    angle_range : (float, float), rad
    n : int
    """

    def __init__(self, maps: EngineMaps, *, kp=0.002, ki=0.02, sample_period=0.012,
                 feedforward=True, load_torque=67.7, max_flow=0.18, temperature=300.0,
                 inertia=0.35, angle_range=(0.0162, 1.3886), n=1):
        self.maps = maps
        self.kp, self.ki = float(kp), float(ki)
        self.h = float(sample_period)
        self.feedforward = bool(feedforward)
        self.load_torque, self.max_flow, self.temperature = load_torque, max_flow, temperature
        self.inertia = float(inertia)
        self.angle_range = tuple(float(a) for a in angle_range)
        self.integral = np.zeros(n)

    def reset(self, plate=None, speed=None, accel=0.0):
        """Bumpless start: preload the integrator so the output equals ``plate`` at ``speed``."""
        self.integral = np.zeros_like(self.integral)
        if plate is not None:
            ff = self._feedforward(speed, accel) if (self.feedforward and speed is not None) else 0.0
            ki = np.broadcast_to(self.ki, self.integral.shape)
            self.integral = np.where(ki > 0.0, (np.asarray(plate) - ff) / np.where(ki > 0, ki, 1.0),
                                     0.0)

    def _feedforward(self, speed_des, accel_des):
        torque = self.load_torque + self.inertia * np.asarray(accel_des, dtype=float)
        return self.maps.steady_state(speed_des, torque, self.max_flow, self.temperature)[1]

    def update(self, speed, speed_des, accel_des=0.0) -> dict:
        """One sample: filtered speed, reference [rad/s] and its derivative -> plate angle [rad]."""
        error = np.asarray(speed_des, dtype=float) - np.asarray(speed, dtype=float)
        ff = self._feedforward(speed_des, accel_des) if self.feedforward else np.zeros_like(error)
        candidate = self.integral + self.h * error
        raw = ff + self.kp * error + self.ki * candidate
        lo, hi = self.angle_range
        winding = ((raw > hi) & (error > 0)) | ((raw < lo) & (error < 0))
        self.integral = np.where(winding, self.integral, candidate)
        plate = np.clip(ff + self.kp * error + self.ki * self.integral, lo, hi)
        return {"error": error, "feedforward": ff, "plate_des": plate}
