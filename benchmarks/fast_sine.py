#!/usr/bin/env python3
"""What stops the robust mode at 5 Hz +/-50 rpm on the test stand: the speed's gain, the slew.

``python benchmarks/fast_sine.py [--seeds 3] [--out results/fast_sine]``

The robust additions follow 1-4 Hz within 20 rpm on the test stand but not
5 Hz at +/-50 rpm (the robustness map).  This benchmark takes that cell
apart, offline, one row per variant (each seed one 15 s run counted from
5 s, as in the map):

* the speed's fundamental against the reference's (gain and phase): how much
  of the error is a loop gain that is too low;
* the throttle command's own waveform, the mean and six harmonics of the
  reference's frequency fitted to it: its largest rate [deg/s], what the
  controller asks of the stepper before any noise, against the test stand's
  pull-out rate (``teststand.step_loss_rate_deg_s``, 720 deg/s) and against
  what a perfect track needs (:func:`throttle_core.teststand.plate_demand`);
  and the rate of what is left (the noise the loop passes to the plate);
* how many samples ask the stepper for more than its pull-out rate, where
  the test stand loses steps.

The variants: the robust mode as it is; the firing pulsation taken off the
pressure reading (``teststand.pressure_ripple_pct`` 0: sampled every 12 ms
it reads as 17 Hz and reaches the plate through ``lambda2*S2``); the
controller's inertia set by hand to 0.5 kg m^2 (the estimates do not learn
above 4.5 Hz, and the speed follows at 0.6 of the reference with the model's
0.35), with and without the ripple, and with the step loss switched off
(``teststand.step_loss_rate_deg_s`` 10000).  None of these is a setting of
the robust mode: they are probes of the limit.  Writes ``fast_sine.json``
and ``fast_sine.md`` (the README's table).
"""

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from throttle_core.config import config_dir, load_scenario
from throttle_core.metrics import harmonics, tracking_error
from throttle_core.report import markdown_table
from throttle_core.schemas import SAMPLE_PERIOD_S
from throttle_core.simulator import simulate
from throttle_core.teststand import TestStandEngine, plate_demand

SCENARIO = "fig11_experiment_3hz"
FREQ_HZ, AMPLITUDE_RPM = 5.0, 50.0
DURATION_S, SETTLE_S = 15.0, 5.0
ROBUST = str(config_dir() / "modes" / "robust.yaml")
#: label -> {node: {parameter: value}} on top of the robust mode
VARIANTS = {
    "robust mode as is": {},
    "pressure ripple 0": {"engine_plant": {"teststand.pressure_ripple_pct": 0.0}},
    "inertia 0.5 by hand": {"speed_surface": {"model.inertia_kg_m2": 0.5}},
    "inertia 0.5, ripple 0": {
        "speed_surface": {"model.inertia_kg_m2": 0.5},
        "engine_plant": {"teststand.pressure_ripple_pct": 0.0},
    },
    "inertia 0.5, no step loss": {
        "speed_surface": {"model.inertia_kg_m2": 0.5},
        "engine_plant": {"teststand.step_loss_rate_deg_s": 10000.0},
    },
    "inertia 0.5, ripple 0, no step loss": {
        "speed_surface": {"model.inertia_kg_m2": 0.5},
        "engine_plant": {
            "teststand.pressure_ripple_pct": 0.0,
            "teststand.step_loss_rate_deg_s": 10000.0,
        },
    },
}
PULL_OUT_DEG_S = 720.0  # the test stand's, as the map runs it (teststand.step_loss_rate_deg_s)


def plate_figures(t, plate_rad, freq_hz, settle, h=SAMPLE_PERIOD_S) -> dict:
    """The command's largest rate of its fitted waveform (mean and six harmonics), the spread
    of the rate of what is left, and the samples whose move asks for more than the pull-out
    rate [deg/s; samples after ``settle``]."""
    plate = np.degrees(np.asarray(plate_rad, dtype=float))
    mask = np.asarray(t) >= settle
    fit, _ = harmonics(t, plate, freq_hz, 6, settle)
    rest = plate[mask] - fit
    return {
        "waveform_rate_deg_s": float(np.abs(np.diff(fit)).max() / h),
        "rest_rate_std_deg_s": float(np.diff(rest).std() / h),
        "beyond_pull_out": int((np.abs(np.diff(plate[mask])) / h > PULL_OUT_DEG_S).sum()),
    }


def speed_gain(t, speed, speed_des, freq_hz, settle) -> complex:
    """The speed's fundamental over the reference's (complex: gain and phase)."""
    _, got = harmonics(t, speed, freq_hz, 1, settle)
    _, want = harmonics(t, speed_des, freq_hz, 1, settle)
    return complex(got[0] / want[0])


