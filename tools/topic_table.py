#!/usr/bin/env python3
"""Print the graph's topic table (markdown) from throttle_nodes.interfaces.TOPICS.

The README carries its output between the ``topic-table`` markers; a test
checks that the two agree.  Usage: ``python tools/topic_table.py``.
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src" / "throttle_nodes"), str(ROOT / "src" / "throttle_core")]
from throttle_nodes.interfaces import TOPICS  # noqa: E402


def table() -> str:
    lines = ["| topic | type | fields, units | rate | QoS | publisher | subscribers |",
             "|---|---|---|---|---|---|---|"]
    for t in TOPICS:
        lines.append(f"| `{t.name}` | `{t.msg_type}` | {t.fields} | {t.rate} | {t.qos} | "
                     f"{t.publisher} | {t.subscribers} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(table())
