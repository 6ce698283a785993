#!/usr/bin/env python3
"""What one message of each topic costs to write and to read, rclpy's way against the codecs' bytes.

``python benchmarks/wire.py [--repeats 7] [--number 2000] [--out results/wire]``

For every topic of the sample path, side by side in one run: building the
message and serialising it (``rclpy.serialization.serialize_message`` of
``Codec.encode``, what ``Publisher.publish(msg)`` does before DDS) against
``Codec.encode_bytes``; deserialising it and decoding the values against
``Codec.decode_bytes`` (read in place).  No DDS: the per-message Python and C
work alone.  Medians of ``--repeats`` timings of ``--number`` calls each, and
the ratio.  A benchmark, not a test: it prints a markdown table and writes it
with JSON to ``--out``.
"""

import argparse
import json
import statistics
import sys
import timeit
from pathlib import Path

from rclpy.serialization import deserialize_message, serialize_message

from throttle_core.registry import TOPICS
from throttle_core.report import markdown_table
from throttle_nodes import interfaces as itf

STAMP = 1_234_567_890_123


def _median_us(func, repeats, number) -> float:
    return statistics.median(timeit.repeat(func, repeat=repeats, number=number)) / number * 1e6


def measure(topic, repeats, number) -> dict:
    """Microseconds per message, both ways, for one topic."""
    codec = itf.codec(topic)
    values = itf.example_values(topic)
    data = codec.encode_bytes(STAMP, values)
    reader = itf.codec(topic)
    reader.decode_bytes(data)  # the shape learnt, as after a node's first message
    cls = codec.msg_class
    row = {
        "topic": topic,
        "bytes": len(data),
        "write_rclpy_us": _median_us(
            lambda: serialize_message(codec.encode(STAMP, values)), repeats, number
        ),
        "write_bytes_us": _median_us(lambda: codec.encode_bytes(STAMP, values), repeats, number),
        "read_rclpy_us": _median_us(
            lambda: reader.decode(deserialize_message(data, cls)), repeats, number
        ),
        "read_bytes_us": _median_us(lambda: reader.decode_bytes(data), repeats, number),
    }
    row["write_ratio"] = row["write_rclpy_us"] / row["write_bytes_us"]
    row["read_ratio"] = row["read_rclpy_us"] / row["read_bytes_us"]
    return row


def markdown(rows, repeats, number) -> str:
    """The table the README includes."""
    lines = [
        f"Microseconds per message, medians of {repeats} x {number} calls in one process, no DDS "
        "(rclpy: the message object and its (de)serialisation; bytes: the codec's layout):",
        "",
    ]
    heads = ["topic", "bytes", "write: rclpy / bytes [us]", "read: rclpy / bytes [us]"]
    cells = [
        [f"`{r['topic']}`", r["bytes"]]
        + [
            f"{r[f'{way}_rclpy_us']:.1f} / {r[f'{way}_bytes_us']:.1f} ({r[f'{way}_ratio']:.1f} x)"
            for way in ("write", "read")
        ]
        for r in rows
    ]
    return "\n".join(lines + [markdown_table(heads, cells)]) + "\n"


def main(argv=None) -> int:
    """Measure every topic of the sample path; print and write the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--number", type=int, default=2000)
    parser.add_argument("--out", type=Path, default=Path("results/wire"))
    args = parser.parse_args(argv)
    topics = [t for t, spec in TOPICS.items() if spec.layout in itf._CODECS]
    rows = [measure(t, args.repeats, args.number) for t in topics]
    text = markdown(rows, args.repeats, args.number)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "wire.md").write_text(text)
    (args.out / "wire.json").write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
