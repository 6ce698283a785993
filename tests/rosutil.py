"""Helpers for tests that run rclpy: isolated contexts, spinning until a condition."""

import itertools
import os
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
# Each context gets its own DDS domain, so tests (and parallel CI jobs) never hear each other.
_DOMAINS = itertools.count(120 + (os.getpid() % 40) * 2)


def new_domain() -> int:
    return next(_DOMAINS) % 230


class Ros:
    """An rclpy context on a private domain, with an executor and a helper node."""

    def __init__(self):
        self.domain = new_domain()
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, domain_id=self.domain)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.node = rclpy.create_node("test_probe", context=self.context)
        self.executor.add_node(self.node)
        self.nodes = [self.node]

    def add(self, node):
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def spin_until(self, predicate, timeout=10.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return predicate()

    def close(self):
        for node in self.nodes:
            node.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)
