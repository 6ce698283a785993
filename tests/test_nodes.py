"""Node tests: messages into one node, its output asserted (in-process, private DDS domain)."""

import math
import time

import pytest
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.task import Future

from throttle_core import ops
from throttle_core.config import default_maps_file
from throttle_core.maps import EngineMaps
from throttle_core.registry import TOPICS
from throttle_core.timing import WARN
from throttle_core.units import R_AIR
from throttle_nodes import interfaces as itf, lifecycle_manager
from throttle_bags.recorder import RecorderNode
from throttle_nodes.adaptation import AdaptationNode
from throttle_nodes.base import ConfigurationError
from throttle_nodes.manifold_surface import ManifoldSurfaceNode
from throttle_nodes.sensor_filters import SensorFiltersNode
from throttle_nodes.speed_surface import SpeedSurfaceNode

from rosutil import Ros

MAPS = EngineMaps.from_file(default_maps_file())
H = 12_000_000
DEG = math.pi / 180.0


@pytest.fixture()
def ros():
    r = Ros()
    yield r
    r.close()


class Feed:
    """Publish signal dicts on graph topics through the nodes' own codecs; collect outputs.

    With ``node``, a publisher for each of its inputs is matched first: a sample's stamp is
    taken after discovery, not before it (the node's stamp gate refuses a stamp three periods
    old, which a busy machine's discovery between two topics of one sample can exceed).
    """

    def __init__(self, ros, node=None):
        self.ros = ros
        self.pubs, self.codecs, self.got = {}, {}, {}
        for topic in node.spec.input_topics() if node is not None else ():
            self._publisher(topic)

    def _publisher(self, topic):
        if topic not in self.pubs:
            self.codecs[topic] = itf.codec(topic)
            self.pubs[topic] = self.ros.node.create_publisher(
                self.codecs[topic].msg_class, topic, itf.topic_qos(topic)
            )
            self.ros.spin_until(lambda: self.pubs[topic].get_subscription_count() > 0, 5.0)
        return self.pubs[topic]

    def send(self, topic, stamp, values):
        self._publisher(topic).publish(self.codecs[topic].encode(stamp, values))

    def collect(self, topic):
        """The outputs on ``topic`` (a list that fills as they come); matched before it returns."""
        codec = itf.codec(topic)
        self.got[topic] = []
        sub = self.ros.node.create_subscription(
            codec.msg_class,
            topic,
            lambda m: self.got[topic].append(codec.decode(m)),
            itf.topic_qos(topic),
        )
        self.ros.spin_until(lambda: sub.get_publisher_count() > 0, 5.0)
        return self.got[topic]

    def now(self):
        return self.ros.node.get_clock().now().nanoseconds


def sensors(feed, stamp, speed, pressure, temperature_k):
    feed.send("engine/speed", stamp, {"speed_rad_s": speed})
    feed.send("engine/manifold_pressure", stamp, {"pressure_pa": pressure})
    feed.send("engine/manifold_temperature", stamp, {"temperature_k": temperature_k})


def test_sensor_filters_gas_law_and_filter(ros):
    """Air mass is P*V/(R*T); the speed filter starts at its first input, then y = a*y + (1-a)*u.

    V = 5 L from the map file, R = 287.05 J/(kg K); a = exp(-0.012/0.02) = 0.5488.
    """
    node = ros.add(SensorFiltersNode(context=ros.context))
    feed = Feed(ros, node)
    out = feed.collect("sensor_filters/state")
    start = feed.now()
    sensors(feed, start, 314.0, 48000.0, 300.0)
    sensors(feed, start + H, 324.0, 48000.0, 300.0)
    assert ros.spin_until(lambda: len(out) == 2)
    (s0, first), (s1, second) = out
    assert first["air_mass_kg"] == pytest.approx(48000.0 * 0.005 / (R_AIR * 300.0), rel=1e-12)
    assert first["speed_filtered_rad_s"] == pytest.approx(314.0)
    a = math.exp(-0.6)
    assert second["speed_filtered_rad_s"] == pytest.approx(a * 314.0 + (1 - a) * 324.0, rel=1e-12)
    assert s1 - s0 == H


def test_sensor_filters_invalid_measurement_is_nan_and_error(ros):
    """A NaN pressure gives a NaN sample (the actuator's cue to go safe) and ERROR, not a crash."""
    node = ros.add(SensorFiltersNode(context=ros.context))
    feed = Feed(ros, node)
    out = feed.collect("sensor_filters/state")
    sensors(feed, feed.now(), 314.0, float("nan"), 300.0)
    assert ros.spin_until(lambda: len(out) == 1)
    assert all(math.isnan(v) for v in out[0][1].values())
    level, message = node.health()
    assert level == "ERROR" and "pressure" in message


