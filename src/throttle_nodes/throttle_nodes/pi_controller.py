"""PI baseline controller node with the stepper throttle actuator (managed).

The controller a practitioner would start from, made fair: the static-map
feedforward of the reference's inertia and load torque, read
``time_advance_s`` ahead in the reference's preview (the same delay
compensation the sliding controller has), the reference filtered like the
speed, anti-windup.  It replaces the three sliding-controller nodes
(``controller:=pi`` in the launch file, ``--controller pi`` in the runner)
and commands the throttle through the same stepper, with the same lifecycle,
watchdog and trip behaviour as the manifold surface
(:mod:`throttle_nodes.actuator`).

Subscribes: ``sensor_filters/state``, ``speed_reference``,
``engine/throttle_position``.  Publishes ``throttle/command`` and
``pi_controller/state`` (``error_rad_s``, ``feedforward_rad``,
``plate_des_rad``, ``command_rad``, ``enabled``).

Parameters: the ``pi_controller`` schema; gains and feedforward change live.
"""

from __future__ import annotations

from .actuator import ActuatorNode
from .process import main as run_main


class PIControllerNode(ActuatorNode):
    """The PI baseline around :class:`throttle_core.processors.PIControllerCore`."""

    NODE = "pi_controller"


def main(args=None):
    """``ros2 run throttle_nodes pi_controller``."""
    run_main(PIControllerNode, args)


if __name__ == "__main__":
    main()
