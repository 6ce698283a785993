"""Recorder node: every topic of the graph into a rosbag2 bag, written with ``rosbags``.

It discovers topics every ``discovery_period_s`` (those under the node's
namespace, plus ``/clock`` and ``/diagnostics``; or exactly ``topics``, a
comma-separated list) and subscribes to each with a QoS compatible with its
publishers, as ``ros2 bag record`` does: reliable only if every publisher is
reliable, transient-local only if every publisher is.  Messages are stored
serialised as they arrive (no deserialisation), stamped with the receive time
of the node's clock (sim time under ``use_sim_time``), with the publishers'
QoS in the metadata.

Storage: MCAP (default) or sqlite3 (``storage``), bag format version 8 (what
Jazzy's rosbag2 writes).  SIGINT/SIGTERM close the bag properly.  With
``split_duration_s`` > 0 the run is recorded as a sequence of complete bags
``<bag_path>/part_NNNN``, each closed after that many seconds of receive
time, so a SIGKILL loses at most the open part.
"""
from __future__ import annotations

import importlib
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from throttle_core.parameters import Param, Schema

from . import interfaces as itf
from .base import ConfigurationError, ThrottleNode, main as run_node

RECORDER = Schema("recorder", (
    Param("bag_path", "", "Folder of the bag to write (must not exist)", read_only=True),
    Param("storage", "mcap", "Storage plugin", choices=("mcap", "sqlite3"), read_only=True),
    Param("topics", "", "Comma-separated topics to record; empty: every topic of the graph",
          read_only=True),
    Param("exclude_topics", "/rosout,/parameter_events", "Comma-separated topics never recorded",
          read_only=True),
    Param("discovery_period_s", 0.2, "How often new topics are looked for [s]", low=0.01, high=60.0),
    Param("split_duration_s", 0.0, "Close the bag and start a new part every this many "
          "seconds of receive time; 0 writes one bag", low=0.0, high=1e6, read_only=True),
))

_TIME_ZERO = QosTime(sec=0, nsec=0)
_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def message_class(type_name: str):
    """'sensor_msgs/msg/JointState' -> the Python class."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def bag_qos(qos: QoSProfile) -> Qos:
    return Qos(history=QosHistory.KEEP_LAST if qos.history == HistoryPolicy.KEEP_LAST else QosHistory.KEEP_ALL,
               depth=int(qos.depth),
               reliability=(QosReliability.RELIABLE if qos.reliability == ReliabilityPolicy.RELIABLE
                            else QosReliability.BEST_EFFORT),
               durability=(QosDurability.TRANSIENT_LOCAL if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
                           else QosDurability.VOLATILE),
               deadline=_TIME_ZERO, lifespan=_TIME_ZERO, liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=_TIME_ZERO, avoid_ros_namespace_conventions=False)


class RecorderNode(ThrottleNode):
    def __init__(self, **kwargs):
        super().__init__("recorder", RECORDER, **kwargs)
        p = self.params
        if not p["bag_path"]:
            raise ConfigurationError("recorder: bag_path is required")
        self.root = Path(p["bag_path"])
        self.storage = StoragePlugin.MCAP if p["storage"] == "mcap" else StoragePlugin.SQLITE3
        self.wanted = {t.strip() for t in p["topics"].split(",") if t.strip()}
        self.excluded = {t.strip() for t in p["exclude_topics"].split(",") if t.strip()}
        self.subscriptions_by_topic: dict = {}
        self.topic_info: dict = {}          # topic -> (type, [Qos])
        self.writer: Writer | None = None
        self.connections: dict = {}
        self.part = 0
        self.part_start_ns: int | None = None
        self.messages = 0
        self.split_ns = int(p["split_duration_s"] * 1e9)
        self._open_writer()
        self.create_timer(p["discovery_period_s"], self.discovery_callback,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.discovery_callback()
        self.set_health("OK", f"recording to {self.root.name}")

    # ------------------------------------------------------------- bag
    def _bag_dir(self) -> Path:
        return self.root / f"part_{self.part:04d}" if self.split_ns > 0 else self.root

    def _open_writer(self):
        path = self._bag_dir()
        self.writer = Writer(path, version=8, storage_plugin=self.storage)
        self.writer.open()
        self.connections = {}
        for topic, (type_name, qos) in self.topic_info.items():
            self._add_connection(topic, type_name, qos)

    def _add_connection(self, topic, type_name, qos):
        self.connections[topic] = self.writer.add_connection(
            topic, type_name, typestore=_TYPESTORE, offered_qos_profiles=qos)

    def close(self):
        if self.writer is not None:
            self.writer.close()
            self.writer = None

    def on_shutdown(self):
        self.close()
        self.get_logger().info(f"bag closed: {self.messages} messages in {self.root}")

    # -------------------------------------------------------- discovery
    def _in_graph(self, topic: str) -> bool:
        if topic in self.excluded:
            return False
        if self.wanted:
            return topic in self.wanted or topic.lstrip("/") in self.wanted
        namespace = self.get_namespace().rstrip("/") + "/"
        return topic.startswith(namespace) or topic in (itf.CLOCK, itf.DIAGNOSTICS)

    def discovery_callback(self):
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscriptions_by_topic or not self._in_graph(topic) or not types:
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            type_name = types[0]
            offered = [info.qos_profile for info in publishers]
            reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
            transient = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST, depth=1000,
                reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)
            try:
                cls = message_class(type_name)
            except (ImportError, AttributeError, ValueError):
                self.get_logger().warning(f"cannot record {topic}: unknown type {type_name}")
                self.subscriptions_by_topic[topic] = None
                continue
            self.topic_info[topic] = (type_name, [bag_qos(q) for q in offered])
            self._add_connection(topic, type_name, self.topic_info[topic][1])
            self.subscriptions_by_topic[topic] = self.create_subscription(
                cls, topic, lambda data, t=topic: self.write_callback(t, data), qos, raw=True)
            self.get_logger().info(f"recording {topic} [{type_name}]")

    def write_callback(self, topic: str, data: bytes):
        now = self.get_clock().now().nanoseconds
        if self.split_ns > 0:
            if self.part_start_ns is None:
                self.part_start_ns = now
            elif now - self.part_start_ns >= self.split_ns:
                self.close()
                self.part += 1
                self.part_start_ns = now
                self._open_writer()
        self.writer.write(self.connections[topic], now, data)
        self.messages += 1

    def diagnostic_values(self) -> dict:
        return {"messages": self.messages, "topics": len(self.connections), "part": self.part}


def main(args=None):
    run_node(RecorderNode, args)


if __name__ == "__main__":
    main()
