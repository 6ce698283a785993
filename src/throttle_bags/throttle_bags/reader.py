"""Read a rosbag2 bag (MCAP or sqlite3, one bag or split parts) into numpy arrays per signal.

:func:`read_bag` returns ``{topic: Signals}`` with topics relative to the
graph's namespace.  Each :class:`Signals` holds the header stamps (integer ns
and seconds, converted once), the receive times, and one array per field:

* ``sensor_msgs/JointState``: ``<name>`` from ``position``, ``<name>/velocity``,
  ``<name>/effort`` (so named-signal vectors give one array per signal and
  ``engine/speed`` gives ``crankshaft/velocity``);
* ``FluidPressure``: ``fluid_pressure``; ``Temperature``: ``temperature``;
* ``trajectory_msgs/JointTrajectory``: ``velocity`` and ``acceleration`` of
  point 0, and ``preview`` (velocities of every point, 2-D);
* ``rosgraph_msgs/Clock``: ``clock`` [s];
* ``diagnostic_msgs/DiagnosticArray``: ``statuses``, a list of
  ``(stamp_s, name, level, message, {key: value})``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


@dataclass
class Signals:
    """The messages of one topic as arrays, in stamp order."""

    msgtype: str
    stamp_ns: np.ndarray
    receive_ns: np.ndarray
    fields: dict = field(default_factory=dict)
    statuses: list = field(default_factory=list)

    @property
    def t(self) -> np.ndarray:
        return self.stamp_ns * 1e-9

    def __getitem__(self, name) -> np.ndarray:
        return self.fields[name]

    def __len__(self):
        return int(self.stamp_ns.size)

    def at(self, stamps_ns: np.ndarray, name: str) -> np.ndarray:
        """Field ``name`` at the given stamps (NaN where this topic has no such sample)."""
        index = np.searchsorted(self.stamp_ns, stamps_ns)
        index = np.clip(index, 0, max(len(self) - 1, 0))
        out = np.full(np.shape(stamps_ns), np.nan)
        if len(self):
            hit = self.stamp_ns[index] == stamps_ns
            out[hit] = self.fields[name][index[hit]]
        return out


def bag_parts(path: Path) -> list[Path]:
    """The bag folders of a run: the bag itself, or its ``part_NNNN`` folders in order."""
    path = Path(path)
    if (path / "metadata.yaml").is_file():
        return [path]
    parts = sorted(p for p in path.glob("part_*") if (p / "metadata.yaml").is_file())
    if not parts:
        raise FileNotFoundError(f"no rosbag2 bag (metadata.yaml) in {path}")
    return parts


def _stamp_ns(msg) -> int:
    stamp = msg.header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _extract(msgtype: str, msg, rows: dict, statuses: list):
    def add(name, value):
        rows.setdefault(name, []).append(value)

    if msgtype == "sensor_msgs/msg/JointState":
        for i, name in enumerate(msg.name):
            if i < len(msg.position):
                add(name, float(msg.position[i]))
            if i < len(msg.velocity):
                add(f"{name}/velocity", float(msg.velocity[i]))
            if i < len(msg.effort):
                add(f"{name}/effort", float(msg.effort[i]))
    elif msgtype == "sensor_msgs/msg/FluidPressure":
        add("fluid_pressure", float(msg.fluid_pressure))
    elif msgtype == "sensor_msgs/msg/Temperature":
        add("temperature", float(msg.temperature))
    elif msgtype == "trajectory_msgs/msg/JointTrajectory":
        first = msg.points[0] if len(msg.points) else None
        add("velocity", float(first.velocities[0]) if first is not None and len(first.velocities) else np.nan)
        add("acceleration", float(first.accelerations[0])
            if first is not None and len(first.accelerations) else np.nan)
        add("preview", [float(p.velocities[0]) for p in msg.points if len(p.velocities)])
    elif msgtype == "rosgraph_msgs/msg/Clock":
        add("clock", int(msg.clock.sec) + int(msg.clock.nanosec) * 1e-9)
    elif msgtype == "diagnostic_msgs/msg/DiagnosticArray":
        stamp = _stamp_ns(msg) * 1e-9
        for status in msg.status:
            level = status.level if isinstance(status.level, int) else int.from_bytes(bytes(status.level), "little")
            statuses.append((stamp, status.name, level, status.message,
                             {kv.key: kv.value for kv in status.values}))


def graph_namespace(topics) -> str:
    """The namespace the graph's topics share (``/clock``, ``/diagnostics`` aside); '' if none."""
    graph = [t for t in topics if t not in ("/clock", "/diagnostics")]
    namespace = "/" + graph[0].strip("/").split("/")[0] if graph else ""
    if graph and not all(t.startswith(namespace + "/") for t in graph):
        return ""
    return namespace


def read_bag(path, namespace: str | None = None, topics=None) -> dict[str, Signals]:
    """Read every topic (or ``topics``) of the bag at ``path``; names relative to ``namespace``.

    The namespace defaults to the common prefix of the graph's topics
    (everything but ``/clock``, ``/diagnostics``).
    """
    raw: dict[str, dict] = {}
    with AnyReader(bag_parts(path), default_typestore=TYPESTORE) as reader:
        if namespace is None:
            namespace = graph_namespace([c.topic for c in reader.connections])
        prefix = namespace.rstrip("/") + "/" if namespace else "/"
        for conn, receive_ns, data in reader.messages(connections=reader.connections):
            topic = conn.topic[len(prefix):] if conn.topic.startswith(prefix) else conn.topic
            if topics is not None and topic not in topics:
                continue
            slot = raw.setdefault(topic, {"msgtype": conn.msgtype, "stamp": [], "recv": [],
                                          "rows": {}, "statuses": []})
            msg = reader.deserialize(data, conn.msgtype)
            has_header = hasattr(msg, "header")
            slot["stamp"].append(_stamp_ns(msg) if has_header else
                                 (int(msg.clock.sec) * 1_000_000_000 + int(msg.clock.nanosec)
                                  if hasattr(msg, "clock") else receive_ns))
            slot["recv"].append(receive_ns)
            _extract(conn.msgtype, msg, slot["rows"], slot["statuses"])
    out = {}
    for topic, slot in raw.items():
        stamp = np.asarray(slot["stamp"], dtype=np.int64)
        order = np.argsort(stamp, kind="stable")
        fields = {}
        for name, values in slot["rows"].items():
            if name == "preview":
                fields[name] = [values[i] for i in order]
            elif len(values) == len(order):
                fields[name] = np.asarray(values, dtype=float)[order]
        out[topic] = Signals(slot["msgtype"], stamp[order], np.asarray(slot["recv"], dtype=np.int64)[order],
                             fields, slot["statuses"])
    return out
