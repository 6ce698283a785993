"""Writing rosbag2 bags with ``rosbags``: one writer for the recorder, the player and the tools.

:class:`BagWriter` opens a bag (MCAP or sqlite3, format version 8, what
Jazzy's rosbag2 writes), adds a connection the first time a topic is written,
and takes either serialised bytes or an rclpy message (serialised with
``rclpy.serialization``).  ``split_ns`` > 0 writes a sequence of complete
bags ``part_NNNN``, each closed after that much message time, so an abrupt
end loses at most the open part.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_ZERO = QosTime(sec=0, nsec=0)

#: The QoS the graph's data topics offer (reliable, keep-last 200, transient-local).
DATA_QOS = Qos(history=QosHistory.KEEP_LAST, depth=200, reliability=QosReliability.RELIABLE,
               durability=QosDurability.TRANSIENT_LOCAL, deadline=_ZERO, lifespan=_ZERO,
               liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=_ZERO,
               avoid_ros_namespace_conventions=False)


def qos(reliable: bool, transient: bool, depth: int, keep_last: bool = True) -> Qos:
    return Qos(history=QosHistory.KEEP_LAST if keep_last else QosHistory.KEEP_ALL, depth=int(depth),
               reliability=QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               durability=QosDurability.TRANSIENT_LOCAL if transient else QosDurability.VOLATILE,
               deadline=_ZERO, lifespan=_ZERO, liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=_ZERO, avoid_ros_namespace_conventions=False)


def message_class(msgtype: str):
    """'sensor_msgs/msg/JointState' -> the rclpy message class."""
    import importlib
    package, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def type_name(msg) -> str:
    """'sensor_msgs/msg/JointState' of an rclpy message object."""
    module = type(msg).__module__.split(".")
    return f"{module[0]}/msg/{type(msg).__name__}"


_NUMERIC = {"double": np.float64, "float": np.float32, "int8": np.int8, "uint8": np.uint8,
            "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
            "int64": np.int64, "uint64": np.uint64, "octet": np.uint8}


def to_rosbags(msg, msgtype: str | None = None):
    """An rclpy message as the rosbags typestore's message of the same type.

    Bags are serialised with rosbags rather than ``rclpy.serialization``: the
    latter (rclpy 7.1.6 wheels) returns buffers with stray trailing bytes that
    strict CDR readers, rosbags among them, reject.
    """
    msgtype = msgtype or type_name(msg)
    cls = TYPESTORE.types[msgtype]
    values = {}
    for field, kind in msg.get_fields_and_field_types().items():
        value = getattr(msg, field)
        base = kind.split("<")[0].split("[")[0]
        if kind.startswith("sequence<") or "[" in kind:
            inner = kind[len("sequence<"):-1] if kind.startswith("sequence<") else kind.split("[")[0]
            inner = inner.split(",")[0]
            if inner in _NUMERIC:
                values[field] = np.asarray(value, dtype=_NUMERIC[inner])
            elif "/" in inner:
                values[field] = [to_rosbags(v, _full(inner)) for v in value]
            else:
                values[field] = list(value)
        elif "/" in base:
            values[field] = to_rosbags(value, _full(base))
        else:
            values[field] = value
    return cls(**values)


def _full(name: str) -> str:
    """rclpy's 'std_msgs/Header' -> 'std_msgs/msg/Header'."""
    package, message = name.split("/")
    return f"{package}/msg/{message}"


def serialize(msg, msgtype: str | None = None) -> bytes:
    """CDR bytes of an rclpy message (through rosbags, see :func:`to_rosbags`)."""
    msgtype = msgtype or type_name(msg)
    return bytes(TYPESTORE.serialize_cdr(to_rosbags(msg, msgtype), msgtype))


class BagWriter:
    """A rosbag2 bag being written; see the module docstring."""

    def __init__(self, path, storage: str = "mcap", split_ns: int = 0):
        self.root = Path(path)
        self.storage = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self.split_ns = int(split_ns)
        self.topics: dict = {}               # topic -> (type, [Qos])
        self.part = 0
        self.part_start: int | None = None
        self.count = 0
        self._writer = None
        self._connections: dict = {}
        self._open()

    def _path(self) -> Path:
        return self.root / f"part_{self.part:04d}" if self.split_ns > 0 else self.root

    def _open(self):
        self._writer = Writer(self._path(), version=8, storage_plugin=self.storage)
        self._writer.open()
        self._connections = {}
        for topic, (msgtype, offered) in self.topics.items():
            self._connect(topic, msgtype, offered)

    def _connect(self, topic, msgtype, offered):
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=offered)

    def add_topic(self, topic: str, msgtype: str, offered=(DATA_QOS,)):
        if topic not in self.topics:
            self.topics[topic] = (msgtype, list(offered))
            self._connect(topic, msgtype, list(offered))

    def write(self, topic: str, time_ns: int, data, msgtype: str | None = None):
        """Write ``data`` (bytes, or an rclpy message) on ``topic`` at ``time_ns``."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            msgtype = msgtype or type_name(data)
            data = serialize(data, msgtype)
        if topic not in self.topics:
            if msgtype is None:
                raise ValueError(f"first message on {topic} needs its type")
            self.add_topic(topic, msgtype)
        if self.split_ns > 0:
            if self.part_start is None:
                self.part_start = time_ns
            elif time_ns - self.part_start >= self.split_ns:
                self._writer.close()
                self.part += 1
                self.part_start = time_ns
                self._open()
        self._writer.write(self._connections[topic], int(time_ns), bytes(data))
        self.count += 1

    def close(self):
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
