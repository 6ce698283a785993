"""Recorder node: every topic of the graph into a rosbag2 bag (MCAP, split, crash-tolerant).

At start it subscribes to every topic of the graph's table (the registry:
known types and QoS, so nothing of a short run is missed while discovery
catches up); then every ``discovery_period_s`` it looks for other topics
(under the node's namespace, plus ``/clock`` and ``/diagnostics``; or exactly
``topics``, a comma-separated list) and subscribes to each new one with a QoS
compatible with its publishers, as ``ros2 bag record`` does
(:func:`throttle_bags.bagio.compatible_qos`).  Messages are stored serialised
as they arrive (no deserialisation), stamped with the receive time of the
node's clock (sim time under ``use_sim_time``), with the publishers' QoS in
the metadata.

In lock-step it republishes every ``registry.PROGRESS_EVERY``-th ``/clock``
message it has written on ``recorder/progress`` (the bytes as received): the
plant, which waits for it, then never runs further ahead than the writers'
history holds, so a starved recorder slows the run and loses nothing.

The bag (:class:`throttle_bags.bagio.BagWriter`) is one folder with one
``metadata.yaml`` and a new file every ``split_duration_s``; SIGINT/SIGTERM
close it completely, after taking what had already reached the process (for at most 0.5 s);
a SIGKILL loses at most the last second of the open file.

Parameters: the ``recorder`` schema (``bag_path``: absolute, or relative to
``$THROTTLE_BAG_DIR``, else ``$ROS_HOME/throttle_bags``; empty: a new
``throttle_<date>_<time>`` there).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock as ClockMsg

from throttle_core.registry import PROGRESS_EVERY, TOPICS
from throttle_core.timing import ERROR, OK
from throttle_nodes import cdr, interfaces as itf
from throttle_nodes.base import ConfigurationError, NodeBase
from throttle_nodes.process import main as run_main

from .bagio import BagWriter, compatible_qos, message_class, qos as bag_qos

#: Subscription depth: the recorder may fall this many messages behind before it loses any.
RECORD_DEPTH = 1000


def bag_folder(path: str) -> Path:
    """Where a ``bag_path`` parameter puts the bag (see the module docstring)."""
    base = os.environ.get("THROTTLE_BAG_DIR") or str(
        Path(os.environ.get("ROS_HOME", Path.home() / ".ros")) / "throttle_bags"
    )
    if not path:
        path = time.strftime("throttle_%Y%m%d_%H%M%S")
    folder = Path(path).expanduser()
    return folder if folder.is_absolute() else Path(base) / folder


def offered_qos(profile: QoSProfile):
    """An rclpy QoS profile as the bag's metadata records it."""
    return bag_qos(
        profile.reliability == ReliabilityPolicy.RELIABLE,
        profile.durability == DurabilityPolicy.TRANSIENT_LOCAL,
        profile.depth,
        profile.history != HistoryPolicy.KEEP_ALL,
    )


