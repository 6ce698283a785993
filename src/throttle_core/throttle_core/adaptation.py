"""Parameter adaptation of ``C_t`` and ``MAX`` (paper section 5).

Original Lyapunov laws (eqs 32, 38)::

    dCt_hat/dt  = a1*S1/Ct_hat * (wdot_des - lambda1*S1 + T_L/J_e)
    dMAX_hat/dt = a2*S2*mdot_ai_des/MAX_hat

Modified laws, "stable in the sense of the average" (eqs 39, 41)::

    dCt_hat/dt  = beta1*S1/Ct_hat,   beta1 = a1*T_L/J_e
    dMAX_hat/dt = beta2*S2/MAX_hat,  beta2 = a2*mean(mdot_ai_des)

Both laws of a pair share their gain ``a``: with ``wdot_des = 0`` and ``S1``
small the original regressor is ``T_L/J_e``, so the two adapt at the same mean
rate and differ only in how much of the reference's acceleration (or of the
flow's ripple) they let through.  The regressor ``wdot_des - lambda1*S1 +
T_L/J_e`` of eq (32) is ``T_net_des/J_e`` (eq 28), which the speed surface
already computes.  The mean throttle flow of eq (41) is a slow first-order
average of ``mdot_ai_des``.

Euler integration at the sample period; the estimate is projected onto
``[min_ratio, max_ratio] * nominal`` after every step, so it never nears zero
(both sit in denominators).  A non-finite input leaves the estimate unchanged.

Beyond the paper, ``scale_invariant`` (off by default: off is the paper's
law) multiplies the ``C_t`` rate by ``(Ct_hat/Ct_nominal)^2``.  Why: the
engine makes ``C_t*T_des/Ct_hat``, so an estimate error ``d`` moves the torque
by ``-T_des*d/Ct_hat``, and with ``dCt_hat/dt = beta1*S1/Ct_hat`` the pair
``J*dS1/dt = -T_des*d/Ct_hat``, ``dd/dt = beta1*S1/Ct_hat`` oscillates at
``w_a = sqrt(beta1*T_des/J)/Ct_hat``: 4.2 rad/s on the nominal engine
(``beta1`` 0.097, ``T_des`` ~ ``T_L`` 67.7 N m, ``J`` 0.38 kg m^2), twice that
with ``C_t`` 50 % low, where it meets the speed loop (``lambda1`` 10 1/s
behind a 50 ms delay) and the two ring up together (measured on the test
stand at 1 Hz with the robust additions: the estimate swinging 0.34-0.97
within a few cycles).  With the factor, ``w_a = sqrt(beta1*T_des/J)/Ct_nominal``
whatever ``C_t`` is.  The sign and the equilibrium are the paper's (the factor
is positive), and so is its Lyapunov argument: the quadratic parameter term
becomes ``W = integral from C_t to Ct_hat of (c - C_t)*Ct_nominal^2/(a1*c^2) dc``,
positive away from ``C_t``, whose derivative cancels the same cross term.

Adaptation holds while ``hold`` is true: the controller passes it when the
throttle saturates (the ``TC^-1`` argument outside [0, 1]), since ``S1`` and
``S2`` then measure the actuator's limit, not a parameter error.  Without the
hold, a saturated plate reads as "less air than desired" and drives
``MAX_hat`` to its lower bound (seen with MAX and C_t both 50 % low, where the
1 Hz sine needs more torque than the throttle can give).  The speed surface's
own saturation (a desired torque beyond the map) is no reason to hold: a low
``Ct_hat`` causes it, and only adaptation undoes it.
"""

from __future__ import annotations

from . import ops
from .sensors import filter_coefficient
from .schemas import SAMPLE_PERIOD_S

LAWS = ("off", "original", "modified")


