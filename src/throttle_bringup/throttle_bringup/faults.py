"""Fault campaign: every fault case through the real graph, with a table of what happened.

``python -m throttle_bringup.faults [--fast] [--cases NAME ...] [--out DIR]``

Sensor faults are injected by the plant simulator (``fault.*``: NaN speed,
pressure out of range, stale sensors, out-of-order stamps), node losses by
SIGKILL from the runner, bad configuration by parameters and a broken map
file, recorder stops by SIGTERM and SIGKILL, and machine load by a process
that keeps one core busy.  Lock-step where timing does not matter (the
results are then exact), real time where the fault is about timing.  For each
case the table gives the expected behaviour, the measured time from the fault
to the safe command (the actuator disabled, or the plant's own limp-home) and
to the plate commanded closed, what data was lost, and pass/fail.  ``--fast``
runs the cases the test suite runs.
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import signal
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from throttle_core.config import default_maps_file
from throttle_core.report import table

from .run import GraphRunner

H = 0.012
#: the safe (closed) plate angle, with a tolerance of 0.01 deg (the plant's stop is 0.92609 deg)
SAFE_RAD = math.radians(0.926 + 0.01)
SCENARIO = "fig09_experiment_1hz"


@dataclass
class Case:
    name: str
    expected: str
    fast: bool
    run: callable


def _env():
    domain = 100 + (os.getpid() + int(time.monotonic() * 1000)) % 100
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def _runner(folder, lockstep=True, plant=None, nodes=None, duration=3.0, **kw):
    params = {"engine_plant": {"duration_s": duration, **(plant or {})}}
    params.update(nodes or {})
    return GraphRunner(SCENARIO, lockstep=lockstep, out=folder, extra_params=params, env=_env(), **kw)


def _bag(folder):
    from throttle_bags.reader import read_bag
    return read_bag(Path(folder) / "bag")


def safe_times(data, fault_ns: int | None = None) -> dict:
    """Times [ms] from the fault to the actuator's safe command and to the plate commanded closed.

    The fault instant is the first ground-truth sample with ``fault_active``
    (sensor faults) or ``fault_ns`` (a kill, in wall-clock ns).  The safe
    command is the first ``manifold_surface/state`` with the actuator
    disabled, or the plant's applied command dropping to the closed stop
    (its limp-home), whichever comes first.
    """
    truth = data["engine/ground_truth"]
    if fault_ns is None:
        active = np.nonzero(truth["fault_active"] > 0.5)[0]
        if not active.size:
            return {"safe_cmd_ms": math.nan, "closed_ms": math.nan}
        fault_ns = int(truth.stamp_ns[active[0]])
    candidates = []
    state = data.get("manifold_surface/state")
    if state is not None:
        off = np.nonzero((state.stamp_ns >= fault_ns) & (state["enabled"] < 0.5))[0]
        if off.size:
            candidates.append(int(state.stamp_ns[off[0]]))
    after = truth.stamp_ns >= fault_ns
    closed = np.nonzero(after & (truth["plate_command_rad"] <= SAFE_RAD))[0]
    closed_ns = int(truth.stamp_ns[closed[0]]) if closed.size else None
    if closed_ns is not None:
        candidates.append(closed_ns)
    safe = min(candidates) if candidates else None
    return {"safe_cmd_ms": (safe - fault_ns) * 1e-6 if safe is not None else math.nan,
            "closed_ms": (closed_ns - fault_ns) * 1e-6 if closed_ns is not None else math.nan}


def _within(ms, periods=3):
    """The safe command within ``periods`` control periods (36 ms for 3)."""
    return math.isfinite(ms) and ms <= periods * H * 1e3 + 1e-6


# ------------------------------------------------------------------ cases
def sensor_fault(kind, lockstep):
    def run(folder):
        result = _runner(folder, lockstep, {"fault.kind": kind, "fault.start_s": 1.0,
                                           "fault.duration_s": 0.5}).run(timeout_s=120)
        data = _bag(folder)
        t = safe_times(data)
        lost = len(data["engine/ground_truth"]) - int(round(3.0 / H))
        ok = result.ok and _within(t["safe_cmd_ms"])
        return {**t, "data_lost": f"{max(lost, 0)} samples", "pass": ok,
                "note": "" if result.ok else "; ".join(result.failures)[:120]}
    return run


def kill_node(name):
    def run(folder):
        killed = {}

        def kill(runner):
            killed["ns"] = time.time_ns()
            os.kill(runner.process(name).popen.pid, signal.SIGKILL)

        result = _runner(folder, lockstep=False).run(timeout_s=120, actions=[(1.0, kill)])
        data = _bag(folder)
        t = safe_times(data, killed.get("ns"))
        reported = any(name in f for f in result.failures)
        return {**t, "data_lost": f"node {name}", "pass": reported and not result.ok
                and _within(t["safe_cmd_ms"]),
                "note": "run failed and reported the death" if reported else "death not reported"}
    return run


def recorder_stop(sig):
    def run(folder):
        def stop(runner):
            os.kill(runner.process("recorder").popen.pid, sig)

        split = {"recorder": {"split_duration_s": 1.0}} if sig == signal.SIGKILL else {}
        result = _runner(folder, lockstep=False, duration=4.0, nodes=split).run(
            timeout_s=120, actions=[(2.0, stop)])
        from throttle_bags.reader import bag_parts
        try:
            data = _bag(folder)
            count = len(data["engine/ground_truth"])
            readable = True
        except Exception:  # noqa: BLE001 - an unreadable bag is the failure reported
            count, readable = 0, False
        parts = len(bag_parts(Path(folder) / "bag")) if readable else 0
        # real time: stopped 2 s into a 4 s run, the bag should hold about 167 samples
        note = f"{parts} readable part(s), {count} samples of ground truth"
        if sig == signal.SIGKILL:
            # killed: it loses at most the open part, 1 s = 84 samples
            ok = readable and count >= 167 - 84 - 10
        else:
            ok = readable and count >= 167 - 10
        return {"safe_cmd_ms": math.nan, "closed_ms": math.nan, "data_lost": note,
                "pass": ok and "recorder" in " ".join(result.failures), "note": "runner reported the stop"}
    return run


def bad_parameter(folder):
    result = _runner(folder, nodes={"speed_surface": {"lambda1": -10.0}}).run(timeout_s=90)
    log = (Path(folder) / "logs" / "speed_surface.log").read_text()
    ok = not result.ok and "out of range" in log
    return {"safe_cmd_ms": math.nan, "closed_ms": math.nan, "data_lost": "run refused",
            "pass": ok, "note": log.strip().splitlines()[-1][-110:] if log.strip() else ""}


def bad_map(folder):
    Path(folder).mkdir(parents=True, exist_ok=True)
    data = yaml.safe_load(default_maps_file().read_text())
    data["net_torque_nm"][10][5] = data["net_torque_nm"][10][4] - 5.0
    broken = Path(folder) / "broken_map.yaml"
    broken.write_text(yaml.safe_dump(data))
    result = _runner(folder, nodes={"speed_surface": {"maps_file": str(broken.resolve())}}).run(timeout_s=90)
    log = (Path(folder) / "logs" / "speed_surface.log").read_text()
    ok = not result.ok and "not strictly increasing" in log
    return {"safe_cmd_ms": math.nan, "closed_ms": math.nan, "data_lost": "run refused",
            "pass": ok, "note": log.strip().splitlines()[-1][-110:] if log.strip() else ""}


def _burn(stop):
    while not stop.is_set():
        sum(i * i for i in range(10000))


def cpu_load(folder):
    stop = multiprocessing.Event()
    hog = multiprocessing.Process(target=_burn, args=(stop,))
    hog.start()
    try:
        result = _runner(folder, lockstep=False, duration=10.0).run(timeout_s=120)
    finally:
        stop.set()
        hog.join()
    data = _bag(folder)
    cmd = data["throttle/command"]
    latency = (cmd.receive_ns - cmd.stamp_ns) * 1e-9
    from throttle_bags.analysis import bag_arrays
    from throttle_core.metrics import tracking_error
    arrays = bag_arrays(data)
    ok_rows = np.isfinite(arrays["speed"]) & np.isfinite(arrays["speed_des"])
    err = tracking_error(arrays["t"][ok_rows], arrays["speed"][ok_rows], arrays["speed_des"][ok_rows], 1.0)
    missed = int(np.sum(latency > H))
    return {"safe_cmd_ms": math.nan, "closed_ms": math.nan,
            "data_lost": f"{missed} late commands of {cmd.stamp_ns.size}",
            "pass": result.ok and err["rms_rpm"] < 20.0,
            "note": f"RMS {err['rms_rpm']:.1f} rpm, latency p99 {np.percentile(latency, 99) * 1e3:.1f} ms"}


CASES = [
    Case("nan_speed", "NaN speed: actuator safe within 3 periods, no crash", True,
         sensor_fault("nan_speed", True)),
    Case("pressure_out_of_range", "3 bar manifold pressure: safe within 3 periods", True,
         sensor_fault("pressure_out_of_range", True)),
    Case("bad_parameter", "lambda1 = -10: node refuses to start, run fails with the reason", True,
         bad_parameter),
    Case("bad_map", "non-monotonic torque map: node refuses to start with the reason", True, bad_map),
    Case("stale_sensors", "sensors silent 0.5 s (real time): watchdog safe within 3 periods", False,
         sensor_fault("stale_sensors", False)),
    Case("out_of_order_stamps", "repeated sensor stamps (real time): dropped, safe within 3 periods",
         False, sensor_fault("out_of_order_stamps", False)),
    Case("kill_speed_surface", "SIGKILL speed_surface: safe within 3 periods, run fails loudly", False,
         kill_node("speed_surface")),
    Case("kill_manifold_surface", "SIGKILL the actuator node: plant's throttle closes within 3 periods",
         False, kill_node("manifold_surface")),
    Case("recorder_sigterm", "recorder SIGTERM mid-run: a complete, readable bag", True,
         recorder_stop(signal.SIGTERM)),
    Case("recorder_sigkill", "recorder SIGKILL, 1 s parts: closed parts readable, loss <= 1 part",
         False, recorder_stop(signal.SIGKILL)),
    Case("cpu_load", "a core kept busy (real time, 10 s): keeps running, counts late commands", False,
         cpu_load),
]


def run_campaign(names=None, fast=False, out: Path | None = None, progress=True) -> list[dict]:
    cases = [c for c in CASES if (not names or c.name in names) and (not fast or c.fast)]
    base = Path(out) if out else Path(tempfile.mkdtemp(prefix="faults_"))
    rows = []
    for case in cases:
        if progress:
            print(f"fault case {case.name} ...", flush=True)
        try:
            row = case.run(base / case.name)
        except Exception as exc:  # noqa: BLE001 - a crashing case is a failing row, not a crash
            row = {"safe_cmd_ms": math.nan, "closed_ms": math.nan, "data_lost": "-", "pass": False,
                   "note": f"{type(exc).__name__}: {exc}"[:120]}
        rows.append({"case": case.name, "expected": case.expected, **row,
                     "result": "pass" if row["pass"] else "FAIL"})
    return rows


COLUMNS = [("case", "case"), ("expected", "expected"), ("safe_cmd_ms", "to safe cmd [ms]"),
           ("closed_ms", "to closed [ms]"), ("data_lost", "data lost"), ("result", "result"),
           ("note", "note")]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true")
    parser.add_argument("--cases", nargs="*")
    parser.add_argument("--out", type=Path)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    rows = run_campaign(args.cases, args.fast, args.out)
    print(table(rows, COLUMNS))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2, default=str) + "\n")
    return 0 if all(r["pass"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
