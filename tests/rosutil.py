"""Helpers for tests that run rclpy: isolated contexts, spinning until a condition."""

import collections
import itertools
import os
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from throttle_bringup.faults import host_stolen_failures
from throttle_bringup.run import choose_domain

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
# Each context and graph gets a DDS domain nobody else on this machine uses (the runner's
# choose_domain: a lock file per domain, and discovery ports checked free), so tests, parallel
# CI jobs and other runs never hear each other.  The last few leases are kept: a test holds
# at most three graphs at once.
_CURSOR = itertools.count(os.getpid())
_LEASES: collections.deque = collections.deque()
_KEEP = 6


def new_domain() -> int:
    domain, lock = choose_domain(start=next(_CURSOR))
    _LEASES.append(lock)
    while len(_LEASES) > _KEEP:
        _LEASES.popleft().close()
    return domain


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


def skip_if_the_host_stole(rows):
    """Skip, not pass, a real-time campaign whose only failures are cases that failed in every
    run (four, the campaign's reruns) while the hypervisor took a CPU away for at least the
    watchdog's 36 ms: the machine kept the rig from measuring them.  A failure in any run
    without such a loss is the code's, and fails the test as usual."""
    stolen = host_stolen_failures(rows)
    if stolen:
        notes = "; ".join(
            f"{r['case']}: {r.get('observed', r.get('note', ''))[:160]}" for r in stolen
        )
        pytest.skip(f"every run of {len(stolen)} case(s) lost a CPU to the hypervisor: {notes}")