def test_refused_messages_never_reach_the_core(ros):
    """A stamp an hour ahead, a JointState with 2 names and 1 value, an oversized message:
    refused and counted; a genuine sample right after is processed."""
    node = ros.add(SensorFiltersNode(context=ros.context))
    feed = Feed(ros, node)
    out = feed.collect("sensor_filters/state")
    now = feed.now()
    sensors(feed, now + 3600 * 10**9, 314.0, 48000.0, 300.0)
    bad = itf.codec("engine/speed").msg_class()
    bad.header.stamp = itf.ns_to_stamp(now)
    bad.name, bad.velocity = ["crankshaft", "camshaft"], [314.0]
    huge = itf.codec("engine/speed").msg_class()
    huge.header.stamp = itf.ns_to_stamp(now)
    huge.name, huge.velocity = ["crankshaft"] * 5000, [314.0] * 5000
    feed.pubs["engine/speed"].publish(bad)
    feed.pubs["engine/speed"].publish(huge)
    ros.spin_until(lambda: sum(node.refused.values()) >= 5, 5.0)
    assert node.refused["engine/speed: malformed"] == 1
    assert node.refused["engine/speed: oversized"] == 1
    assert node.refused["engine/manifold_pressure: stamp future"] == 1
    assert out == []
    sensors(feed, feed.now(), 314.0, 48000.0, 300.0)
    assert ros.spin_until(lambda: len(out) == 1)


def filtered(speed, mass=0.0026):
    return {
        "speed_filtered_rad_s": speed,
        "air_mass_kg": mass,
        "pressure_pa": float(MAPS.pressure(mass, 300.0)),
        "temperature_k": 300.0,
        "speed_measured_rad_s": speed,
    }


def reference(speed, accel, preview=None):
    """A reference message's values; a preview of accelerations gets the speeds they imply."""
    values = {"speed_rad_s": speed, "accel_rad_s2": accel}
    if preview is not None:
        speeds = [speed]
        for a0, a1 in zip(preview, preview[1:]):
            speeds.append(speeds[-1] + 0.006 * (a0 + a1))  # trapezoid over 12 ms
        values.update(
            preview_offsets_s=[i * 0.012 for i in range(len(preview))],
            preview_speed_rad_s=speeds,
            preview_accel_rad_s2=preview,
        )
    return values


def test_speed_surface_on_reference_gives_load_torque(ros):
    """On the reference, wdot_des = 0: S1 = 0, T_net_des = T_L = 67.7 N m, m_a_des = T'^-1(67.7).

    With a constant preview of 50 rad/s^2 covering the advance (21 points, 0.24 s)
    the advanced acceleration is 50, so T_net_des = 0.35*50 + 67.7 = 85.2 N m.
    """
    node = ros.add(SpeedSurfaceNode(context=ros.context))
    feed = Feed(ros, node)
    out = feed.collect("speed_surface/state")
    w, start = 314.0, feed.now()
    feed.send("sensor_filters/state", start, filtered(w))
    feed.send("speed_reference", start, reference(w, 0.0))
    assert ros.spin_until(lambda: len(out) == 1)
    s = out[0][1]
    assert s["s1_rad_s"] == pytest.approx(0.0, abs=1e-12)
    assert s["torque_des_nm"] == pytest.approx(67.7)
    assert s["mass_des_kg"] == pytest.approx(
        MAPS.on(ops.SCALAR).mass_for_torque(w, 67.7), rel=1e-12
    )
    feed.send("sensor_filters/state", start + H, filtered(w))
    feed.send("speed_reference", start + H, reference(w, 0.0, [0.0] + [50.0] * 20))
    assert ros.spin_until(lambda: len(out) == 2)
    s = out[1][1]
    assert s["accel_used_rad_s2"] == pytest.approx(50.0)
    assert s["torque_des_nm"] == pytest.approx(0.35 * 50.0 + 67.7)


