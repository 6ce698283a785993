"""The per-sample work of every node of the graph, without ROS: one core per node.

A core is built from its node's validated parameters (the schema of
:mod:`throttle_core.schemas`), takes the inputs of one sample as
``{topic: {signal: value}}`` and returns its outputs the same way, named as
:data:`throttle_core.registry.TOPICS` declares them (:func:`check_outputs`
holds every core to that).  The rclpy nodes only match inputs by stamp, call
:meth:`Core.step` and publish; the offline simulator calls the same cores in
the registry's order.  So the lock-step graph and the offline run are the
same computation.

With ``n`` None a core works on Python floats (the graph: one engine); with
``n`` draws on numpy arrays (batches).  Each core keeps a
:class:`~throttle_core.timing.Health` that its node reports on
``/diagnostics``.
"""

from __future__ import annotations

import importlib
import math

import numpy as np

from . import ops
from . import reference as ref
from .actuator import HELD, ActuatorSupervisor, StepLossMonitor, StepperThrottle, ThrottleDriver
from .adaptation import CtAdaptation, MaxAdaptation
from .baseline import PISpeedController
from .config import load_maps
from .plant import EnginePlant, LoadProfile
from .registry import NODES, TOPICS
from .sensors import FaultInjector, FirstOrderFilter, SensorNoise, invalid_reason
from .surfaces import ManifoldMassSurface, SpeedSurface
from .teststand import TestStandEngine
from .timing import ERROR, WARN, Health
from .units import deg_to_rad, rpm_to_rad_s

NAN = math.nan


def nan_signals(topic: str) -> dict:
    """Every signal of ``topic`` as NaN (a sample that could not be computed)."""
    return dict.fromkeys(TOPICS[topic].signals, NAN)


def check_outputs(name: str, outputs: dict) -> None:
    """Raise ValueError unless ``outputs`` holds exactly the declared signals of its topics."""
    spec = NODES[name]
    for topic, values in outputs.items():
        if topic not in spec.outputs:
            raise ValueError(f"{name} publishes {topic}, which its spec does not declare")
        expected = set(TOPICS[topic].signals)
        got = {k for k in values if not k.startswith("preview_")}
        if got != expected:
            raise ValueError(
                f"{name} on {topic}: missing {sorted(expected - got)}, "
                f"unknown {sorted(got - expected)}"
            )


class Core:
    """Base of the node cores: parameters, backend, health, live changes."""

    #: the node this core belongs to (registry name)
    node = ""

    def __init__(self, params: dict, n: int | None = None, maps=None):
        self.params = dict(params)
        self.n = n
        self.xp = ops.backend(n)
        self.h = params["sample_period_s"]
        self.health = Health()
        self._maps = maps

    @property
    def maps(self):
        """The controller's engine maps (loaded once, shared by the cores of a run)."""
        if self._maps is None:
            self._maps = load_maps(self.params)
        return self._maps

    def configure(self, params: dict, changed: set) -> None:
        """Take a live change of the parameters in ``changed``; raise ValueError to refuse."""
        self.params = dict(params)
        self.apply(changed)

    def apply(self, changed: set) -> None:
        """Hand changed values to the core objects (default: nothing is live)."""

    def check_lagged(self, topic: str, values: dict) -> str | None:
        """Why a lagged input's values are refused on receipt, or None."""
        return None

    def step(self, stamp_ns: int, inputs: dict) -> dict:
        """One sample: ``{topic: {signal: value}}`` in, the same out."""
        raise NotImplementedError

    def lagged_initials(self) -> dict:
        """Values of the lagged inputs before the first one arrives."""
        return {}


