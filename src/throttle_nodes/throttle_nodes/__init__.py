"""rclpy nodes of the throttle-control graph: thin wrappers around ``throttle_core``.

Each node declares its parameters from the core's schema, builds the core
object, wires topics, and calls the core's ``update`` once per sample; see
:mod:`throttle_nodes.interfaces` for the topics.
"""
