"""The graph's topics as ROS messages: QoS profiles, and codecs between messages and signals.

Topic names, types, layouts and QoS are declared once in
:mod:`throttle_core.registry`; this module only turns them into rclpy objects.
A :class:`Codec` encodes ``{signal: value}`` into a message that it allocates
once and fills in place every sample, and decodes a received message into
``(stamp_ns, {signal: value})``, refusing (with :class:`InvalidMessage`) one
whose shape is wrong: names and values of unequal length, a missing signal,
more than :data:`MAX_ITEMS` entries.  Nodes subscribe to serialised bytes and
drop a message longer than :data:`MAX_BYTES` before deserialising it, so an
oversized message costs nothing.  On the sample path the codecs write and read
those bytes directly (:meth:`Codec.encode_bytes`, :meth:`Codec.decode_bytes`,
through :mod:`throttle_nodes.cdr`): the same bytes, without a message object.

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
from rclpy.serialization import deserialize_message

from throttle_core.registry import QOS, TOPICS, WRITER_DEPTH
from throttle_core.schemas import SAMPLE_PERIOD_S
from throttle_core.timing import ns as to_ns
from throttle_nodes import cdr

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

    #: Message shapes a codec keeps (a topic has one; a trajectory one per preview).
    MAX_LAYOUTS = 4

    def __init__(self, topic: str):
        self.topic = TOPICS[topic]
        self.msg_class = message_class(self.topic.msg_type)
        self.signals = self.topic.signals
        self._msg = None
        self._write_layouts: dict = {}  # shape key -> cdr.Layout
        self._read_layouts: dict = {}  # size in bytes -> [cdr.Layout] (shapes of that size)
        self._learnt = 0

    def encode(self, stamp_ns: int, values: dict):
        """The topic's message for ``values`` stamped ``stamp_ns`` (filled in place)."""
        raise NotImplementedError

    def decode(self, msg) -> tuple[int, dict]:
        """``(stamp_ns, values)`` of a received message, or :class:`InvalidMessage`."""
        raise NotImplementedError

    # the same as bytes: a layout per message shape (see throttle_nodes.cdr)
    def shape(self, values: dict):
        """A hashable key of the message shape ``values`` need (one shape: None)."""
        return None

    def layout(self, shape) -> cdr.Layout:
        """The :class:`cdr.Layout` of a message of ``shape``, as :meth:`encode` fills it."""
        raise NotImplementedError

    def slots(self, values: dict) -> list:
        """The floats of ``values`` in the order of the layout's slots."""
        raise NotImplementedError

    def unslot(self, layout: cdr.Layout, slots: list) -> dict:
        """``values`` from the floats read from a message of ``layout``."""
        raise NotImplementedError

    def _layout_for(self, shape, layouts: dict) -> cdr.Layout:
        found = layouts.get(shape)
        if found is None:
            found = self.layout(shape)
            if len(layouts) < self.MAX_LAYOUTS:  # the first shapes are kept, later ones not
                layouts[shape] = found
        return found

    def encode_bytes(self, stamp_ns: int, values: dict) -> bytes:
        """The serialised message :meth:`encode` would give (byte for byte, zero padding)."""
        layout = self._layout_for(self.shape(values), self._write_layouts)
        return layout.pack(stamp_ns, self.slots(values))

    def decode_bytes(self, data: bytes) -> tuple[int, dict]:
        """:meth:`decode` of serialised bytes: read in place when they are exactly what
        :meth:`encode_bytes` writes for some values, else deserialised by rclpy (and the
        shape learnt, so the next message of it is read in place)."""
        for layout in self._read_layouts.get(len(data), ()):
            got = layout.unpack(data)
            if got is not None:
                return got[0], self.unslot(layout, got[1])
        stamp, values = self.decode(deserialize_message(data, self.msg_class))
        if self._learnt < self.MAX_LAYOUTS:
            # the first few shapes are learnt: a publisher that keeps changing shapes (a
            # foreign planner, an attacker) then costs rclpy's reading alone, no more
            layout = self._layout_for(self.shape(values), self._write_layouts)
            same_size = self._read_layouts.setdefault(layout.size, [])
            if layout not in same_size:
                same_size.append(layout)
                self._learnt += 1
        return stamp, values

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

    def layout(self, shape):
        """header, name = the signals, position = their values, no velocity, no effort."""
        w = cdr.Writer()
        w.header()
        w.strings(self.signals)
        w.doubles(len(self.signals))
        w.doubles(0)
        w.doubles(0)
        return cdr.Layout(w)

    def slots(self, values):
        """The signals' values in order."""
        return [float(values[s]) for s in self.signals]

    def unslot(self, layout, slots):
        """``{signal: value}``."""
        return dict(zip(self.signals, slots))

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

    def layout(self, shape):
        """header, name = [joint], the value in position or velocity, the other empty."""
        w = cdr.Writer()
        w.header()
        w.strings([self.topic.joint])
        w.doubles(int(self.field == "position"))
        w.doubles(int(self.field == "velocity"))
        w.doubles(0)
        return cdr.Layout(w)

    def slots(self, values):
        """The joint's value."""
        return [float(values[self.signal])]

    def unslot(self, layout, slots):
        """``{signal: value}``."""
        return {self.signal: slots[0]}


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

    def layout(self, shape):
        """header, fluid_pressure, variance 0 (unknown)."""
        return _scalar_layout()

    def slots(self, values):
        """The pressure [Pa]."""
        return [float(values["pressure_pa"])]

    def unslot(self, layout, slots):
        """``{"pressure_pa": value}``."""
        return {"pressure_pa": slots[0]}


