"""Bags: metrics on known arrays, reading and writing, replay, re-run, figures, cross-checks."""

import math
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rosgraph_msgs.msg import Clock

import yaml

from throttle_bags.analysis import run_metrics, samples_published
from throttle_bags.bagio import BagWriter
from throttle_bags.offline_bag import write_offline_bag
from throttle_bags.play import BagPlayer
from throttle_bags.reader import Signals, aligned, read_bag
from throttle_bags.rerun import rerun
from throttle_bringup.paper import generate
from throttle_core import metrics as m
from throttle_core.config import load_scenario
from throttle_core.simulator import simulate
from throttle_nodes import interfaces as itf

from rosutil import Ros

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "bags" / "reference"
REF_OVERRIDES = {"engine_plant": {"duration_s": 2.0}}


# --------------------------------------------------------------- metrics
def test_tracking_error_of_a_known_sine():
    """An error A*sin(2*pi*t) has RMS A/sqrt(2), peak A and mean 0 over whole periods."""
    t = np.arange(0.0, 5.0, 0.001)
    amplitude_rad_s = 10.0 * math.pi / 30.0  # 10 rpm
    err = m.tracking_error(
        t, 300.0 + amplitude_rad_s * np.sin(2 * np.pi * t), np.full_like(t, 300.0), settle=1.0
    )
    assert err["rms_rpm"] == pytest.approx(10.0 / math.sqrt(2), rel=1e-3)
    assert err["peak_rpm"] == pytest.approx(10.0, rel=1e-4)
    assert err["mean_rpm"] == pytest.approx(0.0, abs=1e-3)


def test_convergence_time_of_an_exponential():
    """est = truth*(1 + 0.5*exp(-t/tau)) enters the 5 % band at t = tau*ln(10) and stays."""
    t = np.arange(0.0, 10.0, 0.001)
    est = 1.5 * (1 + 0.5 * np.exp(-t / 0.8))
    conv = m.convergence(t, est, 1.5, band=0.05)
    assert conv["time_s"] == pytest.approx(0.8 * math.log(10.0), abs=2e-3)
    assert m.convergence(t, np.full_like(t, 2.0), 1.5)["time_s"] == math.inf


def test_decay_rate_activity_and_latency():
    """decay_rate of exp(-7t) is 7; a 1 Hz triangle of +/-10 deg travels 40 deg a second."""
    t = np.arange(0.0, 1.0, 0.001)
    assert m.decay_rate(t, 3.0 * np.exp(-7.0 * t), 0.1, 0.9) == pytest.approx(7.0, rel=1e-9)
    t = np.arange(0.0, 4.0001, 0.001)
    tri = np.radians(10.0) * (2 / np.pi) * np.arcsin(np.sin(2 * np.pi * t))
    act = m.throttle_activity(t, tri, settle=1.0)
    assert act["mean_rate_deg_s"] == pytest.approx(40.0, rel=1e-3)
    lat = m.latency_stats(np.r_[np.full(98, 0.002), 0.004, 0.010])
    assert lat["median_ms"] == pytest.approx(2.0) and lat["max_ms"] == pytest.approx(10.0)


# ---------------------------------------------------------- bag reading
def _estimates(k):
    return {"ct_hat": 1.0 + k, "max_hat_kg_s": 0.18 * k, "mean_flow_in_des_kg_s": -k}


def _write(bag, k, receive=None):
    codec = itf.codec("adaptation/estimates")
    stamp = k * 12_000_000
    bag.write(
        "/throttle/adaptation/estimates",
        stamp if receive is None else receive,
        codec.encode(stamp, _estimates(k)),
    )


