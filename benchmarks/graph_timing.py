#!/usr/bin/env python3
"""Timing of the node graph, side by side: groupings x realtime option x machine load.

``python benchmarks/graph_timing.py [--seconds 60] [--groupings isolated,control,single]
[--realtime off,on] [--load idle,busy,poll] [--repeats 1] [--out results/timing]``

Every combination runs the README's scenario through the real graph in real
time for ``--seconds`` (``busy``: two processes beside it keep both cores
busy; ``poll``: one per CPU on the SCHED_IDLE scheduler, :class:`Load`), then
every grouping runs it in lock-step.  Measured, from the plant's
own figures (its final ``/diagnostics``, over the whole run) and the bag:

* rate and period jitter of the samples, the longest gap between two;
* sensor-to-throttle latency (the plant publishing sample k to the plant
  receiving its command): median, p99, max, and the commands later than one
  period, a command that never came among them (lost, or its sample refused on the
  way as too old; it is slower than every answer in the percentiles, so one makes the
  maximum infinite);
* actuator trips and engine stalls (a run that tripped is a false trip: no
  fault was injected), and how often the throttle driver sprang the plate
  closed for want of a fresh command (a command two periods late closes it for
  one period) and for how many periods;
* CPU per process, % of one core, and how long, per sample, the main
  threads of the plant's and the control chain's processes (where their
  callbacks run) waited for a CPU while runnable, summed: the scheduler's
  share of the latency (a node woken by a message waits that long for a CPU
  that another process holds);
* the CPU time the hypervisor took from the machine during the run (the
  kernel's steal time, the most of any CPU): a host that stops a virtual CPU
  stops whatever runs on it; and, read every 20 ms, when: how many of the
  late commands (those the plant's diagnostics listed by stamp) had a CPU
  stalled by the host in the two periods up to their deadline, against how
  much of the run such stalls cover (:func:`host_stalls`);
* lock-step: simulated seconds per wall second of the whole run and of the
  sample loop (first sample to last, from the stamps of the plant's log); the
  CPU time of every process from the first sample on, per sample, and the
  speed that CPU time allows on this machine's CPUs (all of them busy all
  the time): a loop that is slower waits, one that is as fast is CPU-bound.

A benchmark, not a test: it prints and writes JSON and a markdown table
(``timing.md``, which the README includes verbatim).  Combinations run in
turn in one invocation, so they are compared on the same machine state;
``--repeats`` runs the whole matrix that many times (medians are reported).
"""

import argparse
import json
import multiprocessing
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from throttle_bags.analysis import diagnostics_summary, late_samples, outcome
from throttle_bags.reader import aligned, read_bag
from throttle_bringup.run import GraphRunner, HostSteal
from throttle_core import registry
from throttle_core.config import config_dir, merge_overrides
from throttle_core.report import markdown_table, table
from throttle_core.schemas import INTRA_PROCESS
from throttle_nodes.local import ROLES

SCENARIO = "fig11_experiment_3hz"
H = 0.012
nan = float("nan")


def _burn(stop, cpu=None):
    if cpu is not None:  # ``poll``: only when nothing else wants this CPU (SCHED_IDLE)
        os.sched_setaffinity(0, {cpu})
        os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    while not stop.is_set():
        sum(i * i for i in range(10000))


class Load:
    """``count`` busy-looping processes for the duration of a ``with`` block.

    ``poll``: one per CPU on the SCHED_IDLE scheduler, so no CPU halts between samples but
    every other process runs first (what the kernel's ``idle=poll`` does; a virtual CPU that
    halts is woken through the host, which a sample then waits for).
    """

    def __init__(self, count: int, poll: bool = False):
        self.count = count
        self.poll = poll

    def __enter__(self):
        self.stop = multiprocessing.Event()
        cpus = sorted(os.sched_getaffinity(0))
        self.procs = [
            multiprocessing.Process(
                target=_burn, args=(self.stop, cpus[i % len(cpus)] if self.poll else None)
            )
            for i in range(self.count)
        ]
        for p in self.procs:
            p.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        for p in self.procs:
            p.join()


