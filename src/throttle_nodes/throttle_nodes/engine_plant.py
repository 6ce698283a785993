"""Engine/dynamometer plant simulator node: the graph's clock source.

Publishes every sample k (stamp ``t_k``): ``engine/speed``,
``engine/throttle_position``, ``engine/manifold_pressure``,
``engine/manifold_temperature``, ``engine/throttle_air_flow`` (noisy sensors)
and ``engine/ground_truth`` (noise-free state); in lock-step mode also
``/clock``.  Subscribes to ``throttle/command`` (plate angle for sample k).

Lock-step (``lockstep: true``, sim time): sample k+1 is computed only when the
command stamped ``t_k`` has arrived, so runs are deterministic and as fast as
the graph allows; if it does not come within ``lockstep_timeout_s`` the plate
goes to its closed stop for that sample (the throttle body's return spring)
and the fault is reported.  Real time (``lockstep: false``): a steady timer
samples every ``sample_period_s``; the command of the previous sample is
applied over the period, and with no command for ``watchdog.timeout_periods``
periods the plate springs closed (the throttle body's limp-home).

Parameters: the ``engine_plant`` schema of :mod:`throttle_core.schemas`
(plant truth ``plant.*``, load ``load.*``, noise ``noise.*``, ``duration_s``,
``seed``).  Diagnostics report the sensor-to-throttle latency (sample published
to command received), missed commands and the achieved period.
"""
from __future__ import annotations

import math
import time

from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import FluidPressure, JointState, Temperature

from throttle_core import config as cfg
from throttle_core.plant import samples_in
from throttle_core.schemas import ENGINE_PLANT
from throttle_core.sensors import SensorNoise, measure
from throttle_core.units import rpm_to_rad_s

from . import interfaces as itf
from .base import ThrottleNode, main as run_node

STARTUP_TIMEOUT_S = 60.0


