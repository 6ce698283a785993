"""Manifold air-mass surface controller node with the stepper throttle actuator.

Subscribes: ``sensor_filters/state`` (air mass, filtered speed, pressure),
``speed_surface/state`` (desired air mass), ``engine/throttle_position``
(where the plate is), ``adaptation/estimates`` (``MAX`` estimate of the
previous sample; waited for in lock-step).  Publishes ``throttle/command``
(plate angle after the stepper) and ``manifold_surface/state`` (``s2_kg``,
``flow_in_des_kg_s``, ``plate_des_rad`` and the other terms of eqs 15-18),
both stamped ``t_k``.

Safety: the actuator starts at the safe angle and disabled.  It enables itself
on the first complete, finite sample (the graph is then configured and
active: every upstream node has published), taking the measured plate
position as its start so the first move is bumpless.  Any non-finite input
latches a fault, and so do an out-of-order input stamp and, in real time, no
complete sample for ``watchdog.timeout_periods`` periods (stale or lost
upstream node): the command to the safe angle goes out at once (at the latest
three periods after the fault), the stepper slews there at its full rate
(10.8 deg per period), diagnostics go to ERROR with the reason, and only the
``~/enable`` service (std_srvs/SetBool, true) re-arms it, which is logged.

Parameters: the ``manifold_surface`` schema; ``lambda2``, ``form``,
``pri_floor`` and ``model.max_kg_s`` can be changed live.
"""
from __future__ import annotations

import math
import time

from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

from throttle_core import config as cfg
from throttle_core.schemas import MANIFOLD_SURFACE

from . import interfaces as itf
from .base import LaggedSampler, SampleSync, ThrottleNode, main as run_node


