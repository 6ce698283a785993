"""Writing rosbag2 bags: one folder, one ``metadata.yaml``, split files, a bounded loss on a kill.

:class:`BagWriter` writes the layout rosbag2 writes: a bag folder holding
``<name>_0.mcap``, ``<name>_1.mcap``, ... and one ``metadata.yaml`` listing
every closed file (``relative_file_paths`` and ``files``), rewritten at each
split, so ``ros2 bag info`` / ``ros2 bag play`` open the whole run.  With
``split_ns`` > 0 a new file starts after that much receive time (rosbag2's
``--max-bag-duration``).  The open file is flushed after every ``flush_ns``
of message time: a SIGKILL loses at most that tail of it, and the rest of
the open file, which ``metadata.yaml`` does not list yet, is recovered by
:func:`throttle_bags.reader.read_bag` with a streaming read (as ``ros2 bag
reindex`` would on a full install).

MCAP files are written with the ``mcap`` library (the format's reference
implementation) in the rosbag2 profile: schemas in ``ros2msg`` from the
``rosbags`` type store, channels carrying their offered QoS, CDR messages.
``sqlite3`` writes one file through ``rosbags`` (no splitting).
"""

from __future__ import annotations

import importlib
from io import StringIO
from pathlib import Path

import numpy as np
import yaml
from mcap.writer import CompressionType, Writer as McapWriter
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer as Rosbag2Writer
from rosbags.rosbag2.metadata import dump_qos_v8, dump_qos_v9
from rosbags.typesys import Stores, get_typestore

from throttle_core.registry import WRITER_DEPTH

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_ZERO = QosTime(sec=0, nsec=0)
VERSION = 9


def qos(reliable: bool, transient: bool, depth: int, keep_last: bool = True) -> Qos:
    """A QoS profile as bag metadata records it."""
    return Qos(
        history=QosHistory.KEEP_LAST if keep_last else QosHistory.KEEP_ALL,
        depth=int(depth),
        reliability=QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
        durability=QosDurability.TRANSIENT_LOCAL if transient else QosDurability.VOLATILE,
        deadline=_ZERO,
        lifespan=_ZERO,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_ZERO,
        avoid_ros_namespace_conventions=False,
    )


#: The QoS the graph's writers offer (reliable, volatile, keep-last WRITER_DEPTH).
DATA_QOS = qos(True, False, WRITER_DEPTH)


def compatible_qos(offered) -> tuple[bool, bool]:
    """(reliable, transient-local) a subscriber may ask for and still match every publisher.

    The rule ``ros2 bag record`` follows: reliable only if every publisher is
    reliable (a best-effort publisher does not reach a reliable subscriber),
    transient-local only if every publisher is.  ``offered`` are the
    publishers' profiles as bag metadata records them.
    """
    offered = list(offered)
    reliable = bool(offered) and all(q.reliability == QosReliability.RELIABLE for q in offered)
    transient = bool(offered) and all(
        q.durability == QosDurability.TRANSIENT_LOCAL for q in offered
    )
    return reliable, transient


def message_class(msgtype: str):
    """'sensor_msgs/msg/JointState' -> the rclpy message class."""
    package, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def type_name(msg) -> str:
    """'sensor_msgs/msg/JointState' of an rclpy message object."""
    module = type(msg).__module__.split(".")
    return f"{module[0]}/msg/{type(msg).__name__}"


_NUMERIC = {
    "double": np.float64,
    "float": np.float32,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "octet": np.uint8,
}


def to_rosbags(msg, msgtype: str | None = None):
    """An rclpy message as the rosbags type store's message of the same type.

    Messages built in Python are serialised with rosbags rather than
    ``rclpy.serialization.serialize_message``: the latter (rclpy 7.1.6
    wheels) returns buffers with stray trailing bytes that strict CDR readers,
    rosbags among them, reject.
    """
    msgtype = msgtype or type_name(msg)
    cls = TYPESTORE.types[msgtype]
    values = {}
    for field, kind in msg.get_fields_and_field_types().items():
        value = getattr(msg, field)
        base = kind.split("<")[0].split("[")[0]
        if kind.startswith("sequence<") or "[" in kind:
            inner = (
                kind[len("sequence<") : -1] if kind.startswith("sequence<") else kind.split("[")[0]
            )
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
    package, message = name.split("/")
    return f"{package}/msg/{message}"


