"""The two sliding surfaces of the multi-surface controller (paper sections 3-4).

:class:`SpeedSurface` drives ``S1 = w - w_des`` with ``dS1/dt = -lambda1*S1``
(eqs 7-10) and advances the desired acceleration by the throttle-to-torque
delay (eqs 20-23).  Its output, the desired manifold air mass, is the synthetic
input of :class:`ManifoldMassSurface`, which drives ``S2 = m_a - m_a_des`` with
``dS2/dt = -lambda2*S2`` (eqs 11-18) and inverts the throttle map for the plate
angle (eq 14).

Beyond the paper, the speed surface has two robust additions, each a
parameter that is zero (off, the paper's law) by default:

* a switching term ``-J_e*k*sat(S1/phi)`` with a boundary layer ``phi``
  (Slotine and Li 1991, ch. 7): with ``k`` above the bound of the torque
  uncertainty divided by ``J_e`` it makes ``S1`` reach the layer in finite
  time however wrong the model is within that bound;
* integral action ``-J_e*k_i*integral(S1)``: it absorbs a constant torque
  error (an unknown load, a ``C_t`` error the adaptation is not running for)
  that would otherwise leave the steady error ``dT/(J_e*lambda1)``.  It holds
  while the desired torque saturates (anti-windup).

Both surfaces run on either backend of :mod:`throttle_core.ops`.  Their
result dicts are named as the signals of their state topics.
"""

from __future__ import annotations

from . import ops
from .maps import EngineMaps
from .plant import cycle_delay
from .sensors import FirstOrderFilter

ADVANCE_MODES = ("none", "extrapolate", "preview")
MANIFOLD_FORMS = ("modified", "plain")


def extrapolate_acceleration(history, n):
    """Quadratic extrapolation of ``wdot_des`` by ``n`` samples (eq 22).

    Parameters
    ----------
    history : sequence of 3 values
        ``wdot_des(t)``, ``wdot_des(t-h)``, ``wdot_des(t-2h)`` [rad/s^2].
    n : float or array
        Advance in samples, ``t_d/h``; need not be whole.
    """
    a0, a1, a2 = history
    return a0 + n * (a0 - a1) + 0.5 * n * n * (a0 - 2.0 * a1 + a2)


