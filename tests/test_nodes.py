"""Node tests: a message into one node, its output asserted (in-process, private DDS domain)."""
import math

import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter
from sensor_msgs.msg import FluidPressure, JointState, Temperature
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from throttle_core.config import default_maps_file
from throttle_core.maps import EngineMaps
from throttle_core.units import R_AIR
from throttle_nodes import interfaces as itf
from throttle_nodes.adaptation import AdaptationNode
from throttle_nodes.manifold_surface import ManifoldSurfaceNode
from throttle_nodes.sensor_filters import SensorFiltersNode
from throttle_nodes.speed_surface import SpeedSurfaceNode

from rosutil import Ros

MAPS = EngineMaps.from_file(default_maps_file())


@pytest.fixture()
def ros():
    r = Ros()
    yield r
    r.close()


def collect(ros, msg_type, topic):
    got = []
    ros.node.create_subscription(msg_type, topic, got.append, itf.DATA_QOS)
    return got


def publisher(ros, msg_type, topic):
    return ros.node.create_publisher(msg_type, topic, itf.DATA_QOS)


def sensors(ros, stamp_ns, speed, pressure, temperature_k):
    pubs = getattr(ros, "_sensor_pubs", None)
    if pubs is None:
        pubs = ros._sensor_pubs = (publisher(ros, JointState, itf.SPEED),
                                   publisher(ros, FluidPressure, itf.MANIFOLD_PRESSURE),
                                   publisher(ros, Temperature, itf.MANIFOLD_TEMPERATURE))
    pubs[0].publish(itf.joint(stamp_ns, itf.CRANKSHAFT, velocity=speed))
    p = FluidPressure(fluid_pressure=pressure)
    p.header.stamp = itf.ns_to_stamp(stamp_ns)
    pubs[1].publish(p)
    t = Temperature(temperature=temperature_k - 273.15)
    t.header.stamp = itf.ns_to_stamp(stamp_ns)
    pubs[2].publish(t)


def test_sensor_filters_gas_law_and_filter(ros):
    """Air mass is P*V/(R*T); the speed filter starts at its first input, then y = a*y + (1-a)*u.

    V = 5 L from the map file, R = 287.05 J/(kg K); a = exp(-0.012/0.02) = 0.5488.
    """
    ros.add(SensorFiltersNode(context=ros.context))
    out = collect(ros, JointState, itf.FILTERED)
    sensors(ros, 0, 314.0, 48000.0, 300.0)
    sensors(ros, 12_000_000, 324.0, 48000.0, 300.0)
    assert ros.spin_until(lambda: len(out) == 2)
    first, second = (itf.read_signals(m) for m in out)
    assert first["air_mass_kg"] == pytest.approx(48000.0 * 0.005 / (R_AIR * 300.0), rel=1e-12)
    assert first["speed_filtered_rad_s"] == pytest.approx(314.0)
    a = math.exp(-0.6)
    assert second["speed_filtered_rad_s"] == pytest.approx(a * 314.0 + (1 - a) * 324.0, rel=1e-12)
    assert out[1].header.stamp.nanosec == 12_000_000


def test_sensor_filters_reject_invalid_measurement(ros):
    """A NaN pressure gives a NaN sample (the actuator's cue to go safe), not a crash."""
    node = ros.add(SensorFiltersNode(context=ros.context))
    out = collect(ros, JointState, itf.FILTERED)
    sensors(ros, 0, 314.0, float("nan"), 300.0)
    assert ros.spin_until(lambda: len(out) == 1)
    assert all(math.isnan(v) for v in out[0].position)
    assert node._health[0] == "ERROR" and "pressure" in node._health[1]


def reference_msg(stamp_ns, speed, accel, preview=None):
    msg = JointTrajectory()
    msg.header.stamp = itf.ns_to_stamp(stamp_ns)
    msg.joint_names = [itf.CRANKSHAFT]
    points = preview or [(0.0, speed, accel)]
    for offset, w, a in points:
        ns = int(round(offset * 1e9))
        p = JointTrajectoryPoint(velocities=[w], accelerations=[a])
        p.time_from_start.sec, p.time_from_start.nanosec = ns // 10 ** 9, ns % 10 ** 9
        msg.points.append(p)
    return msg


def test_speed_surface_on_reference_gives_load_torque(ros):
    """On the reference with wdot_des = 0: S1 = 0, T_net_des = T_L = 67.7 N m, m_a_des = T'^-1(67.7).

    With ``preview`` mode and a preview of constant 50 rad/s^2 the advanced
    acceleration is 50, so T_net_des = 0.35*50 + 67.7 = 85.2 N m.
    """
    ros.add(SpeedSurfaceNode(context=ros.context))
    out = collect(ros, JointState, itf.SPEED_STATE)
    filt = publisher(ros, JointState, itf.FILTERED)
    ref = publisher(ros, JointTrajectory, itf.REFERENCE)
    w = 314.0
    filt.publish(itf.signals(0, itf.FILTERED_SIGNALS, [w, 0.0026, 48000.0, 300.0, w]))
    ref.publish(reference_msg(0, w, 0.0))
    assert ros.spin_until(lambda: len(out) == 1)
    s = itf.read_signals(out[0])
    assert s["s1_rad_s"] == pytest.approx(0.0, abs=1e-12)
    assert s["torque_des_nm"] == pytest.approx(67.7)
    assert s["mass_des_kg"] == pytest.approx(float(MAPS.mass_for_torque(w, 67.7)), rel=1e-12)
    # the next sample waits (lock-step off here: it uses the nominal C_t) and reads the preview
    filt.publish(itf.signals(12_000_000, itf.FILTERED_SIGNALS, [w, 0.0026, 48000.0, 300.0, w]))
    ref.publish(reference_msg(12_000_000, w, 0.0, [(i * 0.012, w, 50.0) for i in range(11)]))
    assert ros.spin_until(lambda: len(out) == 2)
    s = itf.read_signals(out[1])
    assert s["accel_used_rad_s2"] == pytest.approx(50.0)
    assert s["torque_des_nm"] == pytest.approx(0.35 * 50.0 + 67.7)


