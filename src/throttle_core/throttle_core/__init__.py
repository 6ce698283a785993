"""Pure numerical core of the multi-surface sliding-mode throttle controller.

Choi and Hedrick, "Robust Throttle Control of Automotive Engines: Theory and
Experiment", ASME JDSMC 1996.  Nothing in this package imports ``rclpy``: the
ROS 2 nodes in ``throttle_nodes`` wrap these objects, and the offline simulator
in :mod:`throttle_core.simulator` wires the same objects together without ROS.

All quantities are SI inside (rad/s, rad, Pa, K, kg, kg/s, N m, s); rpm and
degrees appear only at the edges, through :mod:`throttle_core.units`.
"""