class SpeedSurface:
    """Speed surface with time advance: eqs (7)-(10) and (20)-(23).

    ``T_net_des = J_e*(wdot_adv - lambda1*S1 - k*sat(S1/phi) - k_i*int(S1)) + T_L`` and
    ``m_a_des = T'_net^-1(w_f, T_net_des/C_t_hat)``, where ``wdot_adv`` is the
    desired acceleration ``t_adv`` ahead: not advanced (``none``), extrapolated
    from the last three samples (``extrapolate``, eq 22) or read from the
    reference's preview (``preview``).  The advance
    ``t_adv = fuel_delay + delay_cycles*4*pi/w_f + extra`` models the plant's
    delay plus the lags the loop adds (filters, manifold).

    With ``filter_reference`` the speed reference passes through the same
    first-order filter as the measured speed before ``S1`` is formed, so that
    the filter's lag does not appear as a tracking error (the surface then
    compares like with like; ``S1 -> 0`` still means ``w -> w_des``, the filter
    being invertible).

    Parameters
    ----------
    maps : EngineMaps
    lambda1 : float, 1/s
    inertia : float, kg m^2; the controller's ``J_e``
    load_torque : float, N m; the controller's ``T_L``
    sample_period : float, s
    advance : {'none', 'extrapolate', 'preview'}
    fuel_delay, delay_cycles, extra_advance : float; the advance model [s, 1, s]
    filter_time_constant : float, s; the speed filter's, for ``filter_reference``
    filter_reference : bool
    switching_gain : float, rad/s^2; ``k`` of the switching term (0: off)
    boundary_layer : float, rad/s; ``phi``
    integral_gain : float, 1/s^2; ``k_i`` (0: off)
    n : None (one engine, floats) or number of draws
    """

    def __init__(
        self,
        maps: EngineMaps,
        *,
        lambda1=10.0,
        inertia=0.35,
        load_torque=67.7,
        sample_period=0.012,
        advance="preview",
        fuel_delay=0.01,
        delay_cycles=1.0,
        extra_advance=0.018,
        filter_time_constant=0.02,
        filter_reference=True,
        switching_gain=0.0,
        boundary_layer=2.0,
        integral_gain=0.0,
        n=None,
    ):
        if advance not in ADVANCE_MODES:
            raise ValueError(f"advance must be one of {ADVANCE_MODES}, got {advance!r}")
        self.xp = ops.backend(n)
        self.m = maps.on(self.xp)
        self._ref_filter = FirstOrderFilter(filter_time_constant, sample_period)
        self.sample_period = float(sample_period)
        self.filter_reference = bool(filter_reference)
        self.configure(
            lambda1=lambda1,
            inertia=inertia,
            load_torque=load_torque,
            advance=advance,
            fuel_delay=fuel_delay,
            delay_cycles=delay_cycles,
            extra_advance=extra_advance,
            switching_gain=switching_gain,
            boundary_layer=boundary_layer,
            integral_gain=integral_gain,
        )
        self.reset()

    def configure(
        self,
        *,
        lambda1,
        inertia,
        load_torque,
        advance,
        fuel_delay,
        delay_cycles,
        extra_advance,
        switching_gain,
        boundary_layer,
        integral_gain,
    ):
        """Set the gains and the model (live); the filter, history and integral carry on."""
        if advance not in ADVANCE_MODES:
            raise ValueError(f"advance must be one of {ADVANCE_MODES}, got {advance!r}")
        self.lambda1 = float(lambda1)
        self.inertia = float(inertia)
        self.load_torque = float(load_torque)
        self.advance = advance
        self.fuel_delay = float(fuel_delay)
        self.delay_cycles = float(delay_cycles)
        self.extra_advance = float(extra_advance)
        self.switching_gain = float(switching_gain)
        self.boundary_layer = float(boundary_layer)
        self.integral_gain = float(integral_gain)
        if self.integral_gain == 0.0 and hasattr(self, "integral"):
            self.integral = 0.0 * self.integral

    def reset(self):
        """Forget the filter, the acceleration history and the integral."""
        self._ref_filter.reset()
        self._accel_history = None
        self.integral = self.xp.full(0.0)

    def advance_time(self, speed):
        """``t_adv(w)`` [s]; 0 when the advance is off."""
        if self.advance == "none":
            return 0.0 * speed
        return cycle_delay(speed, self.fuel_delay, self.delay_cycles, self.xp) + self.extra_advance

    def update(self, speed, speed_des, accel_des, ct_hat, preview=None) -> dict:
        """One sample of the speed surface.

        Parameters
        ----------
        speed : filtered engine speed ``w_f`` [rad/s]
        speed_des, accel_des : reference ``w_des`` [rad/s] and ``wdot_des`` [rad/s^2] now
        ct_hat : current estimate of ``C_t`` [1]
        preview : (Table1D of acceleration [rad/s^2] against offset [s]) or None
            The reference's desired acceleration at ``t + offset``; needed in
            ``preview`` mode (without it the surface falls back to eq 22).

        Returns
        -------
        dict named as ``speed_surface/state``: ``s1_rad_s``, ``accel_used_rad_s2``,
        ``torque_des_nm``, ``mass_des_kg``, ``advance_s``, ``speed_ref_used_rad_s``,
        ``switching_nm``, ``integral_nm`` and ``saturated`` (the desired torque is
        outside what the map can give).
        """
        xp = self.xp
        ref = self._ref_filter.update(speed_des) if self.filter_reference else speed_des
        s1 = speed - ref
        if self._accel_history is None:
            self._accel_history = (accel_des, accel_des, accel_des)
        else:
            self._accel_history = (accel_des,) + self._accel_history[:2]
        t_adv = self.advance_time(speed)
        if self.advance == "none":
            accel = accel_des
        elif self.advance == "preview" and preview is not None:
            accel = xp.interp(t_adv, preview)
        else:
            accel = extrapolate_acceleration(self._accel_history, t_adv / self.sample_period)
        switching = 0.0 * s1
        if self.switching_gain > 0.0:
            switching = (
                -self.inertia * self.switching_gain * xp.clip(s1 / self.boundary_layer, -1.0, 1.0)
            )
        integral = -self.inertia * self.integral_gain * self.integral
        torque_des = (
            self.inertia * (accel - self.lambda1 * s1) + switching + integral + self.load_torque
        )
        mass_des = self.m.mass_for_torque(speed, torque_des / ct_hat)
        saturated = (mass_des <= self.m.mass_min) | (mass_des >= self.m.mass_max)
        if self.integral_gain > 0.0:
            # anti-windup: integrate only while the torque demand is within the map
            self.integral = xp.where(
                saturated, self.integral, self.integral + self.sample_period * s1
            )
        return {
            "s1_rad_s": s1,
            "accel_used_rad_s2": accel,
            "torque_des_nm": torque_des,
            "mass_des_kg": mass_des,
            "advance_s": t_adv,
            "speed_ref_used_rad_s": ref,
            "switching_nm": switching,
            "integral_nm": integral,
            "saturated": saturated,
        }


