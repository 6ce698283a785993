"""Integration: the controller nodes in a vehicle stack, without our plant or reference."""

import math
import threading

import numpy as np

from throttle_bringup.run import GraphRunner
from throttle_core.config import config_dir
from throttle_nodes import interfaces as itf

from rosutil import Ros

DEG = math.pi / 180.0


def test_controllers_under_a_namespace_fed_by_an_external_engine_and_planner(tmp_path):
    """Under /car1/powertrain, an 'engine interface' and a 'planner' (this test) publish the
    engine topics and speed_reference in real time; the controller processes (brought up by
    their lifecycle manager) answer the samples with throttle commands stamped with the
    sample's time, inside the plate's range."""
    ros = Ros()
    ns = "/car1/powertrain"
    runner = GraphRunner(
        None,
        lockstep=False,
        namespace=ns,
        out=tmp_path / "run",
        roles=(),
        domain=ros.domain,
        extra_files=[config_dir() / "modes" / "background.yaml"],
    )
    codecs = {
        t: itf.codec(t)
        for t in (
            "engine/speed",
            "engine/manifold_pressure",
            "engine/manifold_temperature",
            "engine/throttle_position",
            "speed_reference",
            "throttle/command",
        )
    }
    commands = []
    ros.node.create_subscription(
        codecs["throttle/command"].msg_class,
        f"{ns}/throttle/command",
        lambda m: commands.append(codecs["throttle/command"].decode(m)),
        itf.topic_qos("throttle/command"),
    )
    pubs = {
        t: ros.node.create_publisher(c.msg_class, f"{ns}/{t}", itf.topic_qos(t))
        for t, c in codecs.items()
        if t != "throttle/command"
    }
    thread = threading.Thread(target=lambda: runner.run(timeout_s=60))
    thread.start()
    sent = []
    try:
        # wait until the controllers subscribe and the actuator is active, then 40 samples at 83 Hz
        ros.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()), 30)
        ros.spin_until(lambda: False, timeout=2.0)
        values = {
            "engine/speed": {"speed_rad_s": 314.16},
            "engine/manifold_pressure": {"pressure_pa": 48000.0},
            "engine/manifold_temperature": {"temperature_k": 300.0},
            "engine/throttle_position": {"plate_rad": 37.0 * DEG},
            "speed_reference": {"speed_rad_s": 314.16, "accel_rad_s2": 0.0},
        }
        for _ in range(40):
            stamp = ros.node.get_clock().now().nanoseconds
            sent.append(stamp)
            for topic, v in values.items():
                pubs[topic].publish(codecs[topic].encode(stamp, v))
            ros.spin_until(lambda: False, timeout=0.012)
        ros.spin_until(lambda: len({s for s, _ in commands} & set(sent)) >= 35, timeout=10)
    finally:
        runner.request_stop()
        thread.join(timeout=60)
        ros.close()
    answered = {s for s, _ in commands} & set(sent)
    # the first samples can pass before discovery completes; the rest are answered
    assert len(answered) >= 35
    angles = np.array([v["plate_rad"] for _, v in commands])
    assert np.all((angles >= 0.926 * DEG - 1e-9) & (angles <= 79.56 * DEG + 1e-9))
    # with config/modes/background.yaml the lifecycle manager, off the sample's path, ran in
    # the background (SCHED_BATCH, nice 10: realtime.background) and the control chain did not
    logs = tmp_path / "run" / "logs"
    assert "scheduler SCHED_BATCH, nice 10" in (logs / "lifecycle_manager.log").read_text()
    assert "SCHED_BATCH" not in (logs / "control.log").read_text()
