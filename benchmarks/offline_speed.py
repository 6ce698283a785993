#!/usr/bin/env python3
"""Benchmark: how many times faster than real time the offline simulator runs.

Runs the scenario ``--repeats`` times as a single draw, then once as a batch of
``--batch`` draws, and prints medians: real-time factor of one run, and of the
batch counted in draw-seconds per wall second, with their ratio (measured side
by side in this one process, so machine load affects both alike).

Usage: ``python benchmarks/offline_speed.py [--scenario NAME] [--repeats 5] [--batch 1000]``
"""
import argparse
import statistics
import time

from throttle_core.simulator import load_scenario, simulate


def timed(scenario, **kwargs):
    start = time.perf_counter()
    simulate(scenario, record=("speed", "speed_des"), **kwargs)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="fig11_experiment_3hz")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--batch", type=int, default=1000)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    duration = scenario.duration
    single = [timed(scenario) for _ in range(args.repeats)]
    batch = [timed(scenario, n=args.batch) for _ in range(max(1, args.repeats // 2))]
    rt_single = duration / statistics.median(single)
    rt_batch = args.batch * duration / statistics.median(batch)
    print(f"scenario {scenario.name}: {duration:.1f} s simulated, {args.repeats} repeats")
    print(f"single draw : median {statistics.median(single):.3f} s wall, {rt_single:.1f} x real time")
    print(f"batch {args.batch:5d}: median {statistics.median(batch):.3f} s wall, "
          f"{rt_batch:.0f} draw-s per s ({rt_batch / rt_single:.0f} x the single draw)")


if __name__ == "__main__":
    main()
