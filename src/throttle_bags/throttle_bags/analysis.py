"""Metrics of a run, from a bag of the graph or from the offline simulator, and its outcome.

Both kinds of run are a :class:`throttle_core.simulator.Run` (``run[topic][signal]``
at the sample stamps; a bag through :func:`throttle_bags.reader.aligned`), so
one function computes the metrics of either.  :func:`outcome` says whether a
run is to be trusted: the actuator must have been tracking until the end
(no latched trip), the engine must not have stalled, the plant must have run
every sample; a run that fails any of these is DEGRADED, with the reasons,
whatever its tracking error.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from throttle_core import metrics as m
from throttle_core.report import table
from throttle_core.schemas import SAMPLE_PERIOD_S
from throttle_core.units import rad_s_to_rpm, rpm_to_rad_s

from .figures import plot_run
from .reader import aligned, read_bag

#: An engine below this speed for longer than STALL_S has stalled.
STALL_RPM = 500.0
STALL_S = 0.1

#: Topics carrying the actuator's ``enabled`` flag, by controller.
ACTUATOR_STATE = {"sliding": "manifold_surface/state", "pi": "pi_controller/state"}


def tracking(run, settle: float) -> dict:
    """RMS, peak and mean of true speed minus reference after ``settle`` [rpm]."""
    speed, ref = run.speed, run.speed_des
    ok = np.isfinite(speed) & np.isfinite(ref)
    if speed.ndim == 2:
        return {k: v for k, v in m.tracking_error(run.t, speed, ref, settle).items()}
    return {k: float(v) for k, v in m.tracking_error(run.t[ok], speed[ok], ref[ok], settle).items()}


def run_metrics(run, scenario) -> dict:
    """Metrics of one run (one engine)."""
    t = run.t
    settle = scenario.settle_time
    plant = scenario.params["engine_plant"]
    out = {
        "scenario": scenario.name,
        "samples": int(t.size),
        "settle_time_s": settle,
        "duration_s": float(t[-1] + scenario.sample_period) if t.size else 0.0,
        "tracking": tracking(run, settle),
    }
    s1 = run.signal("speed_surface/state", "s1_rad_s")
    if np.isfinite(s1).any():
        ok = np.isfinite(s1)
        out["s1"] = m.surface_stats(t[ok], s1[ok], settle)
        out["s1"]["rms_rpm"] = float(rad_s_to_rpm(out["s1"]["rms"]))
    s2 = run.signal("manifold_surface/state", "s2_kg")
    if np.isfinite(s2).any():
        ok = np.isfinite(s2)
        out["s2"] = m.surface_stats(t[ok], s2[ok], settle)
    for name, signal, truth in (
        ("ct_hat", "ct_hat", plant["plant.ct"]),
        ("max_hat", "max_hat_kg_s", plant["plant.max_kg_s"]),
    ):
        est = run.signal("adaptation/estimates", signal)
        if np.isfinite(est).any():
            conv = m.convergence(t, est, truth, band=0.10)
            out[name] = {
                "final": float(est[-1]),
                "truth": truth,
                "final_ratio": conv["final_ratio"],
                "time_to_10pct_s": conv["time_s"],
                "min": float(np.nanmin(est)),
                "max": float(np.nanmax(est)),
            }
    command = run.signal("throttle/command", "plate_rad")
    if np.isfinite(command).any():
        out["throttle"] = m.throttle_activity(t, command, settle)
    return out


def longest_run(flags) -> int:
    """Length of the longest run of True in ``flags``."""
    longest = current = 0
    for flag in flags:
        current = current + 1 if flag else 0
        longest = max(longest, current)
    return longest


def outcome(run, controller: str = "sliding", expected_samples: int | None = None) -> dict:
    """Was the run healthy?  ``{"ok", "reasons", "trips", "holds", "stalled_s", ...}``.

    After the actuator first enabled: a trip is a state that neither tracks
    (``enabled``) nor holds (``held``) following one that did; a hold is a fall
    into ``held`` (the plate safe on a stale input, control resumed or, if the
    input stayed away, a trip).  A stall is the true speed below
    :data:`STALL_RPM` for more than :data:`STALL_S`.  Holds, trips, stalls,
    limp-home and missing samples each make the run DEGRADED, with the reason.
    """
    reasons = []
    state = ACTUATOR_STATE[controller]
    enabled = run.signal(state, "enabled")
    seen = np.isfinite(enabled)
    on = enabled[seen] > 0.5
    held = np.nan_to_num(run.signal(state, "held")[seen]) > 0.5  # NaN in bags without it
    first = int(np.argmax(on)) if on.any() else on.size
    active = (on | held)[first:].astype(int)
    trips = int(np.sum(np.diff(active) < 0))
    holds = int(np.sum(np.diff(held[first:].astype(int)) > 0))
    h = float(run.t[1] - run.t[0]) if run.t.size > 1 else SAMPLE_PERIOD_S
    held_s = float(np.sum(held[first:])) * h
    if not on.any():
        reasons.append("the actuator never enabled")
    elif trips:
        reasons.append(f"the actuator tripped {trips} time(s)")
    elif not on[-1]:
        reasons.append("the actuator was not tracking at the end")
    if holds:
        reasons.append(
            f"the actuator held the plate safe {holds} time(s) on a stale input "
            f"({held_s * 1e3:.0f} ms in all)"
        )
    speed = run.speed
    longest = longest_run(np.isfinite(speed) & (speed < rpm_to_rad_s(STALL_RPM)))
    stalled = longest * h
    if stalled > STALL_S:
        reasons.append(f"the engine stalled (below {STALL_RPM:g} rpm for {stalled:.2f} s)")
    if expected_samples is not None and run.t.size < expected_samples:
        reasons.append(f"{run.t.size} of {expected_samples} samples recorded")
    limp = run.signal("engine/ground_truth", "limp_home")
    limp_samples = int(np.nansum(limp > 0.5))
    if limp_samples:
        reasons.append(f"the throttle driver was in limp-home for {limp_samples} sample(s)")
    return {
        "ok": not reasons,
        "reasons": reasons,
        "trips": trips,
        "holds": holds,
        "held_s": held_s,
        "stalled_s": stalled,
        "limp_home_samples": limp_samples,
    }


def samples_published(data: dict, period_s: float, diag: dict | None = None) -> int:
    """How many samples the plant published, as far as the bag can tell (a bag holding fewer
    lost some): the plant's own count in its last report (the final one at the end of a finite
    run, if it reached the bag) and, in lock-step (``/clock`` recorded), where sample k is
    stamped k h, the last recorded k + 1, so samples lost before the end show even when the
    final report was lost with them.  ``diag``: the bag's :func:`diagnostics_summary`, if the
    caller has it already."""
    diag = diagnostics_summary(data) if diag is None else diag
    count = int(float(diag.get("engine_plant", {}).get("sample", 0)))
    truth = data["engine/ground_truth"]
    if "/clock" in data and len(truth):
        count = max(count, round(int(truth.stamp_ns[-1]) / (period_s * 1e9)) + 1)
    return max(count, len(truth))


def diagnostics_summary(data: dict) -> dict:
    """The last diagnostic status of each node: level, message and values."""
    out = {}
    statuses = data["/diagnostics"].statuses if "/diagnostics" in data else []
    for _stamp, name, level, message, values in statuses:
        out[name.rsplit("/", 1)[-1]] = {"level": level, "message": message, **values}
    return out


def late_statuses(statuses, node: str = "engine_plant"):
    """``(stamp_s, values)`` of each of the node's diagnostic statuses that counts late samples
    (its :class:`LoopStats` figures: ``late``, and ``late_stamps``, the newest late samples'
    stamps in seconds, oldest first), in the bag's order."""
    for stamp_s, name, _level, _message, values in statuses:
        if name.rsplit("/", 1)[-1] == node and "late" in values:
            yield stamp_s, values


