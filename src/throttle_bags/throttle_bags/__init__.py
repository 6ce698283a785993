"""Bags of the throttle-control graph: reading, metrics, figures and replay, on ``rosbags``."""