# ---------------------------------------------------------------------- plant
class EnginePlantCore(Core):
    """The simulated engine on its dynamometer, its sensors and its throttle driver.

    :meth:`sample` gives sample k's measurements and truth; :meth:`offer`
    hands a throttle command to the driver; :meth:`advance` integrates one
    period with the command the driver lets through.
    """

    node = "engine_plant"

    def __init__(self, params, n=None, maps=None, truth: dict | None = None, seeds=None):
        super().__init__(params, n, maps)
        p = self.params
        self.engine = build_engine(p, self.maps, n, truth)
        self.engine.reset(rpm_to_rad_s(p["initial_speed_rpm"]))
        if seeds is None:
            seeds = p["seed"] if n is None else [p["seed"] + i for i in range(n)]
        sigmas = noise_sigmas(p)
        if truth and "noise_speed" in truth:
            sigmas["speed"] = truth["noise_speed"]
        self.noise = SensorNoise(sigmas, seeds)
        self.faults = FaultInjector(p["fault.kind"], p["fault.start_s"], p["fault.duration_s"])
        self.h_ns = int(round(self.h * 1e9))
        lo, hi = self.engine.plate_range
        stepper = stepper_from(p)
        self.driver = ThrottleDriver(
            closed=lo,
            plate_range=(lo, hi),
            max_move=stepper.max_move,
            period_ns=self.h_ns,
            timeout_ns=int(p["watchdog.timeout_periods"] * self.h_ns),
            future_ns=int(p["stamps.future_tolerance_periods"] * self.h_ns),
        )
        self.k = 0
        self.applied = self.xp.to_float(self.engine.plate)
        self.limp_home = False

    def start(self, now_ns: int):
        """The driver starts at the plate's present angle."""
        self.driver.start(self.xp.to_float(self.engine.plate), now_ns)

    def sample(self, t: float) -> tuple[dict, str]:
        """Measurements and truth now (run time ``t``), and what the sensors do with them."""
        truth = self.engine.truth()
        meas = self.engine.measure(truth, self.noise.sample())
        meas, action = self.faults.apply(t, meas)
        truth = {
            **truth,
            "command_rad": self.applied,
            "limp_home": float(self.limp_home),
            "fault_active": float(self.faults.active(t)),
        }
        out = {
            "engine/speed": {"speed_rad_s": meas["speed_rad_s"]},
            "engine/throttle_position": {"plate_rad": meas["plate_rad"]},
            "engine/manifold_pressure": {"pressure_pa": meas["pressure_pa"]},
            "engine/manifold_temperature": {"temperature_k": meas["temperature_k"]},
            "engine/throttle_air_flow": {"flow_in_kg_s": meas["flow_in_kg_s"]},
            "engine/ground_truth": truth,
        }
        return out, action

    def offer(self, stamp_ns: int, value: float, now_ns: int) -> str | None:
        """A throttle command for the driver; the reason it was refused, or None."""
        return self.driver.offer(stamp_ns, value, now_ns)

    def advance(self, now_ns: int, command=None):
        """Integrate one period: the driver's command (or ``command``, a batch's own)."""
        if command is None:
            command = self.driver.tick(now_ns)
            self.limp_home = self.driver.limp_home
        self.applied = command
        self.engine.step(command)
        self.k += 1


def noise_sigmas(p: dict) -> dict:
    """Sensor noise sigma per channel (SI) from ``engine_plant`` parameters."""
    return {
        "speed": rpm_to_rad_s(p["noise.speed_rpm"]),
        "pressure": p["noise.pressure_pa"],
        "temperature": p["noise.temperature_k"],
        "flow_in": p["noise.flow_kg_s"],
    }


def load_profile(p: dict, torque=None) -> LoadProfile:
    """The dynamometer's load of ``engine_plant`` parameters."""
    return LoadProfile(
        torque=p["load.torque_nm"] if torque is None else torque,
        step_times=tuple(p["load.step_times_s"]),
        step_torques=tuple(p["load.step_torques_nm"]),
        speed_coefficient=p["load.speed_coefficient_nm_s_rad"],
        speed_ref=rpm_to_rad_s(p["load.speed_ref_rpm"]),
        fade_speed=rpm_to_rad_s(p["load.fade_speed_rpm"]),
    )