class EnginePlantNode(ThrottleNode):
    """The plant, sampled every period; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__("engine_plant", ENGINE_PLANT, **kwargs)
        p = self.params
        self.maps = cfg.load_maps(p)
        self.plant = cfg.build_plant(p, self.maps)
        self.plant.reset(rpm_to_rad_s(p["initial_speed_rpm"]))
        self.noise = SensorNoise(cfg.noise_sigmas(p), p["seed"])
        self.h_ns = int(round(self.period_s * 1e9))
        self.k = 0
        self.finished = False
        self.exit_code = 0
        self.closed_plate = self.plant.plate_range[0]
        self.command = float(self.plant.plate[0])
        self.command_stamp: int | None = None
        self.missed = 0
        self._pubs = {
            itf.SPEED: self.create_publisher(JointState, itf.SPEED, itf.DATA_QOS),
            itf.THROTTLE_POSITION: self.create_publisher(JointState, itf.THROTTLE_POSITION, itf.DATA_QOS),
            itf.MANIFOLD_PRESSURE: self.create_publisher(FluidPressure, itf.MANIFOLD_PRESSURE, itf.DATA_QOS),
            itf.MANIFOLD_TEMPERATURE: self.create_publisher(Temperature, itf.MANIFOLD_TEMPERATURE, itf.DATA_QOS),
            itf.AIR_FLOW: self.create_publisher(JointState, itf.AIR_FLOW, itf.DATA_QOS),
            itf.GROUND_TRUTH: self.create_publisher(JointState, itf.GROUND_TRUTH, itf.DATA_QOS),
        }
        self.create_subscription(JointState, itf.COMMAND, self.command_callback, itf.DATA_QOS)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._sample_stamp: int | None = None
        self._previous_stamp: int | None = None
        self._silent = 0
        self._started = False
        self._waiting_since = time.monotonic()
        if p["lockstep"]:
            self._clock_pub = self.create_publisher(ClockMsg, itf.CLOCK, itf.CLOCK_QOS)
            self.create_timer(0.05, self.lockstep_watchdog_callback, clock=self._steady)
        self._waiting_for = {n.strip() for n in p["start_nodes"].split(",") if n.strip()}
        self._ready: set = set()
        if self._waiting_for:
            self.create_subscription(DiagnosticArray, itf.DIAGNOSTICS, self.diagnostics_callback,
                                     itf.DIAGNOSTICS_QOS)
        self._start_timer = self.create_timer(0.02, self.start_callback, clock=self._steady)
        self.set_health("OK", "waiting for the graph")

    # ---------------------------------------------------------- samples
    def stamp_ns(self) -> int:
        if self.params["lockstep"]:
            return self.k * self.h_ns
        return self.get_clock().now().nanoseconds

    def publish_sample(self):
        """Measure and publish sample k (and /clock in lock-step)."""
        stamp = self.stamp_ns()
        self._sample_stamp = stamp
        self._sample_wall = time.monotonic()
        self.stats.arrival(self._sample_wall)
        if self.params["lockstep"]:
            self._clock_pub.publish(ClockMsg(clock=itf.ns_to_stamp(stamp)))
        truth = self.plant.truth()
        meas = measure(truth, self.noise.sample(), self.params["plant.temperature_k"])
        fault = self.active_fault()
        if fault == "nan_speed":
            meas["speed"] = meas["speed"] * float("nan")
        elif fault == "pressure_out_of_range":
            meas["pressure"] = meas["pressure"] * 0.0 + 3.0e5
        # out of order: the sensors repeat the previous sample's stamp
        sensor_stamp = self._previous_stamp if fault == "out_of_order_stamps" and \
            self._previous_stamp is not None else stamp
        self._previous_stamp = stamp
        header_stamp = itf.ns_to_stamp(sensor_stamp)
        speed = itf.joint(sensor_stamp, itf.CRANKSHAFT, velocity=meas["speed"][0])
        plate = itf.joint(sensor_stamp, itf.THROTTLE_PLATE, position=meas["plate"][0])
        pressure = FluidPressure(fluid_pressure=float(meas["pressure"][0]),
                                 variance=self.params["noise.pressure_pa"] ** 2)
        pressure.header.stamp = header_stamp
        temperature = Temperature(temperature=float(meas["temperature"][0]) - 273.15,
                                  variance=self.params["noise.temperature_k"] ** 2)
        temperature.header.stamp = header_stamp
        flow = itf.signals(sensor_stamp, itf.AIR_FLOW_SIGNALS, [meas["flow_in"][0]])
        values = [truth["speed"][0], truth["air_mass"][0], truth["pressure"][0], truth["plate"][0],
                  truth["torque_delayed"][0], truth["torque_now"][0], truth["load"][0],
                  truth["flow_in"][0], truth["flow_out"][0], truth["delay"][0], self.command,
                  float(fault != "none")]
        ground = itf.signals(stamp, itf.GROUND_TRUTH_SIGNALS, values)
        sensors = () if fault == "stale_sensors" else (
            (itf.SPEED, speed), (itf.THROTTLE_POSITION, plate), (itf.MANIFOLD_PRESSURE, pressure),
            (itf.MANIFOLD_TEMPERATURE, temperature), (itf.AIR_FLOW, flow))
        for topic, msg in (*sensors, (itf.GROUND_TRUTH, ground)):
            self._pubs[topic].publish(msg)

    def active_fault(self) -> str:
        """The injected sensor fault at this sample ('none' outside its window)."""
        kind = self.params["fault.kind"]
        t = self.k * self.period_s
        start = self.params["fault.start_s"]
        if kind != "none" and start <= t < start + self.params["fault.duration_s"]:
            return kind
        return "none"

    def advance(self, plate_command: float):
        """Integrate one period holding ``plate_command``; finish at ``duration_s``."""
        if not math.isfinite(plate_command):
            plate_command = self.closed_plate
        self.command = plate_command
        self.plant.step(plate_command)
        self.k += 1
        duration = self.params["duration_s"]
        if duration > 0.0 and self.k >= samples_in(duration, self.period_s):
            self.finished = True
            self.get_logger().info(f"run complete: {self.k} samples, {self.missed} missed commands")

    # --------------------------------------------------------- lock-step
    def diagnostics_callback(self, msg: DiagnosticArray):
        namespace = self.get_namespace().rstrip("/")
        for status in msg.status:
            ns, _, name = status.name.rpartition("/")
            if ns == namespace and name in self._waiting_for and any(
                    kv.key == "inputs_connected" and kv.value == "True" for kv in status.values):
                self._ready.add(name)

    def start_callback(self):
        """Start sampling once every node of ``start_nodes`` has its inputs connected.

        Each node reports on /diagnostics when all its input topics have a
        publisher; waiting for that (or the start-up timeout) means no node
        misses the start of a run while DDS discovery catches up.
        """
        missing = self._waiting_for - self._ready
        ready = not missing and (not self._waiting_for or self.count_publishers(itf.COMMAND) > 0)
        if not ready and time.monotonic() - self._waiting_since < STARTUP_TIMEOUT_S:
            return
        if not ready:
            self.set_health("WARN", f"starting before {sorted(missing)} reported ready")
        else:
            self.set_health("OK", "running")
        self._start_timer.cancel()
        self._started = True
        self._waiting_since = time.monotonic()
        if self.params["lockstep"]:
            self.publish_sample()
        else:
            self.create_timer(self.period_s, self.realtime_callback, clock=self._steady)

    def command_callback(self, msg: JointState):
        stamp = itf.stamp_to_ns(msg.header.stamp)
        value = itf.joint_value(msg, itf.THROTTLE_PLATE, "position")
        if not self.params["lockstep"]:
            if self.command_stamp is None or stamp > self.command_stamp:
                self.command_stamp, self._latest_command = stamp, value
                self.stats.done(self._sample_wall, time.monotonic() - self._sample_wall)
            return
        if self.finished or not self._started or stamp != self._sample_stamp:
            return                          # an old or repeated command
        self.stats.done(self._sample_wall, time.monotonic() - self._sample_wall)
        self.advance(value)
        self._waiting_since = time.monotonic()
        if not self.finished:
            self.publish_sample()

    def lockstep_watchdog_callback(self):
        if self.finished or not self._started:
            return
        limit = STARTUP_TIMEOUT_S if self.k == 0 else self.params["lockstep_timeout_s"]
        if time.monotonic() - self._waiting_since > limit:
            self.missed += 1
            self.set_health("ERROR", f"no throttle command for sample {self.k} within {limit:.2f} s: "
                                     "plate closed")
            self.advance(self.closed_plate)
            self._waiting_since = time.monotonic()
            if not self.finished:
                self.publish_sample()

    # --------------------------------------------------------- real time
    def realtime_callback(self):
        if self.finished:
            return
        if self._sample_stamp is not None:      # a sample is out: apply its command over the period
            fresh = self.command_stamp is not None and self.command_stamp >= self._sample_stamp
            if fresh:
                if self._silent >= self.params["watchdog.timeout_periods"]:
                    self.set_health("OK", "throttle commands resumed")
                self._silent = 0
                command = self._latest_command
            else:
                self.missed += 1
                self._silent += 1
                command = self.command
                if self._silent >= self.params["watchdog.timeout_periods"]:
                    command = self.closed_plate
                    self.set_health("ERROR", f"no throttle command for {self._silent} periods: plate closed")
            self.advance(command)
            if self.finished:
                return
        self.publish_sample()

    def diagnostic_values(self) -> dict:
        values = super().diagnostic_values()
        values["missed_commands"] = self.missed
        values["sample"] = self.k
        return values


def main(args=None):
    run_node(EnginePlantNode, args)


if __name__ == "__main__":
    main()