def test_live_parameters_valid_refused_and_fixed(ros):
    """A valid gain reaches the live core; negative, wrong-typed, read-only and use_sim_time
    changes are refused with a reason and change nothing."""
    node = ros.add(SpeedSurfaceNode(context=ros.context))
    ok = node.set_parameters([Parameter("lambda1", value=5.0)])[0]
    assert ok.successful and node.core.surface.lambda1 == 5.0
    bad = node.set_parameters([Parameter("lambda1", value=-1.0)])[0]
    assert not bad.successful
    assert node.core.surface.lambda1 == 5.0 and node.get_parameter("lambda1").value == 5.0
    assert not node.set_parameters([Parameter("lambda1", value="fast")])[0].successful
    frozen = node.set_parameters([Parameter("maps_file", value="other.yaml")])[0]
    assert not frozen.successful and "read-only" in frozen.reason.lower()
    timing = node.set_parameters([Parameter("use_sim_time", value=True)])[0]
    assert not timing.successful and "fixed once the node runs" in timing.reason
    assert not node.lockstep


def test_descriptor_carries_the_open_bound_exactly(ros):
    """lambda1 > 0 is described as [5e-324, 200]: the same set of doubles as (0, 200]."""
    node = ros.add(SpeedSurfaceNode(context=ros.context))
    rng = node.describe_parameter("lambda1").floating_point_range[0]
    assert rng.from_value == math.nextafter(0.0, 1.0) and rng.to_value == 200.0


def _set_request(name, value: ParameterValue):
    return SetParameters.Request(parameters=[ParameterMsg(name=name, value=value)])


def test_malformed_parameter_requests_are_answered_not_raised(ros):
    """Type 99, an empty name, a million-element array: each answered with a failure; the node
    lives on and still takes a valid change."""
    node = ros.add(SpeedSurfaceNode(context=ros.context))
    client = ros.node.create_client(SetParameters, "/speed_surface/set_parameters")
    assert ros.spin_until(client.service_is_ready, 5.0)
    replies = []
    for request in (
        _set_request("lambda1", ParameterValue(type=99, double_value=3.0)),
        _set_request("", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=3.0)),
        _set_request(
            "table.times_s",
            ParameterValue(
                type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[0.0] * 10**6
            ),
        ),
        _set_request(
            "lambda1", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=7.0)
        ),
    ):
        future = client.call_async(request)
        assert ros.spin_until(future.done, 10.0)
        replies.append(future.result().results[0])
    assert [r.successful for r in replies] == [False, False, False, True]
    assert "invalid type 99" in replies[0].reason and "empty" in replies[1].reason
    assert "array longer" in replies[2].reason
    assert node.core.surface.lambda1 == 7.0


def test_parameter_changes_are_rate_limited(ros):
    """Beyond a burst of 20, changes faster than 10 a second are refused cheaply."""
    node = ros.add(SpeedSurfaceNode(context=ros.context))
    results = [
        node._param_service._set(
            [
                ParameterMsg(
                    name="lambda1",
                    value=ParameterValue(
                        type=ParameterType.PARAMETER_DOUBLE, double_value=10.0 + i * 0.01
                    ),
                )
            ]
        )
        for i in range(100)
    ]
    accepted = sum(r.successful for r in results)
    assert 20 <= accepted <= 22
    assert "too many" in results[-1].reason


def test_a_burst_of_parameter_changes_is_logged_once_a_second(ros, monkeypatch):
    """Each accepted change is applied, but logged at most once a second, and the decision is
    taken before rclpy's logger is called (which looks the caller's source file up on every
    call, throttled or not).  The burst of 20 the rate limit lets through, within a second:
    20 changes applied, one log line."""
    node = ros.add(SpeedSurfaceNode(context=ros.context))
    calls = []
    logger = node.get_logger()
    monkeypatch.setattr(node, "get_logger", lambda: calls.append(1) or logger)
    start = time.monotonic()
    for i in range(20):
        assert node.set_parameters([Parameter("lambda1", value=10.0 + i)])[0].successful
    assert time.monotonic() - start < 1.0  # the burst fits in the once-a-second window
    assert node.params["lambda1"] == 29.0  # the last of 10 + 0 ... 10 + 19
    assert len(calls) == 1


def test_parameter_services_serve_a_bounded_number_of_requests(ros):
    """The parameter services answer from a 20 ms timer, 2 requests a tick, from a queue of 10.

    50 requests sent at once: at most 2 * (0.1 / 0.02 + 1) = 12 answers in the first 0.1 s (the
    sample path waits behind no more than two); the rest beyond the queues (10 at the service,
    10 in the client's own request queue) are dropped, not served for seconds after: after 1.5 s
    between 10 and 20 are answered.  A request after the storm is answered within 0.1 s.
    """
    ros.add(SpeedSurfaceNode(context=ros.context))
    client = ros.node.create_client(SetParameters, "speed_surface/set_parameters")
    assert ros.spin_until(client.service_is_ready, 5.0)
    request = SetParameters.Request(
        parameters=[
            ParameterMsg(
                name="lambda1",
                value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=10.0),
            )
        ]
    )
    futures = [client.call_async(request) for _ in range(50)]
    ros.spin_until(lambda: any(f.done() for f in futures), 5.0)
    ros.spin_until(lambda: False, 0.1)
    assert sum(f.done() for f in futures) <= 12
    ros.spin_until(lambda: False, 1.4)
    assert 10 <= sum(f.done() for f in futures) <= 20
    after = client.call_async(request)
    assert ros.spin_until(after.done, 0.1)


