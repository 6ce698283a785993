"""Whole-graph tests: the real node processes in lock-step, asserted from the recorded bag."""

import os
import signal
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from throttle_bags.analysis import analyse_run, diagnostics_summary, outcome
from throttle_bags.reader import aligned, read_bag
from throttle_bringup.run import GraphRunner
from throttle_core import registry
from throttle_core.config import load_scenario
from throttle_core.simulator import simulate
from throttle_nodes import interfaces as itf

from rosutil import new_domain

SCENARIO = "fig11_experiment_3hz"
DURATION = 2.0
OVERRIDES = {"engine_plant": {"duration_s": DURATION}}
SAMPLES = int(round(DURATION / 0.012))  # 167 samples of 12 ms


def run_graph(folder, extra=None, domain=None, **kwargs):
    params = {k: dict(v) for k, v in OVERRIDES.items()}
    for node, values in (extra or {}).items():
        params.setdefault(node, {}).update(values)
    runner = GraphRunner(
        SCENARIO,
        out=folder,
        extra_params=params,
        domain=domain if domain is not None else new_domain(),
        **kwargs,
    )
    result = runner.run(timeout_s=180)
    assert result.ok, result.failures
    # the first sample came when every node was ready, not when the plant's start-up timeout
    # gave up on one (a gate that counts what the graph no longer has waits it out every run)
    log = result.plant_log.read_text()
    assert "started before the graph was ready" not in log, log[-800:]
    if runner.lockstep:
        # lock-step is deterministic only if every command came before the plant's timeout
        assert ", 0 without a command in time" in log, log[-500:]
    return read_bag(result.bag)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("graph")
    return {
        "control": run_graph(base / "a"),
        "again": run_graph(base / "b"),
        "isolated": run_graph(base / "c", grouping="isolated"),
    }


def test_every_topic_once_per_sample(runs):
    """Each topic of the sliding graph holds one message per 12 ms sample, stamped k*12 ms."""
    data = runs["control"]
    expected = np.arange(SAMPLES, dtype=np.int64) * 12_000_000
    names = registry.node_names("sliding")
    for topic in registry.TOPICS:
        if topic.startswith("/") or topic == "recorder/progress":
            continue
        if not registry.publishers(topic, names):
            continue
        assert topic in data, f"{topic} not recorded"
        np.testing.assert_array_equal(data[topic].stamp_ns, expected, err_msg=topic)
    # the recorder's pacing reports: every PROGRESS_EVERY-th clock it wrote, i.e. the clocks of
    # samples 9, 19, ... (10 j - 1 for j = 1 .. 16 in 167 samples), each stamped as its clock
    every = registry.PROGRESS_EVERY
    progress = np.arange(every - 1, SAMPLES, every, dtype=np.int64) * 12_000_000
    np.testing.assert_array_equal(data["recorder/progress"].stamp_ns, progress)
    reporters = {s[1].rsplit("/", 1)[-1] for s in data["/diagnostics"].statuses}
    assert set(names) <= reporters
    assert outcome(aligned(data), "sliding")["ok"]


def test_graph_reproduces_offline_simulator_bit_for_bit(runs):
    """Every signal of every topic equals the offline run of the same scenario and seed, exactly.

    The graph's nodes run the very cores the simulator runs, in the same
    order, on the same floats; the messages carry float64 unchanged, the
    temperature's round trip through deg C (300 K -> 26.850000000000023 C ->
    300 K) is exact, and the preview's offsets are whole nanoseconds in both.
    """
    graph = aligned(runs["control"])
    offline = simulate(load_scenario(SCENARIO, overrides=OVERRIDES))
    compared = 0
    for topic, signals in offline.items():
        for name, values in signals.items():
            np.testing.assert_array_equal(graph[topic][name], values, err_msg=f"{topic} {name}")
            compared += 1
    names = registry.node_names("sliding")
    declared = sum(
        len(t.signals) for t in registry.TOPICS.values() if registry.publishers(t.name, names)
    )
    assert compared == declared == 55


def test_graph_is_deterministic(runs):
    """Two lock-step runs record identical values on every sample topic."""
    a, b = aligned(runs["control"]), aligned(runs["again"])
    for topic in a:
        for name in a[topic]:
            np.testing.assert_array_equal(a[topic][name], b[topic][name], err_msg=f"{topic} {name}")


def test_groupings_give_identical_results(runs):
    """One process per node and the composed control chain record the same values, bit for bit."""
    a, b = aligned(runs["control"]), aligned(runs["isolated"])
    for topic in a:
        for name in a[topic]:
            np.testing.assert_array_equal(a[topic][name], b[topic][name], err_msg=f"{topic} {name}")


def test_pi_controller_graph_equals_offline(tmp_path):
    """The PI baseline as a node of the graph (controller pi) reproduces its offline run exactly."""
    data = run_graph(tmp_path / "pi", controller="pi")
    assert "speed_surface/state" not in data and "pi_controller/state" in data
    graph = aligned(data)
    offline = simulate(load_scenario(SCENARIO, overrides=OVERRIDES), controller="pi")
    for topic in ("throttle/command", "pi_controller/state", "engine/ground_truth"):
        for name, values in offline[topic].items():
            np.testing.assert_array_equal(graph[topic][name], values, err_msg=f"{topic} {name}")