class ManifoldMassSurface:
    """Manifold air-mass surface: modified form (eqs 15-18) or plain form (eq 13).

    ``m_a_des`` is filtered (tau 0.02 s, section 6); the filter's derivative
    ``(m_a_des - m_a_des_f)/tau`` is ``mdot_a_des``.  ``S2 = m_a - m_a_des_f``;
    the desired throttle flow is ``mdot_ai_des = mdot_ao_hat + mdot_a_des -
    lambda2*S2`` with ``mdot_ao_hat = mdot_ao(w_f, m_a_des_f)`` in the modified
    form (eq 16, insensitive to the noise on ``m_a``) or ``mdot_ao(w_f, m_a)``
    in the plain form (eq 13).  The plate angle is ``TC^-1(mdot_ai_des /
    (MAX_hat*PRI))`` (eq 14), with the ``TC^-1`` argument clamped to [0, 1] and
    ``PRI`` floored at ``pri_floor`` (it vanishes as ``Pm -> Pa``).
    """

    def __init__(
        self,
        maps: EngineMaps,
        *,
        lambda2=80.0,
        filter_time_constant=0.02,
        sample_period=0.012,
        form="modified",
        pri_floor=0.05,
        n=None,
    ):
        self.xp = ops.backend(n)
        self.m = maps.on(self.xp)
        self._filter = FirstOrderFilter(filter_time_constant, sample_period)
        self.configure(lambda2=lambda2, form=form, pri_floor=pri_floor)

    def configure(self, *, lambda2, form, pri_floor):
        """Set the gain, form and PRI floor (live); the ``m_a_des`` filter carries on."""
        if form not in MANIFOLD_FORMS:
            raise ValueError(f"form must be one of {MANIFOLD_FORMS}, got {form!r}")
        self.lambda2 = float(lambda2)
        self.form = form
        self.pri_floor = float(pri_floor)

    def reset(self):
        """Forget the ``m_a_des`` filter."""
        self._filter.reset()

    def update(self, mass, speed, pressure, mass_des, max_hat) -> dict:
        """One sample.

        Parameters
        ----------
        mass : measured manifold air mass ``m_a`` [kg]
        speed : filtered engine speed [rad/s]
        pressure : measured manifold pressure [Pa]
        mass_des : desired air mass from the speed surface [kg]
        max_hat : current estimate of ``MAX`` [kg/s]

        Returns
        -------
        dict named as ``manifold_surface/state``: ``s2_kg``, ``mass_des_filtered_kg``,
        ``mass_des_rate_kg_s``, ``flow_out_hat_kg_s``, ``flow_in_des_kg_s``,
        ``plate_des_rad`` and ``saturated``: the throttle cannot give the desired
        flow (``TC^-1`` argument outside [0, 1]).
        """
        xp = self.xp
        mass_f = self._filter.update(mass_des)
        rate = self._filter.derivative()
        s2 = mass - mass_f
        flow_out = self.m.flow_out(speed, mass_f if self.form == "modified" else mass)
        flow_in_des = flow_out + rate - self.lambda2 * s2
        pri = xp.maximum(self.m.pri(pressure / self.m.ambient_pressure), self.pri_floor)
        tc_raw = flow_in_des / (max_hat * pri)
        tc = xp.clip(tc_raw, 0.0, 1.0)
        return {
            "s2_kg": s2,
            "mass_des_filtered_kg": mass_f,
            "mass_des_rate_kg_s": rate,
            "flow_out_hat_kg_s": flow_out,
            "flow_in_des_kg_s": flow_in_des,
            "plate_des_rad": self.m.tc_inverse(tc),
            "saturated": (tc_raw <= 0.0) | (tc_raw >= 1.0),
        }
