"""Bring-up of the throttle-control graph: its node list, launch file and plain-Python runner."""
