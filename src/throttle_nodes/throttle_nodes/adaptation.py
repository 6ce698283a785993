"""Parameter adaptation node: the ``C_t`` and ``MAX`` estimates (paper section 5).

Subscribes: ``speed_surface/state`` (``s1_rad_s``, ``torque_des_nm``) and
``manifold_surface/state`` (``s2_kg``, ``flow_in_des_kg_s``, ``saturated``).
Publishes ``adaptation/estimates`` (``ct_hat``, ``max_hat_kg_s``,
``mean_flow_in_des_kg_s``) stamped ``t_k``: the estimates after sample k, used
by the surfaces from sample k+1.  It publishes every sample, with the nominal
values when a law is off, so consumers can wait for it in lock-step.

Laws: ``ct.law`` / ``max.law`` = off, original (eqs 32, 38) or modified
(eqs 39, 41), switchable live with their gains and bounds; adaptation holds
while the throttle saturates; estimates are projected onto
``[min_ratio, max_ratio] x nominal``.
"""
from __future__ import annotations

import math
import time

from sensor_msgs.msg import JointState

from throttle_core import config as cfg
from throttle_core.schemas import ADAPTATION

from . import interfaces as itf
from .base import SampleSync, ThrottleNode, main as run_node


class AdaptationNode(ThrottleNode):
    def __init__(self, **kwargs):
        super().__init__("adaptation", ADAPTATION, **kwargs)
        self.ct, self.max = cfg.build_adaptation(self.params)
        self.pub = self.create_publisher(JointState, itf.ESTIMATES, itf.DATA_QOS)
        self.sync = SampleSync(("speed_state", "manifold_state"), self.sample_callback)
        self.subscribe_sample(self.sync, "speed_state", JointState, itf.SPEED_STATE)
        self.subscribe_sample(self.sync, "manifold_state", JointState, itf.MANIFOLD_STATE)
        self.watch_inputs((itf.SPEED_STATE, itf.MANIFOLD_STATE))
        self.set_health("OK", f"C_t law {self.ct.law}, MAX law {self.max.law}")

    def apply_parameters(self, params, changed):
        super().apply_parameters(params, changed)
        for est, prefix in ((self.ct, "ct"), (self.max, "max")):
            est.configure(law=params[f"{prefix}.law"], gain=params[f"{prefix}.gain"],
                          min_ratio=params[f"{prefix}.min_ratio"], max_ratio=params[f"{prefix}.max_ratio"])
        self.set_health("OK", f"C_t law {self.ct.law}, MAX law {self.max.law}")

    def sample_callback(self, stamp: int, values: dict):
        started = time.monotonic()
        self.stats.arrival(started)
        sp = itf.read_signals(values["speed_state"])
        mf = itf.read_signals(values["manifold_state"])
        hold = bool(mf.get("saturated", 0.0) > 0.5) or not mf.get("enabled", 0.0) > 0.5
        self.ct.update(sp.get("s1_rad_s", math.nan), sp.get("torque_des_nm", math.nan), hold)
        self.max.update(mf.get("s2_kg", math.nan), mf.get("flow_in_des_kg_s", math.nan), hold)
        out = [self.ct.value[0], self.max.value[0], self.max.mean_flow[0]]
        self.pub.publish(itf.signals(stamp, itf.ESTIMATE_SIGNALS, out))
        self.stats.done(started)


def main(args=None):
    run_node(AdaptationNode, args)


if __name__ == "__main__":
    main()
