"""Write an offline-simulator run as a bag with the graph's topics and message types.

The messages are built by the nodes' own codecs (:mod:`throttle_nodes.interfaces`),
so the bag reads exactly like one the graph recorded and one analysis
(:mod:`throttle_bags.analysis`) serves both.  The preview of
``speed_reference`` is not part of a run's record: the bag holds point 0.

``python -m throttle_bags.offline_bag SCENARIO OUT [--pi]``
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from throttle_core.config import load_scenario
from throttle_core.registry import TOPICS
from throttle_core.simulator import Run, simulate
from throttle_nodes import interfaces as itf

from .bagio import BagWriter


def write_offline_bag(run: Run, path, namespace: str = "/throttle", storage: str = "mcap") -> int:
    """Write ``run`` (one engine) as a bag; return the message count."""
    h_ns = int(round((run.t[1] - run.t[0]) * 1e9)) if run.t.size > 1 else 12_000_000
    prefix = namespace.rstrip("/") + "/"
    codecs = {topic: itf.codec(topic) for topic in run if topic in TOPICS}
    clock = itf.codec(itf.CLOCK)
    with BagWriter(path, storage) as bag:
        for k in range(run.t.size):
            stamp = k * h_ns
            bag.write(itf.CLOCK, stamp, clock.encode(stamp, {}))
            for topic, codec in codecs.items():
                values = {
                    s: float(run[topic].get(s, np.full(run.t.size, np.nan))[k])
                    for s in TOPICS[topic].signals
                }
                bag.write(prefix + topic, stamp, codec.encode(stamp, values))
        return bag.count


def main(argv=None) -> int:
    """Command line: scenario -> bag."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("out")
    parser.add_argument("--pi", action="store_true", help="the PI baseline instead")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    count = write_offline_bag(simulate(scenario, controller="pi" if args.pi else None), args.out)
    print(f"wrote {count} messages to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
