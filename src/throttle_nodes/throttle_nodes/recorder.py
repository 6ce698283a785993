"""Recorder node: every topic of the graph into a rosbag2 bag, written with ``rosbags``.

At start it subscribes to every topic of the graph's table (known types and
QoS: nothing of a short run is missed while discovery catches up); then it
discovers topics every ``discovery_period_s`` (those under the node's
namespace, plus ``/clock`` and ``/diagnostics``; or exactly ``topics``, a
comma-separated list) and subscribes to each new one with a QoS compatible
with its publishers, as ``ros2 bag record`` does: reliable only if every publisher is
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


from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from throttle_bags.bagio import BagWriter, message_class, qos as bag_qos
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
    Param("graph_topics", True, "Subscribe at start to every topic of the graph's table "
          "(known types and QoS), before discovery finds them: nothing of a short run is missed",
          read_only=True),
    Param("discovery_period_s", 0.2, "How often new topics are looked for [s]", low=0.01, high=60.0),
    Param("split_duration_s", 0.0, "Close the bag and start a new part every this many "
          "seconds of receive time; 0 writes one bag", low=0.0, high=1e6, read_only=True),
))


def offered_qos(profile: QoSProfile):
    """An rclpy QoS profile as the bag's metadata records it."""
    return bag_qos(profile.reliability == ReliabilityPolicy.RELIABLE,
                   profile.durability == DurabilityPolicy.TRANSIENT_LOCAL, profile.depth,
                   profile.history != HistoryPolicy.KEEP_ALL)


#: Subscription depth: the recorder may fall this many messages behind before it loses any.
RECORD_DEPTH = 1000


class RecorderNode(ThrottleNode):
    def __init__(self, **kwargs):
        super().__init__("recorder", RECORDER, **kwargs)
        p = self.params
        if not p["bag_path"]:
            raise ConfigurationError("recorder: bag_path is required")
        self.wanted = {t.strip() for t in p["topics"].split(",") if t.strip()}
        self.excluded = {t.strip() for t in p["exclude_topics"].split(",") if t.strip()}
        self.subscriptions_by_topic: dict = {}
        try:
            self.bag = BagWriter(p["bag_path"], p["storage"], int(p["split_duration_s"] * 1e9))
        except Exception as exc:  # noqa: BLE001 - rosbags raises its own WriterError, OSError
            raise ConfigurationError(f"recorder: cannot write the bag {p['bag_path']}: {exc}") from None
        if p["graph_topics"]:
            self.watch_inputs(self.subscribe_graph_topics())
        self.create_timer(p["discovery_period_s"], self.discovery_callback,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.discovery_callback()
        self.set_health("OK", f"recording to {self.bag.root.name}")

    def on_shutdown(self):
        self.bag.close()
        self.get_logger().info(f"bag closed: {self.bag.count} messages in {self.bag.root}")

    # -------------------------------------------------------- discovery
    def _in_graph(self, topic: str) -> bool:
        if topic in self.excluded:
            return False
        if self.wanted:
            return topic in self.wanted or topic.lstrip("/") in self.wanted
        namespace = self.get_namespace().rstrip("/") + "/"
        return topic.startswith(namespace) or topic in (itf.CLOCK, itf.DIAGNOSTICS)

    def subscribe_graph_topics(self):
        """Subscribe now to the topics of :data:`interfaces.TOPICS`, with the QoS they are offered."""
        profiles = {itf.CLOCK: itf.CLOCK_QOS, itf.DIAGNOSTICS: itf.DIAGNOSTICS_QOS}
        topics = []
        for entry in itf.TOPICS:
            topic = self.resolve_topic_name(entry.name)
            if not self._in_graph(topic):
                continue
            offered = profiles.get(entry.name, itf.DATA_QOS)
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECORD_DEPTH,
                             reliability=offered.reliability, durability=offered.durability)
            self._subscribe(topic, entry.msg_type, qos, [offered_qos(offered)])
            if entry.name not in (itf.DIAGNOSTICS,) and (entry.name != itf.CLOCK or self.lockstep):
                topics.append(topic)
        return topics

    def _subscribe(self, topic, type_name, qos, offered):
        try:
            cls = message_class(type_name)
        except (ImportError, AttributeError, ValueError):
            self.get_logger().warning(f"cannot record {topic}: unknown type {type_name}")
            self.subscriptions_by_topic[topic] = None
            return
        self.bag.add_topic(topic, type_name, offered)
        self.subscriptions_by_topic[topic] = self.create_subscription(
            cls, topic, lambda data, t=topic: self.write_callback(t, data), qos, raw=True)
        self.get_logger().info(f"recording {topic} [{type_name}]")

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
                history=HistoryPolicy.KEEP_LAST, depth=RECORD_DEPTH,
                reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)
            self._subscribe(topic, type_name, qos, [offered_qos(q) for q in offered])

    def write_callback(self, topic: str, data: bytes):
        self.bag.write(topic, self.get_clock().now().nanoseconds, data)

    def diagnostic_values(self) -> dict:
        return {**super().diagnostic_values(), "messages": self.bag.count,
                "topics": len(self.bag.topics), "part": self.bag.part}


def main(args=None):
    run_node(RecorderNode, args)


if __name__ == "__main__":
    main()
