#!/usr/bin/env python3
"""All benchmarks in one run: accuracy of every controller, graph timing, offline speed.

``python benchmarks/run_all.py [--out results/benchmarks] [--seeds 5] [--graph-seconds 60]
[--tiny]``

1. Control accuracy on the test-stand engine (and the load steps on the
   controller's own model): the paper's laws with the preview advance, with
   the eq (22) extrapolation and without advance, the robust additions, and
   the fair PI (feedforward, calibrated on the test stand), each over
   ``--seeds`` noise seeds on a process pool: medians of the RMS and peak
   error of the true speed, the worst peak, and the control effort.
2. The graph's timing (``graph_timing.py``): real time for
   ``--graph-seconds`` in the default grouping, and lock-step speed.
3. Offline speed, measured side by side in this run: one engine on Python
   floats (what the graph computes) on the maps and on the test stand, the
   maps engine on numpy (one draw), and a batch of 1000 draws, as multiples
   of real time.

``--tiny`` shrinks everything to seconds (the tests run it).  Writes
``benchmarks.json`` and ``benchmarks.md``.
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

from throttle_core.config import config_dir, load_scenario, merge_overrides
from throttle_core.metrics import throttle_activity, tracking_error
from throttle_core.report import markdown_table
from throttle_core.simulator import simulate

sys.path.insert(0, str(Path(__file__).resolve().parent))
import graph_timing  # noqa: E402

SCENARIOS = {
    "1 Hz sine": ("fig09_experiment_1hz", {}),
    "2 Hz sine": ("fig10_experiment_2hz", {}),
    "3 Hz sine": ("fig11_experiment_3hz", {}),
    "step": ("fig12_experiment_step", {}),
    "C_t, MAX +50 %": ("fig13_14_experiment_adapt_modified", {}),
    "load steps (model)": ("load_steps", {}),
}
ROBUST = config_dir() / "modes" / "robust.yaml"
#: label -> (controller, extra parameter files, overrides) on top of the scenario
CONTROLLERS = {
    "sliding, paper laws, preview": ("sliding", (), {}),
    "sliding, paper laws, eq (22)": (
        "sliding",
        (),
        {"speed_surface": {"time_advance.mode": "extrapolate"}},
    ),
    "sliding, paper laws, no advance": (
        "sliding",
        (),
        {"speed_surface": {"time_advance.mode": "none"}},
    ),
    "sliding + robust additions": ("sliding", (ROBUST,), {}),
    "PI, fair (feedforward)": ("pi", (), {}),
}
RECORD = ("engine/ground_truth:speed_rad_s", "speed_reference:speed_rad_s", "throttle/command")


def _one(job):
    """One offline run (one engine, Python floats): its RMS, peak and control effort."""
    name, controller, files, overrides, seed = job
    scenario = load_scenario(
        name, *files, overrides=merge_overrides(overrides, {"engine_plant": {"seed": seed}})
    )
    out = simulate(scenario, controller=controller, record=RECORD)
    err = tracking_error(out.t, out.speed, out.speed_des, scenario.settle_time)
    effort = throttle_activity(out.t, out["throttle/command"]["plate_rad"], scenario.settle_time)
    return err["rms_rpm"], err["peak_rpm"], effort["mean_rate_deg_s"]


def accuracy(seeds: int, duration: float | None, scenarios=None, workers=None):
    """Medians over seeds of every controller on every scenario (runs on a process pool).

    The test-stand engine simulates one engine per run, so each (scenario,
    controller, seed) is its own run; the pool spreads them over the cores.
    """
    jobs, keys = [], []
    for label, (name, scen_over) in (scenarios or SCENARIOS).items():
        for ctl_label, (controller, files, ctl_over) in CONTROLLERS.items():
            overrides = merge_overrides(scen_over, ctl_over)
            if duration is not None:
                overrides = merge_overrides(
                    overrides,
                    {
                        "engine_plant": {"duration_s": duration},
                        "analysis": {"settle_time_s": min(1.0, duration / 2)},
                    },
                )
            for seed in range(1, seeds + 1):
                jobs.append((name, controller, files, overrides, seed))
                keys.append((label, ctl_label))
    with multiprocessing.Pool(workers or os.cpu_count()) as pool:
        results = pool.map(_one, jobs)
    rows = []
    for key in dict.fromkeys(keys):
        got = np.array([r for k, r in zip(keys, results) if k == key])
        rows.append(
            {
                "scenario": key[0],
                "controller": key[1],
                "rms_rpm": float(np.median(got[:, 0])),
                "peak_rpm": float(np.median(got[:, 1])),
                "worst_peak_rpm": float(np.max(got[:, 1])),
                "effort_deg_s": float(np.median(got[:, 2])),
                "seeds": seeds,
            }
        )
    return rows


def offline_speed(repeats: int, batch: int, duration: float | None):
    """Real-time factors of the offline simulator, measured side by side."""
    over = {"engine_plant": {"duration_s": duration}} if duration else None
    scenario = load_scenario("model_experiment_3hz", overrides=over)
    stand = load_scenario("fig11_experiment_3hz", overrides=over)

    def timed(n, sc=scenario):
        start = time.perf_counter()
        simulate(sc, n=n, record=RECORD)
        return time.perf_counter() - start

    scalar = statistics.median(timed(None) for _ in range(repeats))
    teststand = statistics.median(timed(None, stand) for _ in range(repeats))
    vector = statistics.median(timed(1) for _ in range(repeats))
    many = statistics.median(timed(batch) for _ in range(max(1, repeats // 2)))
    d = scenario.duration
    return {
        "simulated_s": d,
        "scalar_x_real_time": d / scalar,
        "teststand_x_real_time": d / teststand,
        "numpy_one_x_real_time": d / vector,
        "scalar_over_numpy": vector / scalar,
        "batch": batch,
        "batch_draw_s_per_s": batch * d / many,
        "batch_over_scalar": (batch * d / many) / (d / scalar),
    }


def graph(seconds: float):
    """Real time in the default grouping, and lock-step speed."""
    with tempfile.TemporaryDirectory() as tmp:
        rt = graph_timing.realtime_run("control", "off", "idle", seconds, Path(tmp) / "rt")
        ls = graph_timing.lockstep_run("control", Path(tmp) / "ls")
    return {"realtime": rt, "lockstep": ls}


def markdown(results) -> str:
    """The benchmark's tables."""
    lines = [
        "# Benchmarks",
        "",
        "## Control accuracy (offline simulator, medians over seeds)",
        "",
    ]
    heads = ["scenario", "controller", "RMS [rpm]", "peak [rpm]", "worst peak [rpm]"]
    heads += ["effort [deg/s]"]
    cells = [
        [r["scenario"], r["controller"], f"{r['rms_rpm']:.2f}", f"{r['peak_rpm']:.2f}"]
        + [f"{r['worst_peak_rpm']:.2f}", f"{r['effort_deg_s']:.1f}"]
        for r in results["accuracy"]
    ]
    lines.append(markdown_table(heads, cells))
    if "graph" in results:
        rt, ls = results["graph"]["realtime"], results["graph"]["lockstep"]
        heads = ["mode", "seconds", "rate [Hz]", "latency median / p99 / max [ms]", "late"]
        heads += ["trips", "holds", "x real time (loop)"]
        latency = (
            f"{rt['latency_median_ms']:.2f} / {rt['latency_p99_ms']:.2f} / "
            f"{rt['latency_max_ms']:.1f}"
        )
        cells = [
            ["real time", f"{rt['seconds']:.0f}", f"{rt['rate_hz']:.2f}", latency, rt["late"]]
            + [rt["trips"], rt["holds"], 1],
            ["lock-step", 10]
            + ["-"] * 5
            + [f"{ls['x_real_time_run']:.2f} ({ls['x_real_time_loop']:.2f})"],
        ]
        lines += ["", "## Node graph (control grouping)", "", markdown_table(heads, cells)]
    o = results["offline"]
    lines += [
        "",
        "## Offline simulator",
        "",
        f"One engine on Python floats: {o['scalar_x_real_time']:.1f} x real time on the maps, "
        f"{o['teststand_x_real_time']:.1f} x on the test-stand engine; the maps engine "
        f"{o['scalar_over_numpy']:.1f} x faster than the same run on numpy "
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
        "offline": offline_speed(1 if tiny else 5, 20 if tiny else 1000, 3.0 if tiny else None),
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