def test_start_up_configuration_is_checked(tmp_path, ros):
    """A misspelt key in the node's own section stops it with the key's name (exit 2 in main)."""
    path = tmp_path / "p.yaml"
    path.write_text("/**/speed_surface:\n  ros__parameters:\n    lamda1: 3.0\n")
    with pytest.raises(ConfigurationError, match="unknown parameter 'lamda1'"):
        SpeedSurfaceNode(param_files=[str(path)], context=ros.context)


def manifold_sample(feed, stamp, mass_des, plate_deg=37.0, w=314.16, mass=0.0028):
    feed.send("sensor_filters/state", stamp, filtered(w, mass))
    speed_state = dict.fromkeys(TOPICS["speed_surface/state"].signals, 0.0)
    speed_state.update(mass_des_kg=mass_des, torque_des_nm=67.7, ct_hat=1.0)
    feed.send("speed_surface/state", stamp, speed_state)
    feed.send("engine/throttle_position", stamp, {"plate_rad": plate_deg * DEG})


OLDER = "sample: older than the last command"


def answered_sample(ros, feed, node, cmds, plate_deg=37.0):
    """Send a sample stamped now; the plate angle [deg] of the command answering it.

    While the inputs are stale the actuator's watchdog sends the safe command every period,
    stamped with the node's clock, and a sample stamped before one of those is refused as older
    than the last command (commands go out in stamp order, by design).  On a busy machine a
    sample can lose that race: it is then sent again, for that refusal only, at most 3 times.
    """
    for _ in range(3):
        refused = node.refused.get(OLDER, 0)
        stamp = feed.now()
        manifold_sample(feed, stamp, 0.0028, plate_deg)
        assert ros.spin_until(
            lambda: any(c[0] == stamp for c in cmds) or node.refused.get(OLDER, 0) > refused
        )
        answer = [c for c in cmds if c[0] == stamp]
        if answer:
            return answer[0][1]["plate_rad"] / DEG
    raise AssertionError("3 samples in a row older than the watchdog's commands")


def test_actuator_lifecycle_trip_and_rearm(ros):
    """Managed actuator: active enables bumpless on the first valid sample (from the measured
    plate); inactive walks the plate to the safe angle; re-activated, it starts from its last
    command (the driver follows that, not the measured plate still on its way down); a NaN is an
    error transition to unconfigured (plate to 0.926 deg, 4 samples from
    37 deg at 10.8 deg each); valid samples do not re-enable it; configure + activate does.

    Real time: every sample is stamped with the clock, as the plant stamps them.
    """
    node = ros.add(ManifoldSurfaceNode(context=ros.context))
    feed = Feed(ros, node)
    cmds = feed.collect("throttle/command")

    def sample(mass_des, plate_deg=37.0):
        count = len(cmds)
        manifold_sample(feed, feed.now(), mass_des, plate_deg)
        assert ros.spin_until(lambda: len(cmds) > count)
        return cmds[-1][1]["plate_rad"] / DEG

    assert node.lifecycle_state == "unconfigured"
    node.trigger_configure()
    assert node.lifecycle_state == "inactive"
    node.trigger_activate()
    # nothing commanded yet: bumpless from the measured plate, within one move of 37 deg
    assert abs(sample(0.0028) - 37.0) <= 10.8 + 1e-9 and node.core.supervisor.enabled
    node.trigger_deactivate()
    assert sample(0.0028) < 37.0 - 10.8  # inactive: walking to the safe angle, 10.8 deg a sample
    node.trigger_activate()
    # re-enabled from the last command (more closed than the measured 37 deg), one move on
    before = cmds[-1][1]["plate_rad"] / DEG
    assert sample(0.0028) == pytest.approx(before + 10.8, abs=1e-9)
    angles = [sample(float("nan")) for _ in range(5)]
    assert node.lifecycle_state == "unconfigured" and "non-finite" in node.trip_reason
    assert angles[4] == pytest.approx(0.926, abs=1e-9)
    assert sample(0.0028) == pytest.approx(0.926, abs=1e-9)
    node.trigger_configure()
    node.trigger_activate()
    sample(0.0028, plate_deg=0.926)
    assert node.core.supervisor.enabled and node.trip_reason is None