class RecorderNode(NodeBase, Node):
    """Records the graph into a bag; see the module docstring."""

    NODE = "recorder"

    def __init__(self, param_files=(), **kwargs):
        Node.__init__(self, self.NODE, start_parameter_services=False, **kwargs)
        self._setup(param_files)
        self._started = True
        p = self.params
        self.wanted = {t.strip() for t in p["topics"].split(",") if t.strip()}
        self.excluded = {t.strip() for t in p["exclude_topics"].split(",") if t.strip()}
        self.subscriptions_by_topic: dict = {}
        self._known: dict = {}  # graph topic -> the resolved name it is recorded under
        self.folder = bag_folder(p["bag_path"])
        try:
            self.bag = BagWriter(self.folder, p["storage"], int(p["split_duration_s"] * 1e9))
        except (OSError, ValueError) as exc:
            raise ConfigurationError(
                f"recorder: cannot write the bag {self.folder}: {exc}"
            ) from None
        self._progress = self.create_publisher(
            itf.codec(itf.PROGRESS).msg_class, itf.PROGRESS, itf.writer_qos(itf.PROGRESS)
        )
        self._clocks = 0
        for name, topic in TOPICS.items():
            self._subscribe_known(name, topic)
        self._clock_topic = self._known.get(itf.CLOCK)
        self._feeds_clock = None  # whether the recorded /clock sets the node's clock
        # the plant's ground truth comes every sample: its first ends the start-up reports
        self._sample_topic = self._known.get("engine/ground_truth")
        self.create_timer(
            p["discovery_period_s"],
            self.discovery_callback,
            clock=Clock(clock_type=ClockType.STEADY_TIME),
        )
        self.discovery_callback()
        self.get_logger().info(f"recording to {self.folder}")

    def health(self):
        """OK while recording."""
        if self.bag is None:
            return (ERROR, "bag closed")
        return (OK, f"recording to {self.folder.name}")

    def on_exit(self):
        """Close the bag (before the node goes, so the last log line reaches /rosout)."""
        if self.bag is not None:
            self.bag.close()
            self.get_logger().info(f"bag closed: {self.bag.count} messages in {self.folder}")
            self.bag = None

    # -------------------------------------------------------- discovery
    def _in_graph(self, topic: str) -> bool:
        if topic in self.excluded:
            return False
        if self.wanted:
            return topic in self.wanted or topic.lstrip("/") in self.wanted
        namespace = self.get_namespace().rstrip("/") + "/"
        return topic.startswith(namespace) or topic in (itf.CLOCK, itf.DIAGNOSTICS)

    def _subscribe_known(self, name, topic):
        resolved = self.resolve_topic_name(name)
        if not self._in_graph(resolved) or (name == itf.CLOCK and not self.lockstep):
            return
        offered = itf.topic_qos(name)
        profile = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=RECORD_DEPTH,
            reliability=offered.reliability,
            durability=offered.durability,
        )
        self._subscribe(resolved, topic.msg_type, profile, [offered_qos(offered)])
        self._known[name] = resolved

    def _subscribe(self, topic, type_name, profile, offered):
        try:
            cls = message_class(type_name)
        except (ImportError, AttributeError, ValueError):
            self.get_logger().warning(f"cannot record {topic}: unknown type {type_name}")
            self.subscriptions_by_topic[topic] = None
            return
        self.bag.add_topic(topic, type_name, offered)
        self.subscriptions_by_topic[topic] = self.create_subscription(
            cls, topic, lambda data, t=topic: self.write_callback(t, data), profile, raw=True
        )

    def readiness(self) -> dict:
        """Start gate: the publishers each graph topic's reader has matched (``heard.<topic>``),
        so the plant's first sample is not sent to a reader that would still drop it."""
        out = {}
        for name, resolved in self._known.items():
            sub = self.subscriptions_by_topic.get(resolved)
            if sub is not None:
                out[f"heard.{name}"] = sub.get_publisher_count()
        out.update(self.clock_report())
        return {"inputs_connected": True, **out, "ready": self.bag is not None}

    def discovery_callback(self):
        """Subscribe to new topics of the graph with a QoS their publishers are compatible with."""
        if self.bag is None:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscriptions_by_topic or not self._in_graph(topic) or not types:
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            offered = [offered_qos(info.qos_profile) for info in publishers]
            reliable, transient = compatible_qos(offered)
            profile = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=RECORD_DEPTH,
                reliability=ReliabilityPolicy.RELIABLE
                if reliable
                else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL
                if transient
                else DurabilityPolicy.VOLATILE,
            )
            self._subscribe(topic, types[0], profile, offered)

    def drain_progress(self) -> int:
        """Messages written so far (the process drains the queues on a stop while it grows)."""
        return -1 if self.bag is None else self.bag.count

    def write_callback(self, topic: str, data: bytes):
        """Store one serialised message at the node clock's receive time (sim time in lock-step)."""
        if self.bag is None:
            return
        if len(data) > self.params["max_message_bytes"]:
            return self.refuse(topic, "oversized, not recorded")
        if topic == self._clock_topic:
            self._clock_tick(data)
        self.bag.write(topic, self.get_clock().now().nanoseconds, data)
        if topic == self._sample_topic and not self._first_sample:
            self.first_sample()
        if topic == self._clock_topic:
            self._clocks += 1
            if self._clocks % PROGRESS_EVERY == 0:
                self._progress.publish(data)

    def _clock_tick(self, data: bytes):
        """The recorded ``/clock`` sets the recorder's clock too (``take_clock``: one reader of
        the tick, not two): read as the graph writes it (``cdr.time_ns``), anything else through
        rclpy's deserialisation.  A tick that holds no time is recorded and leaves the clock."""
        if self._feeds_clock is None:
            self._feeds_clock = self.take_clock()
        if not self._feeds_clock:
            return
        stamp = cdr.time_ns(data)
        if stamp is None:
            try:
                t = deserialize_message(data, ClockMsg).clock
            except Exception:  # noqa: BLE001 - bytes that are no Clock: nothing to set
                return
            stamp = cdr.valid_time_ns(t.sec, t.nanosec)
        if stamp is not None:
            self.feed_clock(stamp)

    def diagnostic_values(self) -> dict:
        """Messages, topics and the file being written."""
        values = super().diagnostic_values()
        if self.bag is not None:
            values.update(messages=self.bag.count, topics=len(self.bag.topics), part=self.bag.part)
        return values


def main(args=None):
    """``ros2 run throttle_bags recorder``."""
    run_main(RecorderNode, args)


if __name__ == "__main__":
    main()
