#!/usr/bin/env python3
"""Stalls of the real-time graph while other processes join its domain.

``python benchmarks/join_stall.py [--runs 6] [--load busy] [--realtime on]
[--kinds subscriber,none] [--transports shm,udp] [--out results/join_stall]``

Each run is the Fig. 9 scenario (1 Hz about 3000 rpm) through the graph in
real time for 12 s.  At 1, 3, 5, 7 and 9 s after the plant's first sample a
new Python process starts and lives 1.5 s; by kind it

* ``node``: joins the run's domain with a bare rclpy node;
* ``subscriber``: joins with a node subscribed to ``engine/speed`` (the
  graph's QoS), as ``ros2 topic echo`` would;
* ``none``: only sleeps (the same process start-up, no join: the control).

``busy``: two busy-looping processes beside it.  Transports: ``shm``, Fast
DDS's default (shared memory between processes of one host, UDP besides);
``udp``, ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4`` for the graph and the process
started.  From each run's bag: every gap between two of the plant's samples
longer than 25 ms, and the actuator's holds and trips.  A benchmark, not a
test: it prints and writes ``join_stall.json`` and ``join_stall.md``.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from graph_timing import Load
from throttle_bags.analysis import outcome
from throttle_bags.reader import aligned, read_bag
from throttle_bringup.run import GraphRunner, choose_domain
from throttle_core.report import markdown_table

SCENARIO = "fig09_experiment_1hz"
SECONDS = 12.0
JOINS_AT = (1.0, 3.0, 5.0, 7.0, 9.0)
LIFE_S = 1.5
GAP_MS = 25.0
#: transport -> the environment the graph and the started processes get beside this one's
TRANSPORTS = {"shm": {}, "udp": {"FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}}
_SPIN = (
    "import time, rclpy\n"
    "rclpy.init()\n"
    "node = rclpy.create_node('joiner', namespace='throttle')\n"
    "{extra}"
    f"end = time.monotonic() + {LIFE_S}\n"
    "while time.monotonic() < end:\n"
    "    rclpy.spin_once(node, timeout_sec=0.05)\n"
)
CODE = {
    "node": _SPIN.format(extra=""),
    "subscriber": _SPIN.format(
        extra=(
            "from throttle_nodes import interfaces as itf\n"
            "codec = itf.codec('engine/speed')\n"
            "node.create_subscription(codec.msg_class, 'engine/speed', lambda m: None, "
            "itf.topic_qos('engine/speed'))\n"
        )
    ),
    "none": f"import time\ntime.sleep({LIFE_S})\n",
}


def one_run(kind: str, transport: str, realtime: bool, folder: Path) -> dict:
    """One run with a process of ``kind`` started at each of :data:`JOINS_AT`."""
    domain, lock = choose_domain()
    started = []
    env = {**os.environ, **TRANSPORTS[transport]}

    def start(_runner):
        env["ROS_DOMAIN_ID"] = str(domain)
        started.append(subprocess.Popen([sys.executable, "-c", CODE[kind]], env=env))

    runner = GraphRunner(
        SCENARIO,
        lockstep=False,
        out=folder,
        domain=domain,
        realtime=realtime,
        env=env,
        extra_params={"engine_plant": {"duration_s": SECONDS}},
    )
    try:
        result = runner.run(timeout_s=SECONDS + 120, actions=[(t, start) for t in JOINS_AT])
    finally:
        for proc in started:
            proc.wait()
        lock.close()
    data = read_bag(result.bag)
    stamps = data["engine/ground_truth"].stamp_ns
    gaps = np.diff(stamps) * 1e-6
    where = np.flatnonzero(gaps > GAP_MS)
    health = outcome(aligned(data), "sliding")
    return {
        "kind": kind,
        "transport": transport,
        "ok": result.ok,
        "processes": len(started),
        "gaps": [[float((stamps[i] - stamps[0]) * 1e-9), float(gaps[i])] for i in where],
        "longest_gap_ms": float(gaps.max()),
        **{k: int(health[k]) for k in ("trips", "holds")},
    }


def markdown(results) -> str:
    """The table of the README: one row per (kind, transport)."""
    heads = [
        "process started",
        "transport",
        "processes",
        f"gaps > {GAP_MS:g} ms [ms]",
        "holds",
        "trips",
        "runs",
    ]
    cells = []
    for key, runs in results["runs"].items():
        kind, transport = key.split("/")
        gaps = [g for r in runs for _t, g in r["gaps"]]
        cells.append(
            [
                kind,
                transport,
                str(sum(r["processes"] for r in runs)),
                ", ".join(f"{g:.0f}" for g in sorted(gaps)) or "none",
                str(sum(r["holds"] for r in runs)),
                str(sum(r["trips"] for r in runs)),
                str(len(runs)),
            ]
        )
    head = (
        f"{SECONDS:g} s real-time runs, a process started at "
        f"{', '.join(f'{t:g}' for t in JOINS_AT)} s, realtime option {results['realtime']}, "
        f"{results['load']}:\n\n"
    )
    return head + markdown_table(heads, cells) + "\n"


def main(argv=None) -> int:
    """Run every (kind, transport) ``--runs`` times, interleaved; print and write the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=6)
    parser.add_argument("--load", choices=("idle", "busy"), default="busy")
    parser.add_argument("--realtime", choices=("off", "on"), default="on")
    parser.add_argument("--kinds", default="subscriber,none")
    parser.add_argument("--transports", default="shm,udp")
    parser.add_argument("--out", type=Path, default=Path("results") / "join_stall")
    args = parser.parse_args(argv)
    kinds = args.kinds.split(",")
    transports = args.transports.split(",")
    for asked, known in ((kinds, CODE), (transports, TRANSPORTS)):
        unknown = set(asked) - set(known)
        if unknown:
            parser.error(f"unknown {sorted(unknown)}: choose from {sorted(known)}")
    pairs = [(k, t) for k in kinds for t in transports]
    results = {
        "when": time.strftime("%Y-%m-%d"),
        "load": args.load,
        "realtime": args.realtime,
        "runs": {f"{k}/{t}": [] for k, t in pairs},
    }
    with tempfile.TemporaryDirectory() as tmp, Load(2 if args.load == "busy" else 0):
        for run in range(args.runs):
            for kind, transport in pairs:  # interleaved: each sees the same machine state
                print(f"{kind}, {transport} ({run + 1} of {args.runs})", flush=True)
                folder = Path(tmp) / f"{kind}_{transport}_{run}"
                got = one_run(kind, transport, args.realtime == "on", folder)
                results["runs"][f"{kind}/{transport}"].append(got)
                print(f"  gaps over {GAP_MS:g} ms: {got['gaps']}, trips {got['trips']}", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "join_stall.json").write_text(json.dumps(results, indent=2) + "\n")
    text = markdown(results)
    (args.out / "join_stall.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
