"""Fault campaign: every fault case through the real graph, with a table of what happened.

``python -m throttle_bringup.faults [--fast] [--cases NAME ...] [--grouping G] [--json F]``

Sensor faults are injected by the plant simulator (``fault.*``: NaN speed,
pressure out of range, stale sensors, out-of-order stamps), node losses by
SIGKILL from the runner, bad configuration by parameters and a broken map
file, recorder stops by SIGTERM and SIGKILL, machine load by processes that
keep the cores busy.  Lock-step where timing does not matter (the results are
then exact), real time where the fault is about timing.

A case passes only if it tested something: the actuator must have been
enabled and tracking, without a trip, from its start up to the fault
(:func:`armed_before`; a hold on a stale input that resumed is said, not a
trip); a case whose actuator tripped earlier fails, whatever happened after.
Each row gives the expected behaviour, the time from the fault to the safe
command (the actuator disabled, or the driver's limp-home) and to the plate
commanded closed, what data was lost, and pass/FAIL.
``--fast`` runs the cases the test suite runs.  The attack campaign is its
sibling, :mod:`throttle_bringup.attacks`.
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

from throttle_bags.analysis import diagnostics_summary
from throttle_bags.reader import aligned, read_bag
from throttle_core import registry
from throttle_core.config import default_maps_file, load_scenario
from throttle_core.maps import MapError
from throttle_core.metrics import tracking_error
from throttle_core.report import markdown_table, table
from throttle_core.schemas import SAFE_DEG, SAMPLE_PERIOD
from throttle_nodes import realtime as rt

from .run import GraphRunner, HostSteal, fresh_folder

H = SAMPLE_PERIOD.default
#: The safe command must come within this many periods of the fault (36 ms).
DEADLINE_PERIODS = 3
#: the safe (closed) plate angle, with a tolerance of 0.01 deg
SAFE_RAD = math.radians(SAFE_DEG.default + 0.01)
SCENARIO = "fig09_experiment_1hz"


@dataclass
class Case:
    """One case of the campaign."""

    name: str
    expected: str
    fast: bool
    run: callable
    #: the groupings the case means something in (None: every one)
    groupings: tuple | None = None


def _runner(
    folder,
    lockstep=True,
    plant=None,
    nodes=None,
    duration=3.0,
    grouping=registry.DEFAULT_GROUPING,
    realtime=False,
    **kw,
):
    """The campaign's graph; ``realtime`` (the realtime option) matters in real time only."""
    params = {"engine_plant": {"duration_s": duration, **(plant or {})}}
    params.update(nodes or {})
    return GraphRunner(
        SCENARIO,
        lockstep=lockstep,
        out=folder,
        extra_params=params,
        grouping=grouping,
        realtime=realtime and not lockstep,
        **kw,
    )


def armed_before(data, fault_ns: int) -> tuple[bool, str]:
    """Was the actuator enabled, without a trip since it first enabled, up to ``fault_ns``?

    A hold (a stale input: the plate to the safe angle for a sample or a few, then
    resumed on its own, ``held`` in the actuator's state) is not a trip: the actuator
    is still armed, and is said in the note.  It must be tracking again at the last
    sample before the fault, or the fault met a plate already at the safe angle.
    """
    state = data.get("manifold_surface/state")
    if state is None or not len(state):
        return False, "no actuator state recorded"
    before = state.stamp_ns < fault_ns
    enabled = state["enabled"][before] > 0.5
    if not enabled.any():
        return False, "the actuator never enabled before the fault"
    first = int(np.argmax(enabled))
    stamps = state.stamp_ns[before][first:]  # from the first enabled sample to the fault
    held = state.fields.get("held", np.zeros(state.stamp_ns.size))[before][first:] > 0.5
    off = ~enabled[first:]
    if (off & ~held).any():
        tripped = stamps[off & ~held][0]
        return (
            False,
            f"the actuator had tripped {(fault_ns - tripped) * 1e-6:.0f} ms before the fault",
        )
    if off[-1]:
        return False, "the actuator was held (plate at the safe angle) when the fault came"
    if off.any():
        holds = int(np.sum(off[1:] & ~off[:-1]) + off[0])
        last = stamps[off][-1]
        return True, (
            f"armed and tracking (held {holds} time(s) on a stale input and resumed, the last "
            f"{(fault_ns - last) * 1e-6:.0f} ms before the fault)"
        )
    return True, "armed and tracking"