def test_speed_surface_live_parameters(ros):
    """A valid gain change is taken; a negative lambda1, a wrong type, a read-only change are refused."""
    node = ros.add(SpeedSurfaceNode(context=ros.context))
    ok = node.set_parameters([Parameter("lambda1", value=5.0)])[0]
    assert ok.successful and node.surface.lambda1 == 5.0
    bad = node.set_parameters([Parameter("lambda1", value=-1.0)])[0]
    assert not bad.successful and "out of range" in bad.reason
    assert node.surface.lambda1 == 5.0 and node.get_parameter("lambda1").value == 5.0
    typed = node.set_parameters([Parameter("lambda1", value="fast")])[0]
    assert not typed.successful
    frozen = node.set_parameters([Parameter("maps_file", value="other.yaml")])[0]
    assert not frozen.successful and "read-only" in frozen.reason.lower()
    mode = node.set_parameters([Parameter("time_advance.mode", value="sideways")])[0]
    assert not mode.successful and "not one of" in mode.reason
    assert node.surface.advance == "preview"


def test_manifold_surface_goes_safe_on_nan_and_stays_until_rearmed(ros):
    """A valid sample enables the actuator at the measured plate; a NaN trips it to the safe angle.

    From 37 deg the stepper closes at 12 steps (10.8 deg) per sample: 4 samples
    reach the 0.926 deg stop.  A later valid sample does not re-enable it.
    """
    node = ros.add(ManifoldSurfaceNode(context=ros.context))
    cmds = collect(ros, JointState, itf.COMMAND)
    filt = publisher(ros, JointState, itf.FILTERED)
    speed_state = publisher(ros, JointState, itf.SPEED_STATE)
    plate = publisher(ros, JointState, itf.THROTTLE_POSITION)
    w, mass = 314.16, 0.0028
    p_m = float(MAPS.pressure(mass, 300.0))
    # real time: samples are stamped with the clock, or the stale-input watchdog would trip
    start = ros.node.get_clock().now().nanoseconds

    def sample(k, mass_des):
        stamp = start + k * 12_000_000
        filt.publish(itf.signals(stamp, itf.FILTERED_SIGNALS, [w, mass, p_m, 300.0, w]))
        values = [0.0, 67.7, mass_des, 0.0, 0.06, w, w, 0.0, 1.0, 0.0]
        speed_state.publish(itf.signals(stamp, itf.SPEED_STATE_SIGNALS, values))
        plate.publish(itf.joint(stamp, itf.THROTTLE_PLATE, position=math.radians(37.0)))

    sample(0, mass)
    assert ros.spin_until(lambda: len(cmds) == 1)
    assert node.enabled
    assert abs(math.degrees(itf.joint_value(cmds[0], itf.THROTTLE_PLATE, "position")) - 37.0) < 11.0
    for k in range(1, 6):
        sample(k, float("nan"))
    assert ros.spin_until(lambda: len(cmds) == 6)
    angles = [math.degrees(itf.joint_value(m, itf.THROTTLE_PLATE, "position")) for m in cmds]
    assert angles[5] == pytest.approx(0.926, abs=1e-9)
    assert not node.enabled and node._health[0] == "ERROR"
    sample(6, mass)
    assert ros.spin_until(lambda: len(cmds) == 7)
    assert math.degrees(itf.joint_value(cmds[6], itf.THROTTLE_PLATE, "position")) == pytest.approx(0.926)


def test_adaptation_node_raises_ct_for_positive_s1(ros):
    """Modified law: dCt/dt = a1*S1*(T_L/J_e)/Ct; one 12 ms step at S1 = 5 rad/s adds 5e-4*5*193.4*0.012."""
    node = ros.add(AdaptationNode(context=ros.context, parameter_overrides=[
        Parameter("ct.law", value="modified")]))
    assert node.ct.law == "modified"
    out = collect(ros, JointState, itf.ESTIMATES)
    sp = publisher(ros, JointState, itf.SPEED_STATE)
    mf = publisher(ros, JointState, itf.MANIFOLD_STATE)
    sp.publish(itf.signals(0, itf.SPEED_STATE_SIGNALS, [5.0, 67.7, 0.0026, 0, 0.06, 314, 314, 0, 1, 0]))
    mf.publish(itf.signals(0, itf.MANIFOLD_STATE_SIGNALS, [0, 0.0026, 0, 0.045, 0.045, 0.6, 0.6, 0.18, 0, 1]))
    assert ros.spin_until(lambda: len(out) == 1)
    ct = itf.read_signals(out[0])["ct_hat"]
    assert ct == pytest.approx(1.0 + 5e-4 * 5.0 * (67.7 / 0.35) * 0.012, rel=1e-9)
