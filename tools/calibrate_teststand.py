#!/usr/bin/env python3
"""Calibrate the controllers on the test-stand engine, as a practitioner calibrates on the engine.

Two searches, each run as one offline simulation per candidate and seed on a
process pool (the test-stand engine simulates one engine per process):

* ``advance``: the speed surface's ``time_advance.extra_s`` (the part of the
  advance the delay law does not model: filter and manifold lags), on the
  paper's 1, 2 and 3 Hz sines with the paper's laws.  The paper's
  experiments ran "when the time delay is modelled": this measures it.
  Score: the worst of the three mean RMS errors.
* ``pi``: the fair PI baseline, static-map feedforward on, its gains and the
  feedforward's time advance, on the 1, 2, 3 Hz sines and the step.  Score:
  the mean of the four RMS errors (the worst breaks ties).

Nothing else is calibrated: the controller keeps its maps, inertia and load.
With ``--write`` the winners replace the calibration block at the end of
``config/scenarios/base/teststand.yaml`` (between its markers); the printed
table is the record.  Usage:
``python tools/calibrate_teststand.py {advance,pi,all} [--write] [--seeds N]``.
"""

import argparse
import itertools
import multiprocessing
import os
import sys
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src" / "throttle_core"))
from throttle_core.config import load_scenario  # noqa: E402
from throttle_core.metrics import tracking_error  # noqa: E402
from throttle_core.simulator import simulate  # noqa: E402

BASE = ROOT / "config" / "scenarios" / "base" / "teststand.yaml"
BEGIN = "# --- calibrated on the test stand by tools/calibrate_teststand.py, not by hand ---"
END = "# --- end of calibration ---"
SINES = ("fig09_experiment_1hz", "fig10_experiment_2hz", "fig11_experiment_3hz")
PI_SCENARIOS = (*SINES, "fig12_experiment_step")


def rms_of(job) -> float:
    """One run: ``(scenario, controller, overrides, seed)`` -> RMS error [rpm] after settling."""
    name, controller, overrides, seed = job
    over = {k: dict(v) for k, v in overrides.items()}
    over.setdefault("engine_plant", {})["seed"] = seed
    sc = load_scenario(name, overrides=over)
    run = simulate(
        sc,
        controller=controller,
        record=("engine/ground_truth:speed_rad_s", "speed_reference:speed_rad_s"),
    )
    rms = tracking_error(run.t, run.speed, run.speed_des, sc.settle_time)["rms_rpm"]
    return float(rms) if np.isfinite(rms) else float("inf")


def _scores(pool, candidates, scenarios, controller, seeds):
    """Mean RMS over the seeds, per candidate and scenario: ``(n_candidates, n_scenarios)``."""
    jobs = [
        (name, controller, over, seed)
        for over in candidates
        for name in scenarios
        for seed in seeds
    ]
    values = np.array(pool.map(rms_of, jobs, chunksize=4))
    return values.reshape(len(candidates), len(scenarios), len(seeds)).mean(axis=2)


def calibrate_advance(pool, seeds) -> dict:
    """The ``extra_s`` that minimises the worst sine's mean RMS."""
    grid = np.round(np.arange(-0.01, 0.0301, 0.0025), 4)
    candidates = [{"speed_surface": {"time_advance.extra_s": float(x)}} for x in grid]
    scores = _scores(pool, candidates, SINES, "sliding", seeds)
    print("extra_s [ms] | " + " | ".join(f"{n[3:5]}: RMS [rpm]" for n in SINES) + " | worst")
    for x, row in zip(grid, scores):
        print(f"{x * 1e3:6.1f} | " + " | ".join(f"{v:6.2f}" for v in row) + f" | {row.max():6.2f}")
    best = int(np.argmin(scores.max(axis=1)))
    print(f"advance: extra_s = {grid[best]:.4f} s (worst mean RMS {scores[best].max():.2f} rpm)")
    return {"speed_surface": {"time_advance": {"extra_s": float(grid[best])}}}


def calibrate_pi(pool, seeds) -> dict:
    """The PI gains and feedforward advance that minimise the mean RMS of the four scenarios."""
    kps = np.geomspace(0.004, 0.06, 7)
    kis = np.geomspace(0.01, 0.5, 7)
    advances = (0.05, 0.07, 0.09, 0.11)
    grid = list(itertools.product(kps, kis, advances))
    candidates = [
        {
            "pi_controller": {
                "kp_deg_per_rpm": float(kp),
                "ki_deg_per_rpm_s": float(ki),
                "feedforward": True,
                "time_advance_s": float(adv),
            }
        }
        for kp, ki, adv in grid
    ]
    scores = _scores(pool, candidates, PI_SCENARIOS, "pi", seeds)
    order = np.lexsort((scores.max(axis=1), scores.mean(axis=1)))
    print("kp [deg/rpm] | ki [deg/rpm s] | advance [s] | " + " | ".join(PI_SCENARIOS) + " | mean")
    for i in order[:8]:
        kp, ki, adv = grid[i]
        print(
            f"{kp:.4g} | {ki:.4g} | {adv:g} | "
            + " | ".join(f"{v:.2f}" for v in scores[i])
            + f" | {scores[i].mean():.2f}"
        )
    kp, ki, adv = grid[order[0]]
    print(f"pi: kp {kp:.4g} deg/rpm, ki {ki:.4g} deg/rpm s, advance {adv:g} s")
    return {
        "pi_controller": {
            "kp_deg_per_rpm": float(f"{kp:.4g}"),
            "ki_deg_per_rpm_s": float(f"{ki:.4g}"),
            "feedforward": True,
            "time_advance_s": float(adv),
        }
    }


def write_block(found: dict):
    """Replace the calibration block of the test-stand base file with ``found`` (merged)."""
    text = BASE.read_text()
    head, _, rest = text.partition(BEGIN)
    old = yaml.safe_load(rest.partition(END)[0]) if rest else None
    merged = {}
    for section, values in (old or {}).items():
        merged[section] = values.get("ros__parameters", {})
    for node, values in found.items():
        merged.setdefault(f"/**/{node}", {}).update(values)
    body = yaml.safe_dump(
        {k: {"ros__parameters": v} for k, v in sorted(merged.items())}, sort_keys=True
    )
    BASE.write_text(head.rstrip("\n") + "\n" + BEGIN + "\n" + body + END + "\n")
    print(f"wrote the calibration block of {BASE.relative_to(ROOT)}")


def main(argv=None) -> int:
    """Run the chosen searches; with ``--write`` record the winners."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=("advance", "pi", "all"))
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args(argv)
    seeds = list(range(1, args.seeds + 1))
    found = {}
    with multiprocessing.Pool(os.cpu_count()) as pool:
        if args.what in ("advance", "all"):
            found.update(calibrate_advance(pool, seeds))
        if args.what in ("pi", "all"):
            found.update(calibrate_pi(pool, seeds))
    if args.write:
        write_block(found)
    return 0


if __name__ == "__main__":
    sys.exit(main())