def safe_times(data, fault_ns: int) -> dict:
    """Times [ms] from the fault to the safe command and to the plate commanded closed.

    The safe command is the first ``manifold_surface/state`` with the actuator
    disabled, or the driver's limp-home (``limp_home`` in the ground truth),
    whichever comes first; the plate is commanded closed when the command the
    plate follows reaches the safe angle.
    """
    truth = data["engine/ground_truth"]
    candidates = []
    state = data.get("manifold_surface/state")
    if state is not None:
        off = np.nonzero((state.stamp_ns >= fault_ns) & (state["enabled"] < 0.5))[0]
        if off.size:
            candidates.append(int(state.stamp_ns[off[0]]))
    after = truth.stamp_ns >= fault_ns
    limp = np.nonzero(after & (truth["limp_home"] > 0.5))[0]
    if limp.size:
        candidates.append(int(truth.stamp_ns[limp[0]]))
    closed = np.nonzero(after & (truth["command_rad"] <= SAFE_RAD))[0]
    closed_ns = int(truth.stamp_ns[closed[0]]) if closed.size else None
    safe = min(candidates) if candidates else None
    return {
        "safe_cmd_ms": (safe - fault_ns) * 1e-6 if safe is not None else math.nan,
        "closed_ms": (closed_ns - fault_ns) * 1e-6 if closed_ns is not None else math.nan,
    }


def within(ms, periods=DEADLINE_PERIODS) -> bool:
    """The safe command within ``periods`` control periods (36 ms for 3)."""
    return math.isfinite(ms) and ms <= periods * H * 1e3 + 1e-6


def _fault_instant(data) -> int | None:
    truth = data["engine/ground_truth"]
    active = np.nonzero(truth["fault_active"] > 0.5)[0]
    return int(truth.stamp_ns[active[0]]) if active.size else None


def _verdict(data, fault_ns, result_ok=True, extra_ok=True, note=""):
    armed, why = armed_before(data, fault_ns)
    t = safe_times(data, fault_ns)
    ok = armed and within(t["safe_cmd_ms"]) and extra_ok and result_ok
    return {**t, "armed": armed, "pass": ok, "note": (note + "; " if note else "") + why}


# ------------------------------------------------------------------ cases
def sensor_fault(kind, lockstep):
    """A sensor fault from 1.0 s for 0.5 s of a 3 s run."""

    def run(folder, grouping, realtime=False):
        result = _runner(
            folder,
            lockstep,
            {"fault.kind": kind, "fault.start_s": 1.0, "fault.duration_s": 0.5},
            grouping=grouping,
            realtime=realtime,
        ).run(timeout_s=120)
        data = read_bag(result.bag)
        fault = _fault_instant(data)
        lost = 250 - len(data["engine/ground_truth"])
        row = _verdict(
            data, fault, result.ok, note="" if result.ok else "; ".join(result.failures)[:100]
        )
        return {**row, "data_lost": f"{max(lost, 0)} samples"}

    return run


def _signaller(name, sig, box: dict):
    """A runner action: ``sig`` to the process hosting ``name``; ``box`` gets when and which."""

    def act(runner):
        box["ns"] = time.time_ns()
        box["process"] = runner.process(name).process.name
        os.kill(runner.process(name).popen.pid, sig)

    return act


def kill_node(name):
    """SIGKILL the process hosting ``name`` 1 s into a real-time run."""

    def run(folder, grouping, realtime=False):
        killed = {}
        result = _runner(folder, lockstep=False, grouping=grouping, realtime=realtime).run(
            timeout_s=120, actions=[(1.0, _signaller(name, signal.SIGKILL, killed))]
        )
        data = read_bag(result.bag)
        reported = any(killed.get("process", "?") in f for f in result.failures)
        row = _verdict(
            data,
            killed["ns"],
            extra_ok=reported and not result.ok,
            note=f"killed {killed['process']}; death {'reported' if reported else 'NOT reported'}",
        )
        return {**row, "data_lost": f"process {killed['process']}"}

    return run