class _Estimate:
    def __init__(self, *, law, gain, nominal, min_ratio, max_ratio, sample_period, n=None):
        self.xp = ops.backend(n)
        self.nominal = float(nominal)
        self.h = float(sample_period)
        self.value = self.xp.full(self.nominal)
        self.configure(law=law, gain=gain, min_ratio=min_ratio, max_ratio=max_ratio)

    def configure(self, *, law, gain, min_ratio, max_ratio):
        """Set law, gain and bounds (live); the estimate is projected onto the new bounds."""
        if law not in LAWS:
            raise ValueError(f"adaptation law must be one of {LAWS}, got {law!r}")
        if not 0.0 < min_ratio <= 1.0 <= max_ratio:
            raise ValueError("adaptation bounds must satisfy 0 < min_ratio <= 1 <= max_ratio")
        self.law = law
        self.gain = float(gain)
        self.bounds = (min_ratio * self.nominal, max_ratio * self.nominal)
        self.value = self.xp.clip(self.value, *self.bounds)

    def reset(self, value=None):
        """Back to the nominal value (or ``value``)."""
        self.value = self.xp.full(self.nominal if value is None else value)

    def _integrate(self, rate, hold):
        xp = self.xp
        # an overflowing rate (inf/NaN from extreme inputs) counts as non-finite: no update
        step = xp.where(xp.isfinite(rate) & xp.logical_not(hold), self.h * rate, 0.0)
        self.value = xp.clip(self.value + step, *self.bounds)
        return self.value


def _finite(xp, *values):
    return xp.all_finite(*values)


class CtAdaptation(_Estimate):
    """Estimate of the torque constant ``C_t`` [1]: eq (32) or eq (39)."""

    def __init__(
        self,
        *,
        law="modified",
        gain=5e-4,
        nominal=1.0,
        min_ratio=0.3,
        max_ratio=2.0,
        sample_period=SAMPLE_PERIOD_S,
        inertia=0.35,
        load_torque=67.7,
        scale_invariant=False,
        n=None,
    ):
        self.scale_invariant = bool(scale_invariant)
        super().__init__(
            law=law,
            gain=gain,
            nominal=nominal,
            min_ratio=min_ratio,
            max_ratio=max_ratio,
            sample_period=sample_period,
            n=n,
        )
        self.set_model(inertia=inertia, load_torque=load_torque)

    def set_model(self, *, inertia, load_torque):
        """The controller's ``J_e`` [kg m^2] and ``T_L`` [N m] (the regressors' scale)."""
        self.inertia = float(inertia)
        self.load_accel = float(load_torque) / self.inertia

    def update(self, s1, torque_des, hold=False):
        """Advance one sample with ``S1`` [rad/s] and ``T_net_des`` [N m]; return ``Ct_hat``."""
        if self.law == "off":
            return self.value
        xp = self.xp
        regressor = torque_des / self.inertia if self.law == "original" else self.load_accel
        ok = _finite(xp, s1, regressor)
        s1 = xp.where(ok, s1, 0.0)
        regressor = xp.where(ok, regressor, 0.0)
        rate = self.gain * s1 * regressor / self.value
        if self.scale_invariant:
            rate = rate * (self.value / self.nominal) ** 2
        return self._integrate(rate, hold)


class MaxAdaptation(_Estimate):
    """Estimate of the throttle's ``MAX`` [kg/s]: eq (38) or eq (41)."""

    def __init__(
        self,
        *,
        law="modified",
        gain=2500.0,
        nominal=0.18,
        min_ratio=0.3,
        max_ratio=2.0,
        sample_period=SAMPLE_PERIOD_S,
        average_time_constant=1.0,
        initial_flow=0.045,
        n=None,
    ):
        super().__init__(
            law=law,
            gain=gain,
            nominal=nominal,
            min_ratio=min_ratio,
            max_ratio=max_ratio,
            sample_period=sample_period,
            n=n,
        )
        self._avg_a = filter_coefficient(average_time_constant, sample_period)
        self.initial_flow = float(initial_flow)
        self.mean_flow = self.xp.full(self.initial_flow)

    def reset(self, value=None):
        """Back to the nominal value and the initial mean flow."""
        super().reset(value)
        self.mean_flow = self.xp.full(self.initial_flow)

    def update(self, s2, flow_in_des, hold=False):
        """Advance one sample with ``S2`` [kg] and ``mdot_ai_des`` [kg/s]; return ``MAX_hat``."""
        xp = self.xp
        flow_ok = _finite(xp, flow_in_des) & (xp.abs(flow_in_des) < 10.0)
        self.mean_flow = xp.where(
            flow_ok,
            self._avg_a * self.mean_flow + (1 - self._avg_a) * xp.where(flow_ok, flow_in_des, 0.0),
            self.mean_flow,
        )
        if self.law == "off":
            return self.value
        regressor = flow_in_des if self.law == "original" else self.mean_flow
        ok = _finite(xp, s2, regressor) & flow_ok
        s2 = xp.where(ok, s2, 0.0)
        regressor = xp.where(ok, regressor, 0.0)
        return self._integrate(self.gain * s2 * regressor / self.value, hold)
