"""The graph's own messages as CDR bytes, written and read without ROS message objects.

Every sample crosses about thirteen topics, and rclpy's generic path costs
each of them a Python message object at both ends: building and converting
one on publish (about 11 us for a 14-signal JointState here, against 4 us for
publishing bytes), converting the received bytes into one on take (about
19 us; a 21-point JointTrajectory several times that).  The graph's messages
have a fixed shape per topic, so a :class:`Layout` holds a topic's serialised
bytes once, with the places of the stamp and of the values, and a sample
only writes those places.  Reading is the same in reverse, made safe by
writing the values read back into the layout and comparing: only bytes equal
to what the layout would write are read this way; anything else (another
publisher's padding or field order, a different shape, a malformed message)
goes through rclpy's deserialisation as before, so both ways read a message
to the same values (``tests/test_interfaces.py`` checks the bytes against
``rclpy.serialization`` for every topic).

The encoding is the one rmw_fastrtps uses for ROS 2 types: plain CDR,
little-endian (encapsulation ``00 01 00 00``); each primitive aligned to its
size counted from after the 4-byte encapsulation header; strings as a uint32
length including the terminating NUL, then the bytes and the NUL; sequences
as a uint32 count, then the elements (OMG DDS-XTYPES 1.3, 7.4.3 "XCDR
version 1").  Padding is written as zeros.
"""

from __future__ import annotations

import struct

#: CDR_LE encapsulation, no options.
ENCAPSULATION = b"\x00\x01\x00\x00"
_ORIGIN = len(ENCAPSULATION)
_TIME = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_F64 = struct.Struct("<d")


def time_ns(data: bytes) -> int | None:
    """The time at the start of a message of the graph's encoding whose first field is a
    ``builtin_interfaces/Time`` (``rosgraph_msgs/Clock``) [ns]; None for other bytes (another
    encapsulation, too short) or for a time that is not one (:func:`valid_time_ns`)."""
    if len(data) < _ORIGIN + _TIME.size or data[:_ORIGIN] != ENCAPSULATION:
        return None
    return valid_time_ns(*_TIME.unpack_from(data, _ORIGIN))


def valid_time_ns(sec: int, nanosec: int) -> int | None:
    """A ``builtin_interfaces/Time``'s fields as nanoseconds; None for a time that is not one
    (negative seconds, 1e9 ns or more)."""
    if sec < 0 or nanosec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec


class Writer:
    """Builds one message's bytes field by field, noting where the stamp and the values go."""

    def __init__(self):
        self.buf = bytearray(ENCAPSULATION)
        self.stamp_at: int | None = None
        self.slots: list[int] = []

    def _align(self, size: int):
        self.buf += bytes(-(len(self.buf) - _ORIGIN) % size)

    def u32(self, value: int):
        """A uint32 (a sequence's count, a string's length)."""
        self._align(4)
        self.buf += _U32.pack(value)

    def f64(self, value: float = 0.0, slot: bool = True):
        """A float64; ``slot``: a value of the sample (written every time), else a constant."""
        self._align(8)
        if slot:
            self.slots.append(len(self.buf))
        self.buf += _F64.pack(value)

    def time(self, ns: int = 0):
        """builtin_interfaces/Time or Duration of ``ns`` nanoseconds, a constant."""
        self._align(4)
        self.buf += _TIME.pack(ns // 1_000_000_000, ns % 1_000_000_000)

    def stamp(self):
        """The sample's stamp (a builtin_interfaces/Time written every time)."""
        self._align(4)
        self.stamp_at = len(self.buf)
        self.buf += _TIME.pack(0, 0)

    def string(self, text: str):
        """A string (UTF-8, NUL-terminated)."""
        data = text.encode()
        self.u32(len(data) + 1)
        self.buf += data + b"\0"

    def header(self):
        """std_msgs/Header: the stamp and an empty frame_id."""
        self.stamp()
        self.string("")

    def strings(self, texts):
        """A sequence of strings."""
        self.u32(len(texts))
        for text in texts:
            self.string(text)

    def doubles(self, count: int):
        """A sequence of ``count`` float64 values of the sample."""
        self.u32(count)
        for _ in range(count):
            self.f64()


class Layout:
    """One message shape: its bytes with the stamp and values as places to write and read."""

    def __init__(self, writer: Writer, **extra):
        if writer.stamp_at is None:
            raise ValueError("a layout needs a stamp")
        self.template = bytes(writer.buf)
        self.size = len(self.template)
        self.stamp_at = writer.stamp_at
        self.count = len(writer.slots)
        # consecutive values are written with one struct each
        runs, start = [], 0
        for i in range(1, self.count + 1):
            if i == self.count or writer.slots[i] != writer.slots[i - 1] + 8:
                runs.append((writer.slots[start], struct.Struct(f"<{i - start}d"), start, i))
                start = i
        self._runs = tuple(runs)
        self._out = bytearray(self.template)
        self._check = bytearray(self.template)
        self.__dict__.update(extra)

    def _write(self, buf, stamp_ns: int, values):
        _TIME.pack_into(buf, self.stamp_at, stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)
        for offset, run, start, end in self._runs:
            run.pack_into(buf, offset, *values[start:end])

    def pack(self, stamp_ns: int, values) -> bytes:
        """The message's bytes for the stamp and ``values`` (floats, in slot order)."""
        self._write(self._out, stamp_ns, values)
        return bytes(self._out)

    def unpack(self, data: bytes):
        """``(stamp_ns, values)`` when ``data`` is exactly what :meth:`pack` writes, else None."""
        if len(data) != self.size:
            return None
        sec, nsec = _TIME.unpack_from(data, self.stamp_at)
        values = []
        for offset, run, _start, _end in self._runs:
            values.extend(run.unpack_from(data, offset))
        stamp_ns = sec * 1_000_000_000 + nsec
        self._write(self._check, stamp_ns, values)
        if self._check != data:
            return None
        return stamp_ns, values