#: ``--load``: busy-looping processes beside the graph, and whether they poll (Load)
LOADS = {"idle": (0, False), "busy": (2, False), "poll": (len(os.sched_getaffinity(0)), True)}


#: ``--realtime``: the option on or off, or off with the recorder and the lifecycle manager in
#: the background (``config/modes/background.yaml``), to compare with off side by side.
MODES = {"off": "off", "on": "on", "background": "off, background"}


def without_ipc(ipc: bool) -> dict:
    """Parameters that take the container's nodes off its bus: ``use_intra_process_comms``
    false for every node of the sample's path (the nodes the bus serves, ``local.ROLES``: the
    chain, and the plant where it shares their process; the recorder and the manager do not
    declare the parameter)."""
    if ipc:
        return {}
    return {
        name: {INTRA_PROCESS.name: False}
        for name, spec in registry.NODES.items()
        if spec.role in ROLES
    }


#: Each late command is set beside the host's stalls: in the :data:`HOST_WINDOW_S` up to its
#: deadline (its sample's stamp and one period: the sample's own period and the one before it,
#: whose work can still be queued), did one CPU lose more than a clock tick (10 ms, most of a
#: period) to the hypervisor for certain (``/proc/stat``'s counter, in whole ticks, up by two or
#: more)?  Read every :data:`HOST_EVERY_S`, the window is known to within that on each side.
#: The same question of every sample says how much of the run such windows cover: the share of
#: the late commands that would fall in them by chance.
HOST_WINDOW_S = 2 * H
HOST_STALL_MS = 2 * 1000.0 / os.sysconf("SC_CLK_TCK")
#: How often the host's counters are read during a real-time run [s] (HostSteal's timeline).
HOST_EVERY_S = 0.02


def host_stalls(host, late_s, sample_s, period_s: float = H) -> dict:
    """Of the late commands (their samples' stamps ``late_s`` [s], wall clock), how many came in
    a host stall (:data:`HOST_WINDOW_S`), and the share of all samples (``sample_s``) whose
    window held one [%]; NaN where the machine keeps no steal counters (no timeline)."""
    if not host.times:
        return {
            "late_listed": len(late_s),
            "late_in_host_stall": nan,
            "samples_in_host_stall_pct": nan,
        }

    def stalled(t: float) -> bool:
        return host.most_between(t + period_s - HOST_WINDOW_S, t + period_s) >= HOST_STALL_MS

    covered = sum(map(stalled, sample_s))
    return {
        "late_listed": len(late_s),
        "late_in_host_stall": sum(map(stalled, late_s)),
        "samples_in_host_stall_pct": 100.0 * covered / len(sample_s) if len(sample_s) else nan,
    }


def realtime_run(grouping, mode, load, seconds, folder, ipc=True) -> dict:
    """One real-time run (``mode`` of :data:`MODES`; ``ipc``: the container's bus); its figures."""
    runner = GraphRunner(
        SCENARIO,
        lockstep=False,
        grouping=grouping,
        realtime=mode == "on",
        out=folder,
        extra_params=merge_overrides(
            {"engine_plant": {"duration_s": float(seconds)}}, without_ipc(ipc)
        ),
        extra_files=[config_dir() / "modes" / "background.yaml"] if mode == "background" else (),
    )
    with Load(*LOADS[load]):
        host = HostSteal(every_s=HOST_EVERY_S)
        result = runner.run(timeout_s=seconds + 120)
        host.stop()
        stolen = host.most_ms(nan)
    data = read_bag(result.bag)
    stamps = data["engine/ground_truth"].stamp_ns
    _late, late_s = late_samples(data["/diagnostics"].statuses if "/diagnostics" in data else [])
    gaps = np.diff(stamps) * 1e-9
    plant = diagnostics_summary(data).get("engine_plant", {})
    health = outcome(aligned(data), "sliding")
    cpu = {name: 100.0 * s / result.wall_s for name, s in result.cpu_s.items()}
    # the sample loop's waits (from the plant's first sample on) over its samples, per process;
    # the sample's path is the plant's and the control chain's processes, one after the other
    waits = {name: 1e3 * s / max(stamps.size, 1) for name, s in result.wait_s.items()}
    path = [p.process.name for p in result.processes if p.process.realtime]
    return {
        "grouping": grouping,
        "realtime": MODES[mode],
        "load": load,
        "ipc": "on" if ipc else "off",
        "seconds": seconds,
        "ok": result.ok,
        "rate_hz": 1.0 / float(np.mean(gaps)),
        "jitter_ms": float(np.std(gaps) * 1e3),
        "longest_gap_ms": float(gaps.max() * 1e3),
        "latency_median_ms": float(plant.get("latency_median_ms", "nan")),
        "latency_p99_ms": float(plant.get("latency_p99_ms", "nan")),
        "latency_max_ms": float(plant.get("latency_max_ms", "nan")),
        "late": int(plant.get("late", -1)),
        "unanswered": int(plant.get("unanswered", -1)),
        "limp_events": int(plant.get("limp_home.events", -1)),
        "limp_periods": int(plant.get("limp_home.periods", -1)),
        "samples": int(stamps.size),
        "trips": health["trips"],
        "holds": health["holds"],
        "held_ms": health["held_s"] * 1e3,
        "stalled_s": health["stalled_s"],
        "actuator": diagnostics_summary(data).get("manifold_surface", {}).get("message", ""),
        "cpu_percent": cpu,
        "cpu_wait_ms_per_sample": waits,
        "path_wait_ms_per_sample": sum(waits.get(name, nan) for name in path),
        "host_steal_ms": stolen,
        **host_stalls(host, late_s, stamps * 1e-9),
        "realtime_applied": _realtime_report(data),
    }