def serialize(msg, msgtype: str | None = None) -> bytes:
    """CDR bytes of an rclpy message (through rosbags, see :func:`to_rosbags`)."""
    msgtype = msgtype or type_name(msg)
    return bytes(TYPESTORE.serialize_cdr(to_rosbags(msg, msgtype), msgtype))


class _McapFile:
    """One MCAP file of a bag, in the rosbag2 profile."""

    def __init__(self, path: Path):
        self.path = path
        self.stream = path.open("xb")
        self.writer = McapWriter(
            self.stream, chunk_size=256 * 1024, compression=CompressionType.NONE
        )
        self.writer.start(profile="ros2", library="throttle_bags")
        self.schemas: dict = {}
        self.channels: dict = {}
        self.counts: dict = {}
        self.start_ns: int | None = None
        self.end_ns = 0

    def channel(self, topic, msgtype, offered):
        if topic not in self.channels:
            if msgtype not in self.schemas:
                text, _ = TYPESTORE.generate_msgdef(msgtype, ros_version=2)
                self.schemas[msgtype] = self.writer.register_schema(
                    msgtype, "ros2msg", text.encode()
                )
            self.channels[topic] = self.writer.register_channel(
                topic, "cdr", self.schemas[msgtype], {"offered_qos_profiles": dump_qos_v8(offered)}
            )
            self.counts[topic] = 0
        return self.channels[topic]

    def write(self, channel_topic, time_ns, data):
        self.writer.add_message(
            self.channels[channel_topic], log_time=time_ns, data=data, publish_time=time_ns
        )
        self.counts[channel_topic] += 1
        self.start_ns = time_ns if self.start_ns is None else min(self.start_ns, time_ns)
        self.end_ns = max(self.end_ns, time_ns)

    def flush(self):
        self.writer.flush()

    def close(self, metadata: str):
        self.writer.add_metadata("rosbag2", {"serialized_metadata": metadata})
        self.writer.finish()
        self.stream.close()


