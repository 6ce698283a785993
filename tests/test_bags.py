"""Bags: metrics on known arrays, reading and writing, replay, re-run, figures, cross-checks."""
import math
import shutil
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from throttle_bags.analysis import bag_arrays, run_metrics
from throttle_bags.bagio import BagWriter
from throttle_bags.offline_bag import write_offline_bag
from throttle_bags.paper import generate
from throttle_bags.play import BagPlayer
from throttle_bags.reader import read_bag
from throttle_bags.rerun import rerun
from throttle_core import metrics as m
from throttle_core.simulator import load_scenario, simulate
from throttle_nodes import interfaces as itf

from rosutil import Ros

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "bags" / "reference"
REF_OVERRIDES = {"engine_plant": {"duration_s": 2.0}}


# --------------------------------------------------------------- metrics
def test_tracking_error_of_a_known_sine():
    """An error A*sin(2*pi*t) has RMS A/sqrt(2), peak A and mean 0 over whole periods."""
    t = np.arange(0.0, 5.0, 0.001)
    amplitude_rad_s = 10.0 * math.pi / 30.0        # 10 rpm
    err = m.tracking_error(t, 300.0 + amplitude_rad_s * np.sin(2 * np.pi * t), np.full_like(t, 300.0),
                           settle=1.0)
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
def test_reference_bag_reads_as_the_offline_run():
    """The committed reference bag (2 s of Fig. 11 through the graph) equals the offline run."""
    data = read_bag(REFERENCE / "bag")
    arrays = bag_arrays(data)
    assert arrays["t"].size == 167
    np.testing.assert_array_equal(np.diff(data["engine/ground_truth"].stamp_ns), 12_000_000)
    offline = simulate(load_scenario("fig11_experiment_3hz", overrides=REF_OVERRIDES))
    for name in ("speed", "s1", "plate_cmd", "mass_des"):
        np.testing.assert_allclose(arrays[name], offline[name][:, 0], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_write_read_round_trip(tmp_path, storage):
    """Messages written with BagWriter come back with equal values, stamps and receive times."""
    path = tmp_path / "bag"
    values = np.random.default_rng(0).normal(size=(50, 3))
    with BagWriter(path, storage) as bag:
        for k, row in enumerate(values):
            stamp = k * 12_000_000
            bag.write("/throttle/x/state", stamp + 7, itf.signals(stamp, ("a_kg", "b_s", "c_nm"), row))
    data = read_bag(path)
    sig = data["x/state"]
    np.testing.assert_array_equal(sig.stamp_ns, np.arange(50) * 12_000_000)
    np.testing.assert_array_equal(sig.receive_ns, np.arange(50) * 12_000_000 + 7)
    np.testing.assert_array_equal(np.c_[sig["a_kg"], sig["b_s"], sig["c_nm"]], values)


def test_split_bag_reads_as_one(tmp_path):
    """A bag split into parts every 0.5 s reads back as one run with nothing lost."""
    with BagWriter(tmp_path / "bag", split_ns=500_000_000) as bag:
        for k in range(200):
            bag.write("/throttle/y", k * 12_000_000, itf.signals(k * 12_000_000, ("v",), [k]))
    assert len(list((tmp_path / "bag").glob("part_*"))) == 5       # 2.4 s / 0.5 s
    sig = read_bag(tmp_path / "bag")["y"]
    np.testing.assert_array_equal(sig["v"], np.arange(200))


def test_offline_run_as_bag_gives_the_same_metrics(tmp_path):
    """The offline simulator's run written as a graph bag gives the metrics of the run itself."""
    scenario = load_scenario("fig09_experiment_1hz", overrides={"engine_plant": {"duration_s": 2.0}})
    out = simulate(scenario)
    write_offline_bag(out, tmp_path / "bag")
    from_bag = run_metrics(bag_arrays(read_bag(tmp_path / "bag")), scenario)
    direct = run_metrics({k: (v[:, 0] if v.ndim == 2 else v) for k, v in out.items()}, scenario)
    assert from_bag["tracking"] == pytest.approx(direct["tracking"], abs=1e-12)
    assert from_bag["s1"] == pytest.approx(direct["s1"], abs=1e-12)


def test_independent_mcap_reader_decodes_the_bag():
    """The mcap + mcap-ros2-support packages read the graph's MCAP: same speeds as rosbags."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    speeds = []
    with open(REFERENCE / "bag" / "bag.mcap", "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, decoded in reader.iter_decoded_messages(
                topics=["/throttle/engine/ground_truth"]):
            speeds.append(decoded.position[list(decoded.name).index("speed_rad_s")])
    ours = read_bag(REFERENCE / "bag")["engine/ground_truth"]["speed_rad_s"]
    np.testing.assert_array_equal(np.array(speeds), ours)


# ---------------------------------------------------------------- replay
def test_replay_publishes_values_and_clock_with_timing():
    """Played at 4x with /clock: every ground-truth message arrives unchanged, /clock carries the
    bag's times, and the 2 s bag takes at least 0.5 s (2/4) of wall time: the pacing holds."""
    ros = Ros()
    try:
        got, clocks = [], []
        ros.node.create_subscription(JointState, "/throttle/" + itf.GROUND_TRUTH, got.append, itf.DATA_QOS)
        ros.node.create_subscription(Clock, "/clock", clocks.append, 100)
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
    np.testing.assert_array_equal([itf.read_signals(g)["speed_rad_s"] for g in got], recorded["speed_rad_s"])
    bag_times = read_bag(REFERENCE / "bag")["engine/speed"].receive_ns
    clock_ns = {itf.stamp_to_ns(c.clock) for c in clocks}
    assert set(bag_times.tolist()) <= clock_ns | {0}
    assert elapsed >= (bag_times[-1] - bag_times[0]) * 1e-9 / 4.0 * 0.95


# ------------------------------------------------------------------ re-run
def test_rerun_same_tuning_reproduces_new_tuning_changes_the_law(tmp_path):
    """Re-running speed_surface with the recorded parameters gives the recorded outputs exactly;
    with lambda1 = 5 the gain recovered from eq (9)'s terms is 5."""
    same = read_bag(rerun(REFERENCE, "speed_surface", tmp_path / "same"))
    new = read_bag(rerun(REFERENCE, "speed_surface", tmp_path / "new", {"lambda1": 5}))
    rec = read_bag(REFERENCE / "bag")[itf.SPEED_STATE]
    for field, values in rec.fields.items():
        np.testing.assert_array_equal(same[itf.SPEED_STATE][field], values, err_msg=field)
    st = new[itf.SPEED_STATE]
    ok = np.abs(st["s1_rad_s"]) > 0.05
    gain = (0.35 * st["accel_used_rad_s2"] + 67.7 - st["torque_des_nm"])[ok] / (0.35 * st["s1_rad_s"][ok])
    np.testing.assert_allclose(gain, 5.0, rtol=1e-9)
    assert np.array_equal(st["s1_rad_s"], rec["s1_rad_s"])    # open loop: same inputs, same S1


def test_rerun_rejects_a_bad_tuning(tmp_path):
    with pytest.raises(ValueError, match="out of range"):
        rerun(REFERENCE, "speed_surface", tmp_path / "bad", {"lambda1": -2.0})


# ---------------------------------------------------------------- figures
def test_figure_command_on_one_scenario(tmp_path):
    """The figure command, run on Fig. 9 through the graph, writes the PNG, the report and metrics
    that agree with the offline simulator (same seed) to 1e-6 rpm."""
    result = generate(tmp_path, ["fig09_experiment_1hz"])
    png = tmp_path / "fig09.png"
    assert png.is_file() and png.stat().st_size > 20_000
    assert "fig09_experiment_1hz" in (tmp_path / "report.md").read_text()
    graph = result["rows"][0]["metrics"]["tracking"]
    scenario = load_scenario("fig09_experiment_1hz")
    off = simulate(scenario, record=("speed", "speed_des"))
    expected = m.tracking_error(off["t"], off["speed"][:, 0], off["speed_des"][:, 0], 1.0)
    assert graph["rms_rpm"] == pytest.approx(float(expected["rms_rpm"]), abs=1e-6)
    assert graph["peak_rpm"] == pytest.approx(float(expected["peak_rpm"]), abs=1e-6)