def lose_adaptation(folder, grouping, realtime=False):
    """SIGKILL the adaptation node's own process 1 s into a real-time run: the controllers go
    on with the last estimates, the actuator says so (WARN on /diagnostics), no hold, no trip.

    One process per node only (``Case.groupings``): composed, the adaptation shares the
    control chain's process, whose loss is ``kill_speed_surface``'s.  The runner keeps
    the graph running ``FAILURE_GRACE_S`` after a death is seen (then stops it cleanly); the
    actuator's states over the first 0.4 s of that are checked.
    """
    killed = {}
    result = _runner(folder, lockstep=False, grouping=grouping, realtime=realtime).run(
        timeout_s=120, actions=[(1.0, _signaller("adaptation", signal.SIGKILL, killed))]
    )
    data = read_bag(result.bag)
    reported = any(killed.get("process", "?") in f for f in result.failures)
    armed, why = armed_before(data, killed["ns"])
    state = data["manifold_surface/state"]
    window = (state.stamp_ns >= killed["ns"]) & (state.stamp_ns < killed["ns"] + 400_000_000)
    # 0.4 s of samples at 83.3 Hz: 33; at least 25 of them recorded
    went_on = int(window.sum()) >= 25 and bool((state["enabled"][window] > 0.5).all())
    truth = data["engine/ground_truth"]
    limp = (truth.stamp_ns >= killed["ns"]) & (truth["limp_home"] > 0.5)
    statuses = data["/diagnostics"].statuses if "/diagnostics" in data else []
    warned = [
        stamp * 1e9 - killed["ns"]
        for stamp, name, level, message, _values in statuses
        if name.endswith("manifold_surface")
        and level == 1
        and "adaptation/estimates stale" in message
        and stamp * 1e9 >= killed["ns"]
    ]
    note = (
        f"killed {killed['process']}; death {'reported' if reported else 'NOT reported'}; "
        + (f"WARN {warned[0] * 1e-6:.0f} ms after" if warned else "NO stale-estimates WARN")
        + f"; {int(window.sum())} samples in 0.4 s "
        + ("tracking" if went_on else "NOT all tracking")
        + ("" if not limp.any() else "; driver limp-home")
        + f"; {why}"
    )
    return {
        "safe_cmd_ms": math.nan,
        "closed_ms": math.nan,
        "armed": armed,
        "data_lost": f"process {killed['process']}",
        "pass": bool(
            armed and reported and not result.ok and went_on and warned and not limp.any()
        ),
        "note": note,
    }


def _published_by(data, before_ns: int) -> tuple[int, int]:
    """(samples the plant had published, the stamp of its report): its last ``/diagnostics``
    report stamped at or before ``before_ns`` (0 samples if there is none)."""
    statuses = data["/diagnostics"].statuses if "/diagnostics" in data else []
    reports = [
        (int(round(stamp * 1e9)), int(values["sample"]))
        for stamp, name, _level, _message, values in statuses
        if name.endswith("engine_plant") and "sample" in values and stamp * 1e9 <= before_ns
    ]
    if not reports:
        return 0, before_ns
    until, count = max(reports)
    return count, until


def recorder_stop(sig):
    """SIGTERM or SIGKILL the recorder 2.5 s into a 4 s real-time run (files split every
    second).  Due in the bag: what the plant had published by its last report (1 Hz) before
    2.3 s (SIGTERM: at least 1.3 s of samples, over 80) or 1.3 s (SIGKILL: the last flush; at
    least 0.3 s of samples, over 20)."""

    def run(folder, grouping, realtime=False):
        stopped = {}
        result = _runner(
            folder,
            lockstep=False,
            duration=4.0,
            grouping=grouping,
            realtime=realtime,
            nodes={"recorder": {"split_duration_s": 1.0}},
        ).run(timeout_s=120, actions=[(2.5, _signaller("recorder", sig, stopped))])
        try:
            data = read_bag(Path(folder) / "bag")
            count = len(data["engine/ground_truth"])
        except (OSError, KeyError, ValueError) as exc:
            return {
                "safe_cmd_ms": math.nan,
                "closed_ms": math.nan,
                "armed": True,
                "data_lost": "bag unreadable",
                "pass": False,
                "note": str(exc)[:100],
            }
        listed = yaml.safe_load((Path(folder) / "bag" / "metadata.yaml").read_text())[
            "rosbag2_bagfile_information"
        ]["relative_file_paths"]
        # Every sample the plant published more than 0.2 s before the stop (the recorder's queue
        # on a busy machine) must be in the bag; after a SIGKILL, those before the last flush
        # (the bag writer flushes every second) and the 0.2 s: 1.2 s before it.  How many the
        # plant had published is its own count, on its last report before then (a plant that the
        # machine stalled published fewer samples than the time would give).
        stamps = data["engine/ground_truth"].stamp_ns
        before = stopped["ns"] - int((1.2 if sig == signal.SIGKILL else 0.2) * 1e9)
        need, until = _published_by(data, before)
        kept = int(np.sum(stamps <= until))
        reported = any("recorder" in f for f in result.failures)
        return {
            "safe_cmd_ms": math.nan,
            "closed_ms": math.nan,
            "armed": True,
            # (kept counts the sample in flight at that report too: one more than due)
            "data_lost": f"{count} samples kept ({min(kept, need)} of the {need} due), "
            f"{len(listed)} file(s) listed",
            "pass": kept >= need and need > (80 if sig == signal.SIGTERM else 20) and reported,
            "note": "the runner reported the stop" if reported else "stop NOT reported",
        }

    return run