def test_actuator_holds_on_a_short_silence_and_trips_on_a_long_one(ros):
    """Real time, defaults: watchdog 3 periods (36 ms), recover_within_s 0.25 s.  Inputs silent
    0.15 s: a hold (state held=1, still active), the safe angle 0.926 deg commanded at once: the
    node has sent nothing for about the watchdog's 36 ms either, so the driver's own timeout (3
    periods) is closing the plate, and a walk from 37 deg would open it again; the next valid
    sample enables it again, bumpless for the driver: from the last command (the safe angle, more
    closed than the measured 37 deg), one move of 10.8 deg: 0.926 + 10.8 = 11.726 deg.
    Silent 0.6 s (> 0.036 + 0.25 s): a latched trip,
    the lifecycle in unconfigured, the reason naming the stale input."""
    node = ros.add(ManifoldSurfaceNode(context=ros.context))
    feed = Feed(ros, node)
    cmds = feed.collect("throttle/command")
    states = feed.collect("manifold_surface/state")

    def sample(plate_deg=37.0):
        return answered_sample(ros, feed, node, cmds, plate_deg)

    node.trigger_configure()
    node.trigger_activate()
    for _ in range(3):
        sample()
    assert node.core.supervisor.enabled
    ros.spin_until(lambda: False, 0.15)
    assert node.core.supervisor.state == "held" and node.lifecycle_state == "active"
    assert states[-1][1]["held"] == 1.0 and states[-1][1]["enabled"] == 0.0
    assert cmds[-1][1]["plate_rad"] / DEG == pytest.approx(0.926, abs=1e-9)
    assert sample() == pytest.approx(0.926 + 10.8, abs=1e-9) and node.core.supervisor.enabled
    assert node.core.supervisor.holds == 1 and node.core.supervisor.trips == 0
    ros.spin_until(lambda: False, 0.6)
    assert node.lifecycle_state == "unconfigured" and "stale input" in node.trip_reason
    assert "within 0.25 s" in node.trip_reason
    assert node.core.supervisor.trips == 1
    # the watchdog drove the plate to the safe angle meanwhile; latched: a valid sample stays there
    assert sample() == pytest.approx(0.926, abs=1e-9) and not node.core.supervisor.enabled


def test_estimates_are_stale_only_when_the_samples_have_left_them_behind(ros):
    """The adaptation's estimates after sample k arrive after k's command and serve from k+1, so
    one period behind the newest sample is fresh.  Real time, defaults: they are stale (a WARN
    naming them) once the newest sample is more than the watchdog's 3 periods (36 ms) ahead of
    them: samples go on without estimates until one is over 4 periods ahead.  A clock that moved
    on with no sample at all is not theirs to report: after a 0.1 s silence the estimates are 8
    periods older than the clock but behind no sample, and the health names the watchdog's hold
    (the check against the clock said "estimates stale" for every stall of the node's own
    process: 35 checks in one 30 s run of the graph, against 0 behind a sample)."""
    node = ros.add(ManifoldSurfaceNode(context=ros.context))
    feed = Feed(ros, node)
    cmds = feed.collect("throttle/command")
    node.trigger_configure()
    node.trigger_activate()
    period = node.period_ns
    estimates = {
        "ct_hat": float("nan"),
        "max_hat_kg_s": node.params["model.max_kg_s"],
        "mean_flow_in_des_kg_s": float("nan"),
    }

    def sample(with_estimates=True):
        """A sample stamped now (the estimates, if sent, one period before it); its stamp and
        the health after the next watchdog check (a quarter period)."""
        stamp = feed.now()
        if with_estimates:
            feed.send("adaptation/estimates", stamp - period, estimates)
            ros.spin_until(lambda: False, 0.002)
        count = len(cmds)
        manifold_sample(feed, stamp, 0.0028)
        assert ros.spin_until(lambda: len(cmds) > count)
        ros.spin_until(lambda: False, 0.004)
        return stamp, node.health()

    for _ in range(3):
        first, (level, message) = sample()
        assert "stale" not in message, message
    newest = first
    while newest - (first - period) <= 4 * period:
        ros.spin_until(lambda: False, 0.008)
        newest, (level, message) = sample(with_estimates=False)
    behind = int(message.split("(")[1].split()[0]) if "(" in message else 0
    assert level == WARN and message.startswith("adaptation/estimates stale ("), message
    assert behind >= 4
    _, (level, message) = sample()
    assert "stale" not in message, message
    ros.spin_until(lambda: False, 0.1)
    level, message = node.health()
    assert node.core.supervisor.state == "held"
    assert "estimates" not in message and "held" in message, message