def _realtime_report(data) -> dict:
    diag = diagnostics_summary(data).get("engine_plant", {})
    return {k: v for k, v in diag.items() if k.startswith("realtime.")}


def lockstep_run(grouping, folder, ipc=True) -> dict:
    """One lock-step run of the scenario's 10 s (``ipc``: the container's bus); its speed."""
    runner = GraphRunner(SCENARIO, grouping=grouping, out=folder, extra_params=without_ipc(ipc))
    result = runner.run(timeout_s=600)
    return {
        "grouping": grouping,
        "ipc": "on" if ipc else "off",
        "ok": result.ok,
        "simulated_s": 10.0,
        "wall_s": result.wall_s,
        "loop_s": result.loop_s,
        "x_real_time_run": 10.0 / result.wall_s,
        "x_real_time_loop": 10.0 / result.loop_s if result.loop_s else nan,
        "loop_cpu_s": result.loop_cpu_s,
        **cpu_bound(result.loop_cpu_s, result.samples, len(os.sched_getaffinity(0)), 10.0),
    }


def cpu_bound(loop_cpu_s: dict, samples, cpus: int, simulated_s: float) -> dict:
    """The sample loop's CPU time (every process's) per sample [ms], and the speed it allows:
    shared out over ``cpus`` CPUs all busy all the time, the loop takes at least that CPU time
    over ``cpus`` of wall time, so it runs at most ``simulated_s`` over that x real time."""
    total = sum(loop_cpu_s.values())
    return {
        "cpu_ms_per_sample": 1e3 * total / samples if samples else nan,
        "x_real_time_cpu_bound": simulated_s * cpus / total if total > 0 else nan,
    }


def _median_rows(rows, keys):
    out = []
    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    for key, members in groups.items():
        merged = dict(members[0])
        for field, value in members[0].items():
            if (
                isinstance(value, (int, float))
                and not isinstance(value, bool)
                and field not in keys
            ):
                merged[field] = statistics.median(m[field] for m in members)
        summed_fields = ("trips", "holds", "held_ms", "unanswered", "limp_events", "limp_periods")
        for summed in (*summed_fields, "host_steal_ms"):
            if summed in merged:
                merged[summed] = sum(m[summed] for m in members)
        merged["runs"] = len(members)
        out.append(merged)
    return out


def _largest(per_process: dict) -> tuple:
    """(process, value) of the largest value, or ("-", nan)."""
    return max(per_process.items(), key=lambda kv: kv[1]) if per_process else ("-", nan)


