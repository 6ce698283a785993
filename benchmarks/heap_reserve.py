#!/usr/bin/env python3
"""What the realtime option's heap reserve saves on a large request's take.

``python benchmarks/heap_reserve.py [--rounds 5] [--takes 4] [--mb 8] [--out results/heap_reserve]``

An 8 MB ``SetParameters`` request (the attack campaign's ``huge_parameter_array``)
is taken by rclpy in the thread that runs the node's callbacks, with the GIL
held: the whole process waits for it.  Each round starts one child process per
memory setting, in turn, and each child times ``--takes`` takes of such a
request by rclpy (sent by another process, one a second), the first one in a
fresh process as an attacker meets it:

* ``plain``: nothing locked (the default launch);
* ``locked``: ``mlockall`` only (the realtime option before the reserve);
* ``reserve``: ``mlockall`` and :func:`throttle_nodes.realtime.keep_heap`
  (what ``realtime.lock_memory`` applies).

Prints the median over rounds of the first take and of the later takes per
setting, and the ratio of the first takes to ``reserve``'s, measured side by
side in one run.  A benchmark, not a test: it writes ``heap_reserve.json``
and ``heap_reserve.md``.
"""

import argparse
import array
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from throttle_bringup.domains import choose_domain
from throttle_core.report import markdown_table

SETTINGS = ("plain", "locked", "reserve")


def child(setting: str, takes: int, mb: int) -> dict:
    """Time ``takes`` takes of one ``mb`` MB request in this process (``setting`` applied)."""
    from throttle_nodes import realtime

    applied = "nothing locked"
    if setting != "plain":
        # what realtime.lock_memory applies (``locked``: without the reserve)
        locked, applied = realtime.lock(realtime.HEAP_RESERVE_MB if setting == "reserve" else 0)
        if not locked:
            return {"error": applied}
    import rclpy
    from rcl_interfaces.srv import SetParameters

    rclpy.init()
    server = rclpy.create_node("taker")
    service = server.create_service(SetParameters, "taker/set_parameters", lambda q, r: r)
    # the sender in a process of its own, as an attacker's: its allocations are not ours
    sender = subprocess.Popen(
        [sys.executable, __file__, "--send", "--takes", str(takes), "--mb", str(mb)]
    )
    times, sizes = [], []
    deadline = time.monotonic() + 20.0 + 2.0 * takes
    while len(times) < takes and time.monotonic() < deadline:
        time.sleep(0.2)  # a waiting request is whole by then (sent 1 s apart)
        start = time.perf_counter()
        with service.handle:
            taken, header = service.handle.service_take_request(SetParameters.Request)
        if header is None:
            continue
        times.append((time.perf_counter() - start) * 1e3)
        sizes.append(len(taken.parameters[0].value.double_array_value))
        del taken
    sender.wait(timeout=30)
    rclpy.shutdown()
    return {"applied": applied, "take_ms": times, "elements": sizes}


def send(takes: int, mb: int) -> None:
    """The sender: ``takes`` requests of ``mb`` MB to the taker, one a second."""
    import rclpy
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    rclpy.init()
    node = rclpy.create_node("sender")
    client = node.create_client(SetParameters, "taker/set_parameters")
    if not client.wait_for_service(timeout_sec=15.0):
        raise SystemExit("sender: the taker's service never appeared")
    values = array.array("d", [1.0]) * (mb * (1 << 20) // 8)
    value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=values)
    request = SetParameters.Request(parameters=[Parameter(name="huge", value=value)])
    for _ in range(takes):
        client.call_async(request)
        time.sleep(1.0)
    rclpy.shutdown()


def run(rounds: int, takes: int, mb: int) -> dict:
    """``rounds`` rounds of one child per setting, in turn; the children's results."""
    domain, _lock = choose_domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    results = {s: [] for s in SETTINGS}
    for r in range(rounds):
        for setting in SETTINGS:
            out = subprocess.run(
                [
                    sys.executable,
                    __file__,
                    "--child",
                    setting,
                    "--takes",
                    str(takes),
                    "--mb",
                    str(mb),
                ],
                env=env,
                capture_output=True,
                text=True,
                timeout=120,
            )
            line = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else "{}"
            result = json.loads(line)
            if out.returncode or "error" in result or not result:
                raise SystemExit(f"{setting}: {result.get('error') or out.stderr[-400:]}")
            results[setting].append(result)
            print(
                f"round {r + 1} {setting:8s} take ms "
                + " ".join(f"{t:.1f}" for t in result["take_ms"])
            )
    return results


def summary(results: dict, mb: int) -> list[dict]:
    """Per setting: medians of the first and of the later takes, and ratios to ``reserve``."""
    first = {s: float(np.median([r["take_ms"][0] for r in rs])) for s, rs in results.items()}
    rows = []
    for setting, rs in results.items():
        later = [t for r in rs for t in r["take_ms"][1:]]
        expected = mb * (1 << 20) // 8
        rows.append(
            {
                "setting": setting,
                "applied": rs[0]["applied"],
                "first_take_median_ms": first[setting],
                "first_take_range_ms": [
                    min(r["take_ms"][0] for r in rs),
                    max(r["take_ms"][0] for r in rs),
                ],
                "later_take_median_ms": float(np.median(later)) if later else None,
                "first_vs_reserve": first[setting] / first["reserve"],
                "all_taken_whole": all(n == expected for r in rs for n in r["elements"]),
            }
        )
    return rows


def main(argv=None) -> int:
    """Command line: run the rounds (or, with --child / --send, one side of one)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--takes", type=int, default=4)
    parser.add_argument("--mb", type=int, default=8)
    parser.add_argument("--out", type=Path, default=Path("results/heap_reserve"))
    parser.add_argument("--child", choices=SETTINGS)
    parser.add_argument("--send", action="store_true")
    args = parser.parse_args(argv)
    if args.send:
        send(args.takes, args.mb)
        return 0
    if args.child:
        print(json.dumps(child(args.child, args.takes, args.mb)))
        return 0
    rows = summary(run(args.rounds, args.takes, args.mb), args.mb)
    table = markdown_table(
        (
            "memory",
            "applied",
            "first take, median [ms]",
            "first take, range [ms]",
            "later takes, median [ms]",
            "first take / reserve's",
            "taken whole",
        ),
        [
            (
                r["setting"],
                r["applied"],
                f"{r['first_take_median_ms']:.1f}",
                "{:.1f}-{:.1f}".format(*r["first_take_range_ms"]),
                f"{r['later_take_median_ms']:.1f}",
                f"{r['first_vs_reserve']:.2f}",
                "yes" if r["all_taken_whole"] else "NO",
            )
            for r in rows
        ],
    )
    heading = (
        f"rclpy's take of one {args.mb} MB SetParameters request, {args.rounds} rounds of a fresh "
        f"process per setting, {args.takes} takes each."
    )
    print(heading + "\n\n" + table)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "heap_reserve.json").write_text(json.dumps({"mb": args.mb, "rows": rows}, indent=2))
    (args.out / "heap_reserve.md").write_text(heading + "\n\n" + table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
