"""Monte-Carlo robustness campaign: plant truth drawn at random, the closed loop per draw.

The draws (:func:`draw`) are made up front from one seed, each with its own
noise seed, so a draw's result does not depend on how the campaign is cut
into chunks or where a chunk runs.  :func:`run_chunk` runs one chunk as one
vectorised batch of the offline simulator; :func:`campaign` hands chunks to
any ``concurrent.futures.Executor`` -- a local ``ProcessPoolExecutor``, or a
Dask cluster through ``distributed.Client.get_executor()`` -- and reassembles
them in order.

Ranges (uniform), the defaults of :data:`RANGES`: ``C_t`` and ``MAX`` within
+/-50 % of nominal (the paper's "50 percent parametric uncertainty", which
the adaptation is for); ``J_e`` +/-10 % and the dynamometer load +/-5 % (both
measured on a test stand, and not adapted: a one-factor sweep with the other
values nominal gave peak errors of 33 and 44 rpm for ``J_e`` -30 % and +43 %,
and 33 / 28 rpm for loads of 50 / 85 N m, because ``Ct_hat`` then absorbs the
load error and scales the inertia torque wrongly); fuelling delay 5-15 ms and
0.8-1.2 cycles of transport delay (50 ms +/- 20 % at 3000 rpm); speed noise
3.5-10.5 rpm sigma (the paper's 20 rpm level as 3 sigma, +/-50 %).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .metrics import tracking_error
from .config import load_scenario
from .simulator import simulate
from .units import rpm_to_rad_s

#: name -> (low, high), uniform; ``ct`` and ``max_flow`` as multiples of nominal.
RANGES = {
    "ct": (0.5, 1.5),
    "max_flow": (0.5, 1.5),
    "inertia": (0.315, 0.385),
    "fuel_delay": (0.005, 0.015),
    "delay_cycles": (0.8, 1.2),
    "load": (64.3, 71.1),
    "noise_speed_rpm": (3.5, 10.5),
}


@dataclass(frozen=True)
class Draws:
    """Plant truth and noise seed of every draw (arrays of one length)."""

    truth: dict
    seeds: np.ndarray

    def __len__(self):
        return int(self.seeds.size)

    def chunk(self, start: int, stop: int) -> "Draws":
        """Draws ``start`` to ``stop``."""
        return Draws({k: v[start:stop] for k, v in self.truth.items()}, self.seeds[start:stop])


def draw(n: int, seed: int = 0, nominal_max: float = 0.18, ranges=None) -> Draws:
    """``n`` draws of plant truth from ``ranges`` (default :data:`RANGES`), seeded."""
    ranges = ranges or RANGES
    rng = np.random.default_rng(seed)
    values = {name: rng.uniform(lo, hi, n) for name, (lo, hi) in ranges.items()}
    truth = {
        "ct": values["ct"],
        "max_flow": values["max_flow"] * nominal_max,
        "inertia": values["inertia"],
        "fuel_delay": values["fuel_delay"],
        "delay_cycles": values["delay_cycles"],
        "load": values["load"],
        "noise_speed": rpm_to_rad_s(values["noise_speed_rpm"]),
    }
    seeds = rng.integers(0, 2**31 - 1, n)
    return Draws(truth, seeds)


def run_chunk(
    scenario_name: str, draws: Draws, duration: float | None = None, overrides: dict | None = None
) -> dict:
    """Run one chunk of draws as a vectorised batch; per-draw RMS and peak error [rpm]."""
    scenario = load_scenario(scenario_name, overrides=overrides)
    out = simulate(
        scenario,
        n=len(draws),
        truth=draws.truth,
        seeds=draws.seeds,
        duration=duration,
        record=("engine/ground_truth:speed_rad_s", "speed_reference:speed_rad_s"),
    )
    err = tracking_error(out.t, out.speed, out.speed_des, scenario.settle_time)
    return {"rms_rpm": np.asarray(err["rms_rpm"]), "peak_rpm": np.asarray(err["peak_rpm"])}


def campaign(
    scenario_name: str,
    draws: Draws,
    *,
    chunk: int = 1000,
    executor=None,
    duration: float | None = None,
    overrides: dict | None = None,
    progress=None,
) -> dict:
    """Run every draw; chunks go to ``executor`` (``None``: in this process).

    ``progress`` is called with the number of draws each finished chunk held.
    Returns the draws' truth and per-draw ``rms_rpm``, ``peak_rpm`` in draw order.
    """
    bounds = [(i, min(i + chunk, len(draws))) for i in range(0, len(draws), chunk)]
    if executor is None:
        results = []
        for a, b in bounds:
            results.append(run_chunk(scenario_name, draws.chunk(a, b), duration, overrides))
            if progress:
                progress(b - a)
    else:
        futures = [
            executor.submit(run_chunk, scenario_name, draws.chunk(a, b), duration, overrides)
            for a, b in bounds
        ]
        results = []
        for (a, b), future in zip(bounds, futures):
            results.append(future.result())
            if progress:
                progress(b - a)
    return {
        "truth": draws.truth,
        "seeds": draws.seeds,
        "rms_rpm": np.concatenate([r["rms_rpm"] for r in results]),
        "peak_rpm": np.concatenate([r["peak_rpm"] for r in results]),
    }


def summary(result: dict, limit_rpm: float = 20.0) -> dict:
    """Distribution of the errors; the fraction of draws whose peak stays within ``limit_rpm``."""
    rms, peak = result["rms_rpm"], result["peak_rpm"]
    finite = np.isfinite(peak)
    q = lambda x, p: float(np.percentile(x[finite], p)) if finite.any() else float("nan")  # noqa: E731
    return {
        "draws": int(rms.size),
        "within_limit": float(np.mean(finite & (peak < limit_rpm))),
        "limit_rpm": limit_rpm,
        "rms_rpm": {"median": q(rms, 50), "p90": q(rms, 90), "p99": q(rms, 99), "max": q(rms, 100)},
        "peak_rpm": {
            "median": q(peak, 50),
            "p90": q(peak, 90),
            "p99": q(peak, 99),
            "max": q(peak, 100),
        },
    }