def build_engine(p: dict, maps, n=None, truth: dict | None = None):
    """The engine the plant simulates: on the maps, or the test stand (``engine``).

    ``truth`` replaces plant values per draw (``ct``, ``max_flow``,
    ``inertia``, ``fuel_delay``, ``delay_cycles``, ``load``) for batches.
    """
    o = truth or {}
    load = LoadProfile(
        **{**load_profile(p).__dict__, **({"torque": o["load"]} if "load" in o else {})}
    )
    kwargs = dict(
        ct=o.get("ct", p["plant.ct"]),
        max_flow=o.get("max_flow", p["plant.max_kg_s"]),
        inertia=o.get("inertia", p["plant.inertia_kg_m2"]),
        fuel_delay=o.get("fuel_delay", p["plant.fuel_delay_s"]),
        delay_cycles=o.get("delay_cycles", p["plant.delay_cycles"]),
        load=load,
        sample_period=p["sample_period_s"],
        substeps=p["substeps"],
        plate_rate=deg_to_rad(p["plant.plate_rate_deg_s"]),
        plate_range=(deg_to_rad(p["stepper.min_deg"]), deg_to_rad(p["stepper.max_deg"])),
        n=n,
    )
    if p["engine"] == "teststand":
        return TestStandEngine.from_params(p, **kwargs)
    return EnginePlant(maps, temperature=p["plant.temperature_k"], **kwargs)


# -------------------------------------------------------------------- sensing
class SensorFiltersCore(Core):
    """Speed filter and air mass by the gas law; an implausible sample gives NaN (and ERROR)."""

    node = "sensor_filters"

    def __init__(self, params, n=None, maps=None):
        super().__init__(params, n, maps)
        self.filter = FirstOrderFilter(params["speed_filter_time_constant_s"], self.h)
        self.air_mass = self.maps.air_mass

    def step(self, stamp_ns, inputs):
        """Filter sample k."""
        speed = inputs["engine/speed"]["speed_rad_s"]
        pressure = inputs["engine/manifold_pressure"]["pressure_pa"]
        temperature = inputs["engine/manifold_temperature"]["temperature_k"]
        if self.n is None:
            reason = invalid_reason(
                {"speed_rad_s": speed, "pressure_pa": pressure, "temperature_k": temperature}
            )
            if reason:
                self.health.report(ERROR, f"invalid measurement: {reason}")
                return {"sensor_filters/state": nan_signals("sensor_filters/state")}
        self.health.good("filtering")
        return {
            "sensor_filters/state": {
                "speed_filtered_rad_s": self.filter.update(speed),
                "air_mass_kg": self.air_mass(pressure, temperature),
                "pressure_pa": pressure,
                "temperature_k": temperature,
                "speed_measured_rad_s": speed,
            }
        }


class SpeedReferenceCore(Core):
    """The scenario's reference and its preview; reference time starts at the first sample."""

    node = "speed_reference"

    def __init__(self, params, n=None, maps=None):
        super().__init__(params, n, maps)
        self.t0: int | None = None
        self.apply(set())

    def apply(self, changed):
        """Rebuild the reference (every parameter is live)."""
        try:
            self.reference = build_reference(self.params)
        except ValueError as exc:
            raise ValueError(f"speed_reference: {exc}") from None
        count = int(math.floor(self.params["preview_horizon_s"] / self.h + 1e-9)) + 1
        # offsets in whole nanoseconds, as the message's time_from_start carries them
        h_ns = int(round(self.h * 1e9))
        self.offsets_list = [k * h_ns * 1e-9 for k in range(count)]
        self.offsets = np.array(self.offsets_list)

    def step(self, stamp_ns, inputs):
        """Reference at sample k and the preview from it."""
        if self.t0 is None:
            self.t0 = stamp_ns
        t = (stamp_ns - self.t0) * 1e-9
        speeds, accels = self.reference.sample(t + self.offsets)
        self.health.good(f"{self.params['profile']} reference")
        speeds, accels = speeds.tolist(), accels.tolist()
        return {
            "speed_reference": {
                "speed_rad_s": speeds[0],
                "accel_rad_s2": accels[0],
                "preview_offsets_s": self.offsets_list,
                "preview_speed_rad_s": speeds,
                "preview_accel_rad_s2": accels,
            }
        }


