#!/usr/bin/env python3
"""Robustness map: model error x frequency, for the paper's laws, the robust additions, the fair PI.

``python benchmarks/robustness.py [--seeds 2] [--workers N] [--tiny] [--out results/robustness]``

Every cell is one controller on the test-stand engine with one error more
than the test stand already has (its own maps, delays and sensors; inertia
0.38 against the controller's 0.35 kg m^2), one factor at a time:

* ``J_e`` -30 / +30 % of the controller's 0.35 kg m^2 (0.245, 0.455);
* delay -10 / +10 ms (the ECU's fuel latency 0 and 20 ms, nominal 10);
* load -10 / +10 N m (57.7, 77.7 against the controller's 67.7);
* ``C_t`` and ``MAX`` -50 / +50 % (the paper's parametric uncertainty);
* speed-sensor noise 40 rpm peak (twice the paper's 20 rpm);

against a +/-100 rpm sine about 3000 rpm at 1, 2 and 3 Hz and +/-50 rpm at
4 and 5 Hz (the torque budget: ``J_e*A*Omega`` at 5 Hz, 50 rpm is 58 N m).
A cell whose reference asks for more torque than that engine makes at full
throttle (``J*A*Omega + T_L`` plus the dynamometer's drag, against
``TestStandEngine.full_load_torque`` at 3000 rpm) is marked: no controller
can follow it there (C_t 50 % low at 3 Hz: 146 N m asked, 127 N m at most).
Runs last 15 s; errors count from 5 s (the adaptations have settled).  Each
(cell, seed) is one offline run on a process pool.  Writes ``robustness.json``,
``robustness.md`` (the README's table: per controller, the worst peak over the
seeds in every cell and the cells under 20 rpm) and ``robustness.png`` (the
heat maps).

Then the long runs: the 3 Hz cells the robust additions claim (J_e, delay and
load either way, and the test stand as is) over 60 s on ``--long-seeds`` seeds
(10), with and without the step-loss monitor.  Lost steps pile up over a run:
15 s can hide what 60 s shows.  Their table gives the worst peak, the median
RMS and the largest gap between the step count and the plate over each run's
last 5 s.
"""

import argparse
import json
import multiprocessing
import os
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from throttle_core.config import config_dir, load_scenario  # noqa: E402
from throttle_core.metrics import tracking_error  # noqa: E402
from throttle_core.report import markdown_table  # noqa: E402
from throttle_core.simulator import simulate  # noqa: E402
from throttle_core.teststand import TestStandEngine  # noqa: E402
from throttle_core.units import rpm_to_rad_s  # noqa: E402

SCENARIO = "fig11_experiment_3hz"
LIMIT_RPM = 20.0
ROBUST = str(config_dir() / "modes" / "robust.yaml")
#: label -> engine_plant overrides (one model error each)
ERRORS = {
    "test stand as is": {},
    "J_e -30 %": {"plant.inertia_kg_m2": 0.245},
    "J_e +30 %": {"plant.inertia_kg_m2": 0.455},
    "delay -10 ms": {"plant.fuel_delay_s": 0.0},
    "delay +10 ms": {"plant.fuel_delay_s": 0.02},
    "load -10 N m": {"load.torque_nm": 57.7},
    "load +10 N m": {"load.torque_nm": 77.7},
    "C_t -50 %": {"plant.ct": 0.5},
    "C_t +50 %": {"plant.ct": 1.5},
    "MAX -50 %": {"plant.max_kg_s": 0.09},
    "MAX +50 %": {"plant.max_kg_s": 0.27},
    "noise 40 rpm": {"teststand.speed_noise_rpm": 40.0},
}
#: frequency [Hz] -> amplitude [rpm]
FREQUENCIES = {1.0: 100.0, 2.0: 100.0, 3.0: 100.0, 4.0: 50.0, 5.0: 50.0}
#: label -> (controller, extra parameter files, node overrides)
CONTROLLERS = {
    "paper laws": ("sliding", (), {}),
    "robust additions": ("sliding", (ROBUST,), {}),
    "fair PI": ("pi", (), {}),
}
#: the long runs: the cells the robust additions claim at 3 Hz, 60 s, with and without the monitor
LONG_ERRORS = [
    "test stand as is",
    "J_e -30 %",
    "J_e +30 %",
    "delay -10 ms",
    "delay +10 ms",
    "load -10 N m",
    "load +10 N m",
]
LONG_VARIANTS = {
    "robust additions": CONTROLLERS["robust additions"],
    "without the step-loss monitor": (
        "sliding",
        (ROBUST,),
        {"manifold_surface": {"step_loss.tolerance_deg": 0.0}},
    ),
}