def _scalar_layout() -> cdr.Layout:
    """A header, a value, a variance of 0 (FluidPressure, Temperature)."""
    w = cdr.Writer()
    w.header()
    w.f64()
    w.f64(0.0, slot=False)
    return cdr.Layout(w)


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

    def layout(self, shape):
        """header, temperature [deg C], variance 0 (unknown)."""
        return _scalar_layout()

    def slots(self, values):
        """The temperature in deg C."""
        return [float(values["temperature_k"]) - 273.15]

    def unslot(self, layout, slots):
        """``{"temperature_k": value}``."""
        return {"temperature_k": slots[0] + 273.15}


class TrajectoryCodec(Codec):
    """trajectory_msgs/JointTrajectory: point i at ``i*h`` holds speed and acceleration.

    Encoded from ``speed_rad_s``, ``accel_rad_s2`` and, when given, the preview
    lists ``preview_offsets_s``, ``preview_speed_rad_s``, ``preview_accel_rad_s2``
    (point 0 = now); decoded to the same.  A single point means no preview.
    """

    def __init__(self, topic: str):
        super().__init__(topic)
        self._last_offsets = None  # (offsets [s], their ns): the shape of the last values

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
                ns = to_ns(offset)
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

    def shape(self, values):
        """The points' times from start [ns]."""
        offsets = values.get("preview_offsets_s") or [0.0]
        last = self._last_offsets
        if last is None or last[0] != offsets:
            self._last_offsets = last = (
                list(offsets),
                tuple(to_ns(offset) for offset in offsets),
            )
        return last[1]

    def layout(self, shape):
        """header, joint_names = [joint], per point: no positions, one velocity, one
        acceleration, no effort, its time from start."""
        w = cdr.Writer()
        w.header()
        w.strings([self.topic.joint])
        w.u32(len(shape))
        for ns in shape:
            w.doubles(0)
            w.doubles(1)
            w.doubles(1)
            w.doubles(0)
            w.time(ns)
        return cdr.Layout(w, offsets_s=[ns * 1e-9 for ns in shape])  # as decode() gives them

    def slots(self, values):
        """Speed and acceleration of each point in turn."""
        speeds = values.get("preview_speed_rad_s") or [values["speed_rad_s"]]
        accels = values.get("preview_accel_rad_s2") or [values["accel_rad_s2"]]
        out = [0.0] * (2 * len(speeds))
        out[0::2] = [float(w) for w in speeds]
        out[1::2] = [float(a) for a in accels]
        return out

    def unslot(self, layout, slots):
        """The values :meth:`decode` gives."""
        values = {"speed_rad_s": slots[0], "accel_rad_s2": slots[1]}
        if len(slots) > 2:
            values.update(
                preview_offsets_s=list(layout.offsets_s),
                preview_speed_rad_s=slots[0::2],
                preview_accel_rad_s2=slots[1::2],
            )
        return values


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

    def layout(self, shape):
        """The time alone."""
        w = cdr.Writer()
        w.stamp()
        return cdr.Layout(w)

    def slots(self, values):
        """None."""
        return []

    def unslot(self, layout, slots):
        """None."""
        return {}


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


def example_values(topic: str, points: int = 21) -> dict:
    """Distinct, valid values for every signal of ``topic`` (tests and the wire benchmark).

    A trajectory gets ``points`` points one sample period apart (the default preview: 0.24 s /
    12 ms + 1 = 21); one point is the reference alone, without a preview.
    """
    layout = TOPICS[topic].layout
    if layout == "trajectory":
        offsets = [i * SAMPLE_PERIOD_S for i in range(points)]
        speeds = [314.0 + 0.5 * i for i in range(points)]
        accels = [-2.0 + 0.25 * i for i in range(points)]
        values = {"speed_rad_s": speeds[0], "accel_rad_s2": accels[0]}
        if points > 1:
            values.update(
                preview_offsets_s=offsets, preview_speed_rad_s=speeds, preview_accel_rad_s2=accels
            )
        return values
    if layout == "temperature":
        return {"temperature_k": 301.5}
    return {s: 0.125 + 1.5 * i for i, s in enumerate(codec(topic).signals)}


def finite(*values) -> bool:
    """True when every value is a finite number."""
    return all(math.isfinite(v) for v in values)
