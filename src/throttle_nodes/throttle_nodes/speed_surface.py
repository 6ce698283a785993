"""Speed-surface controller node: S1, desired torque and desired manifold air mass.

Subscribes: ``sensor_filters/state`` (filtered speed), ``speed_reference``
(reference with preview), ``adaptation/estimates`` (``C_t`` estimate of the
previous sample; waited for in lock-step).  Publishes ``speed_surface/state``
(named signals: ``s1_rad_s``, ``torque_des_nm``, ``mass_des_kg`` -- the
manifold surface's input -- and the terms of the law) stamped ``t_k``.

Eqs (7)-(10) with the time advance (20)-(23): ``time_advance.mode`` preview
reads the reference's preview at ``t_adv``; extrapolate uses eq (22); none
turns it off.  A non-finite input gives NaN outputs (the actuator then goes
safe) and leaves the surface's state untouched.

Parameters: the ``speed_surface`` schema; ``lambda1``, ``model.*`` and
``time_advance.*`` can be changed live.
"""
from __future__ import annotations

import math
import time

import numpy as np
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from throttle_core import config as cfg
from throttle_core.schemas import SPEED_SURFACE

from . import interfaces as itf
from .base import LaggedSampler, SampleSync, ThrottleNode, main as run_node


def reference_from_msg(msg: JointTrajectory):
    """(w_des, wdot_des, preview or None) from a speed_reference message."""
    points = msg.points
    if not points or not points[0].velocities:
        return math.nan, math.nan, None
    w = float(points[0].velocities[0])
    a = float(points[0].accelerations[0]) if points[0].accelerations else 0.0
    if len(points) < 2 or not all(p.accelerations for p in points):
        return w, a, None
    offsets = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in points])
    accels = np.array([p.accelerations[0] for p in points], dtype=float)
    return w, a, (offsets, accels)


class SpeedSurfaceNode(ThrottleNode):
    def __init__(self, **kwargs):
        super().__init__("speed_surface", SPEED_SURFACE, **kwargs)
        self.maps = cfg.load_maps(self.params)
        self.surface = cfg.build_speed_surface(self.params, self.maps)
        self.pub = self.create_publisher(JointState, itf.SPEED_STATE, itf.DATA_QOS)
        self.sampler = LaggedSampler(self.lockstep, self.params["model.ct"], self.process)
        self.sync = SampleSync(("filtered", "reference"), self.sampler.sample)
        self.subscribe_sample(self.sync, "filtered", JointState, itf.FILTERED)
        self.subscribe_sample(self.sync, "reference", JointTrajectory, itf.REFERENCE)
        self.create_subscription(JointState, itf.ESTIMATES, self.estimates_callback, itf.DATA_QOS)
        self.watch_inputs((itf.FILTERED, itf.REFERENCE, itf.ESTIMATES))
        self.set_health("OK", "waiting for samples")

    def apply_parameters(self, params, changed):
        super().apply_parameters(params, changed)
        surface = cfg.build_speed_surface(params, self.maps)
        surface.take_state(self.surface)
        self.surface = surface

    def estimates_callback(self, msg: JointState):
        ct = itf.read_signals(msg).get("ct_hat", math.nan)
        self.sampler.estimate(itf.stamp_to_ns(msg.header.stamp), ct)

    def process(self, stamp: int, values: dict, ct_hat: float):
        started = time.monotonic()
        self.stats.arrival(started)
        speed = itf.read_signals(values["filtered"]).get("speed_filtered_rad_s", math.nan)
        w_des, a_des, preview = reference_from_msg(values["reference"])
        if not self.finite(speed, w_des, a_des, ct_hat) or ct_hat <= 0.0:
            self.set_health("ERROR", "non-finite input (speed, reference or C_t estimate)")
            out = [math.nan] * len(itf.SPEED_STATE_SIGNALS)
        else:
            if self._health[0] != "OK" or self._health[1] == "waiting for samples":
                self.set_health("OK", "tracking")
            sp = self.surface.update(speed, w_des, a_des, ct_hat, preview)
            out = [sp["s1"], sp["torque_des"], sp["mass_des"], sp["accel_used"], sp["advance"],
                   sp["speed_ref_used"], w_des, a_des, ct_hat, float(sp["saturated"])]
        self.pub.publish(itf.signals(stamp, itf.SPEED_STATE_SIGNALS, out))
        self.stats.done(started)


def main(args=None):
    run_node(SpeedSurfaceNode, args)


if __name__ == "__main__":
    main()
