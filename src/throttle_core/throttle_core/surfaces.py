"""The two sliding surfaces of the multi-surface controller (paper sections 3-4).

:class:`SpeedSurface` drives ``S1 = w - w_des`` with ``dS1/dt = -lambda1*S1``
(eqs 7-10) and advances the desired acceleration by the throttle-to-torque
delay (eqs 20-23).  Its output, the desired manifold air mass, is the synthetic
input of :class:`ManifoldMassSurface`, which drives ``S2 = m_a - m_a_des`` with
``dS2/dt = -lambda2*S2`` (eqs 11-18) and inverts the throttle map for the plate
angle (eq 14).

Beyond the paper, the speed surface has five robust additions, each a
parameter that is zero (off, the paper's law) by default:

* a switching term ``-J_e*k*sat(S1/phi)`` with a boundary layer ``phi``
  (Slotine and Li 1991, ch. 7): with ``k`` above the bound of the torque
  uncertainty divided by ``J_e`` it makes ``S1`` reach the layer in finite
  time however wrong the model is within that bound;
* integral action ``-J_e*k_i*integral(S1)``: it absorbs a constant torque
  error (an unknown load, a ``C_t`` error the adaptation is not running for)
  that would otherwise leave the steady error ``dT/(J_e*lambda1)``.  It holds
  while the desired torque saturates (anti-windup);
* an inertia estimate ``J_hat`` in place of ``J_e``, identified from the
  engine's own response, not from the tracking error: the loop's lag at
  3 Hz puts ``S1`` more than 90 degrees behind the reference's acceleration
  (a gradient on ``S1*wdot_des`` would drive the estimate the wrong way),
  while the engine's acceleration follows the torque it was asked for one
  advance earlier in phase, ``J*dw/dt = T_des(t - t_adv) - T_L``.  Both sides
  pass the same filters (the speed filter and a 30 ms one against the
  differentiated noise), and the equation error ``eps = J_hat*a_f -
  (T_f - T_L)`` drives the normalised gradient ``dJ_hat/dt =
  -gamma_J*eps*z/(J_hat*(z0^2 + z^2))``, whose instrument ``z`` is the
  reference's acceleration under the same filters: free of the sensor
  noise, so the estimate is not biased by it (an instrumental variable;
  Ljung, "System Identification", 1999, sec. 7.6).  ``z0`` (20 rad/s^2)
  keeps a steady speed from amplifying the noise.  Projected to
  ``[0.25, 4]*J_e`` (``INERTIA_BOUNDS``), frozen while the torque demand saturates;
* an advance estimate ``t_hat`` in place of the modelled ``t_adv``, from the
  same equation error: the torque is read ``t_hat + t_lag`` back, between
  samples, and a loop delay longer by ``d`` leaves ``eps = -d*dT/dt``, where
  ``dT/dt`` is about ``J_hat`` times the reference's jerk one advance
  earlier; so ``dt_hat/dt = -gamma_t*eps*zj/(J_hat*(zj0^2 + zj^2))`` with the
  filtered reference's jerk ``zj`` as the instrument (at a sine orthogonal to
  the inertia estimate's ``z``, so the two do not trade against each other).
  On the test stand the fuel latency moves the fuel path only, so the mean
  of the two paths, where the fundamental's phase is, moves by half of it:
  the estimate settles 4-5 ms later for 10 ms more latency.  ``t_lag``
  (``ident_lag_s``) is the part of the delay from the demand to the
  acceleration that the best-tracking advance leaves out, measured where
  ``t_adv`` was calibrated: on the test stand the estimate's equation error
  crosses zero 3.75-4.5 ms beyond the calibrated advance (3 Hz, seed 1).
  Projected to ``t_adv +/- 30 ms``, frozen while the torque demand
  saturates.  (An earlier law correlated ``S1`` with the modelled loop's
  response to the jerk; beside the inertia estimate it settled biased and
  stayed off.)
* a direction-dependent advance (``air_path_lead``, ``L``): a port-injected
  engine burns ``min(fuel, air/AFR)``, and its fuel was metered from the air
  one fuel path earlier, so its torque follows a rising charge late (lean,
  fuel-limited) and a falling one early (rich, air-limited): ``T(t) =
  min(c(t - d_a), c(t - d_f))``, ``c`` the charge in torque units, ``d_f -
  d_a`` about 31 ms on the test stand at 3000 rpm (``python -m
  throttle_core.teststand``).  For a sine of swing ``A`` the minimum of two
  copies ``delta`` apart is the copy at the mean delay times
  ``cos(Omega*delta/2)`` less ``A*sin(Omega*delta/2)*|cos|``: a second harmonic
  of ``(4/(3*pi))*sin(Omega*delta/2)*A`` (12 % of the swing at 3 Hz) that no
  single advance inverts.  Its inverse is the larger of the two demands,
  ``c(t) = max(T(t + d_a), T(t + d_f))``: on a rising piece the fuel path's
  term is the larger and the engine takes it late, on a falling one the air
  path's, so ``min(c(t - d_a), c(t - d_f)) = T(t)``.  The surface asks the
  map for the air mass of ``max(T_des(t_adv + L/2), T_des(t_adv - L/2))``:
  centred on ``t_adv``, since the single advance (``extra_s``, calibrated)
  matches the mean of the two paths, where the fundamental's phase is.
  Only the mass demand takes the maximum: ``torque_des_nm``, what the
  engine is to make, stays the single advance's, and so do the inertia
  identification and the adaptation (fed the maximum, they read its mean
  and second harmonic as torque the engine made: at ``L`` 30 ms ``J_hat``
  settled 6 % higher and the error's fundamental rose from 7.7 to 12.8
  rpm).  Measured on the test stand (3 Hz, seed 1, the robust mode's
  other additions on): the error's second harmonic 7.3 against 3.6 rpm with
  ``L`` 25 ms; the robust mode's 20 ms is the best peak over 40 seeds at
  2 and 3 Hz (with the advance estimate on, 22.5-27.5 ms were), below the
  31 ms of the paths because the manifold loop rounds the maximum's corners.
  While the reference runs faster than ``IDENT_MAX_HZ`` (its band is
  ``"fast"``) the lead is dropped: at 5 Hz +/-50 rpm the maximum's mean
  costs more than its second harmonic gains (worst peak over 6 seeds, 15 s
  runs counted from 5 s: 29 rpm without it against 54 rpm with ``L`` 25 ms).
"""

