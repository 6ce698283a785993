#!/usr/bin/env python3
"""Tune the PI baseline honestly: a grid search on the same experiment scenarios.

Every (Kp, Ki) pair of a logarithmic grid runs as one draw of a batch (same
noise seed for all) on the 1, 2 and 3 Hz experiment sines and the step; the
score is the worst of the four RMS errors of the true speed after the settling
time.  The winner is printed in the units of ``config/defaults.yaml``
(``pi_controller``); copy it there.  The PI gets the same sensors, filter,
stepper and delay as the sliding controller, and the static-map feedforward
unless ``--no-feedforward``.

Usage: ``python tools/tune_pi_baseline.py [--no-feedforward]``
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src" / "throttle_core"))
from throttle_core.config import load_scenario  # noqa: E402
from throttle_core.metrics import tracking_error  # noqa: E402
from throttle_core.simulator import simulate  # noqa: E402

SCENARIOS = (
    "fig09_experiment_1hz",
    "fig10_experiment_2hz",
    "fig11_experiment_3hz",
    "fig12_experiment_step",
)


def main():
    """Search the grid, print the winner."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-feedforward", action="store_true")
    parser.add_argument(
        "--worst", action="store_true", help="score by the worst scenario, not the mean"
    )
    args = parser.parse_args()
    kp_deg_rpm = np.geomspace(0.002, 0.2, 11)
    ki_deg_rpm_s = np.geomspace(0.01, 5.0, 11)
    kp, ki = (g.ravel() for g in np.meshgrid(kp_deg_rpm, ki_deg_rpm_s, indexing="ij"))
    n = kp.size
    worst = np.zeros(n)
    total = np.zeros(n)
    for name in SCENARIOS:
        sc = load_scenario(
            name, overrides={"pi_controller": {"feedforward": not args.no_feedforward}}
        )
        seed = sc.params["engine_plant"]["seed"]

        def gains(cores):
            # every draw its own (Kp, Ki), in rad per rad/s: deg per rpm / 6
            pi = cores["pi_controller"].pi
            pi.kp, pi.ki = kp / 6.0, ki / 6.0

        run = simulate(
            sc,
            controller="pi",
            n=n,
            seeds=[seed] * n,
            configure=gains,
            record=("engine/ground_truth:speed_rad_s", "speed_reference:speed_rad_s"),
        )
        rms = tracking_error(run.t, run.speed, run.speed_des, sc.settle_time)["rms_rpm"]
        worst = np.maximum(worst, np.nan_to_num(rms, nan=np.inf))
        total += np.nan_to_num(rms, nan=np.inf) / len(SCENARIOS)
        print(f"{name}: best RMS {np.min(rms):.1f} rpm")
    score = worst if args.worst else total
    best = int(np.argmin(score))
    print(
        f"best: kp_deg_per_rpm {kp[best]:.4g}, ki_deg_per_rpm_s {ki[best]:.4g}, "
        f"mean RMS {total[best]:.1f} rpm, worst {worst[best]:.1f} rpm"
    )


if __name__ == "__main__":
    main()
