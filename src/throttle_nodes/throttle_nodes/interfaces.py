"""The graph's topics as ROS messages: QoS profiles, and codecs between messages and signals.

Topic names, types, layouts and QoS are declared once in
:mod:`throttle_core.registry`; this module only turns them into rclpy objects.
A :class:`Codec` encodes ``{signal: value}`` into a message that it allocates
once and fills in place every sample, and decodes a received message into
``(stamp_ns, {signal: value})``, refusing (with :class:`InvalidMessage`) one
whose shape is wrong: names and values of unequal length, a missing signal,
more than :data:`MAX_ITEMS` entries.  Nodes subscribe to serialised bytes and
drop a message longer than :data:`MAX_BYTES` before deserialising it, so an
oversized message costs nothing.

Standard messages only (common_interfaces): any ROS 2 stack reads every topic
without our packages.  Signals without a standard type are *named signal
vectors*: a ``sensor_msgs/JointState`` whose ``name`` lists the signals (each
ending in its unit) and whose ``position`` holds the values.
"""

from __future__ import annotations

import array
import importlib
import math

from builtin_interfaces.msg import Duration, Time
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from throttle_core.registry import QOS, TOPICS, WRITER_DEPTH

#: Largest number of names, values or trajectory points a received message may hold.
MAX_ITEMS = 256
#: Largest serialised message accepted on any input [bytes] (a full preview is about 6 kB).
MAX_BYTES = 16384

CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"
COMMAND = "throttle/command"
PROGRESS = "recorder/progress"


class InvalidMessage(ValueError):
    """A received message of the wrong shape (refused and counted, never processed)."""


def qos_profile(kind: str, depth: int | None = None) -> QoSProfile:
    """The rclpy profile of a QoS kind of :data:`throttle_core.registry.QOS`."""
    reliability, durability, default_depth = QOS[kind]
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=default_depth if depth is None else depth,
        reliability=ReliabilityPolicy.RELIABLE
        if reliability == "reliable"
        else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if durability == "transient_local"
        else DurabilityPolicy.VOLATILE,
    )


def topic_qos(topic: str) -> QoSProfile:
    """The profile a topic of the graph is subscribed with (and offered, but for the depth)."""
    return qos_profile(TOPICS[topic].qos)


def writer_qos(topic: str) -> QoSProfile:
    """The profile a topic of the graph is published with: :func:`topic_qos` keeping
    :data:`throttle_core.registry.WRITER_DEPTH` samples for readers that fall behind."""
    kind = TOPICS[topic].qos
    return qos_profile(kind, WRITER_DEPTH if kind != "diagnostics" else None)


def message_class(msg_type: str):
    """``'sensor_msgs/msg/JointState'`` -> the rclpy message class."""
    package, kind, name = msg_type.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds -> builtin_interfaces/Time."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds (exact, for matching samples)."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _set_stamp(header, stamp_ns: int):
    header.stamp.sec = stamp_ns // 1_000_000_000
    header.stamp.nanosec = stamp_ns % 1_000_000_000


class Codec:
    """Messages of one topic to and from ``{signal: value}``; see the module docstring."""

    def __init__(self, topic: str):
        self.topic = TOPICS[topic]
        self.msg_class = message_class(self.topic.msg_type)
        self.signals = self.topic.signals
        self._msg = None

    def encode(self, stamp_ns: int, values: dict):
        """The topic's message for ``values`` stamped ``stamp_ns`` (filled in place)."""
        raise NotImplementedError

    def decode(self, msg) -> tuple[int, dict]:
        """``(stamp_ns, values)`` of a received message, or :class:`InvalidMessage`."""
        raise NotImplementedError

    def decode_recorded(self, msg) -> tuple[int, dict]:
        """As :meth:`decode`, for a message read from a bag (see :class:`SignalsCodec`)."""
        return self.decode(msg)


class SignalsCodec(Codec):
    """A named-signal vector: JointState ``name`` = signals, ``position`` = values."""

    def encode(self, stamp_ns, values):
        """The message for ``values`` (see :meth:`Codec.encode`)."""
        msg = self._msg
        if msg is None:
            msg = self._msg = self.msg_class()
            msg.name = list(self.signals)
        _set_stamp(msg.header, stamp_ns)
        msg.position = array.array("d", [float(values[s]) for s in self.signals])
        return msg

    def decode(self, msg):
        """``(stamp_ns, values)`` (see :meth:`Codec.decode`)."""
        names, position = msg.name, msg.position
        if len(names) != len(position) or len(names) > MAX_ITEMS:
            raise InvalidMessage(f"{len(names)} names and {len(position)} values")
        values = dict(zip(names, position))
        for s in self.signals:
            if s not in values:
                raise InvalidMessage(f"no signal '{s}'")
        return stamp_to_ns(msg.header.stamp), values

    def decode_recorded(self, msg):
        """A recorded message may come from an older graph with fewer signals: those it has."""
        names, position = msg.name, msg.position
        if len(names) != len(position) or len(names) > MAX_ITEMS:
            raise InvalidMessage(f"{len(names)} names and {len(position)} values")
        return stamp_to_ns(msg.header.stamp), dict(zip(names, position))


class JointCodec(Codec):
    """One joint of a JointState: its velocity or its position."""

    def __init__(self, topic):
        super().__init__(topic)
        self.field = "velocity" if self.topic.layout == "joint_velocity" else "position"
        self.signal = self.signals[0]

    def encode(self, stamp_ns, values):
        """The message for ``values`` (see :meth:`Codec.encode`)."""
        msg = self._msg
        if msg is None:
            msg = self._msg = self.msg_class()
            msg.name = [self.topic.joint]
        _set_stamp(msg.header, stamp_ns)
        setattr(msg, self.field, array.array("d", [float(values[self.signal])]))
        return msg

    def decode(self, msg):
        """``(stamp_ns, values)`` (see :meth:`Codec.decode`)."""
        names, data = msg.name, getattr(msg, self.field)
        if len(names) != len(data) or len(names) > MAX_ITEMS:
            raise InvalidMessage(f"{len(names)} names and {len(data)} {self.field} values")
        try:
            value = data[list(names).index(self.topic.joint)]
        except ValueError:
            raise InvalidMessage(f"no joint '{self.topic.joint}'") from None
        return stamp_to_ns(msg.header.stamp), {self.signal: value}


