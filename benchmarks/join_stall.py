#!/usr/bin/env python3
"""Stalls of the real-time graph while other processes join its domain.

``python benchmarks/join_stall.py [--runs 6] [--load busy] [--realtime on]
[--kinds subscriber,none] [--transports shm,udp] [--joiners subnet]
[--out results/join_stall]``

Each run is the Fig. 9 scenario (1 Hz about 3000 rpm) through the graph in
real time for 12 s.  At 1, 3, 5, 7 and 9 s after the plant's first sample a
new Python process starts and lives 3 s after joining; by kind it

* ``node``: joins the run's domain with a bare rclpy node;
* ``subscriber``: joins with a node subscribed to ``engine/speed`` (the
  graph's QoS), as ``ros2 topic echo`` would;
* ``none``: only sleeps (the same process start-up, no join: the control).

``busy``: two busy-looping processes beside it.  Transports of the graph's
processes: ``shm``, Fast DDS's default as the graph's
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` has it (shared memory between
the processes of the host, loopback UDP besides: ``dds.shared_memory`` on);
``udp``, loopback UDP only (``off``, the default,
:func:`throttle_nodes.realtime.choose_transport`); ``auto``: with the
realtime option, UDP for its real-time processes, shared memory for the
others (the recorder, the lifecycle manager); without it, shared memory.  The processes started
have Fast DDS's default transports and (``--joiners``) the ROS default
discovery range, SUBNET, as a shell without ``ROS_AUTOMATIC_DISCOVERY_RANGE``
has it, or the graph's LOCALHOST; a subscriber prints how many samples it
heard, so a join that never reached the graph is seen.  From each run's
bag: every gap between two of the plant's samples longer than 25 ms, and the
actuator's holds and trips.  A benchmark, not a test: it prints and writes
``join_stall.json`` and ``join_stall.md``.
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
LIFE_S = 3.0
GAP_MS = 25.0
#: transport -> ``dds.shared_memory`` of the graph's nodes
TRANSPORTS = {"shm": "on", "auto": "auto", "udp": "off"}
_SPIN = (
    "import time, rclpy\n"
    "rclpy.init()\n"
    "node = rclpy.create_node('joiner', namespace='throttle')\n"
    "heard = []\n"
    "{extra}"
    f"end = time.monotonic() + {LIFE_S}\n"
    "while time.monotonic() < end:\n"
    "    rclpy.spin_once(node, timeout_sec=0.05)\n"
    "print(len(heard), flush=True)\n"
    "node.destroy_node()\n"
    "rclpy.try_shutdown()\n"
)
#: How long a joiner may take to exit after its life [s]: one left its node to the
#: interpreter's exit and spun there for minutes (rclpy 7.1), so it is ended after this.
EXIT_S = 10.0
CODE = {
    "node": _SPIN.format(extra=""),
    "subscriber": _SPIN.format(
        extra=(
            "from throttle_nodes import interfaces as itf\n"
            "codec = itf.codec('engine/speed')\n"
            "node.create_subscription(codec.msg_class, 'engine/speed', heard.append, "
            "itf.topic_qos('engine/speed'))\n"
        )
    ),
    "none": f"import time\ntime.sleep({LIFE_S})\nprint(0)\n",
}
#: discovery range of the processes started: the ROS default (as a shell without
#: ROS_AUTOMATIC_DISCOVERY_RANGE has it), or the graph's own
JOINERS = {"subnet": None, "localhost": "LOCALHOST"}


def _heard(proc) -> int:
    """The count a joiner printed; a joiner that does not exit in :data:`EXIT_S` is killed."""
    try:
        out = proc.communicate(timeout=LIFE_S + EXIT_S)[0]
    except subprocess.TimeoutExpired:
        proc.kill()
        out = proc.communicate()[0]
    return int(out.split()[0]) if out and out.split() else 0


def one_run(kind: str, transport: str, realtime: bool, folder: Path, joiners: str) -> dict:
    """One run with a process of ``kind`` started at each of :data:`JOINS_AT`."""
    domain, lock = choose_domain()
    started = []
    env = {k: v for k, v in os.environ.items() if k != "ROS_AUTOMATIC_DISCOVERY_RANGE"}
    env["ROS_DOMAIN_ID"] = str(domain)
    joiner_env = dict(env)
    if JOINERS[joiners]:
        joiner_env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = JOINERS[joiners]

    def start(_runner):
        command = [sys.executable, "-c", CODE[kind]]
        started.append(subprocess.Popen(command, env=joiner_env, stdout=subprocess.PIPE))

    runner = GraphRunner(
        SCENARIO,
        lockstep=False,
        out=folder,
        domain=domain,
        realtime=realtime,
        env=env,
        extra_params={"engine_plant": {"duration_s": SECONDS}},
    )
    for name in runner.plan.names:
        runner.plan.overrides.setdefault(name, {})["dds.shared_memory"] = TRANSPORTS[transport]
    try:
        result = runner.run(timeout_s=SECONDS + 120, actions=[(t, start) for t in JOINS_AT])
    finally:
        heard = [_heard(proc) for proc in started]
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
        "heard_graph": sum(h > 0 for h in heard),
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
        "heard the graph",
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
                str(sum(r["heard_graph"] for r in runs)) if kind == "subscriber" else "-",
                ", ".join(f"{g:.0f}" for g in sorted(gaps)) or "none",
                str(sum(r["holds"] for r in runs)),
                str(sum(r["trips"] for r in runs)),
                str(len(runs)),
            ]
        )
    head = (
        f"{SECONDS:g} s real-time runs, a process started at "
        f"{', '.join(f'{t:g}' for t in JOINS_AT)} s, realtime option {results['realtime']}, "
        f"{results['load']}; the processes started with discovery range "
        f"{results['joiners'].upper()}:\n\n"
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
    parser.add_argument("--joiners", choices=sorted(JOINERS), default="subnet")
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
        "joiners": args.joiners,
        "runs": {f"{k}/{t}": [] for k, t in pairs},
    }
    with tempfile.TemporaryDirectory() as tmp, Load(2 if args.load == "busy" else 0):
        for run in range(args.runs):
            for kind, transport in pairs:  # interleaved: each sees the same machine state
                print(f"{kind}, {transport} ({run + 1} of {args.runs})", flush=True)
                folder = Path(tmp) / f"{kind}_{transport}_{run}"
                got = one_run(kind, transport, args.realtime == "on", folder, args.joiners)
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