class BagWriter:
    """A rosbag2 bag being written; see the module docstring.

    Parameters
    ----------
    path : the bag folder (must not exist)
    storage : 'mcap' (split files, crash-tolerant) or 'sqlite3' (one file)
    split_ns : start a new file after this much receive time; 0: one file
    flush_ns : flush the open file after this much message time
    """

    def __init__(
        self, path, storage: str = "mcap", split_ns: int = 0, flush_ns: int = 1_000_000_000
    ):
        self.root = Path(path)
        self.storage = storage
        self.split_ns = int(split_ns)
        self.flush_ns = int(flush_ns)
        if storage not in ("mcap", "sqlite3"):
            raise ValueError(f"storage must be mcap or sqlite3, not {storage!r}")
        if storage == "sqlite3" and self.split_ns:
            raise ValueError("split files need storage mcap (sqlite3 writes one file)")
        if self.root.exists():
            raise FileExistsError(f"{self.root} exists already, not overwriting")
        self.topics: dict = {}  # topic -> (type, [Qos])
        self.count = 0
        self.closed: list[dict] = []  # per closed file: path, start, end, count, counts
        self.totals: dict = {}
        self._file = None
        self._sqlite = None
        self._flushed_ns: int | None = None
        if storage == "sqlite3":
            self._sqlite = Rosbag2Writer(
                self.root, version=VERSION, storage_plugin=StoragePlugin.SQLITE3
            )
            self._sqlite.open()
            self._sqlite_connections: dict = {}
        else:
            self.root.mkdir(parents=True)
            self._open()
            self._write_metadata()

    @property
    def part(self) -> int:
        """Index of the file being written."""
        return len(self.closed)

    def _open(self):
        self._file = _McapFile(self.root / f"{self.root.name}_{self.part}.mcap")
        for topic, (msgtype, offered) in self.topics.items():
            self._file.channel(topic, msgtype, offered)

    def add_topic(self, topic: str, msgtype: str, offered=(DATA_QOS,)):
        """Declare a topic before (or at) its first message."""
        if topic in self.topics:
            return
        self.topics[topic] = (msgtype, list(offered))
        self.totals[topic] = 0
        if self._sqlite is not None:
            self._sqlite_connections[topic] = self._sqlite.add_connection(
                topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=list(offered)
            )
        else:
            self._file.channel(topic, msgtype, list(offered))

    def write(self, topic: str, time_ns: int, data, msgtype: str | None = None):
        """Write ``data`` (bytes, or an rclpy message) on ``topic`` at ``time_ns``."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            msgtype = msgtype or type_name(data)
            data = serialize(data, msgtype)
        if topic not in self.topics:
            if msgtype is None:
                raise ValueError(f"first message on {topic} needs its type")
            self.add_topic(topic, msgtype)
        time_ns = int(time_ns)
        self.count += 1
        self.totals[topic] += 1
        if self._sqlite is not None:
            self._sqlite.write(self._sqlite_connections[topic], time_ns, bytes(data))
            return
        if (
            self.split_ns > 0
            and self._file.start_ns is not None
            and time_ns - self._file.start_ns >= self.split_ns
        ):
            self._close_file()
            self._open()
        self._file.write(topic, time_ns, bytes(data))
        if self._flushed_ns is None:
            self._flushed_ns = time_ns
        elif time_ns - self._flushed_ns >= self.flush_ns:
            self._file.flush()
            self._flushed_ns = time_ns

    def _close_file(self):
        f = self._file
        self.closed.append(
            {
                "path": f.path.name,
                "start": f.start_ns or 0,
                "end": f.end_ns,
                "count": sum(f.counts.values()),
                "counts": dict(f.counts),
            }
        )
        f.close(yaml.safe_dump(self._metadata_dict(), sort_keys=False))
        self._file = None
        self._write_metadata()

    def _metadata_dict(self) -> dict:
        files = list(self.closed)
        starts = [f["start"] for f in files if f["count"]]
        ends = [f["end"] for f in files if f["count"]]
        start = min(starts) if starts else 0
        counts: dict = {}
        for f in files:
            for topic, n in f["counts"].items():
                counts[topic] = counts.get(topic, 0) + n
        return {
            "version": VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": (max(ends) - start) if ends else 0},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(f["count"] for f in files),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": topic,
                        "type": msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": dump_qos_v9(offered),
                        "type_description_hash": TYPESTORE.hash_rihs01(msgtype),
                    },
                    "message_count": counts.get(topic, 0),
                }
                for topic, (msgtype, offered) in self.topics.items()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f["path"] for f in files],
            "files": [
                {
                    "path": f["path"],
                    "starting_time": {"nanoseconds_since_epoch": f["start"]},
                    "duration": {"nanoseconds": f["end"] - f["start"]},
                    "message_count": f["count"],
                }
                for f in files
            ],
            "custom_data": None,
            "ros_distro": "jazzy",
        }

    def _write_metadata(self):
        stream = StringIO()
        yaml.safe_dump(
            {"rosbag2_bagfile_information": self._metadata_dict()}, stream, sort_keys=False
        )
        tmp = self.root / "metadata.yaml.tmp"
        tmp.write_text(stream.getvalue())
        tmp.replace(self.root / "metadata.yaml")

    def close(self):
        """Close the open file and write the final ``metadata.yaml``."""
        if self._sqlite is not None:
            self._sqlite.close()
            self._sqlite = None
        elif self._file is not None:
            self._close_file()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