def run_cell(job):
    """One run: ``(variant, error label, frequency, seed, duration, settle)`` -> (RMS, peak
    [rpm], the plate's mean gap below the step count over the last 5 s [deg]); the variant is
    ``(controller, parameter files, node overrides)``."""
    (controller, files, extra), error, freq, seed, duration, settle = job
    overrides = {
        "engine_plant": {**ERRORS[error], "seed": seed, "duration_s": duration},
        "speed_reference": {"frequency_hz": freq, "amplitude_rpm": FREQUENCIES[freq]},
        "analysis": {"settle_time_s": settle},
    }
    for node, values in extra.items():
        overrides.setdefault(node, {}).update(values)
    scenario = load_scenario(SCENARIO, *files, overrides=overrides)
    run = simulate(
        scenario,
        controller=controller,
        record=(
            "engine/ground_truth:speed_rad_s",
            "speed_reference:speed_rad_s",
            "engine/ground_truth:command_rad",
            "engine/ground_truth:plate_rad",
        ),
    )
    err = tracking_error(run.t, run.speed, run.speed_des, settle)
    rms, peak = float(err["rms_rpm"]), float(err["peak_rpm"])
    truth = run["engine/ground_truth"]
    last = run.t >= run.t[-1] - 5.0
    gap = float(np.degrees(np.mean(truth["command_rad"][last] - truth["plate_rad"][last])))
    return (rms if np.isfinite(rms) else 1e9), (peak if np.isfinite(peak) else 1e9), gap


def torque_budget(error, freqs):
    """``{frequency: (asked, available)}`` [N m]: the sine's peak torque demand and the row's
    full-load torque (one engine, one steady state, for all frequencies)."""
    scenario = load_scenario(SCENARIO, overrides={"engine_plant": dict(ERRORS[error])})
    p = scenario.params["engine_plant"]
    engine = TestStandEngine.from_params(
        p, ct=p["plant.ct"], max_flow=p["plant.max_kg_s"], inertia=p["plant.inertia_kg_m2"]
    )
    speed = rpm_to_rad_s(scenario.params["speed_reference"]["mean_rpm"])
    drag = engine.spec.dyno_viscous * speed
    available = engine.full_load_torque(speed)
    budget = {}
    for f in freqs:
        accel = rpm_to_rad_s(FREQUENCIES[f]) * 2.0 * np.pi * f
        budget[f] = (p["plant.inertia_kg_m2"] * accel + p["load.torque_nm"] + drag, available)
    return budget


def _pooled(keys, cell_of, seeds, duration, settle, workers, chunksize) -> dict:
    """Every key on seeds 1..``seeds``, on a process pool: ``{key: (seeds, 3) array}`` of
    :func:`run_cell`'s results; ``cell_of(key)`` is its ``(variant, error, frequency)``."""
    jobs = [(*cell_of(k), s, duration, settle) for k in keys for s in range(1, seeds + 1)]
    with multiprocessing.Pool(workers) as pool:
        out = pool.map(run_cell, jobs, chunksize=chunksize)
    return {k: np.array(out[i * seeds : (i + 1) * seeds]) for i, k in enumerate(keys)}