def build_reference(p: dict) -> ref.Reference:
    """The reference of ``speed_reference`` parameters."""
    profile = p["profile"]
    if profile == "sine":
        return ref.Sine(
            rpm_to_rad_s(p["mean_rpm"]),
            rpm_to_rad_s(p["amplitude_rpm"]),
            p["frequency_hz"],
            p["ramp_in_s"],
        )
    if profile == "step":
        return ref.SmoothStep(
            rpm_to_rad_s(p["step.initial_rpm"]),
            rpm_to_rad_s(p["step.final_rpm"]),
            p["step.time_s"],
            p["step.duration_s"],
        )
    if profile == "table":
        return ref.Table(p["table.times_s"], rpm_to_rad_s(np.asarray(p["table.speeds_rpm"])))
    return ref.Constant(rpm_to_rad_s(p["mean_rpm"]))


# ---------------------------------------------------------------- controllers
def _bounds(p: dict, prefix: str, nominal_key: str) -> tuple[float, float]:
    return (p[f"{prefix}.min_ratio"] * p[nominal_key], p[f"{prefix}.max_ratio"] * p[nominal_key])


def _in_bounds(value, bounds) -> bool:
    return math.isfinite(value) and bounds[0] * (1 - 1e-9) <= value <= bounds[1] * (1 + 1e-9)


class SpeedSurfaceCore(Core):
    """Reference guard, then the speed surface with its time advance (eqs 7-10, 20-23)."""

    node = "speed_surface"

    def __init__(self, params, n=None, maps=None):
        super().__init__(params, n, maps)
        p = self.params
        self.surface = SpeedSurface(
            self.maps,
            sample_period=self.h,
            n=n,
            filter_time_constant=p["speed_filter_time_constant_s"],
            filter_reference=p["filter_reference"],
            **self._gains(p),
        )
        self.guard = ref.ReferenceGuard(
            min_speed=rpm_to_rad_s(p["reference.min_speed_rpm"]),
            max_speed=rpm_to_rad_s(p["reference.max_speed_rpm"]),
            max_accel=rpm_to_rad_s(p["reference.max_accel_rpm_s"]),
            max_jerk=rpm_to_rad_s(p["reference.max_jerk_rpm_s2"]),
            sample_period=self.h,
        )
        self.ct_bounds = _bounds(p, "ct", "model.ct")
        self.short_preview = 0
        self._last_stamp: int | None = None

    @staticmethod
    def _gains(p):
        return dict(
            lambda1=p["lambda1"],
            inertia=p["model.inertia_kg_m2"],
            load_torque=p["model.load_torque_nm"],
            advance=p["time_advance.mode"],
            fuel_delay=p["time_advance.fuel_delay_s"],
            delay_cycles=p["time_advance.delay_cycles"],
            extra_advance=p["time_advance.extra_s"],
            switching_gain=rpm_to_rad_s(p["robust.switching_gain_rpm_s"]),
            boundary_layer=rpm_to_rad_s(p["robust.boundary_layer_rpm"]),
            integral_gain=p["robust.integral_gain_1_s2"],
            inertia_gain=p["robust.inertia_gain"],
            advance_gain=p["robust.advance_gain"],
            ident_lag=p["robust.ident_lag_s"],
            air_path_lead=p["robust.air_path_lead_s"],
        )

    def apply(self, changed):
        """Gains, advance model and robust terms change live; filter and integral carry on."""
        self.surface.configure(**self._gains(self.params))
        self.surface.filter_reference = self.params["filter_reference"]

    def lagged_initials(self):
        """The nominal C_t until the first estimate."""
        return {
            "adaptation/estimates": {
                "ct_hat": self.params["model.ct"],
                "max_hat_kg_s": NAN,
                "mean_flow_in_des_kg_s": NAN,
            }
        }

    def check_lagged(self, topic, values):
        """An estimate outside the adaptation's projection bounds is refused."""
        if self.n is None and not _in_bounds(values.get("ct_hat", NAN), self.ct_bounds):
            return (
                f"ct_hat {values.get('ct_hat')} outside [{self.ct_bounds[0]:g}, "
                f"{self.ct_bounds[1]:g}]"
            )
        return None

    def step(self, stamp_ns, inputs):
        """S1 and the desired air mass for sample k."""
        xp = self.xp
        speed = inputs["sensor_filters/state"]["speed_filtered_rad_s"]
        r = inputs["speed_reference"]
        ct_hat = inputs["adaptation/estimates"]["ct_hat"]
        out = nan_signals("speed_surface/state")
        w_req, a_req = r["speed_rad_s"], r["accel_rad_s2"]
        if not (math.isfinite(w_req) and math.isfinite(a_req)):
            self.health.report(ERROR, "reference is not finite")
            return {"speed_surface/state": out}
        dt = None if self._last_stamp is None else (stamp_ns - self._last_stamp) * 1e-9
        self._last_stamp = stamp_ns
        w_des, a_des, preview_acc, limited = self.guard.apply(
            w_req, a_req, r.get("preview_speed_rad_s"), r.get("preview_accel_rad_s2"), dt
        )
        if self.n is None and not (math.isfinite(speed) and _in_bounds(ct_hat, self.ct_bounds)):
            self.health.report(ERROR, "non-finite input (speed or C_t estimate)")
            return {"speed_surface/state": out}
        preview = None
        offsets = r.get("preview_offsets_s")
        if offsets is not None and len(offsets) > 1:
            preview = ops.Table1D.from_lists(offsets, preview_acc)
            if self.surface.advance == "preview" and offsets[-1] + 1e-9 < xp.to_float(
                self.surface.advance_time(speed)
            ):
                preview = None  # beyond the preview: eq (22) instead, and say so
                self.short_preview += 1
        sp = self.surface.update(speed, w_des, a_des, ct_hat, preview)
        if limited:
            self.health.report(
                WARN,
                "reference outside its limits: followed only within "
                "max speed, acceleration and jerk",
            )
        elif preview is None and self.surface.advance == "preview":
            self.health.report(WARN, "no preview covering the time advance: eq (22) used")
        else:
            self.health.good("tracking")
        out.update(sp)
        out.update(
            speed_des_rad_s=w_des,
            accel_des_rad_s2=a_des,
            ct_hat=ct_hat,
            saturated=sp["saturated"] * 1.0,
            reference_limited=float(limited),
        )
        return {"speed_surface/state": out}


