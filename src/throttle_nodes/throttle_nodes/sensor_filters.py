"""Sensor filter node: filtered speed and manifold air mass for sample k.

Subscribes: ``engine/speed``, ``engine/manifold_pressure``,
``engine/manifold_temperature``.  Publishes ``sensor_filters/state`` (named
signals ``speed_filtered_rad_s``, ``air_mass_kg`` from the ideal gas law,
``manifold_pressure_pa``, ``manifold_temperature_k``, ``speed_measured_rad_s``)
once all three measurements of a sample have arrived.

An invalid sample (non-finite, or outside the physical range: speed 0-1500
rad/s, pressure 0-2 bar, temperature 200-400 K) is not fed to the filter; the
node publishes NaN for that sample, which drives the actuator to its safe
position, and reports ERROR with the reason.  A measurement whose stamp is not
after the last sample's (out of order, repeated) is dropped and reported; the
actuator's watchdog then sees no new sample and goes safe.

Parameters: ``sample_period_s``, ``maps_file`` (for the manifold volume),
``speed_filter_time_constant_s``, ``watchdog.timeout_periods``.
"""
from __future__ import annotations

import math
import time

from sensor_msgs.msg import FluidPressure, JointState, Temperature

from throttle_core import config as cfg
from throttle_core.schemas import SENSOR_FILTERS

from . import interfaces as itf
from .base import SampleSync, ThrottleNode, main as run_node

LIMITS = {"speed": (0.0, 1500.0), "pressure": (0.0, 2.0e5), "temperature": (200.0, 400.0)}


def invalid_reason(values: dict) -> str | None:
    """Why a measurement set is unusable, or None."""
    for name, value in values.items():
        lo, hi = LIMITS[name]
        if not math.isfinite(value):
            return f"{name} is not finite ({value})"
        if not lo <= value <= hi:
            return f"{name} {value:.6g} outside [{lo:g}, {hi:g}]"
    return None


class SensorFiltersNode(ThrottleNode):
    def __init__(self, **kwargs):
        super().__init__("sensor_filters", SENSOR_FILTERS, **kwargs)
        self.maps = cfg.load_maps(self.params)
        self.speed_filter = cfg.build_speed_filter(self.params)
        self.pub = self.create_publisher(JointState, itf.FILTERED, itf.DATA_QOS)
        self.sync = SampleSync(("speed", "pressure", "temperature"), self.sample_callback,
                               on_late=self.late_callback)
        self.subscribe_sample(self.sync, "speed", JointState, itf.SPEED,
                              lambda m: itf.joint_value(m, itf.CRANKSHAFT, "velocity"))
        self.subscribe_sample(self.sync, "pressure", FluidPressure, itf.MANIFOLD_PRESSURE,
                              lambda m: float(m.fluid_pressure))
        self.subscribe_sample(self.sync, "temperature", Temperature, itf.MANIFOLD_TEMPERATURE,
                              lambda m: float(m.temperature) + 273.15)
        self.watch_inputs((itf.SPEED, itf.MANIFOLD_PRESSURE, itf.MANIFOLD_TEMPERATURE))
        self.set_health("OK", "waiting for sensors")

    def late_callback(self, name: str, stamp: int):
        self.set_health("ERROR", f"out-of-order stamp on {name}: {stamp} ns is not after "
                                 f"{self.sync.last_stamp} ns; sample dropped")

    def sample_callback(self, stamp: int, values: dict):
        started = time.monotonic()
        self.stats.arrival(started)
        reason = invalid_reason(values)
        if reason:
            self.set_health("ERROR", f"invalid measurement: {reason}")
            out = [math.nan] * len(itf.FILTERED_SIGNALS)
        else:
            if self._health[0] == "ERROR":
                self.set_health("OK", "measurements valid again")
            elif self._health[1] == "waiting for sensors":
                self.set_health("OK", "filtering")
            speed_f = float(self.speed_filter.update(values["speed"]))
            mass = float(self.maps.air_mass(values["pressure"], values["temperature"]))
            out = [speed_f, mass, values["pressure"], values["temperature"], values["speed"]]
        self.pub.publish(itf.signals(stamp, itf.FILTERED_SIGNALS, out))
        self.stats.done(started)


def main(args=None):
    run_node(SensorFiltersNode, args)


if __name__ == "__main__":
    main()