def late_samples(statuses, node: str = "engine_plant") -> tuple[int, list[float]]:
    """The node's count of late samples over the run (its largest), and the stamps [s] of all
    those its statuses listed: each lists only the newest ``LoopStats.LATE_LISTED``, so a second
    with more late samples than that leaves some out (the count says how many)."""
    total, stamps = 0, set()
    for _stamp_s, values in late_statuses(statuses, node):
        total = max(total, int(float(values["late"])))
        stamps.update(float(t) for t in values.get("late_stamps", "").split())
    return total, sorted(stamps)


COLUMNS = [
    ("source", "run"),
    ("scenario", "scenario"),
    ("rms_rpm", "RMS [rpm]"),
    ("peak_rpm", "peak [rpm]"),
    ("mean_rpm", "mean [rpm]"),
    ("s1_rms_rpm", "S1 RMS [rpm]"),
    ("ct_final", "Ct_hat end"),
    ("max_final", "MAX_hat end [kg/s]"),
    ("samples", "samples"),
    ("outcome", "outcome"),
]


def table_row(source: str, metrics: dict) -> dict:
    """One row of the error table."""
    return {
        "source": source,
        "scenario": metrics["scenario"],
        "samples": metrics["samples"],
        **metrics["tracking"],
        "s1_rms_rpm": metrics.get("s1", {}).get("rms_rpm", math.nan),
        "ct_final": metrics.get("ct_hat", {}).get("final", math.nan),
        "max_final": metrics.get("max_hat", {}).get("final", math.nan),
        "outcome": "OK" if metrics.get("outcome", {}).get("ok", True) else "DEGRADED",
    }