def test_reference_bag_reads_as_the_offline_run():
    """The committed reference bag (2 s of Fig. 11 on the test stand, graph) is the offline run:
    the engine's truth and the throttle commands exactly, the speed surface's state to within
    4 units in the last place.  numpy's float64 sin and cos take another code path on a CPU
    with AVX-512 (X86_V4) than on one without: on a CPU other than the recording one the
    reference sine can differ by 1-2 ulp (seen), and the state fields copied from it; the
    stepper's quantised commands absorb it, so nothing downstream moves.  Graph and offline
    run on one machine are compared bit for bit in ``test_graph.py``."""
    data = read_bag(REFERENCE / "bag")
    run = aligned(data)
    assert run.t.size == 167
    np.testing.assert_array_equal(np.diff(data["engine/ground_truth"].stamp_ns), 12_000_000)
    offline = simulate(load_scenario("fig11_experiment_3hz", overrides=REF_OVERRIDES))
    for topic in ("engine/ground_truth", "speed_surface/state", "throttle/command"):
        for name, values in offline[topic].items():
            if topic == "speed_surface/state":
                np.testing.assert_array_max_ulp(run[topic][name], values, maxulp=4)
            else:
                np.testing.assert_array_equal(run[topic][name], values, err_msg=f"{topic} {name}")


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_write_read_round_trip(tmp_path, storage):
    """Messages written with BagWriter come back with equal values, stamps and receive times."""
    path = tmp_path / "bag"
    with BagWriter(path, storage) as bag:
        for k in range(50):
            _write(bag, k, receive=k * 12_000_000 + 7)
    sig = read_bag(path)["adaptation/estimates"]
    np.testing.assert_array_equal(sig.stamp_ns, np.arange(50) * 12_000_000)
    np.testing.assert_array_equal(sig.receive_ns, np.arange(50) * 12_000_000 + 7)
    np.testing.assert_array_equal(sig["ct_hat"], 1.0 + np.arange(50))


def test_split_bag_is_one_rosbag2_folder(tmp_path):
    """Split every 0.5 s: one folder, bag_0..bag_4.mcap, one metadata.yaml listing all five with
    their counts, read back as one run.  A file takes the samples less than 0.5 s after its
    first: 42 of 12 ms (the 43rd is 504 ms after), so 200 = 4*42 + 32."""
    path = tmp_path / "bag"
    with BagWriter(path, split_ns=500_000_000) as bag:
        for k in range(200):
            _write(bag, k)
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["relative_file_paths"] == [f"bag_{i}.mcap" for i in range(5)]
    assert [f["message_count"] for f in meta["files"]] == [42, 42, 42, 42, 32]
    assert meta["message_count"] == 200
    assert sorted(p.name for p in path.iterdir()) == sorted(
        meta["relative_file_paths"] + ["metadata.yaml"]
    )
    np.testing.assert_array_equal(
        read_bag(path)["adaptation/estimates"]["ct_hat"], 1.0 + np.arange(200)
    )


def test_a_killed_writer_leaves_closed_files_listed_and_the_open_one_recoverable(tmp_path):
    """Abandoned mid-file (as a SIGKILL leaves it): metadata.yaml lists the closed files; the reader
    recovers the open file up to its last flush (1 s of message time), so at most 1 s is lost.

    Split 2 s, flush 1 s, 500 samples of 12 ms = 6 s: files 0-1 closed (4 s, 334 samples), the
    third open with 166 samples, of which those up to the flush at 5.004 s (84) are on disk.
    """
    path = tmp_path / "bag"
    bag = BagWriter(path, split_ns=2_000_000_000, flush_ns=1_000_000_000)
    for k in range(500):
        _write(bag, k)
    bag._file.stream.flush()  # what the OS has of the open file; no close, no summary
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["relative_file_paths"] == ["bag_0.mcap", "bag_1.mcap"]
    recovered = read_bag(path)["adaptation/estimates"]
    lost = 500 - len(recovered)
    assert 0 <= lost <= int(1.0 / 0.012) + 1
    np.testing.assert_array_equal(recovered["ct_hat"], 1.0 + np.arange(len(recovered)))