class ManifoldSurfaceNode(ThrottleNode):
    def __init__(self, **kwargs):
        super().__init__("manifold_surface", MANIFOLD_SURFACE, **kwargs)
        self.maps = cfg.load_maps(self.params)
        self.surface = cfg.build_manifold_surface(self.params, self.maps)
        self.stepper = cfg.build_stepper(self.params)
        self.enabled = False
        self.armed = True            # enable on the first valid sample
        self.fault: str | None = None
        self.command_pub = self.create_publisher(JointState, itf.COMMAND, itf.DATA_QOS)
        self.state_pub = self.create_publisher(JointState, itf.MANIFOLD_STATE, itf.DATA_QOS)
        self.sampler = LaggedSampler(self.lockstep, self.params["model.max_kg_s"], self.process)
        self.sync = SampleSync(("filtered", "speed_state", "plate"), self.sampler.sample,
                               on_late=lambda name, stamp: self.trip(f"out-of-order stamp on {name}"))
        self._last_stamp: int | None = None
        # checked four times a period, so a stale input is caught within a quarter period
        self.create_timer(self.period_s / 4, self.watchdog_callback, clock=self._wall)
        self.subscribe_sample(self.sync, "filtered", JointState, itf.FILTERED)
        self.subscribe_sample(self.sync, "speed_state", JointState, itf.SPEED_STATE)
        self.subscribe_sample(self.sync, "plate", JointState, itf.THROTTLE_POSITION)
        self.create_subscription(JointState, itf.ESTIMATES, self.estimates_callback, itf.DATA_QOS)
        self.create_service(SetBool, "~/enable", self.enable_callback)
        self.watch_inputs((itf.FILTERED, itf.SPEED_STATE, itf.THROTTLE_POSITION, itf.ESTIMATES))
        self.set_health("WARN", "actuator disabled: waiting for the first valid sample")

    def apply_parameters(self, params, changed):
        super().apply_parameters(params, changed)
        surface = cfg.build_manifold_surface(params, self.maps)
        surface.take_state(self.surface)
        self.surface = surface

    def enable_callback(self, request, response):
        if request.data:
            self.get_logger().warning(f"actuator re-armed by request (fault was: {self.fault})")
            self.fault = None
            self.armed = True
            response.message = "armed: enables on the next valid sample"
        else:
            self.enabled = False
            self.armed = False
            self.set_health("WARN", "actuator disabled by request")
            response.message = "disabled: plate going to the safe angle"
        response.success = True
        return response

    def estimates_callback(self, msg: JointState):
        mx = itf.read_signals(msg).get("max_hat_kg_s", math.nan)
        self.sampler.estimate(itf.stamp_to_ns(msg.header.stamp), mx)

    def trip(self, reason: str):
        if self.fault is None:
            self.fault = reason
        self.enabled = False
        self.armed = False
        self.set_health("ERROR", f"fault, plate to safe angle: {reason}")

    def watchdog_callback(self):
        """Real time: the newest sample older than ``watchdog.timeout_periods`` periods -> safe.

        The command then goes on every period, stamped now, the stepper slewing
        to the safe angle; in lock-step the plant's own timeout covers a silent graph.
        """
        if self.lockstep or self._last_stamp is None:
            return
        # age of the newest sample, from its sample time (stamps are ROS time in real time)
        silent = (self.get_clock().now().nanoseconds - self._last_stamp) * 1e-9 / self.period_s
        if silent <= self.params["watchdog.timeout_periods"]:
            return
        if self.fault is None:
            self.trip(f"stale input: newest sample {silent:.1f} periods old")
        stamp = self.get_clock().now().nanoseconds
        command = float(self.stepper.update(math.nan, False)[0])
        self.command_pub.publish(itf.joint(stamp, itf.THROTTLE_PLATE, position=command))
        out = [math.nan] * len(itf.MANIFOLD_STATE_SIGNALS)
        out[6], out[9] = command, 0.0
        self.state_pub.publish(itf.signals(stamp, itf.MANIFOLD_STATE_SIGNALS, out))

    def process(self, stamp: int, values: dict, max_hat: float):
        started = time.monotonic()
        self._last_stamp = stamp
        self.stats.arrival(started)
        filtered = itf.read_signals(values["filtered"])
        mass = filtered.get("air_mass_kg", math.nan)
        speed = filtered.get("speed_filtered_rad_s", math.nan)
        pressure = filtered.get("manifold_pressure_pa", math.nan)
        mass_des = itf.read_signals(values["speed_state"]).get("mass_des_kg", math.nan)
        plate_meas = itf.joint_value(values["plate"], itf.THROTTLE_PLATE, "position")
        valid = self.finite(mass, speed, pressure, mass_des, max_hat, plate_meas) and max_hat > 0.0
        if not valid:
            self.trip("non-finite input (air mass, speed, pressure, desired air mass, MAX or plate)")
            mf = None
        else:
            mf = self.surface.update(mass, speed, pressure, mass_des, max_hat)
            if self.armed and not self.enabled:
                self.stepper.reset(plate_meas)
                self.enabled = True
                self.armed = False
                self.get_logger().info("actuator enabled")
                self.set_health("OK", "actuator enabled")
        plate_des = float(mf["plate_des"]) if mf is not None else math.nan
        command = float(self.stepper.update(plate_des, self.enabled)[0])
        self.command_pub.publish(itf.joint(stamp, itf.THROTTLE_PLATE, position=command))
        if mf is None:
            out = [math.nan] * 7 + [max_hat, math.nan, 0.0]
            out[6] = command
        else:
            out = [mf["s2"], mf["mass_des_filtered"], mf["mass_des_rate"], mf["flow_out_hat"],
                   mf["flow_in_des"], plate_des, command, max_hat, float(mf["saturated"]),
                   float(self.enabled)]
        self.state_pub.publish(itf.signals(stamp, itf.MANIFOLD_STATE_SIGNALS, out))
        self.stats.done(started)


def main(args=None):
    run_node(ManifoldSurfaceNode, args)


if __name__ == "__main__":
    main()
