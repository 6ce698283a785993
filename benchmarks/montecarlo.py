#!/usr/bin/env python3
"""Monte-Carlo robustness campaign: 10,000 draws of plant truth, 10 s of closed loop each.

``python benchmarks/montecarlo.py [--draws 10000] [--workers 2] [--dask]
[--out results/montecarlo]``

Plant truth is drawn within the ranges of ``throttle_core.montecarlo.RANGES``
(C_t and MAX +/-50 %, J_e, delay, load, noise); each draw runs the scenario
(default: the experiment's 1 Hz sine with the modified adaptation laws) in the
vectorised offline simulator.  Chunks of draws go to a local process pool, or
with ``--dask`` to a Dask cluster (a local one here; ``--scheduler ADDRESS`` for
a real one) through the same ``concurrent.futures`` interface.  It prints the
error distribution, the fraction of draws whose peak error stays within
20 rpm, the wall time, and writes ``summary.json`` and ``distribution.png``.
"""

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from throttle_core.montecarlo import campaign, draw, summary  # noqa: E402

SCENARIO = "model_experiment_adapt_modified"


def plot(result, out: Path, limit: float):
    """Histograms of the errors and the worst draws' truth."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    axes[0].hist(result["rms_rpm"], bins=60, color="C0")
    axes[0].set_xlabel("RMS error [rpm]")
    axes[1].hist(result["peak_rpm"], bins=60, color="C3")
    axes[1].axvline(limit, color="k", ls="--", lw=0.8)
    axes[1].set_xlabel("peak error [rpm]")
    axes[2].scatter(
        result["truth"]["ct"],
        result["truth"]["max_flow"] / 0.18,
        s=2,
        c=np.minimum(result["peak_rpm"], 3 * limit),
        cmap="viridis",
    )
    axes[2].set_xlabel("C_t / nominal")
    axes[2].set_ylabel("MAX / nominal")
    axes[2].set_title("colour: peak error", fontsize=9)
    for ax in axes[:2]:
        ax.set_ylabel("draws")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main():
    """Run the campaign; print and plot the distribution."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=10000)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--chunk", type=int, default=500)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--scenario", default=SCENARIO)
    parser.add_argument("--dask", action="store_true")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler")
    parser.add_argument("--out", type=Path, default=Path("results") / "montecarlo")
    args = parser.parse_args()
    draws = draw(args.draws, args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with tqdm(total=args.draws, desc="draws", unit="draw") as bar:
        if args.dask or args.scheduler:
            from distributed import Client, LocalCluster

            cluster = (
                None
                if args.scheduler
                else LocalCluster(
                    n_workers=args.workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                )
            )
            with Client(args.scheduler or cluster) as client:
                result = campaign(
                    args.scenario,
                    draws,
                    chunk=args.chunk,
                    executor=client.get_executor(),
                    duration=args.duration,
                    progress=bar.update,
                )
            if cluster is not None:
                cluster.close()
        elif args.workers > 1:
            with ProcessPoolExecutor(args.workers) as pool:
                result = campaign(
                    args.scenario,
                    draws,
                    chunk=args.chunk,
                    executor=pool,
                    duration=args.duration,
                    progress=bar.update,
                )
        else:
            result = campaign(
                args.scenario, draws, chunk=args.chunk, duration=args.duration, progress=bar.update
            )
    wall = time.perf_counter() - start
    stats = summary(result)
    stats.update(
        scenario=args.scenario,
        duration_s=args.duration,
        wall_s=wall,
        draw_seconds_per_wall_second=args.draws * args.duration / wall,
        executor="dask" if (args.dask or args.scheduler) else f"processes x{args.workers}",
    )
    (args.out / "summary.json").write_text(json.dumps(stats, indent=2) + "\n")
    plot(result, args.out / "distribution.png", stats["limit_rpm"])
    print(json.dumps(stats, indent=2))
    print(
        f"{args.draws} draws of {args.duration:.0f} s in {wall:.1f} s wall; "
        f"{100 * stats['within_limit']:.1f} % stay within {stats['limit_rpm']:.0f} rpm"
    )


if __name__ == "__main__":
    main()
