"""Sensor filter node: filtered speed and manifold air mass for sample k.

Subscribes: ``engine/speed``, ``engine/manifold_pressure``,
``engine/manifold_temperature`` (matched by stamp).  Publishes
``sensor_filters/state`` (``speed_filtered_rad_s``, ``air_mass_kg`` by the
ideal gas law, ``pressure_pa``, ``temperature_k``, ``speed_measured_rad_s``)
once all three measurements of a sample have arrived.

A sample outside the physical range (speed 0-1500 rad/s, pressure 0-2 bar,
temperature 200-400 K) or not finite is not fed to the filter: the node
publishes NaN for that sample, which drives the actuator to its safe
position, and reports ERROR with the reason.  A measurement stamped at or
before the last sample is dropped and counted.

Parameters: ``sample_period_s``, ``maps_file`` (for the manifold volume),
``speed_filter_time_constant_s``, the watchdog and stamp tolerance (all
shared, in ``/**``).
"""

from __future__ import annotations

from .base import ThrottleNode
from .process import main as run_main


class SensorFiltersNode(ThrottleNode):
    """The sensor filters around :class:`throttle_core.processors.SensorFiltersCore`."""

    NODE = "sensor_filters"


def main(args=None):
    """``ros2 run throttle_nodes sensor_filters``."""
    run_main(SensorFiltersNode, args)


if __name__ == "__main__":
    main()