def test_live_parameter_change_takes_effect(tmp_path):
    """lambda1 set from 10 to 4 on the running speed_surface: the recorded law switches once.

    The gain in use is recovered from the recorded terms of eq (9):
    ``lambda1 = (J_e*wdot_adv + T_L - T_net_des) / (J_e*S1)``.  The request is
    sent once the parameter service is up and the run has passed 0.5 s (a
    lock-step run may reach that before discovery completes, so the run lasts
    20 s): before the switch every sample uses 10, after it every sample uses 4.
    """
    domain = new_domain()
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node("param_changer", context=context)
    client = AsyncParameterClient(node, "/throttle/speed_surface")
    state = {"sent": False}
    codec = itf.codec("engine/speed")

    def on_speed(msg):
        if (
            not state["sent"]
            and itf.stamp_to_ns(msg.header.stamp) >= 500_000_000
            and client.services_are_ready()
        ):
            state["sent"] = True
            client.set_parameters([Parameter("lambda1", value=4.0)])

    node.create_subscription(
        codec.msg_class, "/throttle/engine/speed", on_speed, itf.topic_qos("engine/speed")
    )
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    result = {}
    runner = threading.Thread(
        target=lambda: result.update(
            data=run_graph(
                tmp_path / "live", extra={"engine_plant": {"duration_s": 20.0}}, domain=domain
            )
        )
    )
    runner.start()
    try:
        while runner.is_alive():
            executor.spin_once(timeout_sec=0.01)
    finally:
        runner.join()
        node.destroy_node()
        rclpy.shutdown(context=context)
    st = result["data"]["speed_surface/state"]
    s1, torque, accel = st["s1_rad_s"], st["torque_des_nm"], st["accel_used_rad_s2"]
    usable = np.abs(s1) > 0.05
    gain = (0.35 * accel + 67.7 - torque)[usable] / (0.35 * s1[usable])
    t = st.t[usable]
    assert state["sent"]
    switched = np.nonzero(np.isclose(gain, 4.0, atol=1e-6))[0]
    assert switched.size > 0, "the new gain never took effect"
    first = switched[0]
    assert t[first] > 0.5
    assert np.allclose(gain[:first], 10.0, atol=1e-6)
    assert np.allclose(gain[first:], 4.0, atol=1e-6)