def sweep(seeds: int, duration: float, settle: float, workers: int, errors=None, freqs=None):
    """Every (controller, error, frequency): worst peak and median RMS over the seeds."""
    errors = errors or list(ERRORS)
    freqs = freqs or list(FREQUENCIES)
    keys = [(c, e, f) for c in CONTROLLERS for e in errors for f in freqs]
    runs = _pooled(
        keys, lambda k: (CONTROLLERS[k[0]], k[1], k[2]), seeds, duration, settle, workers, 2
    )
    cells = {}
    for key, got in runs.items():
        cells[key] = {"rms_rpm": float(np.median(got[:, 0])), "peak_rpm": float(got[:, 1].max())}
    for e in errors:
        for f, (asked, available) in torque_budget(e, freqs).items():
            for c in CONTROLLERS:
                cells[(c, e, f)].update(
                    torque_asked_nm=asked,
                    torque_available_nm=available,
                    feasible=asked <= available,
                )
    return errors, freqs, cells


def long_sweep(seeds: int, duration: float, settle: float, workers: int, errors=None):
    """The long runs at 3 Hz: ``{(variant, error): {rms_rpm, peak_rpm, gap_deg}}``, the worst
    peak, the median RMS and the largest gap over the seeds."""
    errors = errors or LONG_ERRORS
    keys = [(v, e) for v in LONG_VARIANTS for e in errors]
    runs = _pooled(
        keys, lambda k: (LONG_VARIANTS[k[0]], k[1], 3.0), seeds, duration, settle, workers, 1
    )
    cells = {}
    for key, got in runs.items():
        cells[key] = {
            "rms_rpm": float(np.median(got[:, 0])),
            "peak_rpm": float(got[:, 1].max()),
            "gap_deg": float(np.abs(got[:, 2]).max()),
        }
    return errors, cells


def long_markdown(errors, cells, meta) -> str:
    """The long runs' table: per error, each variant's worst peak, median RMS and gap."""
    heads = ["model error, 3 Hz +/-100 rpm"]
    for v in LONG_VARIANTS:
        heads += [f"{v}: worst peak [rpm]", "median RMS [rpm]", "gap, last 5 s [deg]"]
    rows = []
    for e in errors:
        row = [e]
        for v in LONG_VARIANTS:
            c = cells[(v, e)]
            peak = f"{c['peak_rpm']:.1f}" if c["peak_rpm"] < 1e4 else "unstable"
            row += [
                f"**{peak}**" if c["peak_rpm"] < LIMIT_RPM else peak,
                f"{c['rms_rpm']:.1f}",
                f"{c['gap_deg']:.1f}",
            ]
        rows.append(row)
    inside = {v: sum(cells[(v, e)]["peak_rpm"] < LIMIT_RPM for e in errors) for v in LONG_VARIANTS}
    return "\n".join(
        [
            f"Long runs: {meta['long_duration']:g} s counted from {meta['settle']:g} s, seeds "
            f"1-{meta['long_seeds']}; the gap is the plate's mean distance below the step count "
            f"over a run's last 5 s (lost steps), the largest over the seeds "
            f"({meta['long_wall_s']:.0f} s on {meta['workers']} workers).",
            "",
            "; ".join(
                f"{v}: {n} of {len(errors)} under {LIMIT_RPM:g} rpm" for v, n in inside.items()
            ),
            "",
            markdown_table(heads, rows),
        ]
    )


def markdown(errors, freqs, cells, meta) -> str:
    """Per controller: worst peak [rpm] per cell, and how many cells stay under 20 rpm."""
    lines = [
        f"Worst peak error [rpm] over {meta['seeds']} seed(s), {meta['duration']:g} s runs "
        f"counted from {meta['settle']:g} s, test-stand engine plus the error of the row; "
        f"**bold**: under {LIMIT_RPM:g} rpm; (n/a): the reference asks for more torque than "
        "the engine of that row makes at full throttle, which no controller can follow "
        f"({meta['wall_s']:.0f} s on {meta['workers']} workers).",
        "",
    ]
    heads = ["model error"] + [f"{f:g} Hz +/-{FREQUENCIES[f]:g}" for f in freqs]

    def cell(c):
        text = f"{c['peak_rpm']:.0f}" if c["peak_rpm"] < 1e4 else "unstable"
        text = f"**{text}**" if c["peak_rpm"] < LIMIT_RPM else text
        return text if c["feasible"] else f"{text} (n/a)"

    for ctl in CONTROLLERS:
        inside = sum(cells[(ctl, e, f)]["peak_rpm"] < LIMIT_RPM for e in errors for f in freqs)
        feasible = sum(cells[(ctl, e, f)]["feasible"] for e in errors for f in freqs)
        lines += [
            f"{ctl}: {inside} of {len(errors) * len(freqs)} cells under {LIMIT_RPM:g} rpm "
            f"({feasible} feasible)",
            "",
            markdown_table(
                heads, [[e] + [cell(cells[(ctl, e, f)]) for f in freqs] for e in errors]
            ),
            "",
        ]
    return "\n".join(lines)