class _ActuatorCore(Core):
    """A controller that owns the throttle: stepper plus supervisor (both actuator nodes)."""

    def __init__(self, params, n=None, maps=None):
        super().__init__(params, n, maps)
        self.stepper = stepper_from(self.params, n)
        self.supervisor = ActuatorSupervisor()
        self.commanded = False  # a command has gone out (the stepper's angle is the last one)
        self.step_loss = StepLossMonitor(
            self.stepper,
            deg_to_rad(self.params["step_loss.tolerance_deg"]),
            deg_to_rad(self.params["step_loss.min_rate_deg_s"]),
        )
        if self.step_loss.enabled and n is not None:
            raise ValueError(
                f"{self.node}: step_loss.tolerance_deg needs one engine (the stepper's learned "
                "rate is one number); a batch of draws runs without it"
            )

    def activate(self):
        """Arm: the next valid sample enables the actuator (returns a cleared trip's reason)."""
        return self.supervisor.arm()

    def deactivate(self, reason="deactivated"):
        """Disable: the plate goes to the safe angle."""
        self.supervisor.disarm(reason)

    def trip(self, reason: str) -> bool:
        """Latch a fault (True if this tripped it)."""
        return self.supervisor.trip(reason)

    def hold(self, reason: str) -> bool:
        """Plate to the safe angle until the next valid sample (True if this held it)."""
        return self.supervisor.hold(reason)

    #: the state topic of this actuator
    state_topic = ""

    def safe_outputs(self) -> dict:
        """The safe angle at once, without a sample (stale inputs: by then the driver's own
        timeout is closing the plate, and a walk from the stepper's last angle would open it)."""
        self.stepper.reset()
        command = self.stepper.update(NAN, False)
        self.commanded = True
        state = nan_signals(self.state_topic)
        state.update(command_rad=command, enabled=0.0, held=float(self.supervisor.state == HELD))
        return {"throttle/command": {"plate_rad": command}, self.state_topic: state}

    def actuate(self, plate_des, valid: bool, plate_meas):
        """The stepper command for this sample; (command, tracking)."""
        tracking, just_enabled = self.supervisor.sample(valid)
        slowed = False
        if tracking and not just_enabled:
            slowed = self.step_loss.observe(plate_meas)
        else:
            self.step_loss.reset()
        if just_enabled:
            # bumpless: from the measured plate, or from the last command if that is more
            # closed (the safe angle a hold sent: the driver follows it, and would refuse a
            # jump back to a plate that is still on its way down as faster than the stepper)
            last = self.stepper.angle
            start = self.stepper.xp.where(self.commanded & (last < plate_meas), last, plate_meas)
            self.stepper.reset(start)
        command = self.stepper.update(
            self.step_loss.limit(plate_des) if tracking else plate_des, tracking
        )
        self.step_loss.record(command)
        self.commanded = True
        if not valid:
            self.health.report(ERROR, f"fault, plate to the safe angle: {self.supervisor.reason}")
        elif self.supervisor.state == "tripped":
            self.health.report(ERROR, f"tripped, plate at the safe angle: {self.supervisor.reason}")
        elif not tracking:
            self.health.report(WARN, f"actuator {self.supervisor.state}: plate to the safe angle")
        elif slowed:
            self.health.report(
                WARN,
                f"stepper lost steps (the position sensor's plate moved off the count): rate "
                f"now {math.degrees(self.step_loss.rate):.0f} deg/s",
            )
        elif self.step_loss.steps < self.step_loss.max_steps:
            self.health.good(
                f"tracking, stepper slowed to {math.degrees(self.step_loss.rate):.0f} deg/s "
                f"after lost steps ({self.step_loss.losses} read)"
            )
        else:
            self.health.good("tracking")
        return command, tracking


