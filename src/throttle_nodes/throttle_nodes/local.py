"""Intra-process delivery between the nodes of one container, as rclcpp's intra-process
communication does and rclpy does not.

In a container every message between two of its nodes went out through DDS and back in:
serialised, sent over the loopback, received by a DDS thread, queued for the executor and
taken again, on the sample's path and in the container's CPU time.  With a bus, a topic
that a node of the container publishes and another of its nodes subscribes to (a *local*
topic: :func:`local_topics`) reaches that subscriber straight from the publisher's bytes;
DDS still carries it to every other process (the recorder, a tool).  The subscriber runs
the same checks on those bytes as on a message from DDS (size, codec, stamp gate).

Ordering: a message published from a subscription callback (every sample's output) is
delivered after that callback has returned, never inside it, so no node is entered again in
the middle of its own sample; the messages of one callback go out first in, first out
(:meth:`LocalBus.leave`).  One published from a timer (the actuator's safe command on a stale
input) is delivered before its publish returns: the bus does not see timers begin and end.

The sample's path first: a local topic's DDS write (for the recorder and the tools) waits
until the bus has nothing left to deliver, so the chain's intermediate messages cost the
throttle command no DDS write on its way out (:meth:`LocalBus.post`); the command itself,
which no node of the container takes, is written at once.  The writes keep their order.

A subscriber of a local topic has no DDS reader for it, so no other process's message on
that topic is ever taken: a second publisher there is seen in the graph's publisher count
(the node's publisher guard, ten times a second) and its messages are never used.

The sample's path takes part (:data:`ROLES`): the control chain and, in the single grouping,
the plant, whose sensor samples then reach the chain and whose command comes back without DDS.
The plant's timers publish as callbacks (:func:`callback`), so the chain never runs inside
the plant's own sample, and in lock-step the plant takes the next sample from the executor,
not from inside the delivery of the command (``engine_plant``).  A path node's outputs that
no node of the path takes (the plant's ground truth and air flow) are written to DDS after
the bus's deliveries too (:meth:`LocalBus.write_after`): the recorder gets them after the
command.
"""

from __future__ import annotations

import functools
from collections import deque

from throttle_core import registry
from throttle_core.registry import NODES

#: Roles whose nodes deliver to each other in one process: the sample's path (the plant and
#: the control chain).
ROLES = registry.PATH_ROLES


def chain_members(names) -> list[str]:
    """The nodes of ``names`` that the bus serves (:data:`ROLES`: the path's)."""
    return [n for n in names if NODES[n].role in ROLES]


def local_topics(names) -> frozenset:
    """Topics that one of ``names`` (nodes of one process, :data:`ROLES` only) publishes and
    another subscribes to (not the recorder's pacing)."""
    chain = [NODES[n] for n in chain_members(names)]
    published = {t for spec in chain for t in spec.outputs}
    wanted = {i.topic for spec in chain for i in spec.inputs if i.kind != "pacing"}
    return frozenset(published & wanted) if len(chain) > 1 else frozenset()


def path_takes(topic: str) -> bool:
    """Whether a node of the sample's path (:data:`ROLES`) subscribes to ``topic``."""
    return any(NODES[n].role in ROLES for n in registry.subscribers(topic))


def dds_subscribers(topic: str, groups) -> list[str]:
    """The nodes of ``groups`` (``(process, [nodes])``, ``registry.process_groups``) that take
    ``topic`` over DDS: every subscriber (``registry.subscribers``) but those that hear it on
    their container's bus; what a publisher from outside the graph can reach."""
    names = [n for _, members in groups for n in members]
    on_bus = {
        n for _, members in groups if topic in local_topics(members) for n in chain_members(members)
    }
    return [n for n in registry.subscribers(topic, names) if n not in on_bus]


class LocalBus:
    """The container's deliveries: subscribers by resolved topic name, and a queue drained when
    the outermost callback of the process returns."""

    def __init__(self, topics=(), members=()):
        self.topics = frozenset(topics)
        self.members = frozenset(chain_members(members))
        self.subscribers: dict = {}  # resolved name -> [on_bytes]
        self.publishers: set = set()  # resolved names a node of the bus publishes
        self.delivered = 0
        self._queue: deque = deque()
        self._later: deque = deque()  # (DDS publisher, bytes) written once the queue is empty
        self._depth = 0

    def takes(self, topic: str, node: str) -> bool:
        """Whether the node named ``node`` uses the bus for ``topic``."""
        return topic in self.topics and node in self.members

    def subscribe(self, resolved: str, on_bytes):
        """``on_bytes(data)`` for each message published on ``resolved`` in the process."""
        self.subscribers.setdefault(resolved, []).append(on_bytes)

    def advertise(self, resolved: str):
        """A node of the bus publishes ``resolved``."""
        self.publishers.add(resolved)

    def unpublished(self) -> list:
        """Subscribed names no node of the bus publishes (a remapping that parted them)."""
        return sorted(set(self.subscribers) - self.publishers)

    def post(self, resolved: str, data: bytes, publisher=None):
        """Queue ``data`` for the subscribers of ``resolved``; delivered when the present
        subscription callback returns, at once outside one (a timer's publication).  Then,
        when nothing is left to deliver, ``publisher.publish(data)`` (its DDS write)."""
        for on_bytes in self.subscribers.get(resolved, ()):
            self._queue.append((on_bytes, data))
        if publisher is not None:
            self.write_after(publisher, data)
        elif self._depth == 0:
            self._drain()

    def write_after(self, publisher, data: bytes):
        """``publisher.publish(data)`` once nothing is left to deliver (at once outside a
        callback): a write no node of the bus waits for, kept off the sample's path."""
        self._later.append((publisher, data))
        if self._depth == 0:
            self._drain()

    def enter(self):
        """A subscription callback of the process starts (a message from DDS)."""
        self._depth += 1

    def leave(self):
        """The callback ends: the outermost one delivers what was published meanwhile."""
        self._depth -= 1
        if self._depth == 0:
            self._drain()

    def _drain(self):
        self._depth += 1
        try:
            while self._queue:
                on_bytes, data = self._queue.popleft()
                self.delivered += 1
                on_bytes(data)
        finally:
            self._depth -= 1
            # the DDS writes, also after a failing subscriber: the other processes lose none
            while self._later:
                publisher, data = self._later.popleft()
                publisher.publish(data)


def callback(method):
    """``method`` run as a callback of the process (a timer's, a task's): what it publishes on
    the bus is delivered once it returns, not inside it."""

    @functools.wraps(method)
    def wrapper(*args, **kwargs):
        bus = BUS
        bus.enter()
        try:
            return method(*args, **kwargs)
        finally:
            bus.leave()

    return wrapper


#: The process's bus: no local topics until a container sets one (:func:`install`).
BUS = LocalBus()


def install(names) -> LocalBus:
    """Give the process a bus for the local topics of ``names`` (before the nodes exist): the
    nodes of the process with ``use_intra_process_comms``."""
    global BUS
    BUS = LocalBus(local_topics(names), names)
    return BUS