def test_the_plant_times_late_commands_and_counts_unanswered_samples(ros):
    """Real time, 0.6 s: 50 samples.  A responder answers each sample's throttle position with
    the plate it measured, at once, except sample 10, answered 30 ms after it (2.5 periods:
    after the next tick, so missed there, and refused by the driver as older than sample 11's
    command, but timed), and sample 20, never answered.  At the run's end both samples are
    late and listed by stamp, 20 is the one unanswered (its command never came), and the
    maximum latency is infinite for it.  (Before, the plant timed only a command that came
    before the next tick: neither counted as late, and the run reported 0 late.)"""
    from throttle_nodes.engine_plant import EnginePlantNode

    plant = ros.add(
        EnginePlantNode(
            context=ros.context, parameter_overrides=[Parameter("duration_s", value=0.6)]
        )
    )
    feed = Feed(ros)
    positions = feed.collect("engine/throttle_position")
    command = itf.codec("throttle/command")
    publisher = ros.node.create_publisher(
        command.msg_class, "throttle/command", itf.topic_qos("throttle/command")
    )
    assert ros.spin_until(lambda: publisher.get_subscription_count() > 0, 5.0)
    plant.trigger_configure()
    plant.trigger_activate()
    due, answered = [], 0

    def respond():
        nonlocal answered
        for stamp, values in positions[answered:]:
            if answered == 10:
                due.append((time.monotonic() + 0.030, stamp, values["plate_rad"]))
            elif answered != 20:
                publisher.publish(command.encode(stamp, {"plate_rad": values["plate_rad"]}))
            answered += 1
        while due and time.monotonic() >= due[0][0]:
            _, stamp, plate = due.pop(0)
            publisher.publish(command.encode(stamp, {"plate_rad": plate}))
        return plant.samples is not None and plant.k >= plant.samples

    assert ros.spin_until(respond, 10.0)
    late = plant.stats.late_stamps
    assert positions[10][0] in late and positions[20][0] in late
    assert plant.stats.never >= 1
    assert plant.missed >= 2
    assert plant.stats.values()["latency_max_ms"] == float("inf")


def test_a_sample_older_than_a_safe_command_is_refused(ros):
    """Commands leave in stamp order.  A hold sends the safe angle stamped now (T); a sample
    stamped before T that arrives later (the graph was stalled) is refused, "older than the
    last command", and answered with nothing, so the driver never takes a decision older than
    the one it has; the next sample stamped after T enables the actuator again, one move (10.8
    deg) from the safe angle it last sent: 11.726 deg."""
    node = ros.add(ManifoldSurfaceNode(context=ros.context))
    feed = Feed(ros, node)
    cmds = feed.collect("throttle/command")
    node.trigger_configure()
    node.trigger_activate()
    for _ in range(3):
        answered_sample(ros, feed, node, cmds)
    held_from = feed.now()
    ros.spin_until(lambda: False, 0.1)
    assert node.core.supervisor.state == "held"
    safe = [c for c in cmds if c[0] > held_from]
    assert safe and all(c[1]["plate_rad"] / DEG == pytest.approx(0.926, abs=1e-9) for c in safe)
    # stamped 2 ms before a safe command just received, delivered after it (fresh for the gate)
    count = len(cmds)
    assert ros.spin_until(lambda: len(cmds) > count)
    stalled = cmds[-1][0] - 2_000_000
    manifold_sample(feed, stalled, 0.0028)
    ros.spin_until(lambda: False, 0.05)
    assert not any(c[0] == stalled for c in cmds)
    assert node.refused.get(OLDER) == 1
    answer = answered_sample(ros, feed, node, cmds)
    assert answer == pytest.approx(0.926 + 10.8, abs=1e-9) and node.core.supervisor.enabled
    stamps = [c[0] for c in cmds]
    assert stamps == sorted(stamps)