def stepper_from(p: dict, n=None) -> StepperThrottle:
    """The stepper of a node's ``stepper.*`` and ``safe_angle_deg`` parameters."""
    return StepperThrottle(
        step=deg_to_rad(p["stepper.step_deg"]),
        max_rate=deg_to_rad(p["stepper.max_rate_deg_s"]),
        sample_period=p["sample_period_s"],
        angle_range=(deg_to_rad(p["stepper.min_deg"]), deg_to_rad(p["stepper.max_deg"])),
        safe_angle=deg_to_rad(p["safe_angle_deg"]),
        n=n,
    )


class ManifoldSurfaceCore(_ActuatorCore):
    """The manifold air-mass surface (eqs 11-18) and the stepper throttle actuator."""

    node = "manifold_surface"
    state_topic = "manifold_surface/state"

    def __init__(self, params, n=None, maps=None):
        super().__init__(params, n, maps)
        p = self.params
        self.surface = ManifoldMassSurface(
            self.maps,
            lambda2=p["lambda2"],
            filter_time_constant=p["mass_filter_time_constant_s"],
            sample_period=self.h,
            form=p["form"],
            pri_floor=p["pri_floor"],
            n=n,
        )
        self.max_bounds = _bounds(p, "max", "model.max_kg_s")

    def apply(self, changed):
        """Gain, form and PRI floor change live."""
        p = self.params
        self.surface.configure(lambda2=p["lambda2"], form=p["form"], pri_floor=p["pri_floor"])

    def lagged_initials(self):
        """The nominal MAX until the first estimate."""
        return {
            "adaptation/estimates": {
                "ct_hat": NAN,
                "max_hat_kg_s": self.params["model.max_kg_s"],
                "mean_flow_in_des_kg_s": NAN,
            }
        }

    def check_lagged(self, topic, values):
        """An estimate outside the adaptation's projection bounds is refused."""
        if self.n is None and not _in_bounds(values.get("max_hat_kg_s", NAN), self.max_bounds):
            return (
                f"max_hat_kg_s {values.get('max_hat_kg_s')} outside "
                f"[{self.max_bounds[0]:g}, {self.max_bounds[1]:g}]"
            )
        return None

    def step(self, stamp_ns, inputs):
        """S2, the plate angle and the stepper command for sample k."""
        xp = self.xp
        f = inputs["sensor_filters/state"]
        mass, speed, pressure = f["air_mass_kg"], f["speed_filtered_rad_s"], f["pressure_pa"]
        mass_des = inputs["speed_surface/state"]["mass_des_kg"]
        plate_meas = inputs["engine/throttle_position"]["plate_rad"]
        max_hat = inputs["adaptation/estimates"]["max_hat_kg_s"]
        # every value of the inputs, used or not: one NaN anywhere means a source is broken
        valid = xp.all_finite(
            *f.values(), *inputs["speed_surface/state"].values(), plate_meas, max_hat
        ) & (max_hat > 0.0)
        if self.n is None:
            # as the speed surface does with C_t: an estimate outside the projection's bounds
            # (a hostile or broken source; 5e-324 would make TC's divisor 0) is no estimate
            valid = bool(valid) and _in_bounds(max_hat, self.max_bounds)
        else:
            valid = bool(np.all(valid))
        out = nan_signals("manifold_surface/state")
        if valid:
            mf = self.surface.update(mass, speed, pressure, mass_des, max_hat)
            out.update(mf)
            out["saturated"] = mf["saturated"] * 1.0
            plate_des = mf["plate_des_rad"]
        else:
            plate_des = NAN
        command, tracking = self.actuate(plate_des, valid, plate_meas)
        out.update(command_rad=command, max_hat_kg_s=max_hat, enabled=float(tracking), held=0.0)
        return {"throttle/command": {"plate_rad": command}, "manifold_surface/state": out}