def plot(errors, freqs, cells, path: Path):
    """One heat map per controller: log peak error, the 20 rpm contour marked."""
    fig, axes = plt.subplots(1, len(CONTROLLERS), figsize=(4.2 * len(CONTROLLERS), 5.2))
    for ax, ctl in zip(np.atleast_1d(axes), CONTROLLERS):
        grid = np.array([[cells[(ctl, e, f)]["peak_rpm"] for f in freqs] for e in errors])
        image = ax.imshow(
            np.log10(np.clip(grid, 1.0, 1000.0)), cmap="RdYlGn_r", vmin=0.5, vmax=2.5, aspect="auto"
        )
        for i in range(len(errors)):
            for j in range(len(freqs)):
                value = grid[i, j]
                ax.text(
                    j,
                    i,
                    (f"{value:.0f}" if value < 1e4 else "x")
                    + ("" if cells[(ctl, errors[i], freqs[j])]["feasible"] else "\nn/a"),
                    ha="center",
                    va="center",
                    fontsize=7,
                    fontweight="bold" if value < LIMIT_RPM else "normal",
                )
        ax.set_xticks(range(len(freqs)), [f"{f:g} Hz" for f in freqs])
        ax.set_yticks(range(len(errors)), errors, fontsize=8)
        ax.set_title(f"{ctl}: worst peak [rpm]", fontsize=10)
    fig.colorbar(image, ax=axes, shrink=0.7, label="log10 peak error [rpm]")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def main(argv=None) -> int:
    """Run the sweep; write the table, the JSON and the heat maps."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--out", type=Path, default=Path("results") / "robustness")
    parser.add_argument("--long-seeds", type=int, default=10, help="seeds of the long runs")
    parser.add_argument("--tiny", action="store_true", help="a few cells, short runs (tests)")
    args = parser.parse_args(argv)
    if args.tiny:
        seeds, duration, settle = 1, 6.0, 3.0
        errors, freqs = ["test stand as is", "J_e +30 %"], [1.0, 3.0]
        long_seeds, long_duration, long_errors = 1, 8.0, ["J_e +30 %"]
    else:
        seeds, duration, settle = args.seeds, 15.0, 5.0
        errors, freqs = None, None
        long_seeds, long_duration, long_errors = args.long_seeds, 60.0, None
    start = time.monotonic()
    errors, freqs, cells = sweep(seeds, duration, settle, args.workers, errors, freqs)
    wall = time.monotonic() - start
    long_errors, long_cells = long_sweep(
        long_seeds, long_duration, settle, args.workers, long_errors
    )
    meta = {
        "seeds": seeds,
        "duration": duration,
        "settle": settle,
        "workers": args.workers,
        "wall_s": wall,
        "long_seeds": long_seeds,
        "long_duration": long_duration,
        "long_wall_s": time.monotonic() - start - wall,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    text = "\n".join(
        [markdown(errors, freqs, cells, meta), long_markdown(long_errors, long_cells, meta)]
    )
    (args.out / "robustness.md").write_text(text + "\n")
    (args.out / "robustness.json").write_text(
        json.dumps(
            {
                "meta": meta,
                "cells": [
                    {"controller": c, "error": e, "frequency_hz": f, **v}
                    for (c, e, f), v in cells.items()
                ],
                "long": [
                    {"variant": v, "error": e, "frequency_hz": 3.0, **c}
                    for (v, e), c in long_cells.items()
                ],
            },
            indent=2,
        )
        + "\n"
    )
    plot(errors, freqs, cells, args.out / "robustness.png")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