def markdown(results) -> str:
    """The README's timing tables."""
    lines = [
        f"Real time, {results['seconds']:g} s per run, {results['repeats']} run(s) each "
        "(medians; trips, holds, never-answered samples, closed plates and the host's time "
        "summed):",
        "",
    ]
    # the container's bus: a column only where a run went without it (--ipc)
    split = any(r.get("ipc") == "off" for r in results["runs"])

    def ipc(r) -> list:
        return [r.get("ipc", "on")] if split else []

    ipc_head = ["intra-process"] if split else []
    heads = ["grouping", *ipc_head, "realtime", "load", "rate [Hz]"]
    heads += ["jitter [ms]", "longest gap [ms]"]
    heads += ["latency median / p99 / max [ms]", "late (> 12 ms, or never)", "false trips"]
    heads += ["holds (plate safe) [ms]", "driver closed the plate (periods)"]
    heads += ["CPU % (largest process)", "sample path waited for a CPU [ms per sample]"]
    heads += ["taken by the host [ms]"]
    cells = []
    for r in results["realtime"]:
        cpu = _largest(r["cpu_percent"])
        cells.append(
            [r["grouping"], *ipc(r), r["realtime"], r["load"], f"{r['rate_hz']:.2f}"]
            + [f"{r['jitter_ms']:.2f}", f"{r['longest_gap_ms']:.1f}"]
            + [
                f"{r['latency_median_ms']:.2f} / {r['latency_p99_ms']:.2f} / "
                f"{r['latency_max_ms']:.1f}",
                f"{r['late']:g} of {r['samples']:g}"
                + (f" ({r['unanswered']:g} never)" if r.get("unanswered", 0) > 0 else ""),
                r["trips"],
                f"{r['holds']} ({r['held_ms']:.0f})",
                f"{r.get('limp_events', '-')} ({r.get('limp_periods', '-')})",
                f"{cpu[0]} {cpu[1]:.0f}",
                f"{r.get('path_wait_ms_per_sample', nan):.2f}",
                f"{r.get('host_steal_ms', nan):.0f}",
            ]
        )
    lines.append(markdown_table(heads, cells))
    stalls = [r for r in results["runs"] if r.get("late") and "late_in_host_stall" in r]
    if stalls:
        lines += [
            "",
            "The late commands of each run that had one, beside the host's stalls (a CPU "
            f"losing more than {HOST_STALL_MS / 2:g} ms to the hypervisor in the "
            f"{HOST_WINDOW_S * 1e3:g} ms up to a command's deadline), and how much of the run "
            "such stalls cover:",
            "",
            markdown_table(
                ["grouping", *ipc_head, "realtime", "load", "late", "listed by stamp"]
                + ["in a host stall", "samples in a host stall [%]"],
                [
                    [r["grouping"], *ipc(r), r["realtime"], r["load"], f"{r['late']:g}"]
                    + [f"{r['late_listed']:g}", f"{r['late_in_host_stall']:g}"]
                    + [f"{r['samples_in_host_stall_pct']:.1f}"]
                    for r in stalls
                ],
            ),
        ]
    if results["repeats"] > 1:
        lines += ["", "Each run, latency median / p99 [ms]:", ""]
        each: dict = {}
        for r in (r for r in results["runs"] if "load" in r):
            key = (r["grouping"], *ipc(r), r["realtime"], r["load"])
            each.setdefault(key, []).append(
                f"{r['latency_median_ms']:.2f} / {r['latency_p99_ms']:.2f}"
            )
        lines.append(
            markdown_table(
                ["grouping", *ipc_head, "realtime", "load", "runs"],
                [[*key, ", ".join(v)] for key, v in each.items()],
            )
        )
    if not results["lockstep"]:
        return "\n".join(lines) + "\n"
    rounds = results.get("lockstep_repeats", 1)
    lines += [
        "",
        f"Lock-step, the 10 s scenario, {rounds} round(s) of the groupings (medians):",
        "",
    ]
    heads = ["grouping", *ipc_head, "whole run [s]", "x real time"]
    heads += ["sample loop [s]", "x real time"]
    heads += ["CPU per sample, all processes [ms]", "x real time the CPUs allow"]
    heads += ["sample loop x real time, each round"]
    loops: dict = {}
    for r in (r for r in results["runs"] if "load" not in r):
        loops.setdefault((r["grouping"], r.get("ipc", "on")), []).append(r["x_real_time_loop"])
    cells = [
        [r["grouping"], *ipc(r), f"{r['wall_s']:.1f}", f"{r['x_real_time_run']:.2f}"]
        + [f"{r['loop_s']:.2f}", f"{r['x_real_time_loop']:.2f}"]
        + [f"{r.get('cpu_ms_per_sample', nan):.2f}", f"{r.get('x_real_time_cpu_bound', nan):.2f}"]
        + [", ".join(f"{x:.2f}" for x in loops.get((r["grouping"], r.get("ipc", "on")), []))]
        for r in results["lockstep"]
    ]
    return "\n".join(lines + [markdown_table(heads, cells)]) + "\n"


