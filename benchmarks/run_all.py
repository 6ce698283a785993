#!/usr/bin/env python3
"""All benchmarks in one run: accuracy of every controller, graph timing, speed; JSON + markdown.

``python benchmarks/run_all.py [--out results/benchmarks] [--seeds 5] [--graph-seconds 300] [--tiny]``

1. Control accuracy: the sliding controller with preview advance, with the
   eq (22) extrapolation, without advance, with the modified adaptation laws,
   and the tuned PI baseline, on the same scenarios (1, 2, 3 Hz sines, the
   step, load steps, C_t and MAX 50 % high), each over ``--seeds`` noise seeds
   in one batch: medians of the RMS and peak error of the true speed, and the
   control effort (mean plate rate, deg/s).
2. The graph's timing in real time (rate, latency median/p99/max, missed
   deadlines) for ``--graph-seconds``, and its lock-step speed.
3. Offline speed: one draw, and a batch of 1000 draws, as multiples of real
   time, measured side by side in this run.

``--tiny`` shrinks everything to seconds (the tests run it).
"""
import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from throttle_core.metrics import throttle_activity, tracking_error
from throttle_core.report import table
from throttle_core.simulator import load_scenario, simulate

sys.path.insert(0, str(Path(__file__).resolve().parent))

SCENARIOS = {
    "1 Hz sine": ("fig09_experiment_1hz", {}),
    "2 Hz sine": ("fig10_experiment_2hz", {}),
    "3 Hz sine": ("fig11_experiment_3hz", {}),
    "step": ("fig12_experiment_step", {}),
    "load steps": ("load_steps", {}),
    "C_t, MAX +50 %": ("fig09_experiment_1hz", {"engine_plant": {"plant.ct": 1.5, "plant.max_kg_s": 0.27,
                                                                 "duration_s": 15.0},
                                               "analysis": {"settle_time_s": 5.0}}),
}
OFF = {"ct.law": "off", "max.law": "off"}
CONTROLLERS = {
    "sliding, preview": ("sliding", {"adaptation": OFF}),
    "sliding, eq (22)": ("sliding", {"adaptation": OFF, "speed_surface": {"time_advance.mode": "extrapolate"}}),
    "sliding, no advance": ("sliding", {"adaptation": OFF, "speed_surface": {"time_advance.mode": "none"}}),
    "sliding + adaptation": ("sliding", {"adaptation": {"ct.law": "modified", "max.law": "modified"}}),
    "PI baseline": ("pi", {"adaptation": OFF}),
}


def _merge(*dicts):
    out = {}
    for d in dicts:
        for node, values in d.items():
            out.setdefault(node, {}).update(values)
    return out


def accuracy(seeds: int, duration: float | None, scenarios=None):
    rows = []
    for label, (name, scen_over) in (scenarios or SCENARIOS).items():
        for ctl_label, (controller, ctl_over) in CONTROLLERS.items():
            overrides = _merge(scen_over, ctl_over)
            if duration is not None:
                overrides = _merge(overrides, {"engine_plant": {"duration_s": duration},
                                               "analysis": {"settle_time_s": min(1.0, duration / 2)}})
            scenario = load_scenario(name, overrides=overrides)
            out = simulate(scenario, controller=controller, n=seeds, seeds=range(1, seeds + 1),
                           record=("speed", "speed_des", "plate_cmd"))
            err = tracking_error(out["t"], out["speed"], out["speed_des"], scenario.settle_time)
            effort = [throttle_activity(out["t"], out["plate_cmd"][:, i], scenario.settle_time)["mean_rate_deg_s"]
                      for i in range(seeds)]
            rows.append({"scenario": label, "controller": ctl_label,
                         "rms_rpm": float(np.median(err["rms_rpm"])),
                         "peak_rpm": float(np.median(err["peak_rpm"])),
                         "worst_peak_rpm": float(np.max(err["peak_rpm"])),
                         "effort_deg_s": float(np.median(effort)), "seeds": seeds})
    return rows


