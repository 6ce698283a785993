"""Speed reference node: ``w_des`` and ``wdot_des`` for sample k, with a preview.

Triggered by each ``engine/speed`` sample (the plant is the clock), it
publishes ``speed_reference`` (``trajectory_msgs/JointTrajectory``, joint
``crankshaft``) stamped ``t_k``: point i at ``time_from_start = i*h`` carries
the desired speed (``velocities``) and acceleration (``accelerations``) at
``t_k + i*h``, up to ``preview_horizon_s``.  Point 0 is the reference now; the
rest is the preview the speed surface's time advance reads.  Reference time
starts at the first sample.  A planner of a larger stack can publish the same
message instead of this node (a single point means no preview); the speed
surface bounds and rate-limits whatever arrives.

Parameters: the ``speed_reference`` schema (``profile`` sine/step/table/
constant and its settings, in rpm), changeable live.
"""

from __future__ import annotations

from .base import ThrottleNode
from .process import main as run_main


class SpeedReferenceNode(ThrottleNode):
    """The scenario's reference around :class:`throttle_core.processors.SpeedReferenceCore`."""

    NODE = "speed_reference"


def main(args=None):
    """``ros2 run throttle_nodes speed_reference``."""
    run_main(SpeedReferenceNode, args)


if __name__ == "__main__":
    main()
