"""The benchmark command on a tiny configuration: its numbers are the physics', not just numbers."""

import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    result = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "run_all.py"), "--tiny", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    return json.loads((out / "benchmarks.json").read_text()), out


def test_accuracy_rows_follow_the_delay_argument(tiny):
    """2 s at 3 Hz on the test-stand engine, side by side on one seed.

    Without advance the law lags by the ~70 ms loop delay: an error of the
    order of the sine's A*Omega*t_d = 100 rpm * 18.8 * 0.07 = 130 rpm (measured
    above 100 rpm RMS), more than 5 x the preview law's.  The robust additions
    take out the inertia error (0.03 kg m^2 * 197 rad/s^2 = 5.9 N m) the paper's
    law leaves: lower RMS than the paper's law.  The fair PI follows 3 Hz on
    its feedforward alone (its crossover is a few rad/s behind the delay): at
    least twice the robust sliding controller's RMS in this 2 s run (3 x over
    10 s runs, once the estimates have settled: tests/test_control.py).
    """
    data, _ = tiny
    rows = {(r["scenario"], r["controller"]): r for r in data["accuracy"]}
    paper = rows[("3 Hz sine", "sliding, paper laws, preview")]
    none = rows[("3 Hz sine", "sliding, paper laws, no advance")]
    robust = rows[("3 Hz sine", "sliding + robust additions")]
    pi = rows[("3 Hz sine", "PI, fair (feedforward)")]
    assert none["rms_rpm"] > 100.0 and none["rms_rpm"] > 5 * paper["rms_rpm"]
    assert robust["rms_rpm"] < paper["rms_rpm"]
    assert pi["rms_rpm"] >= 2.0 * robust["rms_rpm"]


def test_offline_speed_is_measured_side_by_side(tiny):
    """The scalar run is several times faster than the same run on numpy (one draw): numpy's
    per-call overhead dominates one engine; a batch of 20 beats one scalar run per draw-second."""
    data, _ = tiny
    o = data["offline"]
    assert o["scalar_over_numpy"] > 2.0
    assert o["batch_over_scalar"] > 1.0


def test_graph_rows_ran_the_graph(tiny):
    """The real-time run sampled at 83.3 Hz (12 ms): 3 s / 12 ms = 250 samples, no latched trip, the
    engine never stalled (a plant paused by the machine may cost a hold, counted, not a trip); the
    lock-step run finished.  The plant's timer skips the ticks a stopped machine missed, so a
    rate off by more than 2 % (60 ms lost in 3 s) while the hypervisor took a CPU for at least
    the watchdog's 36 ms is the machine's: skipped with the figures, as the campaigns' tests do
    (``faults.STEAL_RERUN_MS``); off without such a loss, it fails."""
    from throttle_bringup.faults import STEAL_RERUN_MS

    data, out = tiny
    rt = data["graph"]["realtime"]
    assert rt["ok"]
    assert rt["samples"] == 250 and rt["trips"] == 0 and rt["stalled_s"] == 0.0
    assert rt["holds"] == 0 or rt["held_ms"] < 300.0  # a hold ends within recover_within_s
    assert data["graph"]["lockstep"]["ok"]
    assert (out / "benchmarks.md").read_text().startswith("# Benchmarks")
    on_time = rt["rate_hz"] == pytest.approx(1 / 0.012, rel=0.02)
    if not on_time and rt["host_steal_ms"] >= STEAL_RERUN_MS:
        pytest.skip(
            f"rate {rt['rate_hz']:.2f} Hz, longest gap {rt['longest_gap_ms']:.1f} ms, while the "
            f"hypervisor took {rt['host_steal_ms']:.0f} ms of a CPU"
        )
    assert on_time, (rt["rate_hz"], rt["longest_gap_ms"], rt["host_steal_ms"])