def offline_speed(repeats: int, batch: int, duration: float | None):
    scenario = load_scenario("fig11_experiment_3hz",
                             overrides={"engine_plant": {"duration_s": duration}} if duration else None)

    def timed(n):
        start = time.perf_counter()
        simulate(scenario, n=n, record=("speed", "speed_des"))
        return time.perf_counter() - start

    single = statistics.median(timed(1) for _ in range(repeats))
    many = statistics.median(timed(batch) for _ in range(max(1, repeats // 2)))
    return {"simulated_s": scenario.duration, "single_x_real_time": scenario.duration / single,
            "batch": batch, "batch_draw_s_per_s": batch * scenario.duration / many,
            "batch_over_single": (batch * scenario.duration / many) / (scenario.duration / single)}


def graph(seconds: float, lockstep_seconds: float | None):
    import graph_timing
    with tempfile.TemporaryDirectory() as tmp:
        rt = graph_timing.realtime("events", seconds, Path(tmp) / "rt", 90)
        if lockstep_seconds:
            os.environ["THROTTLE_EXECUTOR"] = "events"
            from throttle_bringup.run import GraphRunner
            runner = GraphRunner("fig11_experiment_3hz", out=Path(tmp) / "ls",
                                 extra_params={"engine_plant": {"duration_s": lockstep_seconds}},
                                 env=dict(os.environ, ROS_DOMAIN_ID="91", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"))
            result = runner.run(timeout_s=600)
            ls = {"simulated_s": lockstep_seconds, "wall_s": result.wall_s,
                  "x_real_time_run": lockstep_seconds / result.wall_s, "ok": result.ok}
        else:
            ls = graph_timing.lockstep("events", Path(tmp) / "ls", 91)
    return {"realtime": rt, "lockstep": ls}


def markdown(results) -> str:
    lines = ["# Benchmarks", "", "## Control accuracy (offline simulator, medians over seeds)", "",
             "| scenario | controller | RMS [rpm] | peak [rpm] | worst peak [rpm] | effort [deg/s] |",
             "|---|---|---|---|---|---|"]
    for r in results["accuracy"]:
        lines.append(f"| {r['scenario']} | {r['controller']} | {r['rms_rpm']:.2f} | {r['peak_rpm']:.2f} | "
                     f"{r['worst_peak_rpm']:.2f} | {r['effort_deg_s']:.1f} |")
    if "graph" in results:
        rt, ls = results["graph"]["realtime"], results["graph"]["lockstep"]
        lines += ["", "## Node graph (7 processes, EventsExecutor)", "",
                  "| mode | seconds | rate [Hz] | latency median / p99 / max [ms] | missed deadlines | x real time |",
                  "|---|---|---|---|---|---|",
                  f"| real time | {rt['seconds']:.0f} | {rt['rate_hz']:.2f} | {rt['latency_median_ms']:.2f} / "
                  f"{rt['latency_p99_ms']:.2f} / {rt['latency_max_ms']:.1f} | {rt['missed_deadlines']} | 1 |",
                  f"| lock-step | {ls.get('simulated_s', ls.get('seconds', 0)):.0f} | - | - | - | "
                  f"{ls['x_real_time_run']:.2f} |", "",
                  "CPU per node, % of one core (real time): " + ", ".join(
                      f"{name} {pct:.0f}" for name, pct in sorted(rt.get("cpu_percent", {}).items()))]
    o = results["offline"]
    lines += ["", "## Offline simulator", "",
              f"One draw: {o['single_x_real_time']:.1f} x real time; a batch of {o['batch']}: "
              f"{o['batch_draw_s_per_s']:.0f} draw-seconds per second ({o['batch_over_single']:.0f} x).", ""]
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results") / "benchmarks")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--graph-seconds", type=float, default=300.0)
    parser.add_argument("--no-graph", action="store_true")
    parser.add_argument("--tiny", action="store_true", help="seconds, not minutes (for the tests)")
    args = parser.parse_args(argv)
    tiny = args.tiny
    results = {"accuracy": accuracy(1 if tiny else args.seeds, 2.0 if tiny else None,
                                    {k: SCENARIOS[k] for k in ("1 Hz sine", "step")} if tiny else None),
               "offline": offline_speed(1 if tiny else 5, 20 if tiny else 1000, 1.0 if tiny else None)}
    if not args.no_graph:
        results["graph"] = graph(2.0 if tiny else args.graph_seconds, 2.0 if tiny else None)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "benchmarks.json").write_text(json.dumps(results, indent=2) + "\n")
    (args.out / "benchmarks.md").write_text(markdown(results))
    print(markdown(results))
    print(table(results["accuracy"], [("scenario", "scenario"), ("controller", "controller"),
                                      ("rms_rpm", "RMS"), ("peak_rpm", "peak")]) if tiny else "")
    return 0


if __name__ == "__main__":
    sys.exit(main())