def bad_parameter(folder, grouping, realtime=False):
    """lambda1 = -10: the node refuses to start, with the reason."""
    result = _runner(folder, nodes={"speed_surface": {"lambda1": -10.0}}, grouping=grouping).run(
        timeout_s=90
    )
    logs = " ".join(p.log.read_text() for p in result.processes)
    ok = not result.ok and "out of range" in logs and "status 2" in " ".join(result.failures)
    return {
        "safe_cmd_ms": math.nan,
        "closed_ms": math.nan,
        "armed": True,
        "data_lost": "run refused",
        "pass": ok,
        "note": next((ln for ln in logs.splitlines() if "configuration error" in ln), "")[-100:],
    }


def bad_map(folder, grouping, realtime=False):
    """A non-monotonic torque map: refused before any process starts, one line per problem."""
    Path(folder).mkdir(parents=True, exist_ok=True)
    data = yaml.safe_load(default_maps_file().read_text())
    data["net_torque_nm"][10][5] = data["net_torque_nm"][10][4] - 5.0
    data["tc_value"][3] = float("nan")
    broken = Path(folder) / "broken_map.yaml"
    broken.write_text(yaml.safe_dump(data))
    try:
        load_scenario(SCENARIO, overrides={"/**": {"maps_file": str(broken.resolve())}})
        lines = []
    except MapError as exc:
        lines = str(exc).splitlines()
    ok = len(lines) == 2 and any("not strictly increasing" in ln for ln in lines)
    return {
        "safe_cmd_ms": math.nan,
        "closed_ms": math.nan,
        "armed": True,
        "data_lost": "run refused",
        "pass": ok,
        "note": f"{len(lines)} lines: "
        + " | ".join(ln.rsplit(":", 1)[-1].strip()[:45] for ln in lines),
    }


def _burn(stop):
    while not stop.is_set():
        sum(i * i for i in range(10000))


def cpu_load(folder, grouping, hogs=2, realtime=False):
    """``hogs`` busy processes beside a 10 s real-time run: no trip, tracking as usual."""
    stop = multiprocessing.Event()
    procs = [multiprocessing.Process(target=_burn, args=(stop,)) for _ in range(hogs)]
    for p in procs:
        p.start()
    try:
        result = _runner(
            folder, lockstep=False, duration=10.0, grouping=grouping, realtime=realtime
        ).run(timeout_s=120)
    finally:
        stop.set()
        for p in procs:
            p.join()
    data = read_bag(result.bag)
    run = aligned(data)
    stamps = data["engine/ground_truth"].stamp_ns
    ok_rows = np.isfinite(run.speed) & np.isfinite(run.speed_des)
    err = tracking_error(run.t[ok_rows], run.speed[ok_rows], run.speed_des[ok_rows], 1.0)
    armed, why = armed_before(data, int(stamps[-1]) + 1)
    # the driver's own figures (its last diagnostics): the commands' times as the bag has them
    # are the recorder's, which runs on the default scheduler beside the busy loops
    plant = diagnostics_summary(data).get("engine_plant", {})
    late, samples = plant.get("late"), plant.get("samples")
    return {
        "safe_cmd_ms": math.nan,
        "closed_ms": math.nan,
        "armed": armed,
        "data_lost": f"{int(float(late))} late of {int(float(samples))}"
        if late is not None and samples is not None
        else "driver's figures not in the bag",
        "pass": bool(result.ok and armed and err["rms_rpm"] < 20.0),  # not numpy's bool (JSON)
        "note": f"RMS {err['rms_rpm']:.1f} rpm, the driver's latency p99 "
        f"{float(plant.get('latency_p99_ms', 'nan')):.1f} ms; {why}",
    }