def test_adaptation_node_raises_ct_for_positive_s1(ros):
    """Modified law: dCt/dt = a1*S1*(T_L/J_e)/Ct.

    One 12 ms step at S1 = 5 rad/s adds 5e-4*5*193.4*0.012.
    """
    node = ros.add(
        AdaptationNode(
            context=ros.context, parameter_overrides=[Parameter("ct.law", value="modified")]
        )
    )
    assert node.core.ct.law == "modified"
    feed = Feed(ros, node)
    out = feed.collect("adaptation/estimates")
    sp = dict.fromkeys(TOPICS["speed_surface/state"].signals, 0.0)
    sp.update(s1_rad_s=5.0, torque_des_nm=67.7)
    mf = dict.fromkeys(TOPICS["manifold_surface/state"].signals, 0.0)
    mf.update(flow_in_des_kg_s=0.045, enabled=1.0, max_hat_kg_s=0.18)
    now = feed.now()
    feed.send("speed_surface/state", now, sp)
    feed.send("manifold_surface/state", now, mf)
    assert ros.spin_until(lambda: len(out) == 1)
    assert out[0][1]["ct_hat"] == pytest.approx(1.0 + 5e-4 * 5.0 * (67.7 / 0.35) * 0.012, rel=1e-9)


def test_mixins_do_not_shadow_rclpy_attributes(ros):
    """Our node plumbing overwrites nothing rclpy's Node or LifecycleNode keeps itself.

    (A dict named ``_guards`` once replaced rclpy's list of guard conditions
    and broke ``destroy_node``.)  Every attribute rclpy sets keeps its type.
    """
    import rclpy.lifecycle
    import rclpy.node

    plain = ros.add(SensorFiltersNode(context=ros.context))
    managed = ros.add(ManifoldSurfaceNode(context=ros.context))
    for node, base in ((plain, rclpy.node.Node), (managed, rclpy.lifecycle.LifecycleNode)):
        reference = base("reference_" + type(node).__name__.lower(), context=ros.context)
        theirs = {k: type(v) for k, v in vars(reference).items()}
        reference.destroy_node()
        changed = {
            k
            for k, v in vars(node).items()
            if k in theirs and type(v) is not theirs[k] and k != "_Node__executor_weakref"
        }  # set once the node joins an executor
        assert changed == set()


class _LifecycleService:
    """A managed node's get_state / change_state as the manager's clients see them; the first
    GetState reply is lost, as a reply is when the service's writer has not yet matched the
    client's reader."""

    def __init__(self, log):
        self.state, self.log, self.lost = State.PRIMARY_STATE_UNCONFIGURED, log, 0

    def client(self, kind):
        service = self

        class Client:
            def service_is_ready(self):
                return True

            def call_async(self, request):
                future = Future()
                service.log.append(kind)
                if kind == "get_state" and service.lost == 0:
                    service.lost = 1
                    return future  # never answered
                if kind == "change_state":
                    service.state = {
                        Transition.TRANSITION_CONFIGURE: State.PRIMARY_STATE_INACTIVE,
                        Transition.TRANSITION_ACTIVATE: State.PRIMARY_STATE_ACTIVE,
                    }[request.transition.id]
                    future.set_result(ChangeState.Response(success=True))
                else:
                    future.set_result(GetState.Response(current_state=State(id=service.state)))
                return future

            def remove_pending_request(self, future):
                service.log.append("abandoned")

        return Client()


def test_lifecycle_manager_asks_again_when_a_reply_is_lost(ros, monkeypatch):
    """The first GetState reply never comes: after RETRY_S (1 s) the manager abandons it and
    asks again, then configures and activates the node, well before transition_timeout_s
    (20 s) would have failed the bring-up."""
    now = [0.0]
    monkeypatch.setattr(lifecycle_manager.time, "monotonic", lambda: now[0])
    node = ros.add(
        lifecycle_manager.LifecycleManagerNode(
            context=ros.context, parameter_overrides=[Parameter("node_names", value="adaptation")]
        )
    )
    log = []
    service = _LifecycleService(log)
    node._lifecycle_clients["adaptation"] = (
        service.client("get_state"),
        service.client("change_state"),
    )
    for _ in range(200):  # 200 ticks of 50 ms: 10 s
        node._bring_up()
        now[0] += 0.05
    assert node.is_ready(), node.health()
    assert service.state == State.PRIMARY_STATE_ACTIVE
    # one lost reply, abandoned once, then get_state/configure, get_state/activate
    assert log == ["get_state", "abandoned", "get_state", "change_state"] + [
        "get_state",
        "change_state",
    ]
    # bring-up over: its 20 Hz timer stops, the report says ready; the start-up reports go on
    # (on the wall clock in lock-step, they put the manager into a short run's bag)
    assert node._bring_up_timer.is_canceled() and not node._startup_timer.is_canceled()
    assert node._ready_reported["ready"] is True


