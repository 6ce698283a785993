"""The two sliding surfaces of the multi-surface controller (paper sections 3-4).

:class:`SpeedSurface` drives ``S1 = w - w_des`` with ``dS1/dt = -lambda1*S1``
(eqs 7-10) and advances the desired acceleration by the throttle-to-torque
delay (eqs 20-23).  Its output, the desired manifold air mass, is the synthetic
input of :class:`ManifoldMassSurface`, which drives ``S2 = m_a - m_a_des`` with
``dS2/dt = -lambda2*S2`` (eqs 11-18) and inverts the throttle map for the plate
angle (eq 14).

All inputs may be scalars or ``(n,)`` arrays (one per draw).
"""
from __future__ import annotations

import numpy as np

from .maps import EngineMaps
from .plant import cycle_delay
from .sensors import FirstOrderFilter

ADVANCE_MODES = ("none", "extrapolate", "preview")
MANIFOLD_FORMS = ("modified", "plain")


def extrapolate_acceleration(history, n):
    """Quadratic extrapolation of ``wdot_des`` by ``n`` samples (eq 22).

    Parameters
    ----------
    history : sequence of 3 arrays
        ``wdot_des(t)``, ``wdot_des(t-h)``, ``wdot_des(t-2h)`` [rad/s^2].
    n : float or array
        Advance in samples, ``t_d/h``; need not be whole.
    """
    a0, a1, a2 = history
    return a0 + n * (a0 - a1) + 0.5 * n * n * (a0 - 2.0 * a1 + a2)


class SpeedSurface:
    """Speed surface with time advance: eqs (7)-(10) and (20)-(23).

    ``T_net_des = J_e*(wdot_adv - lambda1*S1) + T_L`` and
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
    """

    def __init__(self, maps: EngineMaps, *, lambda1=10.0, inertia=0.35, load_torque=67.7,
                 sample_period=0.012, advance="preview", fuel_delay=0.01, delay_cycles=1.0,
                 extra_advance=0.02, filter_time_constant=0.02, filter_reference=True):
        if advance not in ADVANCE_MODES:
            raise ValueError(f"advance must be one of {ADVANCE_MODES}, got {advance!r}")
        self.maps = maps
        self.lambda1 = float(lambda1)
        self.inertia = float(inertia)
        self.load_torque = float(load_torque)
        self.sample_period = float(sample_period)
        self.advance = advance
        self.fuel_delay = float(fuel_delay)
        self.delay_cycles = float(delay_cycles)
        self.extra_advance = float(extra_advance)
        self.filter_reference = bool(filter_reference)
        self._ref_filter = FirstOrderFilter(filter_time_constant, sample_period)
        self._accel_history = None

    def reset(self):
        self._ref_filter.reset()
        self._accel_history = None

    def take_state(self, other: "SpeedSurface"):
        """Continue from ``other``'s filter and history (a live gain change without a bump)."""
        self._ref_filter = other._ref_filter
        self._accel_history = other._accel_history

    def advance_time(self, speed):
        """``t_adv(w)`` [s]; 0 when the advance is off."""
        if self.advance == "none":
            return np.zeros_like(np.asarray(speed, dtype=float))
        return cycle_delay(speed, self.fuel_delay, self.delay_cycles) + self.extra_advance

    def update(self, speed, speed_des, accel_des, ct_hat, preview=None) -> dict:
        """One sample of the speed surface.

        Parameters
        ----------
        speed : filtered engine speed ``w_f`` [rad/s]
        speed_des, accel_des : reference ``w_des`` [rad/s] and ``wdot_des`` [rad/s^2] now
        ct_hat : current estimate of ``C_t`` [1]
        preview : (offsets [s], accelerations [rad/s^2]) or None
            The reference's desired acceleration at ``t + offsets``; needed in
            ``preview`` mode (without it the surface falls back to eq 22).

        Returns
        -------
        dict with ``s1`` [rad/s], ``accel_used`` [rad/s^2], ``torque_des`` [N m],
        ``mass_des`` [kg], ``advance`` [s], ``speed_ref_used`` [rad/s], and
        ``saturated`` (bool): the desired torque is outside what the map can give.
        """
        speed = np.asarray(speed, dtype=float)
        accel_des = np.asarray(accel_des, dtype=float)
        ref = self._ref_filter.update(speed_des) if self.filter_reference else np.asarray(speed_des, float)
        s1 = speed - ref
        if self._accel_history is None:
            self._accel_history = [accel_des, accel_des, accel_des]
        else:
            self._accel_history = [accel_des] + self._accel_history[:2]
        t_adv = self.advance_time(speed)
        if self.advance == "none":
            accel = accel_des
        elif self.advance == "preview" and preview is not None:
            offsets, accels = preview
            accel = np.interp(t_adv, offsets, accels)
        else:
            accel = extrapolate_acceleration(self._accel_history, t_adv / self.sample_period)
        torque_des = self.inertia * (accel - self.lambda1 * s1) + self.load_torque
        mass_des = self.maps.mass_for_torque(speed, torque_des / ct_hat)
        grid = self.maps.mass_grid
        saturated = (mass_des <= grid[0]) | (mass_des >= grid[-1])
        return {"s1": s1, "accel_used": accel, "torque_des": torque_des,
                "mass_des": mass_des, "advance": t_adv, "speed_ref_used": ref,
                "saturated": saturated}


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

    def __init__(self, maps: EngineMaps, *, lambda2=80.0, filter_time_constant=0.02,
                 sample_period=0.012, form="modified", pri_floor=0.05):
        if form not in MANIFOLD_FORMS:
            raise ValueError(f"form must be one of {MANIFOLD_FORMS}, got {form!r}")
        self.maps = maps
        self.lambda2 = float(lambda2)
        self.form = form
        self.pri_floor = float(pri_floor)
        self._filter = FirstOrderFilter(filter_time_constant, sample_period)

    def reset(self):
        self._filter.reset()

    def take_state(self, other: "ManifoldMassSurface"):
        """Continue from ``other``'s ``m_a_des`` filter (a live gain change without a bump)."""
        self._filter = other._filter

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
        dict with ``s2`` [kg], ``mass_des_filtered`` [kg], ``mass_des_rate`` [kg/s],
        ``flow_out_hat``, ``flow_in_des`` [kg/s], ``plate_des`` [rad], and
        ``saturated`` (bool): the throttle cannot give the desired flow (TC^-1
        argument outside [0, 1]).
        """
        mass = np.asarray(mass, dtype=float)
        mass_f = self._filter.update(mass_des)
        rate = self._filter.derivative()
        s2 = mass - mass_f
        flow_out = self.maps.flow_out(speed, mass_f if self.form == "modified" else mass)
        flow_in_des = flow_out + rate - self.lambda2 * s2
        pri = np.maximum(self.maps.pri(np.asarray(pressure) / self.maps.ambient_pressure),
                         self.pri_floor)
        tc_raw = flow_in_des / (max_hat * pri)
        tc = np.clip(tc_raw, 0.0, 1.0)
        return {"s2": s2, "mass_des_filtered": mass_f, "mass_des_rate": rate,
                "flow_out_hat": flow_out, "flow_in_des": flow_in_des,
                "plate_des": self.maps.tc_inverse(tc), "saturated": (tc_raw <= 0.0) | (tc_raw >= 1.0)}
