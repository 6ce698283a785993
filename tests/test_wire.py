"""The codecs' bytes (throttle_nodes.cdr): the same messages as rclpy's, read to the same values.

Two independent CDR implementations are the yardsticks: rclpy's (the C type
support the graph's subscribers and ``ros2 bag`` use) and rosbags' (pure
Python, the one the bags are read with).  No ROS graph: plain functions.
"""

import math
import struct

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore

from throttle_core.registry import TOPICS
from throttle_nodes import cdr
from throttle_nodes import interfaces as itf

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
STAMP = 1_234 * 1_000_000_000 + 567_890_123  # sec and nanosec both non-zero
WIRE_TOPICS = sorted(t for t, spec in TOPICS.items() if spec.layout in itf._CODECS)


@pytest.mark.parametrize("topic", WIRE_TOPICS)
def test_our_bytes_are_the_message_rclpy_and_rosbags_read(topic):
    codec = itf.codec(topic)
    values = itf.example_values(topic)
    ours = codec.encode_bytes(STAMP, values)
    # rclpy reads them as the message the codec builds
    assert deserialize_message(ours, codec.msg_class) == codec.encode(STAMP, values)
    # rosbags, an independent CDR implementation with zero padding, writes the same bytes
    msgtype = TOPICS[topic].msg_type
    again = TYPESTORE.serialize_cdr(TYPESTORE.deserialize_cdr(ours, msgtype), msgtype)
    assert bytes(again) == ours
    assert ours[:4] == cdr.ENCAPSULATION


def test_trajectory_bytes_without_a_preview():
    codec = itf.codec("speed_reference")
    values = itf.example_values("speed_reference", points=1)
    ours = codec.encode_bytes(STAMP, values)
    assert deserialize_message(ours, codec.msg_class) == codec.encode(STAMP, values)
    assert itf.codec("speed_reference").decode_bytes(ours) == (STAMP, values)


@pytest.mark.parametrize("topic", WIRE_TOPICS)
def test_bytes_are_read_in_place_to_what_rclpy_reads(topic, monkeypatch):
    codec = itf.codec(topic)
    values = itf.example_values(topic)
    ours = codec.encode_bytes(STAMP, values)
    expected = codec.decode(deserialize_message(ours, codec.msg_class))
    reader = itf.codec(topic)
    assert reader.decode_bytes(ours) == expected  # the first: rclpy, the shape learnt
    # from now on read in place: rclpy's deserialisation is not called
    monkeypatch.setattr(itf, "deserialize_message", None)
    assert reader.decode_bytes(ours) == expected
    later = codec.encode_bytes(STAMP + 12_000_000, {**values})
    assert reader.decode_bytes(later)[0] == STAMP + 12_000_000


def test_rclpy_bytes_with_their_own_padding_are_read_through_rclpy():
    """rclpy leaves padding bytes as they were in memory: not ours, so read the general way."""
    codec = itf.codec("sensor_filters/state")
    values = itf.example_values("sensor_filters/state")
    theirs = serialize_message(codec.encode(STAMP, values))
    reader = itf.codec("sensor_filters/state")
    reader.decode_bytes(codec.encode_bytes(STAMP, values))  # learns the shape
    assert reader.decode_bytes(theirs) == (STAMP, values)


def _same(a, b) -> bool:
    """Equal values, a NaN equal to a NaN (also inside lists)."""
    if isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b or (math.isnan(a) and math.isnan(b))


def _both(reader, data):
    """(result or exception type) of the codec's read and of rclpy's, for one byte string."""
    out = []
    for read in (
        reader.decode_bytes,
        lambda d: reader.decode(deserialize_message(d, reader.msg_class)),
    ):
        try:
            out.append(read(data))
        except Exception as exc:  # noqa: BLE001 - compared, not hidden
            out.append(type(exc))
    return out


