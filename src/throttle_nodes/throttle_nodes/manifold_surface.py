"""Manifold air-mass surface controller node with the stepper throttle actuator (managed).

Subscribes: ``sensor_filters/state`` (air mass, filtered speed, pressure),
``speed_surface/state`` (desired air mass), ``engine/throttle_position``
(where the plate is), ``adaptation/estimates`` (``MAX`` estimate of the
previous sample; waited for in lock-step; an estimate outside the
adaptation's bounds is refused).  Publishes ``throttle/command`` (plate angle
after the stepper) and ``manifold_surface/state`` (``s2_kg``,
``flow_in_des_kg_s``, ``plate_des_rad``, ``command_rad``, ``enabled`` and the
other terms of eqs 15-18), both stamped ``t_k``.

A ROS 2 lifecycle node (see :mod:`throttle_nodes.actuator`): configure,
activate (arms; bumpless from the measured plate), deactivate (plate to the
safe angle); a trip (non-finite input, stale input, a second publisher on
``throttle/command``) is an error transition to *unconfigured*, plate safe,
reason latched; configure and activate again to re-arm.

Parameters: the ``manifold_surface`` schema; ``lambda2``, ``form`` and
``pri_floor`` change live.
"""

from __future__ import annotations

from .actuator import ActuatorNode
from .process import main as run_main


class ManifoldSurfaceNode(ActuatorNode):
    """The manifold surface and stepper around ``ManifoldSurfaceCore``."""

    NODE = "manifold_surface"


def main(args=None):
    """``ros2 run throttle_nodes manifold_surface``."""
    run_main(ManifoldSurfaceNode, args)


if __name__ == "__main__":
    main()