def run_one(label: str, seed: int) -> dict:
    """One offline run of a variant: tracking, speed gain and the plate's figures."""
    overrides = {
        "engine_plant": {"seed": seed, "duration_s": DURATION_S},
        "speed_reference": {"frequency_hz": FREQ_HZ, "amplitude_rpm": AMPLITUDE_RPM},
        "analysis": {"settle_time_s": SETTLE_S},
    }
    for node, values in VARIANTS[label].items():
        overrides.setdefault(node, {}).update(values)
    scenario = load_scenario(SCENARIO, ROBUST, overrides=overrides)
    run = simulate(
        scenario,
        controller="sliding",
        record=(
            "engine/ground_truth:speed_rad_s",
            "speed_reference:speed_rad_s",
            "throttle/command:plate_rad",
        ),
    )
    err = tracking_error(run.t, run.speed, run.speed_des, SETTLE_S)
    gain = speed_gain(run.t, run.speed, run.speed_des, FREQ_HZ, SETTLE_S)
    plate = plate_figures(run.t, run["throttle/command"]["plate_rad"], FREQ_HZ, SETTLE_S)
    return {
        "variant": label,
        "seed": seed,
        "rms_rpm": float(err["rms_rpm"]),
        "peak_rpm": float(err["peak_rpm"]),
        "gain": abs(gain),
        "phase_deg": math.degrees(math.atan2(gain.imag, gain.real)),
        "samples": int((run.t >= SETTLE_S).sum()),
        **plate,
    }


def _span(runs: list, key: str, fmt: str = "{:.2f}") -> str:
    """``key``'s lowest and highest over ``runs``, formatted: one number where they agree."""
    lo = fmt.format(min(r[key] for r in runs))
    hi = fmt.format(max(r[key] for r in runs))
    return lo if lo == hi else f"{lo}-{hi}"


def summarise(runs: list) -> list:
    """Per variant: worst peak, median RMS, the gain's and phase's spread, the plate's."""
    rows = []
    for label in VARIANTS:
        mine = [r for r in runs if r["variant"] == label]
        if not mine:
            continue

        rows.append(
            {
                "variant": label,
                "peak": max(r["peak_rpm"] for r in mine),
                "rms": statistics.median(r["rms_rpm"] for r in mine),
                "gain": _span(mine, "gain"),
                "phase": _span(mine, "phase_deg", "{:.0f}"),
                "waveform": _span(mine, "waveform_rate_deg_s", "{:.0f}"),
                "rest": _span(mine, "rest_rate_std_deg_s", "{:.0f}"),
                "beyond": _span(mine, "beyond_pull_out", "{:d}"),
            }
        )
    return rows


def markdown(rows, seeds: int, samples: int, perfect_deg_s: float, wall_s: float) -> str:
    """The README's table of :func:`summarise`'s rows, under a line naming the conditions."""
    head = (
        f"{FREQ_HZ:g} Hz +/-{AMPLITUDE_RPM:g} rpm on the test stand, robust mode, seeds 1-{seeds}, "
        f"{DURATION_S:g} s runs counted from {SETTLE_S:g} s ({samples} samples); the stepper's "
        f"pull-out rate {PULL_OUT_DEG_S:g} deg/s, a perfect track's plate {perfect_deg_s:.0f} "
        f"deg/s at most (`python -m throttle_core.teststand`); {wall_s:.0f} s.\n\n"
    )
    columns = [
        ("variant", "variant"),
        ("peak", "worst peak [rpm]"),
        ("rms", "median RMS [rpm]"),
        ("gain", "speed's fundamental / reference's"),
        ("phase", "its phase [deg]"),
        ("waveform", "command's waveform, largest rate [deg/s]"),
        ("rest", "rest of the command, rate spread [deg/s]"),
        ("beyond", "samples beyond pull-out"),
    ]
    cells = [[f"{r[k]:.1f}" if isinstance(r[k], float) else r[k] for k, _ in columns] for r in rows]
    return head + markdown_table([title for _, title in columns], cells)


def main(argv=None) -> int:
    """Run every variant on every seed; print and write the table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("results") / "fast_sine")
    args = parser.parse_args(argv)
    start = time.monotonic()
    runs = [run_one(label, s) for label in VARIANTS for s in range(1, args.seeds + 1)]
    perfect = plate_demand(TestStandEngine(inertia=0.38), FREQ_HZ, AMPLITUDE_RPM)["rate_deg_s"]
    rows = summarise(runs)
    text = markdown(rows, args.seeds, runs[0]["samples"], perfect, time.monotonic() - start)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "fast_sine.json").write_text(json.dumps({"runs": runs, "rows": rows}, indent=1))
    (args.out / "fast_sine.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
