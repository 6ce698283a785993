"""Write an offline-simulator run as a bag with the graph's topics and message types.

The messages are built with the nodes' own helpers
(:mod:`throttle_nodes.interfaces`), so the bag reads exactly like one the
graph recorded and one analysis (:mod:`throttle_bags.analysis`) serves both.
Signals the simulator does not record are NaN.

``python -m throttle_bags.offline_bag SCENARIO OUT [--pi]``
"""
from __future__ import annotations

import argparse
import math
import sys

from rosgraph_msgs.msg import Clock

from throttle_core.simulator import load_scenario, simulate
from throttle_nodes import interfaces as itf

from .analysis import BAG_SIGNALS
from .bagio import BagWriter


def _value(out, name, k):
    return float(out[name][k, 0]) if name in out else math.nan


def write_offline_bag(out: dict, path, namespace: str = "/throttle", storage: str = "mcap") -> int:
    """Write the simulator output ``out`` (one draw) as a bag; return the message count."""
    h_ns = int(round((out["t"][1] - out["t"][0]) * 1e9)) if out["t"].size > 1 else 12_000_000
    layouts = {}
    for name, (topic, field) in BAG_SIGNALS.items():
        layouts.setdefault(topic, {})[field] = name
    prefix = namespace.rstrip("/") + "/"
    named = {itf.GROUND_TRUTH: itf.GROUND_TRUTH_SIGNALS, itf.FILTERED: itf.FILTERED_SIGNALS,
             itf.SPEED_STATE: itf.SPEED_STATE_SIGNALS, itf.MANIFOLD_STATE: itf.MANIFOLD_STATE_SIGNALS}
    with BagWriter(path, storage) as bag:
        for k in range(out["t"].size):
            stamp = k * h_ns
            bag.write(itf.CLOCK, stamp, Clock(clock=itf.ns_to_stamp(stamp)))
            for topic, fields in named.items():
                values = [_value(out, layouts.get(topic, {}).get(f, ""), k) for f in fields]
                bag.write(prefix + topic, stamp, itf.signals(stamp, fields, values))
            bag.write(prefix + itf.SPEED, stamp,
                      itf.joint(stamp, itf.CRANKSHAFT, velocity=_value(out, "speed_meas", k)))
            bag.write(prefix + itf.COMMAND, stamp,
                      itf.joint(stamp, itf.THROTTLE_PLATE, position=_value(out, "plate_cmd", k)))
            estimates = [_value(out, "ct_hat", k + 1 if k + 1 < out["t"].size else k),
                         _value(out, "max_hat", k + 1 if k + 1 < out["t"].size else k), math.nan]
            bag.write(prefix + itf.ESTIMATES, stamp, itf.signals(stamp, itf.ESTIMATE_SIGNALS, estimates))
        return bag.count


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("out")
    parser.add_argument("--pi", action="store_true", help="the PI baseline instead")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    out = simulate(scenario, controller="pi" if args.pi else "sliding")
    count = write_offline_bag(out, args.out)
    print(f"wrote {count} messages to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

