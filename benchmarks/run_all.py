#!/usr/bin/env python3
"""All benchmarks in one run: accuracy of every controller, graph timing, offline speed.

``python benchmarks/run_all.py [--out results/benchmarks] [--seeds 5] [--graph-seconds 60]
[--tiny]``

1. Control accuracy: the sliding controller with the preview advance, with
   the eq (22) extrapolation, without advance, with the modified adaptation
   laws, and the PI baseline with feedforward, on the same scenarios, each
   over ``--seeds`` noise seeds in one batch: medians of the RMS and peak
   error of the true speed, the worst peak, and the control effort.
2. The graph's timing (``graph_timing.py``): real time for
   ``--graph-seconds`` in the default grouping, and lock-step speed.
3. Offline speed, measured side by side in this run: one engine on Python
   floats (what the graph computes), the same on numpy (one draw), and a
   batch of 1000 draws, as multiples of real time.

``--tiny`` shrinks everything to seconds (the tests run it).  Writes
``benchmarks.json`` and ``benchmarks.md``.
"""

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from throttle_core.config import load_scenario
from throttle_core.metrics import throttle_activity, tracking_error
from throttle_core.simulator import simulate

sys.path.insert(0, str(Path(__file__).resolve().parent))
import graph_timing  # noqa: E402

SCENARIOS = {
    "1 Hz sine": ("fig09_experiment_1hz", {}),
    "2 Hz sine": ("fig10_experiment_2hz", {}),
    "3 Hz sine": ("fig11_experiment_3hz", {}),
    "step": ("fig12_experiment_step", {}),
    "load steps": ("load_steps", {}),
    "C_t, MAX +50 %": (
        "fig09_experiment_1hz",
        {
            "engine_plant": {"plant.ct": 1.5, "plant.max_kg_s": 0.27, "duration_s": 15.0},
            "analysis": {"settle_time_s": 5.0},
        },
    ),
}
OFF = {"ct.law": "off", "max.law": "off"}
CONTROLLERS = {
    "sliding, preview": ("sliding", {"adaptation": OFF}),
    "sliding, eq (22)": (
        "sliding",
        {"adaptation": OFF, "speed_surface": {"time_advance.mode": "extrapolate"}},
    ),
    "sliding, no advance": (
        "sliding",
        {"adaptation": OFF, "speed_surface": {"time_advance.mode": "none"}},
    ),
    "sliding + adaptation": (
        "sliding",
        {"adaptation": {"ct.law": "modified", "max.law": "modified"}},
    ),
    "PI baseline": ("pi", {"adaptation": OFF}),
}
RECORD = ("engine/ground_truth:speed_rad_s", "speed_reference:speed_rad_s", "throttle/command")


def _merge(*dicts):
    out = {}
    for d in dicts:
        for node, values in d.items():
            out.setdefault(node, {}).update(values)
    return out


def accuracy(seeds: int, duration: float | None, scenarios=None):
    """Medians over seeds of every controller on every scenario."""
    rows = []
    for label, (name, scen_over) in (scenarios or SCENARIOS).items():
        for ctl_label, (controller, ctl_over) in CONTROLLERS.items():
            overrides = _merge(scen_over, ctl_over)
            if duration is not None:
                overrides = _merge(
                    overrides,
                    {
                        "engine_plant": {"duration_s": duration},
                        "analysis": {"settle_time_s": min(1.0, duration / 2)},
                    },
                )
            scenario = load_scenario(name, overrides=overrides)
            out = simulate(
                scenario, controller=controller, n=seeds, seeds=range(1, seeds + 1), record=RECORD
            )
            err = tracking_error(out.t, out.speed, out.speed_des, scenario.settle_time)
            effort = [
                throttle_activity(
                    out.t, out["throttle/command"]["plate_rad"][:, i], scenario.settle_time
                )["mean_rate_deg_s"]
                for i in range(seeds)
            ]
            rows.append(
                {
                    "scenario": label,
                    "controller": ctl_label,
                    "rms_rpm": float(np.median(err["rms_rpm"])),
                    "peak_rpm": float(np.median(err["peak_rpm"])),
                    "worst_peak_rpm": float(np.max(err["peak_rpm"])),
                    "effort_deg_s": float(np.median(effort)),
                    "seeds": seeds,
                }
            )
    return rows