def test_offline_run_as_bag_gives_the_same_metrics(tmp_path):
    """The offline simulator's run written as a graph bag gives the metrics of the run itself."""
    scenario = load_scenario(
        "fig09_experiment_1hz", overrides={"engine_plant": {"duration_s": 2.0}}
    )
    out = simulate(scenario)
    write_offline_bag(out, tmp_path / "bag")
    from_bag = run_metrics(aligned(read_bag(tmp_path / "bag"), scenario), scenario)
    direct = run_metrics(out, scenario)
    assert from_bag["tracking"] == pytest.approx(direct["tracking"], abs=1e-12)
    assert from_bag["s1"] == pytest.approx(direct["s1"], abs=1e-12)


def test_independent_mcap_reader_decodes_the_bag():
    """The mcap + mcap-ros2-support packages read the graph's MCAP: same speeds as rosbags."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    speeds = []
    with open(REFERENCE / "bag" / "bag_0.mcap", "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, _channel, _message, decoded in reader.iter_decoded_messages(
            topics=["/throttle/engine/ground_truth"]
        ):
            speeds.append(decoded.position[list(decoded.name).index("speed_rad_s")])
    ours = read_bag(REFERENCE / "bag")["engine/ground_truth"]["speed_rad_s"]
    np.testing.assert_array_equal(np.array(speeds), ours)


# ---------------------------------------------------------------- replay
def test_replay_publishes_values_and_clock_with_timing():
    """Played at 4x with /clock: every ground-truth message arrives unchanged, /clock carries the
    bag's times, and the 2 s bag takes at least 0.5 s (2/4) of wall time: the pacing holds."""
    ros = Ros()
    codec = itf.codec("engine/ground_truth")
    try:
        got, clocks = [], []
        ros.node.create_subscription(
            codec.msg_class,
            "/throttle/engine/ground_truth",
            lambda m: got.append(codec.decode(m)[1]),
            1000,
        )
        ros.node.create_subscription(Clock, "/clock", clocks.append, 1000)
        player_node = ros.add(rclpy.create_node("player", context=ros.context))
        player = BagPlayer(player_node, REFERENCE / "bag", rate=4.0, clock=True)
        start = time.monotonic()
        player.play(spin=lambda: ros.executor.spin_once(timeout_sec=0))
        elapsed = time.monotonic() - start
        ros.spin_until(lambda: len(got) >= 167, timeout=5.0)
    finally:
        ros.close()
    recorded = read_bag(REFERENCE / "bag")["engine/ground_truth"]
    assert len(got) == 167
    np.testing.assert_array_equal([g["speed_rad_s"] for g in got], recorded["speed_rad_s"])
    bag_times = recorded.receive_ns
    clock_ns = {itf.stamp_to_ns(c.clock) for c in clocks}
    assert set(bag_times.tolist()) <= clock_ns
    assert elapsed >= (bag_times[-1] - bag_times[0]) * 1e-9 / 4.0 * 0.95


# ------------------------------------------------------------------ re-run
def test_rerun_same_tuning_reproduces_new_tuning_changes_the_law(tmp_path):
    """Re-running speed_surface with the recorded parameters gives the recorded outputs exactly;
    with lambda1 = 5 the gain recovered from eq (9)'s terms is 5."""
    same = read_bag(rerun(REFERENCE, "speed_surface", tmp_path / "same"))
    new = read_bag(rerun(REFERENCE, "speed_surface", tmp_path / "new", {"lambda1": 5}))
    rec = read_bag(REFERENCE / "bag")["speed_surface/state"]
    for field, values in rec.fields.items():
        np.testing.assert_array_equal(same["speed_surface/state"][field], values, err_msg=field)
    st = new["speed_surface/state"]
    ok = np.abs(st["s1_rad_s"]) > 0.05
    gain = (0.35 * st["accel_used_rad_s2"] + 67.7 - st["torque_des_nm"])[ok] / (
        0.35 * st["s1_rad_s"][ok]
    )
    np.testing.assert_allclose(gain, 5.0, rtol=1e-9)
    assert np.array_equal(st["s1_rad_s"], rec["s1_rad_s"])  # open loop: same inputs, same S1


