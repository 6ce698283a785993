"""Speed reference node: ``w_des`` and ``wdot_des`` for sample k, with a preview.

Triggered by each ``engine/speed`` sample (the plant is the clock), it
publishes ``speed_reference`` (``trajectory_msgs/JointTrajectory``, joint
``crankshaft``) stamped ``t_k``: point i at ``time_from_start = i*h`` carries
the desired speed (``velocities``) and acceleration (``accelerations``) at
``t_k + i*h``, up to ``preview_horizon_s``.  Point 0 is the reference now; the
rest is the preview the speed surface's time advance reads.  Reference time
starts at the first sample.  A planner of a larger stack can publish the same
message instead of this node (a single point means no preview).

Parameters: the ``speed_reference`` schema (``profile`` sine/step/table/
constant and its settings, in rpm), live-changeable.
"""
from __future__ import annotations

import time

from builtin_interfaces.msg import Duration
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from throttle_core import config as cfg
from throttle_core.parameters import ParameterError
from throttle_core.schemas import SPEED_REFERENCE

from . import interfaces as itf
from .base import ThrottleNode, main as run_node


class SpeedReferenceNode(ThrottleNode):
    def __init__(self, **kwargs):
        super().__init__("speed_reference", SPEED_REFERENCE, **kwargs)
        self.reference = cfg.build_reference(self.params)
        self.offsets = cfg.preview_offsets(self.params)
        self.t0: int | None = None
        self.pub = self.create_publisher(JointTrajectory, itf.REFERENCE, itf.DATA_QOS)
        self.create_subscription(JointState, itf.SPEED, self.speed_callback, itf.DATA_QOS)
        self.watch_inputs((itf.SPEED,))
        self.set_health("OK", f"{self.params['profile']} reference")

    def apply_parameters(self, params, changed):
        super().apply_parameters(params, changed)
        try:
            self.reference = cfg.build_reference(params)
        except ParameterError as exc:
            raise ValueError(str(exc)) from None
        self.offsets = cfg.preview_offsets(params)

    def speed_callback(self, msg: JointState):
        started = time.monotonic()
        self.stats.arrival(started)
        stamp = itf.stamp_to_ns(msg.header.stamp)
        if self.t0 is None:
            self.t0 = stamp
        t = (stamp - self.t0) * 1e-9
        speeds, accels = self.reference.sample(t + self.offsets)
        out = JointTrajectory()
        out.header.stamp = msg.header.stamp
        out.joint_names = [itf.CRANKSHAFT]
        for offset, w, a in zip(self.offsets, speeds, accels):
            ns = int(round(offset * 1e9))
            out.points.append(JointTrajectoryPoint(
                velocities=[float(w)], accelerations=[float(a)],
                time_from_start=Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)))
        self.pub.publish(out)
        self.stats.done(started)


def main(args=None):
    run_node(SpeedReferenceNode, args)


if __name__ == "__main__":
    main()