from __future__ import annotations

import math

from . import ops
from .maps import EngineMaps
from .plant import cycle_delay
from .sensors import FirstOrderFilter
from .schemas import SAMPLE_PERIOD_S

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
    inertia_gain : float, kg m^2/s; ``gamma_J`` of the inertia estimate (0: off)
    advance_gain : float, 1/s; ``gamma_t`` of the advance estimate (0: off)
    ident_lag : float, s; ``t_lag``, the estimates read the torque ``t_adv + t_lag`` back
    air_path_lead : float, s; ``L`` of the direction-dependent advance (0: off)
    n : None (one engine, floats) or number of draws
    """

    #: Projection of the inertia estimate, as fractions of the model's ``J_e``.
    INERTIA_BOUNDS = (0.25, 4.0)
    #: Projection of the advance estimate around the modelled advance [s].
    ADVANCE_SPAN = 0.03
    #: The inertia estimate's noise filter [s] and its normalisation ``z0`` [rad/s^2].
    IDENT_TIME_CONSTANT = 0.03
    IDENT_Z0 = 20.0
    #: The advance estimate's normalisation [rad/s^3]: ``IDENT_Z0`` at 2 Hz.
    IDENT_JERK0 = 2.0 * math.pi * 2.0 * IDENT_Z0
    #: The estimates learn only from references slower than this [Hz]: the engine's torque
    #: follows rising air on the fuel path and falling air on the air path, about 30 ms apart
    #: (``python -m throttle_core.teststand``), so the phase from torque to acceleration is
    #: uncertain by Omega*30 ms, about 50 deg at 4.5 Hz; beyond it the correlations mislead (at
    #: 5 Hz, ungated, they drove the inertia estimate to its bound and the loop unstable).
    IDENT_MAX_HZ = 4.5
    #: The reference's band (below or above ``IDENT_MAX_HZ``) changes only once the spectral
    #: estimate has stayed on the other side for this long [s], one period at 4 Hz: over the
    #: reference's first period the 1 s means are short sums that flicker across the limit (a
    #: 5 Hz sine's ramp-in read as slower for 7 samples, and the inertia estimate learned from
    #: them, 0.35 -> 0.29 kg m^2, then froze there).  Measured at 3 Hz over 20 seeds with the
    #: earlier robust gains (gamma_J 1, the advance estimate on): the worst peak 22.7 / 20.5 /
    #: 21.3 rpm with 0.12 / 0.25 / 0.36 s, 21.2 rpm with no wait.
    BAND_HOLD_S = 0.25

    def __init__(
        self,
        maps: EngineMaps,
        *,
        lambda1=10.0,
        inertia=0.35,
        load_torque=67.7,
        sample_period=SAMPLE_PERIOD_S,
        advance="preview",
        fuel_delay=0.01,
        delay_cycles=1.0,
        extra_advance=0.018,
        filter_time_constant=0.02,
        filter_reference=True,
        switching_gain=0.0,
        boundary_layer=2.0,
        integral_gain=0.0,
        inertia_gain=0.0,
        advance_gain=0.0,
        ident_lag=0.0,
        air_path_lead=0.0,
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
            inertia_gain=inertia_gain,
            advance_gain=advance_gain,
            ident_lag=ident_lag,
            air_path_lead=air_path_lead,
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
        inertia_gain=0.0,
        advance_gain=0.0,
        ident_lag=0.0,
        air_path_lead=0.0,
    ):
        """Set the gains and the model (live); the filter, history and estimates carry on."""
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
        self.inertia_gain = float(inertia_gain)
        self.advance_gain = float(advance_gain)
        self.ident_lag = float(ident_lag)
        self.air_path_lead = float(air_path_lead)
        if hasattr(self, "integral"):
            if self.integral_gain == 0.0:
                self.integral = 0.0 * self.integral
            if self.inertia_gain == 0.0:
                self.inertia_ratio = 0.0 * self.inertia_ratio + self.inertia
            if self.advance_gain == 0.0:
                self.advance_offset = 0.0 * self.advance_offset

    def reset(self):
        """Forget the filter, the acceleration history, the integral and the estimates."""
        self._ref_filter.reset()
        self._accel_history = None
        self.integral = self.xp.full(0.0)
        # the identified J_e/C_t [kg m^2]: the inertia in the map's torque units
        self.inertia_ratio = self.xp.full(self.inertia)
        self.advance_offset = self.xp.full(0.0)
        self._torques: list = []
        self._last_speed = None
        tau = self._ref_filter.time_constant
        self._ident = {
            name: [FirstOrderFilter(tau, self.sample_period)]
            + [FirstOrderFilter(self.IDENT_TIME_CONSTANT, self.sample_period)]
            for name in ("torque", "instrument")
        }
        self._ident["accel"] = [FirstOrderFilter(self.IDENT_TIME_CONSTANT, self.sample_period)]
        self._last_accel = None
        self._accel_sq = self._jerk_sq = 0.0
        self._spectrum_pole = math.exp(-self.sample_period / 1.0)
        # the band, and the last sample's side with how many samples in a row had it
        self._band, self._side, self._side_run = "unknown", None, 0
        self._band_hold = max(1, int(round(self.BAND_HOLD_S / self.sample_period)))

    def advance_time(self, speed):
        """``t_adv(w)`` [s] (with the adapted offset); 0 when the advance is off."""
        if self.advance == "none":
            return 0.0 * speed
        return (
            cycle_delay(speed, self.fuel_delay, self.delay_cycles, self.xp)
            + self.extra_advance
            + self.advance_offset
        )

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
        ``switching_nm``, ``integral_nm``, ``inertia_hat_kg_m2`` and ``saturated``
        (the desired torque is outside what the map can give).
        """
        xp = self.xp
        ref = self._ref_filter.update(speed_des) if self.filter_reference else speed_des
        s1 = speed - ref
        if self._accel_history is None:
            self._accel_history = (accel_des, accel_des, accel_des)
        else:
            self._accel_history = (accel_des,) + self._accel_history[:2]
        t_adv = self.advance_time(speed)
        accel = demand = self._accel_at(t_adv, accel_des, preview)
        band = self._reference_band(accel_des)
        if self.air_path_lead > 0.0 and self.advance != "none" and band != "fast":
            half = 0.5 * self.air_path_lead
            demand = xp.maximum(
                self._accel_at(t_adv + half, accel_des, preview),
                self._accel_at(t_adv - half, accel_des, preview),
            )
        # J_hat = (J_e/C_t)_hat * C_t_hat: the dynamics identify the ratio, the C_t estimate
        # (the load balance) the scale, so an adapting C_t does not drag the inertia along
        inertia = (
            self.inertia_ratio * ct_hat if self.inertia_gain > 0.0 else self.inertia + 0.0 * s1
        )
        switching = 0.0 * s1
        if self.switching_gain > 0.0:
            switching = (
                -inertia * self.switching_gain * xp.clip(s1 / self.boundary_layer, -1.0, 1.0)
            )
        integral = -inertia * self.integral_gain * self.integral
        torque_des = inertia * (accel - self.lambda1 * s1) + switching + integral + self.load_torque
        # the torque the engine is to make; with the air-path lead, the demand that makes it
        demand_des = torque_des if demand is accel else torque_des + inertia * (demand - accel)
        mass_des = self.m.mass_for_torque(speed, demand_des / ct_hat)
        saturated = (mass_des <= self.m.mass_min) | (mass_des >= self.m.mass_max)
        h = self.sample_period
        if self.integral_gain > 0.0:
            # anti-windup: integrate only while the torque demand is within the map
            self.integral = xp.where(saturated, self.integral, self.integral + h * s1)
        loop_delay = xp.to_float(t_adv)  # the loop delay in samples is one number for a batch
        slow = band == "slow"
        if (self.inertia_gain > 0.0 or self.advance_gain > 0.0) and slow:
            self._identify(speed, torque_des / ct_hat, accel_des, loop_delay, saturated, ct_hat)
        return {
            "s1_rad_s": s1,
            "accel_used_rad_s2": accel,
            "torque_des_nm": torque_des,
            "mass_des_kg": mass_des,
            "advance_s": t_adv,
            "speed_ref_used_rad_s": ref,
            "switching_nm": switching,
            "integral_nm": integral,
            "inertia_hat_kg_m2": inertia,
            "saturated": saturated,
        }

    def _accel_at(self, offset, accel_des, preview):
        """``wdot_des(t + offset)``: from the preview, by eq (22), or now (advance ``none``)."""
        if self.advance == "none":
            return accel_des
        if self.advance == "preview" and preview is not None:
            return self.xp.interp(offset, preview)
        return extrapolate_acceleration(self._accel_history, offset / self.sample_period)

    def _reference_band(self, accel_des) -> str:
        """``"slow"``, ``"fast"`` or (until the first change) ``"unknown"``: where the reference's
        dominant frequency, ``sqrt(<jerk^2>/<accel^2>)``, is against ``IDENT_MAX_HZ``.

        Both means first-order over 1 s, from the first sample; one number for a batch (the
        reference is the same for every draw).  The band changes once the estimate has been on
        the other side for ``BAND_HOLD_S``.  The estimates learn only in ``"slow"``; the
        air-path lead is dropped only in ``"fast"``.
        """
        accel = self.xp.to_float(accel_des)
        last, self._last_accel = self._last_accel, accel
        if last is None:
            self._accel_sq = accel * accel
            return self._band
        jerk = (accel - last) / self.sample_period
        a = self._spectrum_pole
        self._accel_sq = a * self._accel_sq + (1.0 - a) * accel * accel
        self._jerk_sq = a * self._jerk_sq + (1.0 - a) * jerk * jerk
        limit = 2.0 * math.pi * self.IDENT_MAX_HZ
        side = "slow" if self._jerk_sq < limit * limit * self._accel_sq else "fast"
        self._side_run = self._side_run + 1 if side == self._side else 1
        self._side = side
        if self._side_run >= self._band_hold:
            self._band = side
        return self._band

    def _identify(self, speed, torque_map, accel_des, loop_delay, saturated, ct_hat):
        """One step of the inertia and advance estimates (module docstring): the filtered
        equation error of ``J*dw/dt = T(t - t_adv) - T_L``, the torque read ``t_adv`` back
        between samples.

        In the map's torque units: the engine makes ``C_t*T_map``, so ``J*dw/dt = C_t*T_map -
        T_L`` and the regression of the acceleration on ``T_map - T_L/C_t_hat`` identifies
        ``J/C_t``, whatever the C_t estimate is doing meanwhile.  A loop delay longer than
        ``t_adv`` by ``d`` leaves the error ``-d*dT/dt``, ``dT/dt`` about ``J/C_t`` times the
        reference's jerk ``t_adv`` earlier: the advance's gradient takes the filtered jerk as
        its instrument (orthogonal to the acceleration's at a sine).  A batch reads every
        draw's torque at the first draw's delay (``loop_delay`` is one number), so with the
        advance estimate on, a batch's other draws are read at a delay that is not their own.
        """
        xp, h = self.xp, self.sample_period
        self._torques.append(torque_map)
        if len(self._torques) > 64:
            del self._torques[0]
        # x <= len - 2 keeps both reads in the history (one sample of it: d = -1, frac 0, the
        # one torque twice)
        x = min(max((loop_delay + self.ident_lag) / h, 0.0), len(self._torques) - 2.0)
        d = int(x)
        frac = x - d
        delayed = (1.0 - frac) * self._torques[-1 - d] + frac * self._torques[-2 - d]
        last, self._last_speed = self._last_speed, speed
        if last is None:
            return
        f = self._ident
        accel = f["accel"][0].update((speed - last) / h)  # speed is already the filtered one
        torque = f["torque"][1].update(f["torque"][0].update(delayed))
        z_last = f["instrument"][1].value
        z = f["instrument"][1].update(f["instrument"][0].update(accel_des))
        if len(self._torques) <= d + 2:
            return  # not a full loop delay of history yet
        r = self.inertia_ratio
        eps = xp.where(saturated, 0.0, r * accel - (torque - self.load_torque / ct_hat))
        if self.inertia_gain > 0.0:
            step = -self.inertia_gain * h * eps * z / (r * (self.IDENT_Z0**2 + z * z))
            lo, hi = self.INERTIA_BOUNDS
            self.inertia_ratio = xp.clip(r + step, lo * self.inertia, hi * self.inertia)
        if self.advance_gain > 0.0 and z_last is not None:
            zj = (z - z_last) / h  # the filtered reference's jerk
            step = -self.advance_gain * h * eps * zj / (r * (self.IDENT_JERK0**2 + zj * zj))
            self.advance_offset = xp.clip(
                self.advance_offset + step, -self.ADVANCE_SPAN, self.ADVANCE_SPAN
            )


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
        sample_period=SAMPLE_PERIOD_S,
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
