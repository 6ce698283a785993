#!/usr/bin/env python3
"""Print the graph's topic table (markdown) from the registry of topics and nodes.

Publishers and subscribers come from the nodes' declared inputs and outputs
(``throttle_core.registry``), QoS from the topic's kind.  The README carries
the output between the ``topic-table`` markers; a test checks that the two
agree.  Usage: ``python tools/topic_table.py``.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src" / "throttle_core"))
from throttle_core.registry import (  # noqa: E402
    NODES,
    QOS,
    TOPICS,
    WRITER_DEPTH,
    publishers,
    subscribers,
)
from throttle_core.report import markdown_table  # noqa: E402

LAYOUT = {
    "signals": "named signals: {}",
    "joint_velocity": "name=[{joint}], velocity: {}",
    "joint_position": "name=[{joint}], position: {}",
    "pressure": "fluid_pressure: {}",
    "temperature": "temperature: {}",
    "trajectory": "joint [{joint}]: {}",
    "clock": "clock",
    "diagnostics": "status per node",
}


def _who(names):
    return ", ".join(names) if names else "-"


def table() -> str:
    """The markdown table."""
    heads = ["topic", "type", "signals (unit in the name)", "rate", "QoS", "publisher"]
    heads += ["subscribers"]
    cells = []
    for t in TOPICS.values():
        reliability, durability, depth = QOS[t.qos]
        writers = f" (writers {WRITER_DEPTH})" if t.qos != "diagnostics" else ""
        signals = LAYOUT[t.layout].format(", ".join(t.signals), joint=t.joint)
        if t.name == "/clock":
            pubs = ["engine_plant (lock-step; its process's clock set as it publishes)"]
            subs = ["each controller process's clock (use_sim_time)"]
            subs += ["recorder (its clock set from what it records)"]
        elif t.name == "/diagnostics":
            pubs, subs = ["every node"], ["engine_plant (start gate)", "recorder", "monitoring"]
        else:
            pubs, subs = publishers(t.name), subscribers(t.name)
        cells.append(
            [f"`{t.name}`", f"`{t.msg_type}`", f"{signals}; {t.description}", t.rate]
            + [f"{reliability}, {durability}, keep-last {depth}{writers}"]
            + [_who(pubs), _who(subs)]
        )
    return markdown_table(heads, cells)


if __name__ == "__main__":
    print(table())
    print(f"\n{len(TOPICS)} topics, {len(NODES)} nodes")