@pytest.mark.parametrize("topic", ["speed_reference", "engine/speed", "adaptation/estimates"])
def test_every_corrupted_byte_reads_as_rclpy_reads_it(topic, monkeypatch):
    """A corrupted message is read in place only if it is exactly what the layout writes for
    some values; every other byte string goes through rclpy: either way the same outcome.
    Each byte in turn is changed (+1 and to 0xFF) and the message also cut short."""
    codec = itf.codec(topic)
    good = codec.encode_bytes(STAMP, itf.example_values(topic))
    reader = itf.codec(topic)
    reader.decode_bytes(good)
    general = []  # the codec's calls of rclpy's deserialisation
    monkeypatch.setattr(
        itf, "deserialize_message", lambda d, c: general.append(1) or deserialize_message(d, c)
    )
    tried = 0
    for i in range(len(good)):
        for new in ((good[i] + 1) % 256, 0xFF):
            bad = good[:i] + bytes([new]) + good[i + 1 :]
            fast, slow = _both(reader, bad)
            if isinstance(slow, tuple):
                slow_stamp, slow_values = slow
                fast_stamp, fast_values = fast
                assert fast_stamp == slow_stamp
                assert fast_values.keys() == slow_values.keys()
                for k, v in slow_values.items():
                    assert _same(fast_values[k], v), (i, k)
            else:
                assert fast is slow, (i, fast, slow)
            tried += 1
    # every change inside a value (8 bytes a value, 2 changes a byte) is a message of the
    # layout, read in place; so is one in the stamp's seconds (4 bytes); the rest is not
    layout = reader._read_layouts[len(good)][0]  # ours, the first learnt
    in_place = tried - len(general)
    assert 16 * layout.count + 8 <= in_place < tried
    for cut in (4, len(good) // 2, len(good) - 1):
        fast, slow = _both(reader, good[:cut])
        assert not isinstance(fast, tuple) and fast is slow


def test_a_nan_value_crosses_bit_for_bit():
    """A NaN signal (an actuator trip is NaN on the wire) is read back as NaN in place."""
    codec = itf.codec("throttle/command")
    data = codec.encode_bytes(STAMP, {"plate_rad": math.nan})
    reader = itf.codec("throttle/command")
    for _ in range(2):
        stamp, values = reader.decode_bytes(data)
        assert stamp == STAMP and math.isnan(values["plate_rad"])


def test_layout_slots_and_alignment_by_hand():
    """FluidPressure by hand: 4 encapsulation, 8 stamp, 4 + 1 frame_id, 3 padding to the
    double at 16 from the origin (offset 20), then the variance: 36 bytes."""
    layout = itf.codec("engine/manifold_pressure").layout(None)
    assert layout.size == 36 and layout.stamp_at == 4 and layout.count == 1
    data = layout.pack(STAMP, [101325.0])
    assert struct.unpack_from("<iI", data, 4) == (1234, 567_890_123)
    assert struct.unpack_from("<d", data, 20) == (101325.0,)
    assert data[17:20] == b"\0\0\0"  # padding written as zeros


def test_learnt_shapes_are_bounded_and_foreign_ones_do_not_displace_ours(monkeypatch):
    """A preview of the same size but another spacing (a foreign planner, an attacker) is read
    right through rclpy; the codec learns at most MAX_LAYOUTS shapes, so a publisher cycling
    through shapes costs no layout building after the first few, and ours stays read in place."""
    cls = itf.codec("speed_reference").msg_class
    genuine = itf.codec("speed_reference").encode_bytes(
        STAMP, itf.example_values("speed_reference")
    )
    reader = itf.codec("speed_reference")
    expected = reader.decode_bytes(genuine)  # ours first, as at a node's start
    for k in range(2 * itf.Codec.MAX_LAYOUTS):
        values = itf.example_values("speed_reference")
        values["preview_offsets_s"] = [i * (0.013 + 0.001 * k) for i in range(21)]
        foreign = itf.codec("speed_reference").encode_bytes(STAMP, values)
        assert len(foreign) == len(genuine)  # 21 points: the same size, another shape
        assert reader.decode_bytes(foreign) == reader.decode(deserialize_message(foreign, cls))
    assert sum(len(v) for v in reader._read_layouts.values()) == itf.Codec.MAX_LAYOUTS
    monkeypatch.setattr(itf, "deserialize_message", None)
    assert reader.decode_bytes(genuine) == expected