def main(argv=None) -> int:
    """Run the matrix, print and write the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--groupings", default="isolated,control,single")
    parser.add_argument("--realtime", default="off,on", help="of " + ", ".join(MODES))
    parser.add_argument("--load", default="idle,busy", help="of " + ", ".join(LOADS))
    parser.add_argument(
        "--ipc", default="on", help="on, off or on,off: the container's bus (intra-process)"
    )
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument(
        "--lockstep-repeats",
        type=int,
        default=3,
        help="lock-step rounds over the groupings (the host's speed varies by minutes)",
    )
    parser.add_argument("--no-lockstep", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("results") / "timing")
    args = parser.parse_args(argv)
    groupings = args.groupings.split(",")
    for name, known in (("load", LOADS), ("realtime", MODES)):
        unknown = set(getattr(args, name).split(",")) - set(known)
        if unknown:
            parser.error(
                f"--{name}: unknown {', '.join(sorted(unknown))}; known: {', '.join(known)}"
            )
    ipcs = [v == "on" for v in args.ipc.split(",")]
    if set(args.ipc.split(",")) - {"on", "off"}:
        parser.error(f"--ipc: on, off or both, not {args.ipc}")
    rows, lock = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(args.repeats):
            for load in args.load.split(","):
                for rt in args.realtime.split(","):
                    for grouping in groupings:
                        for ipc in ipcs:
                            tag = f"{grouping}, realtime {rt}, {load}, ipc {'on' if ipc else 'off'}"
                            print(f"real time: {tag} ({repeat + 1})", flush=True)
                            rows.append(
                                realtime_run(
                                    grouping,
                                    rt,
                                    load,
                                    args.seconds,
                                    Path(tmp) / f"rt_{repeat}_{load}_{rt}_{grouping}_{ipc}",
                                    ipc,
                                )
                            )
        # lock-step in rounds, the groupings side by side in each: a slow minute of the host
        # then slows one run of each, not every run of one grouping
        for repeat in range(0 if args.no_lockstep else args.lockstep_repeats):
            for grouping in groupings:
                for ipc in ipcs:
                    print(f"lock-step: {grouping}, ipc {ipc} ({repeat + 1})", flush=True)
                    folder = Path(tmp) / f"ls_{repeat}_{grouping}_{ipc}"
                    lock.append(lockstep_run(grouping, folder, ipc))
    results = {
        "seconds": args.seconds,
        "repeats": args.repeats,
        "lockstep_repeats": 0 if args.no_lockstep else args.lockstep_repeats,
        "when": time.strftime("%Y-%m-%d"),
        "realtime": _median_rows(rows, ("grouping", "realtime", "load", "ipc")),
        "lockstep": _median_rows(lock, ("grouping", "ipc")) if lock else [],
        "runs": rows + lock,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "timing.json").write_text(json.dumps(results, indent=2) + "\n")
    (args.out / "timing.md").write_text(markdown(results))
    print(
        table(
            results["realtime"],
            [
                ("grouping", "grouping"),
                ("realtime", "rt"),
                ("load", "load"),
                ("rate_hz", "Hz"),
                ("latency_median_ms", "median ms"),
                ("latency_p99_ms", "p99 ms"),
                ("latency_max_ms", "max ms"),
                ("late", "late"),
                ("trips", "trips"),
            ],
        )
    )
    print(markdown(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