@pytest.mark.parametrize("lockstep", [True, False], ids=["lockstep", "realtime"])
def test_two_vehicles_share_a_domain(tmp_path, lockstep):
    """The vehicles launch's layout through the runner: the graph twice in one domain, under
    /car1 and /car2, at once.  In lock-step each vehicle runs on its own clock (/car1/clock,
    /car2/clock) and records exactly the offline run of the scenario, so not one foreign sample
    reached it; in real time (here without the realtime option, so a busy machine may make a
    vehicle late: not what this test is about) each vehicle's bag holds only its own plant's
    samples, one per stamp, and no node of either saw a second publisher."""
    domain = new_domain()
    results = {}

    def vehicle(name):
        runner = GraphRunner(
            SCENARIO,
            lockstep=lockstep,
            namespace=f"/{name}",
            clock_topic=f"/{name}/clock" if lockstep else None,
            out=tmp_path / name,
            extra_params={"engine_plant": {"duration_s": DURATION}},
            domain=domain,
        )
        results[name] = runner.run(timeout_s=180)

    threads = [threading.Thread(target=vehicle, args=(n,)) for n in ("car1", "car2")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    offline = simulate(load_scenario(SCENARIO, overrides=OVERRIDES)) if lockstep else None
    for name, result in results.items():
        assert result.ok, (name, result.failures)
        data = read_bag(result.bag, namespace=f"/{name}")
        assert len(data["engine/speed"]) == SAMPLES if lockstep else len(data["engine/speed"]) > 0
        for topic in ("engine/speed", "throttle/command"):
            stamps = data[topic].stamp_ns
            assert np.all(np.diff(stamps) > 0), (name, topic, "a stamp twice: two sources")
        logs = " ".join(log.read_text() for log in (tmp_path / name / "logs").glob("*.log"))
        assert "publishers on" not in logs, name
        run = aligned(data)
        if lockstep:
            assert outcome(run, "sliding")["ok"], name
            for topic, signals in offline.items():
                for sig, values in signals.items():
                    np.testing.assert_array_equal(
                        run[topic][sig], values, err_msg=f"{name} {topic} {sig}"
                    )


@pytest.mark.parametrize("waited", [True, False], ids=["waited", "given_up"])
def test_a_frozen_recorder_slows_lockstep_and_loses_nothing(tmp_path, waited):
    """In lock-step the plant runs at most RECORDER_LAG (10) samples ahead of the recorder's
    progress (reported every 5 samples), so no writer (100 samples deep) overwrites a sample
    the recorder has not taken.  The recorder is frozen (SIGSTOP) 0.3 s into a 5 s run (417
    samples):

    * for 1 s, less than ``lockstep_timeout_s`` (2 s): the plant waits, and the bag holds every
      one of the 417 samples of each topic.  Without the pacing the plant (a few hundred
      samples a second here) publishes far more than 100 samples into the frozen recorder
      (117 of 417 recorded in one such run).
    * until the plant has exited: the plant waits 2 s, then says it stops waiting and runs to
      the end; all it published after the freeze is gone with its writers, and the run's
      analysis says so: fewer samples recorded than the plant's own count (417).
    """
    samples = int(round(5.0 / 0.012))  # 417
    for attempt in range(2):
        folder = tmp_path / f"attempt{attempt}"
        result, data, log, verdict = _run_with_a_frozen_recorder(folder, waited)
        if not waited:
            # (the bag ends at the freeze, 0.3 s in: the plant's diagnostics in it may predate
            # its first latency figures, so none of them is read here)
            break
        plant = diagnostics_summary(data)["engine_plant"]
        blocked_in_dds = (
            int(plant.get("recorder_waits", 0)) == 0
            and float(plant.get("latency_max_ms", "nan")) >= 900.0
        )
        if not blocked_in_dds:
            break
        # The SIGSTOP caught the recorder inside Fast DDS's shared-memory transport: the
        # plant's next write to it then blocks (about 1 s, Fast DDS's own wait) and no sample
        # comes through the chain meanwhile (one sample's latency of about the freeze), so the
        # pacing was never reached.  Seen once in CI; the freeze is repeated once.
    assert result.samples == samples, log[-300:]
    if waited:
        every = np.arange(samples, dtype=np.int64) * 12_000_000
        for topic in ("engine/speed", "engine/ground_truth", "throttle/command", "/clock"):
            missing = np.setdiff1d(every, data[topic].stamp_ns) // 12_000_000
            assert missing.size == 0, (topic, "samples not recorded", missing)
        assert verdict["ok"], verdict["reasons"]
        assert int(plant["recorder_waits"]) >= 1, "the plant never waited: nothing was tested"
        assert "no longer waiting" not in log
    else:
        assert "no longer waiting" in log
        recorded = len(data["engine/ground_truth"])
        assert recorded < samples
        assert f"{recorded} of {samples} samples recorded" in verdict["reasons"]
        # (the bag alone may not know the tail was lost: if the plant exits before the
        # recorder thaws, the writers' history goes with it; the runner's count tells)


def _run_with_a_frozen_recorder(folder, waited):
    """A 5 s lock-step run whose recorder is frozen (SIGSTOP) 0.3 s after the first sample,
    for 1 s (``waited``) or until the plant has exited: (result, bag data, plant log,
    the analysis' outcome)."""
    thawed = threading.Event()

    def freeze(runner):
        pid = runner.process("recorder").popen.pid
        plant = runner.process("engine_plant").popen
        os.kill(pid, signal.SIGSTOP)

        def thaw():
            deadline = time.monotonic() + (1.0 if waited else 60.0)
            while time.monotonic() < deadline and (waited or plant.poll() is None):
                time.sleep(0.02)
            os.kill(pid, signal.SIGCONT)
            thawed.set()

        threading.Thread(target=thaw, daemon=True).start()

    folder.mkdir(parents=True)
    runner = GraphRunner(
        SCENARIO,
        out=folder,
        extra_params={"engine_plant": {"duration_s": 5.0}},
        domain=new_domain(),
    )
    result = runner.run(timeout_s=180, actions=[(0.3, freeze)])
    assert thawed.wait(60)
    assert result.ok, result.failures
    data = read_bag(result.bag)
    verdict = analyse_run(
        result.folder, load_scenario(SCENARIO), figure=False, published=result.samples
    )["outcome"]
    return result, data, result.plant_log.read_text(), verdict


def test_the_sample_loop_is_timed_from_the_plant_log():
    """The runner's sample loop: the plant's stamps of "running:" and "run complete:" (rclpy
    log lines, wall clock also in lock-step), not a line that only quotes them."""
    from throttle_bringup.run import _logged_at

    log = (
        "[INFO] [1797220833.421947123] [throttle.engine_plant]: real-time: realtime off\n"
        "[WARN] [1797220833.500000000] [throttle.engine_plant]: not yet running: waiting\n"
        "[INFO] [1797220834.521045070] [throttle.engine_plant]: running: 834 samples (lock-step)\n"
        "[INFO] [1797220836.042205401] [throttle.engine_plant]: run complete: 834 samples, 0 ...\n"
    )
    first, last = _logged_at(log, "running: "), _logged_at(log, "run complete: ")
    assert first == pytest.approx(1797220834.521045070)
    assert last - first == pytest.approx(1.521160331, abs=1e-6)  # 836.042205401 - 834.521045070
    assert _logged_at(log, "limp-home") is None
