"""Replay a bag onto the graph: every message republished with its timing, and ``/clock``.

``python -m throttle_bags.play BAG [--rate R] [--clock] [--topics T ...]``

Messages go out serialised as they were recorded (no deserialisation), on
their recorded topics, with a QoS every recorded publisher was compatible
with (:func:`throttle_bags.bagio.compatible_qos`), paced by their bag
timestamps divided by ``--rate`` (``--rate 0``: as fast as possible).  With
``--clock`` the player publishes ``/clock`` from the bag's time before each
instant's messages (the recorded ``/clock`` is then not replayed), so nodes
started with ``use_sim_time`` follow the bag.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import rclpy
import yaml
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.rosbag2.metadata import parse_qos
from rosgraph_msgs.msg import Clock

from throttle_nodes.interfaces import ns_to_stamp

from .bagio import DATA_QOS, compatible_qos, message_class
from .reader import raw_messages


def recorded_qos(bag) -> dict:
    """``{topic: QoSProfile}`` compatible with the publishers the bag's metadata lists."""
    meta = yaml.safe_load((Path(bag) / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    out = {}
    for entry in meta.get("topics_with_message_count") or []:
        topic = entry["topic_metadata"]
        offered = parse_qos(topic.get("offered_qos_profiles") or []) or [DATA_QOS]
        reliable, transient = compatible_qos(offered)
        out[topic["name"]] = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1000,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE,
        )
    return out


class BagPlayer:
    """Publish a bag's messages from ``node``; see the module docstring."""

    def __init__(self, node, bag, rate: float = 1.0, clock: bool = False, topics=None):
        self.node = node
        self.bag = Path(bag)
        self.rate = float(rate)
        self.clock = clock
        self.topics = set(topics) if topics else None
        self.qos = recorded_qos(self.bag)
        self.publishers = {}
        self.clock_pub = node.create_publisher(Clock, "/clock", 10) if clock else None
        self.sent = 0

    def wanted(self, topic: str) -> bool:
        """Is this recorded topic replayed?"""
        if self.clock and topic == "/clock":
            return False
        return self.topics is None or topic in self.topics or topic.lstrip("/") in self.topics

    def _publisher(self, topic, msgtype):
        if topic not in self.publishers:
            default = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
            self.publishers[topic] = self.node.create_publisher(
                message_class(msgtype), topic, self.qos.get(topic, default)
            )
        return self.publishers[topic]

    def play(self, spin=None, wait_for_subscribers: float = 2.0):
        """Publish everything; ``spin()`` is called between messages (to serve callbacks)."""
        messages = [m for m in raw_messages(self.bag) if self.wanted(m[0])]
        messages.sort(key=lambda m: m[2])
        for topic, msgtype, _, _ in messages:
            self._publisher(topic, msgtype)
        deadline = time.monotonic() + wait_for_subscribers
        while time.monotonic() < deadline and not all(
            p.get_subscription_count() for p in self.publishers.values()
        ):
            if spin:
                spin()
            time.sleep(0.01)
        start_wall, start_bag, last = time.monotonic(), None, None
        for topic, _msgtype, stamp, data in messages:
            start_bag = stamp if start_bag is None else start_bag
            if self.rate > 0:
                due = start_wall + (stamp - start_bag) * 1e-9 / self.rate
                while (delay := due - time.monotonic()) > 0:
                    if spin:
                        spin()
                    time.sleep(min(delay, 0.002))
            if self.clock_pub is not None and stamp != last:
                self.clock_pub.publish(Clock(clock=ns_to_stamp(stamp)))
                last = stamp
            self.publishers[topic].publish(data)
            self.sent += 1
            if spin:
                spin()
        return self.sent


def main(argv=None) -> int:
    """Command line: replay a bag."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag")
    parser.add_argument(
        "--rate", type=float, default=1.0, help="speed factor; 0 = as fast as possible"
    )
    parser.add_argument("--clock", action="store_true", help="publish /clock from the bag's time")
    parser.add_argument("--topics", nargs="*")
    args, ros_args = parser.parse_known_args(argv)
    rclpy.init(args=ros_args)
    node = rclpy.create_node("bag_player")
    try:
        player = BagPlayer(node, args.bag, args.rate, args.clock, args.topics)
        sent = player.play(spin=lambda: rclpy.spin_once(node, timeout_sec=0))
        print(f"replayed {sent} messages from {args.bag}")
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