def test_rerun_of_the_managed_actuator_reproduces_the_commands(tmp_path):
    """The manifold surface (a lifecycle node, brought up by rerun) re-issues the recorded
    commands."""
    same = read_bag(rerun(REFERENCE, "manifold_surface", tmp_path / "m"))
    rec = read_bag(REFERENCE / "bag")["throttle/command"]
    np.testing.assert_array_equal(same["throttle/command"]["plate_rad"], rec["plate_rad"])


def test_rerun_rejects_a_bad_tuning(tmp_path):
    """lambda1 = -2 is refused before any ROS work, with the reason."""
    with pytest.raises(ValueError, match="out of range"):
        rerun(REFERENCE, "speed_surface", tmp_path / "bad", {"lambda1": -2.0})


# ---------------------------------------------------------------- figures
def test_figure_command_on_one_scenario(tmp_path):
    """The figure command, run on Fig. 9 through the graph, writes the PNG, the report and metrics
    that equal the offline simulator's (same seed, same cores)."""
    result = generate(tmp_path, ["fig09_experiment_1hz"])
    png = tmp_path / "fig09.png"
    assert png.is_file() and png.stat().st_size > 20_000
    assert "fig09_experiment_1hz" in (tmp_path / "report.md").read_text()
    graph = result["rows"][0]["metrics"]["tracking"]
    scenario = load_scenario("fig09_experiment_1hz")
    off = simulate(scenario)
    expected = m.tracking_error(off.t, off.speed, off.speed_des, 1.0)
    assert graph["rms_rpm"] == pytest.approx(float(expected["rms_rpm"]), abs=1e-9)
    assert graph["peak_rpm"] == pytest.approx(float(expected["peak_rpm"]), abs=1e-9)


def test_samples_published_as_far_as_the_bag_can_tell():
    """A bag that holds fewer samples than the plant published lost some.  In lock-step
    (``/clock`` recorded) sample k is stamped k h, so with samples 0..9 and 50..99 recorded
    (h = 12 ms) the plant published at least 100 (the last k, 99, plus one), whatever its
    report says; its own count in its last /diagnostics report (here 120) is a bound too; in
    real time, where stamps are the wall clock and a stalled graph skips samples rather than
    losing them, only the report and the count recorded (60) are."""
    h_ns = 12_000_000
    stamps = np.concatenate([np.arange(10), np.arange(50, 100)]) * h_ns
    truth = Signals("sensor_msgs/msg/JointState", stamps, stamps)
    clock = Signals("rosgraph_msgs/msg/Clock", stamps, stamps)
    diagnostics = Signals(
        "diagnostic_msgs/msg/DiagnosticArray",
        np.array([0]),
        np.array([0]),
        statuses=[(0, "/throttle/engine_plant", 0, "running", {"sample": "20"})],
    )
    lockstep = {"engine/ground_truth": truth, "/clock": clock, "/diagnostics": diagnostics}
    assert samples_published(lockstep, 0.012) == 100
    diagnostics.statuses.append((1, "/throttle/engine_plant", 0, "done", {"sample": "120"}))
    assert samples_published(lockstep, 0.012) == 120
    realtime = {"engine/ground_truth": truth, "/diagnostics": Signals("d", stamps[:0], stamps[:0])}
    assert samples_published(realtime, 0.012) == 60


def test_metrics_of_a_run_with_nothing_after_the_settle_time_are_nan():
    """A bag that lost all but the run's first 0.5 s (settle 1 s) has no tracking error to
    give: NaN, for one engine and per draw, not a crash of the analysis."""
    t = np.arange(42) * 0.012  # 0 .. 0.49 s
    speed = np.full(42, 314.0)
    one = m.tracking_error(t, speed, speed + 1.0, settle=1.0)
    assert all(math.isnan(v) for v in one.values())
    draws = m.tracking_error(t, np.tile(speed, (3, 1)).T, np.tile(speed, (3, 1)).T, settle=1.0)
    assert draws["rms_rpm"].shape == (3,) and np.isnan(draws["rms_rpm"]).all()
    assert math.isnan(m.surface_stats(t, speed, settle=1.0)["peak"])
