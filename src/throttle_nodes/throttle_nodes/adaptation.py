"""Parameter adaptation node: the ``C_t`` and ``MAX`` estimates (paper section 5).

Subscribes: ``speed_surface/state`` (``s1_rad_s``, ``torque_des_nm``) and
``manifold_surface/state`` (``s2_kg``, ``flow_in_des_kg_s``, ``saturated``,
``enabled``).  Publishes ``adaptation/estimates`` (``ct_hat``,
``max_hat_kg_s``, ``mean_flow_in_des_kg_s``) stamped ``t_k``: the estimates
after sample k, used by the surfaces from sample k+1.  It publishes every
sample, with the nominal values when a law is off, so the surfaces can wait
for it in lock-step.

Laws: ``ct.law`` / ``max.law`` = off, original (eqs 32, 38) or modified
(eqs 39, 41), switchable live with their gains; adaptation holds while the
throttle saturates or the actuator is not tracking; estimates are projected
onto ``[min_ratio, max_ratio] x nominal``.
"""

from __future__ import annotations

from .base import ThrottleNode
from .process import main as run_main


class AdaptationNode(ThrottleNode):
    """The adaptation laws around :class:`throttle_core.processors.AdaptationCore`."""

    NODE = "adaptation"


def main(args=None):
    """``ros2 run throttle_nodes adaptation``."""
    run_main(AdaptationNode, args)


if __name__ == "__main__":
    main()