def test_recorder_ends_its_start_up_reports_at_the_first_sample(ros, tmp_path):
    """The recorder has no sample of its own: the first of the plant's ground truth (one every
    sample) ends its 20 Hz readiness reports, which only the plant's start gate reads; the
    message itself is recorded."""
    node = ros.add(
        RecorderNode(
            context=ros.context,
            parameter_overrides=[Parameter("bag_path", value=str(tmp_path / "bag"))],
        )
    )
    feed = Feed(ros)
    feed.collect("engine/ground_truth")  # matched with the recorder's reader too
    ros.spin_until(
        lambda: node.subscriptions_by_topic[node._sample_topic].get_publisher_count() > 0, 5.0
    )
    assert not node._startup_timer.is_canceled()
    truth = dict.fromkeys(TOPICS["engine/ground_truth"].signals, 0.0)
    feed.send("engine/ground_truth", H, truth)
    assert ros.spin_until(lambda: node._startup_timer.is_canceled(), 5.0)
    node.on_exit()
    from throttle_bags.reader import raw_messages

    recorded = [t for t, *_ in raw_messages(tmp_path / "bag") if t == "/engine/ground_truth"]
    assert recorded == ["/engine/ground_truth"]


def test_the_node_that_has_the_tick_feeds_its_processs_clocks(ros):
    """``take_clock``: two lock-step nodes of one process share one ``/clock`` subscription
    (``share_clock``); the first that takes the clock detaches it (none left on the graph), the
    other is told it is fed already, and a feed of 24 ms (two samples) sets both clocks.  A
    ``/clock`` from the domain then moves neither."""
    from rosgraph_msgs.msg import Clock

    from throttle_nodes.process import share_clock

    sim = [Parameter("use_sim_time", value=True)]
    a = ros.add(SensorFiltersNode(context=ros.context, parameter_overrides=sim))
    b = ros.add(SpeedSurfaceNode(context=ros.context, parameter_overrides=sim))
    assert share_clock([a, b])
    assert ros.spin_until(lambda: ros.node.count_subscribers("/clock") == 1)
    assert a.take_clock() and not b.take_clock()
    assert ros.spin_until(lambda: ros.node.count_subscribers("/clock") == 0)
    a.feed_clock(2 * H)
    assert a.get_clock().now().nanoseconds == b.get_clock().now().nanoseconds == 2 * H
    pub = ros.node.create_publisher(Clock, "/clock", 10)
    msg = Clock()
    msg.clock.sec = 100
    end = time.monotonic() + 0.3
    while time.monotonic() < end:
        pub.publish(msg)
        ros.spin_until(lambda: False, 0.02)
    assert a.get_clock().now().nanoseconds == b.get_clock().now().nanoseconds == 2 * H


def test_the_recorders_clock_is_the_clock_it_records(ros, tmp_path):
    """In lock-step the recorder's clock follows the ``/clock`` it records (one reader of the
    tick, not two): a tick of 3 s sets it before the tick is written, so the tick is recorded
    at its own time, 3 s.  Bytes too short for a time, or with 2e9 ns, leave the clock; a
    big-endian tick of 5 s (another encapsulation: read by rclpy's deserialisation) sets it."""
    import struct

    from rosgraph_msgs.msg import Clock

    from throttle_bags.reader import raw_messages

    node = ros.add(
        RecorderNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("bag_path", value=str(tmp_path / "bag")),
                Parameter("use_sim_time", value=True),
            ],
        )
    )
    pub = ros.node.create_publisher(Clock, "/clock", itf.topic_qos(itf.CLOCK))
    assert ros.spin_until(lambda: pub.get_subscription_count() == 2)  # its time source, its bag
    msg = Clock()
    msg.clock.sec = 3
    pub.publish(msg)
    assert ros.spin_until(lambda: node.get_clock().now().nanoseconds == 3_000_000_000, 5.0)
    assert ros.spin_until(lambda: pub.get_subscription_count() == 1)  # the bag's alone
    node._clock_tick(bytes([0, 1, 0, 0, 5]))
    node._clock_tick(bytes([0, 1, 0, 0]) + struct.pack("<iI", 4, 2_000_000_000))
    assert node.get_clock().now().nanoseconds == 3_000_000_000
    node._clock_tick(bytes([0, 0, 0, 0]) + struct.pack(">iI", 5, 0))
    assert node.get_clock().now().nanoseconds == 5_000_000_000
    node.on_exit()
    ticks = [(t, ns) for t, _, ns, _ in raw_messages(tmp_path / "bag") if t == "/clock"]
    assert ticks == [("/clock", 3_000_000_000)]