def offline_speed(repeats: int, batch: int, duration: float | None):
    """Real-time factors of the offline simulator, measured side by side."""
    scenario = load_scenario(
        "fig11_experiment_3hz",
        overrides={"engine_plant": {"duration_s": duration}} if duration else None,
    )

    def timed(n):
        start = time.perf_counter()
        simulate(scenario, n=n, record=RECORD)
        return time.perf_counter() - start

    scalar = statistics.median(timed(None) for _ in range(repeats))
    vector = statistics.median(timed(1) for _ in range(repeats))
    many = statistics.median(timed(batch) for _ in range(max(1, repeats // 2)))
    d = scenario.duration
    return {
        "simulated_s": d,
        "scalar_x_real_time": d / scalar,
        "numpy_one_x_real_time": d / vector,
        "scalar_over_numpy": vector / scalar,
        "batch": batch,
        "batch_draw_s_per_s": batch * d / many,
        "batch_over_scalar": (batch * d / many) / (d / scalar),
    }


def graph(seconds: float):
    """Real time in the default grouping, and lock-step speed."""
    with tempfile.TemporaryDirectory() as tmp:
        rt = graph_timing.realtime_run("control", False, False, seconds, Path(tmp) / "rt")
        ls = graph_timing.lockstep_run("control", Path(tmp) / "ls")
    return {"realtime": rt, "lockstep": ls}


def markdown(results) -> str:
    """The benchmark's tables."""
    lines = [
        "# Benchmarks",
        "",
        "## Control accuracy (offline simulator, medians over seeds)",
        "",
        "| scenario | controller | RMS [rpm] | peak [rpm] | worst peak [rpm] | effort [deg/s] |",
        "|---|---|---|---|---|---|",
    ]
    for r in results["accuracy"]:
        lines.append(
            f"| {r['scenario']} | {r['controller']} | {r['rms_rpm']:.2f} | {r['peak_rpm']:.2f} | "
            f"{r['worst_peak_rpm']:.2f} | {r['effort_deg_s']:.1f} |"
        )
    if "graph" in results:
        rt, ls = results["graph"]["realtime"], results["graph"]["lockstep"]
        lines += [
            "",
            "## Node graph (control grouping)",
            "",
            "| mode | seconds | rate [Hz] | latency median / p99 / max [ms] | late | trips | "
            "holds | x real time (loop) |",
            "|---|---|---|---|---|---|---|---|",
            f"| real time | {rt['seconds']:.0f} | {rt['rate_hz']:.2f} | "
            f"{rt['latency_median_ms']:.2f} / "
            f"{rt['latency_p99_ms']:.2f} / {rt['latency_max_ms']:.1f} | {rt['late']} | "
            f"{rt['trips']} | {rt['holds']} | 1 |",
            f"| lock-step | 10 | - | - | - | - | - | {ls['x_real_time_run']:.2f} "
            f"({ls['x_real_time_loop']:.2f}) |",
        ]
    o = results["offline"]
    lines += [
        "",
        "## Offline simulator",
        "",
        f"One engine on Python floats: {o['scalar_x_real_time']:.1f} x real time, "
        f"{o['scalar_over_numpy']:.1f} x the same run on numpy "
        f"({o['numpy_one_x_real_time']:.1f} x); "
        f"a batch of {o['batch']}: {o['batch_draw_s_per_s']:.0f} draw-seconds per second "
        f"({o['batch_over_scalar']:.0f} x the one engine).",
        "",
    ]
    return "\n".join(lines)


def main(argv=None):
    """Run everything; write JSON and markdown."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results") / "benchmarks")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--graph-seconds", type=float, default=60.0)
    parser.add_argument("--no-graph", action="store_true")
    parser.add_argument("--tiny", action="store_true", help="seconds, not minutes (for the tests)")
    args = parser.parse_args(argv)
    tiny = args.tiny
    results = {
        "accuracy": accuracy(
            1 if tiny else args.seeds,
            2.0 if tiny else None,
            {k: SCENARIOS[k] for k in ("1 Hz sine", "3 Hz sine")} if tiny else None,
        ),
        "offline": offline_speed(1 if tiny else 5, 20 if tiny else 1000, 1.0 if tiny else None),
    }
    if not args.no_graph:
        results["graph"] = graph(3.0 if tiny else args.graph_seconds)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "benchmarks.json").write_text(json.dumps(results, indent=2) + "\n")
    (args.out / "benchmarks.md").write_text(markdown(results))
    print(markdown(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