#: The groupings where the controller's process is not the plant's: in the single grouping
#: killing the controller's process kills the engine interface (the plant and its driver) too,
#: and what stands between the engine and an open plate then is the hardware's own watchdog.
APART = tuple(
    g
    for g in registry.GROUPINGS
    if not any(
        {"engine_plant", "speed_surface"} <= set(members)
        for _, members in registry.process_groups(g, registry.node_names())
    )
)
CASES = [
    Case(
        "nan_speed",
        "NaN speed: actuator safe within 3 periods, no crash",
        True,
        sensor_fault("nan_speed", True),
    ),
    Case(
        "pressure_out_of_range",
        "3 bar manifold pressure: safe within 3 periods",
        True,
        sensor_fault("pressure_out_of_range", True),
    ),
    Case(
        "bad_parameter",
        "lambda1 = -10: node refuses to start (exit 2) with the reason",
        True,
        bad_parameter,
    ),
    Case(
        "bad_map",
        "non-monotonic, NaN torque map: refused before start, one line each",
        True,
        bad_map,
    ),
    Case(
        "stale_sensors",
        "sensors silent 0.5 s (real time): watchdog safe within 3 periods",
        False,
        sensor_fault("stale_sensors", False),
    ),
    Case(
        "out_of_order_stamps",
        "repeated sensor stamps (real time): dropped, safe within 3 periods",
        False,
        sensor_fault("out_of_order_stamps", False),
    ),
    Case(
        "kill_speed_surface",
        "SIGKILL speed_surface's process: safe within 3 periods, run fails loudly",
        False,
        kill_node("speed_surface"),
        groupings=APART,
    ),
    Case(
        "kill_manifold_surface",
        "SIGKILL the actuator's process: driver's limp-home within 3 periods",
        False,
        kill_node("manifold_surface"),
        groupings=APART,
    ),
    Case(
        "lose_adaptation",
        "SIGKILL the adaptation's process: WARN, the controllers go on with the last estimates",
        False,
        lose_adaptation,
        groupings=("isolated",),
    ),
    Case(
        "recorder_sigterm",
        "recorder SIGTERM mid-run: a complete, readable bag",
        True,
        recorder_stop(signal.SIGTERM),
    ),
    Case(
        "recorder_sigkill",
        "recorder SIGKILL, 1 s files: closed files and the flushed tail readable, loss <= 1 s",
        False,
        recorder_stop(signal.SIGKILL),
    ),
    Case(
        "cpu_load",
        "two cores kept busy (real time, 10 s): no trip, tracking as usual",
        False,
        cpu_load,
    ),
]


#: A failed case is run again (at most :data:`RERUNS` times) if, during its run, some CPU of the
#: machine was taken away by the hypervisor for at least the watchdog's timeout (3 periods,
#: 36 ms, the kernel's "steal" time): a simulated engine or controller that the machine
#: stopped that long is a fault of the test rig, not a result.  Every rerun is said in the row.
STEAL_RERUN_MS = 36.0
RERUNS = 3


def with_reruns(run, passed, say, rig_failure=None):
    """``run()`` (a case's row), again while it fails (``passed(row)`` false) after a CPU lost
    at least :data:`STEAL_RERUN_MS` to the hypervisor, or where ``rig_failure(row)`` says why
    the rig did not test the case (an attacker that never reached the graph), at most
    :data:`RERUNS` times; ``say(row, notes)`` adds the reruns.

    A row that failed in every run, each beside such a loss, says so for its last run too and
    carries ``"host_stole_every_run": True``: the rig could not measure the case then (the test
    suite skips such a row, with its notes, rather than counting it as the code's failure).
    A row the rig failed in every run stays a failure."""
    notes, stolen = [], []
    for attempt in range(RERUNS + 1):
        host = HostSteal()
        row = run()
        lost = host.most_ms()
        if passed(row):
            break
        stole = lost >= STEAL_RERUN_MS
        rig = "" if stole or rig_failure is None else rig_failure(row)
        if not stole and not rig:
            break
        stolen.append(stole)
        why = f"while a CPU lost {lost:.0f} ms to the hypervisor" if stole else f"untested: {rig}"
        notes.append(f"run {attempt + 1} failed {why}")
    else:
        if all(stolen):
            row = {**row, "host_stole_every_run": True}
    return say(row, notes) if notes else row


def host_stolen_failures(rows) -> list:
    """The failed rows whose every run lost a CPU to the hypervisor (:func:`with_reruns`), or []
    if any row failed otherwise: the cases the machine kept the rig from measuring."""
    failed = [r for r in rows if not r["pass"]]
    if not failed or not all(r.get("host_stole_every_run") for r in failed):
        return []
    return failed


