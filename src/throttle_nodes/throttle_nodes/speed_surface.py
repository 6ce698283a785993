"""Speed-surface controller node: S1, desired torque and desired manifold air mass.

Subscribes: ``sensor_filters/state`` (filtered speed), ``speed_reference``
(reference with preview; one publisher expected), ``adaptation/estimates``
(``C_t`` estimate of the previous sample; waited for in lock-step; an
estimate outside the adaptation's bounds is refused).  Publishes
``speed_surface/state`` (``s1_rad_s``, ``torque_des_nm``, ``mass_des_kg`` --
the manifold surface's input -- and the terms of the law) stamped ``t_k``.

Eqs (7)-(10) with the time advance (20)-(23): ``time_advance.mode`` preview
reads the reference's preview at ``t_adv``; extrapolate uses eq (22); none
turns it off.  Whatever reference arrives passes the reference guard first:
speeds outside ``reference.min/max_speed_rpm``, accelerations or jerks beyond
their limits are not followed (WARN).  With a second publisher on
``speed_reference`` the node holds the last trusted speed (ERROR) until one
publisher is left.  A non-finite input gives NaN outputs (the actuator then
goes safe).

Parameters: the ``speed_surface`` schema; gains, model and time advance live.
"""

from __future__ import annotations

from .base import ThrottleNode
from .process import main as run_main

REFERENCE = "speed_reference"


class SpeedSurfaceNode(ThrottleNode):
    """The speed surface around :class:`throttle_core.processors.SpeedSurfaceCore`."""

    NODE = "speed_surface"

    def __init__(self, param_files=(), **kwargs):
        super().__init__(param_files, **kwargs)
        self._held: dict | None = None

    def untrusted(self, topic, values):
        """Two sources of the reference: hold the last trusted speed, no acceleration."""
        if topic == REFERENCE and self._held is not None:
            return self._held
        return super().untrusted(topic, values)

    def _sample_input(self, topic, stamp, values):
        if topic == REFERENCE and REFERENCE not in self._ambiguous:
            self._held = {"speed_rad_s": values["speed_rad_s"], "accel_rad_s2": 0.0}
        super()._sample_input(topic, stamp, values)


def main(args=None):
    """``ros2 run throttle_nodes speed_surface``."""
    run_main(SpeedSurfaceNode, args)


if __name__ == "__main__":
    main()
