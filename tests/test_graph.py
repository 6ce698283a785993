"""Whole-graph tests: the real node processes in lock-step, asserted from the recorded bag."""
import os
import threading

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState

from throttle_bags.analysis import bag_arrays
from throttle_bags.reader import read_bag
from throttle_bringup.graph import GRAPH
from throttle_bringup.run import GraphRunner
from throttle_core.metrics import tracking_error
from throttle_core.simulator import load_scenario, simulate
from throttle_nodes import interfaces as itf

from rosutil import new_domain

SCENARIO = "fig11_experiment_3hz"
DURATION = 2.0
OVERRIDES = {"engine_plant": {"duration_s": DURATION}}
SAMPLES = int(round(DURATION / 0.012))          # 167 samples of 12 ms
SAMPLE_TOPICS = [itf.SPEED, itf.THROTTLE_POSITION, itf.MANIFOLD_PRESSURE, itf.MANIFOLD_TEMPERATURE,
                 itf.AIR_FLOW, itf.GROUND_TRUTH, itf.REFERENCE, itf.FILTERED, itf.SPEED_STATE,
                 itf.MANIFOLD_STATE, itf.ESTIMATES, itf.COMMAND]


def _env(domain):
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def run_graph(folder, extra=None, domain=None):
    params = {k: dict(v) for k, v in OVERRIDES.items()}
    for node, values in (extra or {}).items():
        params.setdefault(node, {}).update(values)
    runner = GraphRunner(SCENARIO, out=folder, extra_params=params,
                         env=_env(domain if domain is not None else new_domain()))
    result = runner.run(timeout_s=180)
    assert result.ok, result.failures
    return read_bag(result.bag)


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("graph")
    return run_graph(base / "a"), run_graph(base / "b")


def test_every_topic_once_per_sample(two_runs):
    """Each graph topic holds one message per 12 ms sample, stamped t_k = k*12 ms exactly."""
    data = two_runs[0]
    expected = np.arange(SAMPLES, dtype=np.int64) * 12_000_000
    for topic in SAMPLE_TOPICS:
        assert topic in data, f"{topic} not recorded"
        np.testing.assert_array_equal(data[topic].stamp_ns, expected, err_msg=topic)
    assert len(data["/clock"]) == SAMPLES
    names = {s[1].rsplit("/", 1)[-1] for s in data["/diagnostics"].statuses}
    assert {spec.name for spec in GRAPH} <= names


def test_graph_reproduces_offline_simulator(two_runs):
    """The bag equals the offline run of the same scenario and seed, sample by sample.

    Both run the same core objects in the same order with the same noise
    stream; the only arithmetic difference is the manifold temperature's
    round trip through deg C in ``sensor_msgs/Temperature`` (300 K -> 26.85 C
    -> 300 K, exact to 1e-13 K), so the signals agree to 1e-9 of their scale
    and the tracking error to 1e-6 rpm.
    """
    graph = bag_arrays(two_runs[0])
    offline = simulate(load_scenario(SCENARIO, overrides=OVERRIDES))
    for name, scale in (("speed", 300.0), ("s1", 10.0), ("s2", 1e-3), ("plate_cmd", 1.0),
                        ("ct_hat", 1.0), ("torque_des", 100.0), ("mass_des", 1e-3)):
        np.testing.assert_allclose(graph[name], offline[name][:, 0], rtol=0, atol=1e-9 * scale,
                                   err_msg=name)
    e_graph = tracking_error(graph["t"], graph["speed"], graph["speed_des"], 1.0)
    e_off = tracking_error(offline["t"], offline["speed"][:, 0], offline["speed_des"][:, 0], 1.0)
    assert e_graph["rms_rpm"] == pytest.approx(float(e_off["rms_rpm"]), abs=1e-6)
    assert e_graph["peak_rpm"] == pytest.approx(float(e_off["peak_rpm"]), abs=1e-6)


def test_graph_is_deterministic(two_runs):
    """Two lock-step runs record identical values on every sample topic."""
    a, b = two_runs
    for topic in SAMPLE_TOPICS:
        for field, values in a[topic].fields.items():
            if field == "preview":
                assert values == b[topic].fields[field]
            else:
                np.testing.assert_array_equal(values, b[topic].fields[field], err_msg=f"{topic} {field}")


def test_live_parameter_change_takes_effect(tmp_path):
    """lambda1 set from 10 to 4 on the running speed_surface: the recorded law switches once.

    The gain in use is recovered from the recorded terms of eq (9):
    ``lambda1 = (J_e*wdot_adv + T_L - T_net_des) / (J_e*S1)``.  The request is
    sent once the run passes 0.5 s (its service round trip takes a while in a
    lock-step graph running faster than real time): before the switch every
    sample uses 10, after it every sample uses 4.
    """
    domain = new_domain()
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node("param_changer", context=context)
    client = AsyncParameterClient(node, "/throttle/speed_surface")
    done = threading.Event()
    state = {"sent": False}

    def on_speed(msg):
        # a request sent before the service is discovered would be lost: wait until it is
        if not state["sent"] and itf.stamp_to_ns(msg.header.stamp) >= 500_000_000 \
                and client.services_are_ready():
            state["sent"] = True
            client.set_parameters([Parameter("lambda1", value=4.0)])

    node.create_subscription(JointState, "/throttle/" + itf.SPEED, on_speed, itf.DATA_QOS)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=lambda: [executor.spin_once(0.01) for _ in iter(done.is_set, True)])
    spinner.start()
    try:
        data = run_graph(tmp_path / "live", extra={"engine_plant": {"duration_s": 8.0}}, domain=domain)
    finally:
        done.set()
        spinner.join()
        node.destroy_node()
        rclpy.shutdown(context=context)
    st = data[itf.SPEED_STATE]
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