class AdaptationCore(Core):
    """The C_t and MAX estimates (section 5); they hold while the throttle saturates or is off."""

    node = "adaptation"

    def __init__(self, params, n=None, maps=None):
        super().__init__(params, n, maps)
        p = self.params
        self.ct = CtAdaptation(
            law=p["ct.law"],
            gain=p["ct.gain"],
            nominal=p["model.ct"],
            min_ratio=p["ct.min_ratio"],
            max_ratio=p["ct.max_ratio"],
            sample_period=self.h,
            inertia=p["model.inertia_kg_m2"],
            load_torque=p["model.load_torque_nm"],
            scale_invariant=p["ct.scale_invariant"],
            n=n,
        )
        self.max = MaxAdaptation(
            law=p["max.law"],
            gain=p["max.gain"],
            nominal=p["model.max_kg_s"],
            min_ratio=p["max.min_ratio"],
            max_ratio=p["max.max_ratio"],
            sample_period=self.h,
            average_time_constant=p["max.average_time_constant_s"],
            n=n,
        )

    def apply(self, changed):
        """Laws, gains and the model change live; the estimates carry on."""
        p = self.params
        for est, prefix in ((self.ct, "ct"), (self.max, "max")):
            est.configure(
                law=p[f"{prefix}.law"],
                gain=p[f"{prefix}.gain"],
                min_ratio=p[f"{prefix}.min_ratio"],
                max_ratio=p[f"{prefix}.max_ratio"],
            )
        self.ct.set_model(inertia=p["model.inertia_kg_m2"], load_torque=p["model.load_torque_nm"])
        self.ct.scale_invariant = p["ct.scale_invariant"]

    def step(self, stamp_ns, inputs):
        """Estimates after sample k."""
        sp, mf = inputs["speed_surface/state"], inputs["manifold_surface/state"]
        hold = (mf["saturated"] > 0.5) | (mf["enabled"] < 0.5)
        self.ct.update(sp["s1_rad_s"], sp["torque_des_nm"], hold)
        self.max.update(mf["s2_kg"], mf["flow_in_des_kg_s"], hold)
        self.health.good(f"C_t law {self.ct.law}, MAX law {self.max.law}")
        return {
            "adaptation/estimates": {
                "ct_hat": self.ct.value,
                "max_hat_kg_s": self.max.value,
                "mean_flow_in_des_kg_s": self.max.mean_flow,
            }
        }