def analyse_run(
    folder, scenario, print_table: bool = True, figure: bool = True, published: int | None = None
) -> dict:
    """Read ``folder/bag``; write ``folder/metrics.json`` and the figure; print the error table.

    ``published``: the samples the plant says it published (its log; the runner passes it),
    where the bag cannot tell (a recorder that lost the run's tail)."""
    folder = Path(folder)
    data = read_bag(folder / "bag")
    run = aligned(data, scenario)
    metrics = run_metrics(run, scenario)
    diag = diagnostics_summary(data)
    metrics["outcome"] = outcome(
        run,
        scenario.controller,
        expected_samples=max(published or 0, samples_published(data, scenario.sample_period, diag)),
    )
    metrics["topics"] = {topic: len(sig) for topic, sig in sorted(data.items())}
    if "engine_plant" in diag:
        metrics["timing"] = {
            k: float(v)
            for k, v in diag["engine_plant"].items()
            if k.startswith(("latency", "period", "missed", "samples", "late", "unanswered"))
            and k != "late_stamps"  # the late samples' stamps (text), not a figure
        }
    metrics["diagnostics"] = {
        k: {"level": v["level"], "message": v["message"]} for k, v in diag.items()
    }
    if figure:
        metrics["figure"] = str(plot_run(run, scenario, folder / f"{scenario.name}.png"))
    (folder / "metrics.json").write_text(json.dumps(metrics, indent=2, default=float) + "\n")
    if print_table:
        print(
            f"Tracking error of the true speed after {scenario.settle_time:.1f} s, from the bag "
            f"{folder / 'bag'}"
        )
        print(table([table_row("graph", metrics)], COLUMNS))
        if "timing" in metrics:
            t = metrics["timing"]
            print(
                "sensor-to-throttle latency: median "
                f"{t.get('latency_median_ms', math.nan):.2f} ms, "
                f"p99 {t.get('latency_p99_ms', math.nan):.2f} ms, "
                f"max {t.get('latency_max_ms', math.nan):.2f} ms"
            )
        if not metrics["outcome"]["ok"]:
            print("DEGRADED: " + "; ".join(metrics["outcome"]["reasons"]))
        print(f"metrics: {folder / 'metrics.json'}")
        if figure:
            print(f"figure:  {metrics['figure']}")
    return metrics