def run_campaign(
    names=None,
    fast=False,
    out: Path | None = None,
    progress=True,
    grouping=registry.DEFAULT_GROUPING,
    realtime: bool | None = None,
) -> list[dict]:
    """Run the cases; one row each.

    ``realtime``: real-time cases with the realtime option (as deployed); None:
    where this machine lets a process run under SCHED_FIFO (:func:`rt.available`).
    """
    if realtime is None:
        realtime = rt.available()
    cases = [
        c
        for c in CASES
        if (not names or c.name in names)
        and (not fast or c.fast)
        and (c.groupings is None or grouping in c.groupings)
    ]
    base = Path(out) if out else Path(tempfile.mkdtemp(prefix="faults_"))
    rows = []
    for case in cases:
        if progress:
            print(f"fault case {case.name} ({grouping}) ...", flush=True)

        def once(case=case):
            try:
                return case.run(fresh_folder(base / case.name), grouping, realtime=realtime)
            except Exception as exc:  # noqa: BLE001 - a crashing case is a failing row
                return {
                    "safe_cmd_ms": math.nan,
                    "closed_ms": math.nan,
                    "armed": False,
                    "data_lost": "-",
                    "pass": False,
                    "note": f"{type(exc).__name__}: {exc}"[:120],
                }

        row = with_reruns(
            once,
            lambda r: bool(r["pass"]),
            lambda r, notes: {**r, "note": "; ".join([*notes, r["note"]])},
        )
        rows.append(
            {
                "case": case.name,
                "expected": case.expected,
                "grouping": grouping,
                **row,
                "result": "pass" if row["pass"] else "FAIL",
            }
        )
    return rows


COLUMNS = [
    ("case", "case"),
    ("grouping", "grouping"),
    ("expected", "expected"),
    ("safe_cmd_ms", "to safe cmd [ms]"),
    ("closed_ms", "to closed [ms]"),
    ("data_lost", "data lost"),
    ("result", "result"),
    ("note", "note"),
]


def markdown(rows, columns=COLUMNS) -> str:
    """A campaign's table in markdown (for the README): floats to 0.1, NaN as '-'."""

    def cell(v):
        if isinstance(v, float):
            return "-" if math.isnan(v) else f"{v:.1f}"
        return str(v)

    return markdown_table(
        [h for _, h in columns], [[cell(r.get(key, "")) for key, _ in columns] for r in rows]
    )


def campaign_parser(description: str, subject: str) -> argparse.ArgumentParser:
    """The options both campaigns take (``subject``: what the realtime option applies to)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--fast", action="store_true")
    parser.add_argument("--cases", nargs="*")
    parser.add_argument("--out", type=Path)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--markdown", type=Path)
    parser.add_argument(
        "--realtime",
        choices=("auto", "on", "off"),
        default="auto",
        help=f"{subject} with the realtime option (auto: where SCHED_FIFO is allowed)",
    )
    return parser


def chosen_realtime(args) -> bool:
    """``--realtime`` as a decision (auto: :func:`rt.available`)."""
    return {"auto": rt.available, "on": lambda: True, "off": lambda: False}[args.realtime]()


def report_campaign(args, rows, heading: str, columns, realtime: bool) -> int:
    """Print the table, write ``--json`` / ``--markdown``; exit status 1 if a case failed."""
    print(heading)
    print(table(rows, columns))
    for path, text in (
        (args.json, json.dumps({"realtime": realtime, "rows": rows}, indent=2, default=str)),
        (args.markdown, heading + "\n\n" + markdown(rows, columns)),
    ):
        if path:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text + "\n")
    return 0 if all(r["pass"] for r in rows) else 1


def main(argv=None) -> int:
    """Command line: run the campaign, print its table; exit 1 if any case failed."""
    parser = campaign_parser(__doc__.splitlines()[0], "real-time cases")
    parser.add_argument(
        "--grouping",
        nargs="*",
        default=[registry.DEFAULT_GROUPING],
        choices=tuple(registry.GROUPINGS),
    )
    args = parser.parse_args(argv)
    realtime = chosen_realtime(args)
    rows = []
    for grouping in args.grouping:
        rows += run_campaign(
            args.cases,
            args.fast,
            args.out and args.out / grouping,
            grouping=grouping,
            realtime=realtime,
        )
    heading = f"Real-time cases with the realtime option {'on' if realtime else 'off'}."
    return report_campaign(args, rows, heading, COLUMNS, realtime)


if __name__ == "__main__":
    sys.exit(main())
