"""PI speed controller with feedforward and anti-windup: the baseline a practitioner would build.

``alpha = alpha_ff + Kp*e + Ki*integral(e)``, ``e = w_des_f - w_f``, on the same
filtered speed (and the reference through the same filter, as the sliding
controller compares them) and through the same stepper as the sliding
controller.

``alpha_ff`` (optional) is the static-map feedforward: the plate angle whose
steady-state torque is ``T_L + J_e*wdot_des`` at ``w_des`` (eqs 1, 3 with the
manifold in equilibrium), the nominal load plus the reference's inertia
torque.  Read ``advance`` seconds ahead in the reference's preview, it arrives
when the engine's delay lets it act, as the sliding controller's time advance
does; without the advance it arrives late, out of phase at 2-3 Hz.
Anti-windup by conditional integration: the integrator stops while the output
is saturated and the error would drive it further.

On the test-stand engine its gains and feedforward advance come from
``tools/calibrate_teststand.py`` (a grid search on the same scenarios as the
sliding controller, written into ``scenarios/base/teststand.yaml``); the
schema's defaults are those of an earlier search on the maps engine, without
feedforward.  Works on both backends.
"""

from __future__ import annotations

from . import ops
from .maps import EngineMaps
from .sensors import FirstOrderFilter
from .schemas import SAMPLE_PERIOD_S


class PISpeedController:
    """PI(+feedforward) from speed error to plate angle.

    Parameters
    ----------
    maps : EngineMaps
    kp : float, rad per rad/s
    ki : float, rad per rad
    sample_period : float, s
    feedforward : bool
    advance : float, s; how far ahead the feedforward reads the reference
    load_torque, max_flow, temperature, inertia : nominal model for the feedforward
        [N m, kg/s, K, kg m^2]
    filter_time_constant : float, s; the reference is filtered like the speed
    angle_range : (float, float), rad
    n : None (one engine) or number of draws
    """

    def __init__(
        self,
        maps: EngineMaps,
        *,
        kp=0.002,
        ki=0.002,
        sample_period=SAMPLE_PERIOD_S,
        feedforward=True,
        advance=0.0,
        load_torque=67.7,
        max_flow=0.18,
        temperature=300.0,
        inertia=0.35,
        filter_time_constant=0.02,
        angle_range=(0.0162, 1.3886),
        n=None,
    ):
        self.xp = ops.backend(n)
        self.m = maps.on(self.xp)
        self.h = float(sample_period)
        self.load_torque, self.max_flow, self.temperature = load_torque, max_flow, temperature
        self.inertia = float(inertia)
        self.angle_range = tuple(float(a) for a in angle_range)
        self._ref_filter = FirstOrderFilter(filter_time_constant, sample_period)
        self.integral = self.xp.full(0.0)
        self.configure(kp=kp, ki=ki, feedforward=feedforward, advance=advance)

    def configure(self, *, kp, ki, feedforward, advance):
        """Set gains and feedforward (live); the integrator carries on."""
        self.kp, self.ki = kp, ki
        self.feedforward = bool(feedforward)
        self.advance = float(advance)

    def _ahead(self, speed_des, accel_des, preview):
        if preview is None or self.advance <= 0.0:
            return speed_des, accel_des
        speeds, accels = preview
        return self.xp.interp(self.advance, speeds), self.xp.interp(self.advance, accels)

    def _feedforward(self, speed_des, accel_des, preview):
        if not self.feedforward:
            return 0.0
        w, a = self._ahead(speed_des, accel_des, preview)
        torque = self.load_torque + self.inertia * a
        return self.m.steady_state(w, torque, self.max_flow, self.temperature)[1]

    def reset(self, plate, speed_des, accel_des=0.0, preview=None):
        """Bumpless start: preload the integrator so the output equals ``plate``."""
        self._ref_filter.reset()
        xp = self.xp
        ff = self._feedforward(speed_des, accel_des, preview)
        positive = self.ki > 0.0
        self.integral = xp.full(0.0) + xp.where(
            positive, (plate - ff) / xp.where(positive, self.ki, 1.0), 0.0
        )

    def update(self, speed, speed_des, accel_des=0.0, preview=None) -> dict:
        """One sample: filtered speed and the reference [rad/s, rad/s^2] -> plate angle [rad].

        ``preview`` is (speeds, accelerations) as :class:`~throttle_core.ops.Table1D`
        against the offset from now [s], or None.
        """
        xp = self.xp
        error = self._ref_filter.update(speed_des) - speed
        ff = self._feedforward(speed_des, accel_des, preview)
        candidate = self.integral + self.h * error
        raw = ff + self.kp * error + self.ki * candidate
        lo, hi = self.angle_range
        winding = ((raw > hi) & (error > 0)) | ((raw < lo) & (error < 0))
        self.integral = xp.where(winding, self.integral, candidate)
        plate = xp.clip(ff + self.kp * error + self.ki * self.integral, lo, hi)
        return {"error_rad_s": error, "feedforward_rad": ff + 0.0 * error, "plate_des_rad": plate}
