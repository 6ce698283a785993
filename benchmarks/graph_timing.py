#!/usr/bin/env python3
"""Benchmark the node graph's timing: real time at 83.3 Hz, and lock-step speed.

For each executor (rclpy 7.1: EventsExecutor, SingleThreadedExecutor,
MultiThreadedExecutor) it runs the whole graph as separate processes, in real
time for ``--duration`` seconds (the first executor) or ``--alt-duration`` (the
others), then in lock-step for the scenario's 10 s.  From the recorded bag it
reports, in one table measured in this one run:

* achieved sample rate and period jitter (engine/speed stamps, wall clock);
* sensor-to-throttle latency per sample: the recorder's receive time of
  ``throttle/command`` minus its stamp (the sample time), median / p99 / max;
* missed deadlines: samples whose command arrived after the next sample was
  due (latency > 12 ms), and samples with no command at all;
* lock-step speed: simulated seconds per wall second of the sample loop
  (first to last sample, start-up excluded) and of the whole run.

Usage: ``python benchmarks/graph_timing.py [--duration 300] [--alt-duration 60]
[--executors events,single,multi] [--json out.json]``
"""
import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from throttle_bags.reader import read_bag
from throttle_bringup.run import GraphRunner
from throttle_core.metrics import latency_stats
from throttle_core.report import table

SCENARIO = "fig11_experiment_3hz"


def _env(executor, domain):
    return dict(os.environ, THROTTLE_EXECUTOR=executor, ROS_DOMAIN_ID=str(domain),
                ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def realtime(executor, duration, folder, domain):
    runner = GraphRunner(SCENARIO, lockstep=False, out=folder, env=_env(executor, domain),
                         extra_params={"engine_plant": {"duration_s": float(duration)}})
    result = runner.run(timeout_s=duration + 120)
    if not result.ok:
        raise RuntimeError("; ".join(result.failures))
    data = read_bag(result.bag, topics={"engine/speed", "throttle/command", "manifold_surface/state"})
    stamps = data["engine/speed"].stamp_ns
    periods = np.diff(stamps) * 1e-9
    cmd = data["throttle/command"]
    # only the commands answering a sample (the watchdog's own commands are stamped "now")
    answer = np.isin(cmd.stamp_ns, stamps)
    latency = (cmd.receive_ns[answer] - cmd.stamp_ns[answer]) * 1e-9
    lat = latency_stats(latency)
    state = data["manifold_surface/state"]
    during = state.stamp_ns <= stamps[-1]          # the watchdog trips once the plant stops: not counted
    enabled = state["enabled"][during] > 0.5
    first_on = int(np.argmax(enabled)) if enabled.any() else enabled.size
    trips = int(np.sum(np.diff(enabled[first_on:].astype(int)) < 0))
    return {"executor": executor, "mode": "real time", "seconds": duration,
            "rate_hz": 1.0 / float(np.mean(periods)), "jitter_ms": float(np.std(periods) * 1e3),
            "period_p99_ms": float(np.percentile(periods, 99) * 1e3),
            "latency_median_ms": lat["median_ms"], "latency_p99_ms": lat["p99_ms"],
            "latency_max_ms": lat["max_ms"],
            "missed_deadlines": int(np.sum(latency > 0.012)),
            "missing_commands": int(stamps.size - np.unique(cmd.stamp_ns[answer]).size),
            "actuator_trips": trips,
            "cpu_percent": {name: 100.0 * cpu / result.wall_s for name, cpu in result.cpu_s.items()}}


def lockstep(executor, folder, domain):
    runner = GraphRunner(SCENARIO, lockstep=True, out=folder, env=_env(executor, domain))
    result = runner.run(timeout_s=600)
    if not result.ok:
        raise RuntimeError("; ".join(result.failures))
    data = read_bag(result.bag, topics={"engine/speed", "throttle/command"})
    simulated = len(data["engine/speed"]) * 0.012
    loop = _loop_seconds(Path(folder) / "logs" / "engine_plant.log")
    return {"executor": executor, "mode": "lock-step", "seconds": simulated,
            "x_real_time_run": simulated / result.wall_s, "x_real_time_loop": simulated / loop,
            "samples": len(data["engine/speed"]), "wall_s": result.wall_s, "loop_s": loop,
            "commands": len(data["throttle/command"])}


def _loop_seconds(log: Path) -> float:
    """Wall time of the sample loop: the plant's "running" to "run complete" log lines."""
    times = {}
    for line in log.read_text().splitlines():
        for key in ("health OK: running", "run complete"):
            if key in line:
                times[key] = float(line.split("[")[2].split("]")[0])
    return times["run complete"] - times["health OK: running"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=300.0)
    parser.add_argument("--alt-duration", type=float, default=60.0)
    parser.add_argument("--executors", default="events,single,multi")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, executor in enumerate(args.executors.split(",")):
            duration = args.duration if i == 0 else args.alt_duration
            print(f"{executor}: real time for {duration:.0f} s ...", flush=True)
            rows.append(realtime(executor, duration, Path(tmp) / f"rt_{executor}", 60 + 2 * i))
            print(f"{executor}: lock-step ...", flush=True)
            rows.append(lockstep(executor, Path(tmp) / f"ls_{executor}", 61 + 2 * i))
    print(table([r for r in rows if r["mode"] == "real time"],
                [("executor", "executor"), ("seconds", "s"), ("rate_hz", "rate [Hz]"),
                 ("jitter_ms", "jitter [ms]"), ("latency_median_ms", "latency median [ms]"),
                 ("latency_p99_ms", "p99 [ms]"), ("latency_max_ms", "max [ms]"),
                 ("missed_deadlines", "missed"), ("missing_commands", "no command"),
                 ("actuator_trips", "trips")]))
    print()
    print(table([r for r in rows if r["mode"] == "lock-step"],
                [("executor", "executor"), ("seconds", "simulated [s]"), ("wall_s", "wall [s]"),
                 ("x_real_time_run", "x real time (whole run)"),
                 ("x_real_time_loop", "x real time (sample loop)")]))
    for r in rows:
        if r["mode"] == "real time":
            print(f"CPU per node ({r['executor']}, % of one core over the run): " + ", ".join(
                f"{name} {pct:.0f}" for name, pct in sorted(r["cpu_percent"].items())))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
