"""Integration: the controller nodes in a vehicle stack, without our plant or reference."""
import math
import os
import threading
import time

import numpy as np
from sensor_msgs.msg import FluidPressure, JointState, Temperature
from trajectory_msgs.msg import JointTrajectory

from throttle_bringup.run import GraphRunner
from throttle_nodes import interfaces as itf

from rosutil import Ros
from test_nodes import reference_msg


def test_controllers_under_a_namespace_fed_by_an_external_engine_and_planner(tmp_path):
    """Under /car1/powertrain, an 'engine interface' and a 'planner' (this test) publish the
    engine topics and speed_reference; the controller processes answer every sample with a
    throttle command stamped with the sample's time, inside the plate's range."""
    ros = Ros()
    ns = "/car1/powertrain"
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    runner = GraphRunner(None, lockstep=False, namespace=ns, out=tmp_path / "run", env=env,
                         roles=("controller",))
    commands = []
    ros.node.create_subscription(JointState, f"{ns}/{itf.COMMAND}", commands.append, itf.DATA_QOS)
    pubs = {t: ros.node.create_publisher(c, f"{ns}/{t}", itf.DATA_QOS) for t, c in (
        (itf.SPEED, JointState), (itf.MANIFOLD_PRESSURE, FluidPressure),
        (itf.MANIFOLD_TEMPERATURE, Temperature), (itf.THROTTLE_POSITION, JointState),
        (itf.REFERENCE, JointTrajectory))}
    runner_thread = threading.Thread(target=lambda: runner.run(timeout_s=40))
    runner_thread.start()
    sent = []
    try:
        # wait until the controllers subscribe, then publish 20 samples at 83 Hz
        ros.spin_until(lambda: pubs[itf.SPEED].get_subscription_count() >= 1
                       and pubs[itf.REFERENCE].get_subscription_count() >= 1, timeout=30)
        ros.spin_until(lambda: False, timeout=1.0)
        for _ in range(20):
            stamp = ros.node.get_clock().now().nanoseconds
            sent.append(stamp)
            pubs[itf.SPEED].publish(itf.joint(stamp, itf.CRANKSHAFT, velocity=314.16))
            p = FluidPressure(fluid_pressure=48000.0)
            p.header.stamp = itf.ns_to_stamp(stamp)
            pubs[itf.MANIFOLD_PRESSURE].publish(p)
            t = Temperature(temperature=26.85)
            t.header.stamp = itf.ns_to_stamp(stamp)
            pubs[itf.MANIFOLD_TEMPERATURE].publish(t)
            pubs[itf.THROTTLE_POSITION].publish(itf.joint(stamp, itf.THROTTLE_PLATE,
                                                          position=math.radians(37.0)))
            pubs[itf.REFERENCE].publish(reference_msg(stamp, 314.16, 0.0))
            ros.spin_until(lambda: False, timeout=0.012)
        ros.spin_until(lambda: len({itf.stamp_to_ns(c.header.stamp) for c in commands} & set(sent)) >= 15,
                       timeout=10)
    finally:
        runner.request_stop()
        runner_thread.join(timeout=60)
        ros.close()
    answered = {itf.stamp_to_ns(c.header.stamp) for c in commands} & set(sent)
    # the first samples can pass before the adaptation estimates exist; the rest are answered
    assert len(answered) >= 15
    angles = np.array([itf.joint_value(c, itf.THROTTLE_PLATE, "position") for c in commands])
    assert np.all((angles >= math.radians(0.926) - 1e-9) & (angles <= math.radians(79.56) + 1e-9))