class PIControllerCore(_ActuatorCore):
    """The PI baseline (with feedforward and anti-windup) and its stepper actuator."""

    node = "pi_controller"
    state_topic = "pi_controller/state"

    def __init__(self, params, n=None, maps=None):
        super().__init__(params, n, maps)
        p = self.params
        self.pi = PISpeedController(
            self.maps,
            sample_period=self.h,
            load_torque=p["model.load_torque_nm"],
            max_flow=p["model.max_kg_s"],
            temperature=p["temperature_k"],
            inertia=p["model.inertia_kg_m2"],
            filter_time_constant=p["speed_filter_time_constant_s"],
            angle_range=(self.stepper.min_angle, self.stepper.max_angle),
            n=n,
            **self._gains(p),
        )
        self._started = False

    @staticmethod
    def _gains(p):
        # deg per rpm -> rad per rad/s: (pi/180) / (pi/30) = 1/6
        return dict(
            kp=p["kp_deg_per_rpm"] / 6.0,
            ki=p["ki_deg_per_rpm_s"] / 6.0,
            feedforward=p["feedforward"],
            advance=p["time_advance_s"],
        )

    def apply(self, changed):
        """Gains and feedforward change live; the integrator carries on."""
        self.pi.configure(**self._gains(self.params))

    def step(self, stamp_ns, inputs):
        """The PI's plate angle and the stepper command for sample k."""
        xp = self.xp
        speed = inputs["sensor_filters/state"]["speed_filtered_rad_s"]
        r = inputs["speed_reference"]
        plate_meas = inputs["engine/throttle_position"]["plate_rad"]
        w_des, a_des = r["speed_rad_s"], r["accel_rad_s2"]
        valid = xp.all_finite(*inputs["sensor_filters/state"].values(), w_des, a_des, plate_meas)
        valid = bool(valid) if self.n is None else bool(np.all(valid))
        out = nan_signals("pi_controller/state")
        plate_des = NAN
        if valid:
            preview = None
            offsets = r.get("preview_offsets_s")
            if offsets is not None and len(offsets) > 1:
                preview = (
                    ops.Table1D.from_lists(offsets, r["preview_speed_rad_s"]),
                    ops.Table1D.from_lists(offsets, r["preview_accel_rad_s2"]),
                )
            if self.supervisor.state == "armed":
                self.pi.reset(plate_meas, w_des, a_des, preview)
            res = self.pi.update(speed, w_des, a_des, preview)
            plate_des = res["plate_des_rad"]
            out.update(res)
        command, tracking = self.actuate(plate_des, valid, plate_meas)
        out.update(
            command_rad=command,
            speed_des_rad_s=w_des,
            accel_des_rad_s2=a_des,
            enabled=float(tracking),
            held=0.0,
        )
        return {"throttle/command": {"plate_rad": command}, "pi_controller/state": out}


CORES = {
    cls.node: cls
    for cls in (
        EnginePlantCore,
        SensorFiltersCore,
        SpeedReferenceCore,
        SpeedSurfaceCore,
        ManifoldSurfaceCore,
        AdaptationCore,
        PIControllerCore,
    )
}


def core_class(name: str):
    """The core class of node ``name`` (as the registry names it)."""
    module, cls = NODES[name].core.split(":")
    return getattr(importlib.import_module(module), cls)


def live_parameters(name: str) -> set:
    """Parameters of node ``name`` that may change while it runs (the rest are read-only)."""
    return {p.name for p in NODES[name].schema.params if not p.read_only}
