"""Read a rosbag2 bag of the graph into numpy arrays, named as the topics' signals.

:func:`read_bag` returns ``{topic: Signals}`` with topics relative to the
graph's namespace.  Messages are decoded by the same codecs the nodes use
(:mod:`throttle_nodes.interfaces`), so a signal has the same name in a node,
a core's result, a bag and the offline simulator: ``engine/ground_truth``
gives ``speed_rad_s``, ``air_mass_kg``, ...; ``engine/speed`` gives
``speed_rad_s``; ``speed_reference`` gives ``speed_rad_s``, ``accel_rad_s2``.
``/diagnostics`` gives a list of statuses ``(stamp_s, name, level, message,
{key: value})``.

Every file ``metadata.yaml`` lists is read with ``rosbags``; an MCAP file of
the bag folder that it does not list (the file a killed recorder left open)
is recovered up to where it was flushed, with a streaming read.

:func:`aligned` turns a bag into the structure of the offline simulator's
:class:`~throttle_core.simulator.Run`: every topic's signals at the plant's
sample stamps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader

from throttle_core.registry import TOPICS
from throttle_core.simulator import Run
from throttle_nodes import interfaces as itf

from .bagio import TYPESTORE, message_class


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
        """Stamps [s]."""
        return self.stamp_ns * 1e-9

    def __getitem__(self, name) -> np.ndarray:
        return self.fields[name]

    def __len__(self):
        return int(self.stamp_ns.size)

    def at(self, stamps_ns: np.ndarray, name: str) -> np.ndarray:
        """Field ``name`` at the given stamps (NaN where this topic has no such sample)."""
        index = np.clip(np.searchsorted(self.stamp_ns, stamps_ns), 0, max(len(self) - 1, 0))
        out = np.full(np.shape(stamps_ns), np.nan)
        if len(self):
            hit = self.stamp_ns[index] == stamps_ns
            out[hit] = self.fields[name][index[hit]]
        return out


def listed_files(path: Path) -> list[str]:
    """The files ``metadata.yaml`` lists (closed files)."""
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return list(meta.get("relative_file_paths") or [])


def _recover(path: Path):
    """(topic, type, receive_ns, bytes) of an MCAP file left open, up to its last flush."""
    schemas, channels = {}, {}
    with path.open("rb") as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, schemas.get(record.schema_id))
                elif isinstance(record, Message) and record.channel_id in channels:
                    topic, msgtype = channels[record.channel_id]
                    yield topic, msgtype, record.log_time, bytes(record.data)
        except (McapError, EOFError, ValueError, OSError):
            return  # truncated: the rest was never flushed


def raw_messages(path):
    """Every message of the bag as (topic, type, receive_ns, serialised bytes)."""
    path = Path(path)
    if not (path / "metadata.yaml").is_file():
        raise FileNotFoundError(f"no rosbag2 bag (metadata.yaml) in {path}")
    listed = listed_files(path)
    if listed:
        with AnyReader([path], default_typestore=TYPESTORE) as reader:
            for conn, receive_ns, data in reader.messages(connections=reader.connections):
                yield conn.topic, conn.msgtype, receive_ns, bytes(data)
    for extra in sorted(path.glob("*.mcap")):
        if extra.name not in listed:
            yield from _recover(extra)


def graph_namespace(topics) -> str:
    """The namespace the graph's topics share (``/clock``, ``/diagnostics`` aside); '' if none."""
    graph = [t for t in topics if t not in ("/clock", "/diagnostics")]
    namespace = "/" + graph[0].strip("/").split("/")[0] if graph else ""
    if graph and not all(t.startswith(namespace + "/") for t in graph):
        return ""
    return namespace


def _diagnostics(msg, receive_ns, statuses):
    stamp = itf.stamp_to_ns(msg.header.stamp) * 1e-9
    for status in msg.status:
        level = (
            status.level
            if isinstance(status.level, int)
            else int.from_bytes(status.level, "little")
        )
        statuses.append(
            (stamp, status.name, level, status.message, {kv.key: kv.value for kv in status.values})
        )


def read_bag(path, namespace: str | None = None, topics=None) -> dict[str, Signals]:
    """Read every topic (or ``topics``) of the bag at ``path``; names relative to ``namespace``.

    The namespace defaults to the common prefix of the graph's topics.
    """
    messages = list(raw_messages(path))
    if namespace is None:
        namespace = graph_namespace({m[0] for m in messages})
    prefix = namespace.rstrip("/") + "/" if namespace else "/"
    slots: dict = {}
    codecs: dict = {}
    for full, msgtype, receive_ns, data in messages:
        topic = full[len(prefix) :] if full.startswith(prefix) else full
        if topics is not None and topic not in topics:
            continue
        slot = slots.setdefault(
            topic, {"msgtype": msgtype, "stamp": [], "recv": [], "rows": [], "statuses": []}
        )
        msg = deserialize_message(data, message_class(msgtype))
        if topic == itf.DIAGNOSTICS:
            _diagnostics(msg, receive_ns, slot["statuses"])
            slot["stamp"].append(receive_ns)
            slot["recv"].append(receive_ns)
            continue
        if topic not in TOPICS:
            continue
        codec = codecs.get(topic) or codecs.setdefault(topic, itf.codec(topic))
        try:
            stamp, values = codec.decode_recorded(msg)
        except itf.InvalidMessage:
            continue
        slot["stamp"].append(stamp)
        slot["recv"].append(receive_ns)
        slot["rows"].append(values)
    out = {}
    for topic, slot in slots.items():
        stamp = np.asarray(slot["stamp"], dtype=np.int64)
        order = np.argsort(stamp, kind="stable")
        fields = {}
        signals = TOPICS[topic].signals if topic in TOPICS else ()
        for name in signals:
            values = np.array([row.get(name, np.nan) for row in slot["rows"]], dtype=float)
            if values.size == order.size:
                fields[name] = values[order]
        out[topic] = Signals(
            slot["msgtype"],
            stamp[order],
            np.asarray(slot["recv"], dtype=np.int64)[order],
            fields,
            slot["statuses"],
        )
    return out


def aligned(data: dict[str, Signals], scenario=None) -> Run:
    """Every topic's signals at the plant's sample stamps (``engine/ground_truth``): a Run."""
    truth = data["engine/ground_truth"]
    stamps = truth.stamp_ns
    topics = {}
    for topic, sig in data.items():
        if topic in TOPICS and sig.fields:
            topics[topic] = {name: sig.at(stamps, name) for name in sig.fields}
    run = Run((stamps - stamps[0]) * 1e-9, topics, scenario)
    run.stamp_ns = stamps
    return run