def test_robustness_map_tiny_measures_the_inertia_error(tmp_path):
    """The robustness map's tiny form (6 s runs from 3 s, 1 and 3 Hz, the test stand as is and
    with J_e +30 %): at 1 Hz, +30 % inertia (0.455 kg m^2) costs the paper's law an acceleration
    torque error of 0.105 * 66 rad/s^2 = 6.9 N m, about 20 rpm of peak error (measured 23); the
    robust additions identify it and stay under 20 rpm (measured 7), and no worse than the
    paper's law anywhere in the map.  The fair PI is worst at 3 Hz."""
    result = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "robustness.py"), "--tiny"]
        + ["--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    data = json.loads((tmp_path / "robustness.json").read_text())
    cells = {(c["controller"], c["error"], c["frequency_hz"]): c for c in data["cells"]}
    assert len(cells) == 3 * 2 * 2
    heavy = "J_e +30 %"
    assert cells[("paper laws", heavy, 1.0)]["peak_rpm"] > 20.0
    assert cells[("robust additions", heavy, 1.0)]["peak_rpm"] < 20.0
    for (ctl, error, freq), cell in cells.items():
        if ctl == "robust additions":
            assert cell["peak_rpm"] <= cells[("paper laws", error, freq)]["peak_rpm"] * 1.05
    assert cells[("fair PI", "test stand as is", 3.0)]["peak_rpm"] > max(
        cells[(c, "test stand as is", 3.0)]["peak_rpm"] for c in ("paper laws", "robust additions")
    )
    assert (tmp_path / "robustness.png").stat().st_size > 10_000
    # Every tiny cell is within the engine: the most asked, J_e +30 % at 3 Hz, is 0.455 * 10.47 *
    # 18.85 + 67.7 + 0.01 * 314.2 = 160.6 N m against its 254 N m at full throttle.
    assert all(c["feasible"] for c in cells.values())
    assert max(c["torque_asked_nm"] for c in cells.values()) == pytest.approx(160.6, abs=0.1)
    # The markdown: per controller one table, every row as many cells as the heading (model
    # error and two frequencies), a cell bold exactly when its peak is under 20 rpm.
    text = (tmp_path / "robustness.md").read_text()
    assert "\nLong runs: 8 s counted from 3 s" in text
    rows = [
        line.strip("|").split(" | ")
        for line in text.split("\nLong runs:")[0].splitlines()
        if line.startswith("| ") and not line.startswith("| model error")
    ]
    assert len(rows) == 3 * 2 and all(len(r) == 3 for r in rows)
    shown = [cell.strip() for r in rows for cell in r[1:]]
    order = [
        (ctl, e, f)
        for ctl in ("paper laws", "robust additions", "fair PI")
        for e in ("test stand as is", heavy)
        for f in (1.0, 3.0)
    ]
    for text, key in zip(shown, order):
        assert text.startswith("**") == (cells[key]["peak_rpm"] < 20.0), (text, key)
    # The long runs (tiny: J_e +30 % at 3 Hz, 8 s, seed 1): the sine asks the stepper for up to
    # its 900 deg/s, past the test stand's 720, so it loses steps; the monitor slows it after
    # the first loss (at most two steps: floor(0.5 * (10.8 - 8.64) / 0.9) = 1 a sample, read
    # once the count has held), without it they pile up (measured 0.9 against 2.1 deg).
    long = {c["variant"]: c for c in data["long"]}
    assert set(long) == {"robust additions", "without the step-loss monitor"}
    assert long["robust additions"]["gap_deg"] <= 2 * 0.9 + 1e-9
    assert long["without the step-loss monitor"]["gap_deg"] > long["robust additions"]["gap_deg"]


def test_timing_table_sums_what_a_run_must_not_hide():
    """The timing matrix's medians over repeats: rate and latency are medians, while trips,
    holds, never-answered samples and the driver's closed plates are summed (one run's trip is
    the row's).  Two runs: 3 and 5 late (median 4), 0 and 2 never answered (2), the plate
    closed 1 time for 2 periods in the second: the row says "4 of 5000 (2 never)" and
    "1 (2)".  The hypervisor took 20 and 30 ms of a CPU: summed, 50 ms; the longest wait for a
    CPU on the sample's path: 1.6 and 1.0 ms a sample, median 1.3."""
    timing = _graph_timing()
    base = dict(
        grouping="control",
        realtime="off",
        load="idle",
        seconds=60.0,
        rate_hz=83.33,
        jitter_ms=0.4,
        longest_gap_ms=20.0,
        latency_median_ms=3.0,
        latency_p99_ms=6.0,
        latency_max_ms=20.0,
        samples=5000,
        trips=0,
        holds=0,
        held_ms=0.0,
        cpu_percent={},
    )
    runs = [
        {**base, "late": 3, "unanswered": 0, "limp_events": 0, "limp_periods": 0},
        {**base, "late": 5, "unanswered": 2, "limp_events": 1, "limp_periods": 2},
    ]
    runs[0].update(host_steal_ms=20.0, path_wait_ms_per_sample=1.6)
    runs[1].update(host_steal_ms=30.0, path_wait_ms_per_sample=1.0)
    rows = timing._median_rows(runs, ("grouping", "realtime", "load"))
    assert len(rows) == 1 and rows[0]["late"] == 4 and rows[0]["unanswered"] == 2
    text = timing.markdown(
        {"seconds": 60.0, "repeats": 2, "realtime": rows, "lockstep": [], "runs": runs}
    )
    line = next(li for li in text.splitlines() if li.startswith("| control"))
    assert "| 4 of 5000 (2 never) |" in line and "| 1 (2) |" in line
    assert line.endswith("| 1.30 | 50 |")


def test_lock_step_rows_give_the_median_of_the_rounds_and_each_round():
    """Three lock-step rounds of one grouping whose sample loops took 2.0, 5.0 and 2.5 s of the
    10 s scenario (5.00, 2.00 and 4.00 x real time): the row gives the median loop, 2.50 s, its
    4.00 x, and each round's 5.00, 2.00, 4.00 in their order, so a slow minute of the host
    shows as one round, not as the grouping's speed."""
    timing = _graph_timing()
    runs = [
        dict(grouping="isolated", ipc="on", ok=True, simulated_s=10.0, wall_s=w, loop_s=loop)
        for w, loop in ((5.0, 2.0), (9.0, 5.0), (6.0, 2.5))
    ]
    for r in runs:
        r.update(x_real_time_run=10.0 / r["wall_s"], x_real_time_loop=10.0 / r["loop_s"])
        r.update(cpu_ms_per_sample=5.0, x_real_time_cpu_bound=4.8)
    rows = timing._median_rows(runs, ("grouping", "ipc"))
    text = timing.markdown(
        {
            "seconds": 60.0,
            "repeats": 1,
            "lockstep_repeats": 3,
            "realtime": [],
            "lockstep": rows,
            "runs": runs,
        }
    )
    assert "3 round(s)" in text
    line = next(li for li in text.splitlines() if li.startswith("| isolated"))
    assert line == "| isolated | 6.0 | 1.67 | 2.50 | 4.00 | 5.00 | 4.80 | 5.00, 2.00, 4.00 |"


def test_the_cpu_bound_of_a_lock_step_loop():
    """834 samples (10 s at 12 ms) whose processes used 1.2 + 0.9 + 0.9 = 3.0 s of CPU: 3.0 / 834
    = 3.60 ms a sample; on 2 CPUs the loop takes at least 1.5 s, so at most 10 / 1.5 = 6.67 x
    real time (on 1 CPU 3.33 x).  No samples or no CPU time: no figure, not a zero."""
    timing = _graph_timing()
    cpu = {"engine_plant": 1.2, "control": 0.9, "recorder": 0.9}
    two = timing.cpu_bound(cpu, 834, 2, 10.0)
    assert two["cpu_ms_per_sample"] == pytest.approx(3.597, abs=1e-3)
    assert two["x_real_time_cpu_bound"] == pytest.approx(6.667, abs=1e-3)
    assert timing.cpu_bound(cpu, 834, 1, 10.0)["x_real_time_cpu_bound"] == pytest.approx(
        3.333, abs=1e-3
    )
    empty = timing.cpu_bound({}, None, 2, 10.0)
    assert all(v != v for v in empty.values())  # NaN


def test_the_runs_without_the_bus_set_only_parameters_the_nodes_declare():
    """``--ipc off``: ``use_intra_process_comms`` false for every node of the sample's path
    (the plant and the chain; each of them then keeps DDS), and only for nodes whose schema
    declares it: a parameter the recorder does not know stops it at start with no bag (an
    unknown key is a configuration error)."""
    from throttle_core import registry
    from throttle_nodes.local import ROLES

    timing = _graph_timing()
    assert timing.without_ipc(True) == {}
    off = timing.without_ipc(False)
    chain = {n for n, spec in registry.NODES.items() if spec.role in ROLES}
    assert set(off) == chain and "engine_plant" in chain
    assert not {"recorder", "lifecycle_manager"} & chain
    for name, values in off.items():
        declared = {p.name for p in registry.NODES[name].schema.params}
        assert set(values) <= declared, name
    # merged with the run's own overrides node by node: the plant keeps its run length (a
    # plain dict merge of an entry for the plant lost it, and the runs without the bus were
    # 10 s, not 20)
    from throttle_core.config import merge_overrides  # what graph_timing merges them with

    merged = merge_overrides({"engine_plant": {"duration_s": 20.0}}, {"engine_plant": {"x": 1}})
    assert merged == {"engine_plant": {"duration_s": 20.0, "x": 1}}


def _benchmark(name: str):
    """``benchmarks/<name>.py`` as a module (the benchmarks are scripts, not a package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _graph_timing():
    return _benchmark("graph_timing")


def _busy(seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pass


def test_cpu_waits_are_the_time_runnable_without_a_cpu():
    """Three busy processes on one CPU, for T = 1.5 s: a fair scheduler runs each a third of
    the time, so each uses about T/3 = 0.5 s of CPU and waits, runnable, about 2T/3 = 1.0 s
    (what the timing benchmark counts as the scheduler's share of a sample's latency).  The
    bounds leave room for the machine's other work on that CPU, which adds to the waits and
    takes from the CPU time; a sleeping process waits for nothing."""
    import multiprocessing

    from throttle_bringup.run import cpu_seconds, wait_seconds

    cpu = sorted(os.sched_getaffinity(0))[-1]
    ctx = multiprocessing.get_context("fork")
    procs = [ctx.Process(target=_pinned_busy, args=(cpu, 1.5)) for _ in range(3)]
    sleeper = ctx.Process(target=time.sleep, args=(1.5,))
    for p in (*procs, sleeper):
        p.start()
    time.sleep(1.2)
    waits = [wait_seconds(p.pid) for p in procs]
    cpus = [cpu_seconds(p.pid) for p in procs]
    slept = wait_seconds(sleeper.pid)
    for p in (*procs, sleeper):
        p.join()
    # at 1.2 s of the 1.5 (less each child's start): waits ~0.8 s, CPU ~0.4 s each
    assert all(0.5 <= w <= 1.1 for w in waits), (waits, cpus)
    assert all(0.2 <= c <= 0.6 for c in cpus), (waits, cpus)
    assert 0.0 <= slept < 0.05


def _pinned_busy(cpu, seconds):
    os.sched_setaffinity(0, {cpu})
    _busy(seconds)


def test_the_hosts_time_is_read_per_cpu_and_only_grows():
    """The steal time of ``/proc/stat``: one count per CPU of the machine (``cpuN`` lines, not the
    ``cpu`` total), in whole ticks (10 ms at the usual 100 per second), and a counter: a second
    read is never below the first."""
    from throttle_bringup.run import steal_ms

    first = steal_ms()
    time.sleep(0.05)
    second = steal_ms()
    assert len(first) == len(second) == os.cpu_count()
    assert all(b >= a >= 0 for a, b in zip(first, second))
    tick_ms = 1000 / os.sysconf("SC_CLK_TCK")
    assert all(v % tick_ms == 0 for v in first)


def _timeline(reads):
    """A HostSteal whose timeline is ``reads``: the counters [ms per CPU] read every 20 ms from
    t = 0, as its thread would have (no thread, no /proc)."""
    from throttle_bringup.run import HostSteal

    host = HostSteal()
    host.times = [0.02 * k for k in range(len(reads))]
    host.reads = [list(r) for r in reads]
    return host


def test_a_host_stall_is_known_from_the_reads_around_a_window():
    """Reads at 0, 20, 40 and 60 ms of two CPUs' counters (0, 0), (0, 10), (0, 30), (10, 30).
    From 10 to 30 ms the window runs from the read at 0 to the read at 40: the second CPU lost
    30 ms, the most of either.  From 45 to 50 ms: the reads at 40 and 60, the first CPU's 10.
    A window before the first read or after the last has no answer (NaN)."""
    host = _timeline([(0, 0), (0, 10), (0, 30), (10, 30)])
    assert host.most_between(0.01, 0.03) == 30
    assert host.most_between(0.045, 0.05) == 10
    assert math.isnan(host.most_between(-1.0, 0.01)) and math.isnan(host.most_between(0.05, 0.07))


def test_late_commands_are_set_beside_the_host_stalls():
    """Reads every 20 ms over 1 s; the second CPU's counter goes up 30 ms between the reads at
    500 and 520 ms (more than one 10 ms tick for certain: a stall), the first CPU's 10 ms (one
    tick: maybe a sliver) between 300 and 320 ms.  A sample at t asks about the two periods up
    to its deadline, t - 12 ms to t + 12 ms, widened to the reads around them: it meets the
    stall when the read at or before t - 12 ms is at most 500 ms (t < 532 ms) and the read at
    or after t + 12 ms is at least 520 ms (t > 488 ms).  Samples every 12 ms from 105 ms: 67 of
    them up to 897 ms, and 489, 501, 513 and 525 ms meet it: 4 of 67, 5.97 %.  Late commands
    at 301 ms (beside the one tick only) and 501 ms: one in a stall."""
    timing = _graph_timing()
    if timing.HOST_STALL_MS != 20.0:
        pytest.skip("the counter's tick is not 10 ms on this machine")
    reads = []
    for k in range(51):
        t = 0.02 * k
        reads.append((10 if t > 0.31 else 0, 30 if t > 0.51 else 0))
    host = _timeline(reads)
    samples = [0.105 + 0.012 * k for k in range(67)]
    got = timing.host_stalls(host, [0.301, 0.501], samples)
    assert got["late_listed"] == 2 and got["late_in_host_stall"] == 1
    assert got["samples_in_host_stall_pct"] == pytest.approx(100 * 4 / 67)


def test_the_late_samples_are_gathered_from_every_status():
    """Each status of the plant lists only its newest late samples: two statuses listing 1, 2
    and 2, 3, 4 s, the last counting 5 late, give 5 late and the four stamps 1-4 s (the fifth
    fell out of a list); another node's list is not the plant's."""
    from throttle_bags.analysis import late_samples

    statuses = [
        (1.5, "/throttle/engine_plant", 0, "running", {"late": "2", "late_stamps": "1.0 2.0"}),
        (2.5, "/throttle/manifold_surface", 0, "ok", {"late": "9", "late_stamps": "9.0"}),
        (4.5, "/throttle/engine_plant", 0, "running", {"late": "5", "late_stamps": "2.0 3.0 4.0"}),
    ]
    assert late_samples(statuses) == (5, [1.0, 2.0, 3.0, 4.0])


def test_no_steal_counters_no_stall_count():
    """A machine without steal counters has no timeline: the late commands are not set beside
    stalls nobody could see (NaN, not 0 in a stall)."""
    from throttle_bringup.run import HostSteal

    host = HostSteal()
    host.times, host.reads = [], []
    got = _graph_timing().host_stalls(host, [1.0, 2.0], [1.0, 1.5, 2.0])
    assert got["late_listed"] == 2
    assert math.isnan(got["late_in_host_stall"]) and math.isnan(got["samples_in_host_stall_pct"])


def test_the_stall_table_lists_each_run_with_a_late_command():
    """Three runs of one row: 2 late (1 in a stall, 3.0 % of the samples in one), none late,
    and 1 late (none in a stall, 0.5 %).  The stall table lists the two runs with a late
    command, each as measured (not the row's median), and not the run without one."""
    timing = _graph_timing()
    base = dict(grouping="control", realtime="on", load="idle", samples=2500, late_listed=0)
    runs = [
        {**base, "late": 2, "late_listed": 2, "late_in_host_stall": 1},
        {**base, "late": 0, "late_in_host_stall": 0},
        {**base, "late": 1, "late_listed": 1, "late_in_host_stall": 0},
    ]
    runs[0]["samples_in_host_stall_pct"] = 3.0
    runs[1]["samples_in_host_stall_pct"] = 0.0
    runs[2]["samples_in_host_stall_pct"] = 0.5
    text = timing.markdown(
        {"seconds": 30.0, "repeats": 1, "realtime": [], "lockstep": [], "runs": runs}
    )
    rows = [li for li in text.splitlines() if li.startswith("| control")]
    assert rows == [
        "| control | on | idle | 2 | 2 | 1 | 3.0 |",
        "| control | on | idle | 1 | 1 | 0 | 0.5 |",
    ]


def test_harmonics_fit_returns_each_harmonics_phasor():
    """``2 + 3*cos(2 pi 5 t - 0.4) + 0.5*cos(2 pi 10 t + 1)`` sampled every 12 ms for 10 s: the
    fit gives the phasors 3*exp(-0.4j) and 0.5*exp(1j), nothing at the other harmonics, and
    the signal itself (it lies in the fitted space)."""
    from throttle_core.metrics import harmonics

    t = np.arange(0.0, 10.0, 0.012)
    x = 2.0 + 3.0 * np.cos(2 * np.pi * 5 * t - 0.4) + 0.5 * np.cos(2 * np.pi * 10 * t + 1.0)
    fit, phasors = harmonics(t, x, 5.0, 6, settle=1.0)
    assert phasors[0] == pytest.approx(3.0 * np.exp(-0.4j), abs=1e-9)
    assert phasors[1] == pytest.approx(0.5 * np.exp(1.0j), abs=1e-9)
    assert np.abs(phasors[2:]).max() < 1e-9
    assert fit == pytest.approx(x[t >= 1.0], abs=1e-9)


def test_fast_sine_reads_the_plates_waveform_its_rest_and_its_jumps():
    """A command of 30 + 12*sin(2 pi 5 t) deg: its fitted waveform's largest rate is the sampled
    sine's, 12*2*sin(pi*5*0.012)/0.012 = 374.8 deg/s where two samples straddle a crossing
    evenly (within 0.5 %: here the nearest straddle is off centre by under 0.1 rad).  On top,
    +/-0.05 deg alternating every sample (41.7 Hz, no harmonic of 5 Hz up to the sixth): the
    rest's rate is +/-0.1 deg a sample, 8.33 deg/s; and one 15 deg jump, at least 15 - 4.5 deg
    in that sample, more than the 8.64 deg the 720 deg/s pull-out allows, the only sample
    beyond it (the others move 4.6 deg at most).  The speed's gain: a fundamental of 0.6 of
    the reference's, 0.1 rad ahead."""
    fast = _benchmark("fast_sine")
    t = np.arange(0.0, 15.0, 0.012)
    k = np.arange(t.size)
    plate = 30.0 + 12.0 * np.sin(2 * np.pi * 5 * t) + 0.05 * (-1.0) ** k
    got = fast.plate_figures(t, np.radians(plate), 5.0, 5.0)
    assert got["waveform_rate_deg_s"] == pytest.approx(
        12.0 * 2.0 * np.sin(np.pi * 5 * 0.012) / 0.012, rel=5e-3
    )
    assert got["rest_rate_std_deg_s"] == pytest.approx(0.1 / 0.012, rel=1e-3)
    assert got["beyond_pull_out"] == 0
    plate[t >= 10.0] += 15.0
    assert fast.plate_figures(t, np.radians(plate), 5.0, 5.0)["beyond_pull_out"] == 1
    w = 2 * np.pi * 5 * t
    gain = fast.speed_gain(t, 314.0 + 3.0 * np.sin(w + 0.1), 314.0 + 5.0 * np.sin(w), 5.0, 5.0)
    assert abs(gain) == pytest.approx(0.6, rel=1e-6)
    assert np.angle(gain) == pytest.approx(0.1, abs=1e-6)


def test_at_5hz_a_speed_gain_of_nine_tenths_asks_the_plate_for_more_than_pull_out():
    """The README's reading of the 5 Hz +/-50 rpm cell (``make fast-sine``): with the
    controller's inertia at 0.5 kg m^2 by hand and the step loss off, the speed's fundamental
    reaches 0.9 of the reference's or more, and the command's own waveform (no noise) then
    moves faster than the test stand's 720 deg/s pull-out rate; with the model's 0.35 (the
    robust mode as is) the gain stays near 0.6 and that waveform under 500 deg/s (seed 1)."""
    fast = _benchmark("fast_sine")
    high = fast.run_one("inertia 0.5, no step loss", 1)
    assert high["gain"] >= 0.9 and high["waveform_rate_deg_s"] > fast.PULL_OUT_DEG_S
    low = fast.run_one("robust mode as is", 1)
    assert 0.5 < low["gain"] < 0.7 and low["waveform_rate_deg_s"] < 500.0