class PressureCodec(Codec):
    """sensor_msgs/FluidPressure [Pa]."""

    def encode(self, stamp_ns, values):
        """The message for ``values`` (see :meth:`Codec.encode`)."""
        msg = self._msg = self._msg or self.msg_class()
        _set_stamp(msg.header, stamp_ns)
        msg.fluid_pressure = float(values["pressure_pa"])
        return msg

    def decode(self, msg):
        """``(stamp_ns, values)`` (see :meth:`Codec.decode`)."""
        return stamp_to_ns(msg.header.stamp), {"pressure_pa": msg.fluid_pressure}


class TemperatureCodec(Codec):
    """sensor_msgs/Temperature: deg C in the message, K in the signal."""

    def encode(self, stamp_ns, values):
        """The message for ``values`` (see :meth:`Codec.encode`)."""
        msg = self._msg = self._msg or self.msg_class()
        _set_stamp(msg.header, stamp_ns)
        msg.temperature = float(values["temperature_k"]) - 273.15
        return msg

    def decode(self, msg):
        """``(stamp_ns, values)`` (see :meth:`Codec.decode`)."""
        return stamp_to_ns(msg.header.stamp), {"temperature_k": msg.temperature + 273.15}


class TrajectoryCodec(Codec):
    """trajectory_msgs/JointTrajectory: point i at ``i*h`` holds speed and acceleration.

    Encoded from ``speed_rad_s``, ``accel_rad_s2`` and, when given, the preview
    lists ``preview_offsets_s``, ``preview_speed_rad_s``, ``preview_accel_rad_s2``
    (point 0 = now); decoded to the same.  A single point means no preview.
    """

    def encode(self, stamp_ns, values):
        """The message for ``values`` (see :meth:`Codec.encode`)."""
        offsets = values.get("preview_offsets_s") or [0.0]
        speeds = values.get("preview_speed_rad_s") or [values["speed_rad_s"]]
        accels = values.get("preview_accel_rad_s2") or [values["accel_rad_s2"]]
        msg = self._msg
        if msg is None or len(msg.points) != len(offsets):
            msg = self._msg = self.msg_class()
            msg.joint_names = [self.topic.joint]
            point_class = message_class("trajectory_msgs/msg/JointTrajectoryPoint")
            for offset in offsets:
                ns = int(round(offset * 1e9))
                msg.points.append(
                    point_class(
                        velocities=[0.0],
                        accelerations=[0.0],
                        time_from_start=Duration(
                            sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000
                        ),
                    )
                )
        _set_stamp(msg.header, stamp_ns)
        for point, w, a in zip(msg.points, speeds, accels):
            point.velocities[0] = float(w)
            point.accelerations[0] = float(a)
        return msg

    def decode(self, msg):
        """``(stamp_ns, values)`` (see :meth:`Codec.decode`)."""
        points = msg.points
        if not points or len(points) > MAX_ITEMS:
            raise InvalidMessage(f"{len(points)} trajectory points")
        offsets, speeds, accels = [], [], []
        for p in points:
            if len(p.velocities) != 1 or len(p.accelerations) != 1:
                raise InvalidMessage("each point needs one velocity and one acceleration")
            offsets.append(
                (p.time_from_start.sec * 1_000_000_000 + p.time_from_start.nanosec) * 1e-9
            )
            speeds.append(p.velocities[0])
            accels.append(p.accelerations[0])
        if offsets[0] != 0.0 or any(b <= a for a, b in zip(offsets, offsets[1:])):
            raise InvalidMessage("point 0 must be now and the points strictly later in turn")
        if len(msg.joint_names) != 1 or msg.joint_names[0] != self.topic.joint:
            raise InvalidMessage(f"joint_names must be ['{self.topic.joint}']")
        values = {"speed_rad_s": speeds[0], "accel_rad_s2": accels[0]}
        if len(points) > 1:
            values.update(
                preview_offsets_s=offsets, preview_speed_rad_s=speeds, preview_accel_rad_s2=accels
            )
        return stamp_to_ns(msg.header.stamp), values


class ClockCodec(Codec):
    """rosgraph_msgs/Clock: the sample time."""

    def encode(self, stamp_ns, values):
        """The message for ``values`` (see :meth:`Codec.encode`)."""
        msg = self._msg = self._msg or self.msg_class()
        msg.clock.sec = stamp_ns // 1_000_000_000
        msg.clock.nanosec = stamp_ns % 1_000_000_000
        return msg

    def decode(self, msg):
        """``(stamp_ns, values)`` (see :meth:`Codec.decode`)."""
        return stamp_to_ns(msg.clock), {}


_CODECS = {
    "signals": SignalsCodec,
    "joint_velocity": JointCodec,
    "joint_position": JointCodec,
    "pressure": PressureCodec,
    "temperature": TemperatureCodec,
    "trajectory": TrajectoryCodec,
    "clock": ClockCodec,
}


def codec(topic: str) -> Codec:
    """A new codec for ``topic`` (each publisher owns one: it keeps its message)."""
    return _CODECS[TOPICS[topic].layout](topic)


def finite(*values) -> bool:
    """True when every value is a finite number."""
    return all(math.isfinite(v) for v in values)
