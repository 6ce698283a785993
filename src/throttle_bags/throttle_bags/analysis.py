"""Metrics of a run, from a bag of the graph or from the offline simulator, and the error table.

:func:`bag_arrays` turns a bag into the same per-signal arrays the offline
simulator returns (``t``, ``speed``, ``speed_des``, ``s1``, ...), aligned on
the sample stamps; :func:`run_metrics` computes the metrics of
:mod:`throttle_core.metrics` on either; :func:`analyse_run` writes
``metrics.json`` into a run folder and prints the table.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from throttle_core import metrics as m
from throttle_core.report import table
from throttle_core.units import rad_s_to_rpm

from .reader import read_bag

#: offline signal name -> (topic, field) in the bag
BAG_SIGNALS = {
    "speed": ("engine/ground_truth", "speed_rad_s"),
    "air_mass": ("engine/ground_truth", "air_mass_kg"),
    "pressure": ("engine/ground_truth", "manifold_pressure_pa"),
    "plate": ("engine/ground_truth", "plate_rad"),
    "torque_delayed": ("engine/ground_truth", "torque_delayed_nm"),
    "load": ("engine/ground_truth", "load_nm"),
    "speed_meas": ("engine/speed", "crankshaft/velocity"),
    "speed_filtered": ("sensor_filters/state", "speed_filtered_rad_s"),
    "air_mass_meas": ("sensor_filters/state", "air_mass_kg"),
    "speed_des": ("speed_surface/state", "speed_des_rad_s"),
    "accel_des": ("speed_surface/state", "accel_des_rad_s2"),
    "s1": ("speed_surface/state", "s1_rad_s"),
    "torque_des": ("speed_surface/state", "torque_des_nm"),
    "mass_des": ("speed_surface/state", "mass_des_kg"),
    "advance": ("speed_surface/state", "advance_s"),
    "ct_hat": ("speed_surface/state", "ct_hat"),
    "s2": ("manifold_surface/state", "s2_kg"),
    "mass_des_filtered": ("manifold_surface/state", "mass_des_filtered_kg"),
    "flow_in_des": ("manifold_surface/state", "flow_in_des_kg_s"),
    "plate_des": ("manifold_surface/state", "plate_des_rad"),
    "max_hat": ("manifold_surface/state", "max_hat_kg_s"),
    "plate_cmd": ("throttle/command", "throttle_plate"),
}


def bag_arrays(data: dict) -> dict:
    """Offline-simulator-shaped arrays from ``read_bag`` output, on the plant's sample stamps."""
    truth = data["engine/ground_truth"]
    stamps = truth.stamp_ns
    out = {"t": (stamps - stamps[0]) * 1e-9, "stamp_ns": stamps}
    for name, (topic, field) in BAG_SIGNALS.items():
        if topic in data and field in data[topic].fields:
            out[name] = data[topic].at(stamps, field)
    return out


def run_metrics(arrays: dict, scenario) -> dict:
    """Metrics of one run (1-D arrays as from :func:`bag_arrays` or one offline draw)."""
    t = np.asarray(arrays["t"])
    settle = scenario.settle_time
    plant = scenario.params["engine_plant"]
    out = {"scenario": scenario.name, "samples": int(t.size), "settle_time_s": settle,
           "duration_s": float(t[-1] + scenario.sample_period) if t.size else 0.0}
    complete = np.isfinite(arrays["speed"]) & np.isfinite(arrays["speed_des"])
    out["tracking"] = {k: float(v) for k, v in m.tracking_error(
        t[complete], arrays["speed"][complete], arrays["speed_des"][complete], settle).items()}
    for name in ("s1", "s2"):
        if name in arrays and np.isfinite(arrays[name]).any():
            ok = np.isfinite(arrays[name])
            out[name] = m.surface_stats(t[ok], arrays[name][ok], settle)
    out["s1"]["rms_rpm"] = float(rad_s_to_rpm(out["s1"]["rms"])) if "s1" in out else math.nan
    for name, truth in (("ct_hat", plant["plant.ct"]), ("max_hat", plant["plant.max_kg_s"])):
        if name in arrays and np.isfinite(arrays[name]).any():
            est = arrays[name]
            conv = m.convergence(t, est, truth, band=0.10)
            out[name] = {"final": float(est[-1]), "truth": truth, "final_ratio": conv["final_ratio"],
                         "time_to_10pct_s": conv["time_s"], "min": float(np.nanmin(est)),
                         "max": float(np.nanmax(est))}
    if "plate_cmd" in arrays:
        out["throttle"] = m.throttle_activity(t, arrays["plate_cmd"], settle)
    return out


def diagnostics_summary(data: dict) -> dict:
    """The last diagnostic status of each node: level, message and values."""
    out = {}
    statuses = data["/diagnostics"].statuses if "/diagnostics" in data else []
    for _stamp, name, level, message, values in statuses:
        out[name.rsplit("/", 1)[-1]] = {"level": level, "message": message, **values}
    return out


COLUMNS = [("source", "run"), ("scenario", "scenario"), ("rms_rpm", "RMS [rpm]"),
           ("peak_rpm", "peak [rpm]"), ("mean_rpm", "mean [rpm]"), ("s1_rms_rpm", "S1 RMS [rpm]"),
           ("ct_final", "Ct_hat end"), ("max_final", "MAX_hat end [kg/s]"), ("samples", "samples")]


def table_row(source: str, metrics: dict) -> dict:
    row = {"source": source, "scenario": metrics["scenario"], "samples": metrics["samples"],
           **metrics["tracking"], "s1_rms_rpm": metrics.get("s1", {}).get("rms_rpm", math.nan),
           "ct_final": metrics.get("ct_hat", {}).get("final", math.nan),
           "max_final": metrics.get("max_hat", {}).get("final", math.nan)}
    return row


def analyse_run(folder, scenario, print_table: bool = True, figure: bool = True) -> dict:
    """Read ``folder/bag``; write ``folder/metrics.json`` and the figure; print the error table."""
    folder = Path(folder)
    data = read_bag(folder / "bag")
    arrays = bag_arrays(data)
    metrics = run_metrics(arrays, scenario)
    metrics["topics"] = {topic: len(sig) for topic, sig in sorted(data.items())}
    diag = diagnostics_summary(data)
    if "engine_plant" in diag:
        plant = diag["engine_plant"]
        metrics["timing"] = {k: float(v) for k, v in plant.items()
                             if k.startswith(("latency", "period", "missed", "samples"))}
    metrics["diagnostics"] = {k: {"level": v["level"], "message": v["message"]} for k, v in diag.items()}
    if figure:
        from .figures import plot_run
        metrics["figure"] = str(plot_run(arrays, scenario, folder / f"{scenario.name}.png"))
    (folder / "metrics.json").write_text(json.dumps(metrics, indent=2, default=float) + "\n")
    if print_table:
        print(f"Tracking error of the true speed after {scenario.settle_time:.1f} s, from the bag "
              f"{folder / 'bag'}")
        print(table([table_row("graph", metrics)], COLUMNS))
        if "timing" in metrics:
            t = metrics["timing"]
            print(f"sensor-to-throttle latency: median {t.get('latency_median_ms', math.nan):.2f} ms, "
                  f"p99 {t.get('latency_p99_ms', math.nan):.2f} ms, "
                  f"max {t.get('latency_max_ms', math.nan):.2f} ms")
        print(f"metrics: {folder / 'metrics.json'}")
        if figure:
            print(f"figure:  {metrics['figure']}")
    return metrics
