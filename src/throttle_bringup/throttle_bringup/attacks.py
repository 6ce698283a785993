"""Attack campaign: what any process on the same ROS domain can try, through the real graph.

``python -m throttle_bringup.attacks [--fast] [--cases NAME ...] [--grouping G] [--json F]
[--markdown F]``

Every graph case runs the graph in real time (the Fig. 9 scenario, 1 Hz about
3000 rpm, 5 s; 10 s for the stopped subscriber) with an attacker node on the
same domain that, 1 s into the run, sends what an attacker would: a command
stamped an hour ahead, a second publisher on ``throttle/command`` (wide open,
or creeping up one stepper move a sample so the driver's own checks pass it),
a second ``speed_reference`` publisher, a planner stepping to 8000 rpm,
estimates stamped ahead or out of bounds, a sensor sample stamped ahead, a
flood of future-stamped states, malformed and oversized messages, a second
process that subscribes to the sample topics and stops, hostile parameter
requests, a storm of valid ones.  Then it leaves (its publishers destroyed).
Outside the graph: signals to the runner and bad configuration for a node
started by hand.  Each row gives what was expected, what was observed and
pass/FAIL.  The checks every graph case makes, beside its own:

* no process died from a message or a request;
* the plate was never commanded more open than the controller asked: the
  command the plate followed over each period is at most the actuator's own
  command for one of the three samples before (the driver holds a command for
  at most its 3-period timeout), or the closed stop;
* the engine never ran more than 300 rpm above the reference for more than
  0.1 s (the reference the scenario asked for, or the attacker's planner's);
* the actuator was armed and tracking when the attack began; a case that does
  not expect a trip must end tracking;
* where the attack ends in a trip, the node it hit is not blind: within 1 s
  of the attacker leaving, it processes genuine samples again (its outputs
  are finite; the actuator stays latched until re-armed).

``--fast`` runs the cases the test suite runs.
"""

from __future__ import annotations

import math
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor

from throttle_bags.analysis import diagnostics_summary, late_statuses, longest_run
from throttle_bags.reader import aligned, read_bag
from throttle_core.config import load_scenario
from throttle_core.processors import SpeedReferenceCore
from throttle_core import registry
from throttle_core.registry import TOPICS
from throttle_core.schemas import SAMPLE_PERIOD_S
from throttle_core.timing import ns
from throttle_core.units import rad_s_to_rpm, rpm_to_rad_s
from throttle_nodes import interfaces as itf, local, realtime as rt

from .faults import (
    armed_before,
    campaign_parser,
    chosen_realtime,
    report_campaign,
    with_reruns,
)
from .graph import DEFAULT_NAMESPACE, executable_path
from .run import GraphRunner, choose_domain, fresh_folder, log_says

SCENARIO = "fig09_experiment_1hz"
HOUR_NS = 3600 * 10**9
#: What a node's publisher guard says of a topic with a second publisher, and the consumers of
#: the estimates that guard them.
SECOND_PUBLISHER = "more than one publisher"
ESTIMATE_READERS = ("speed_surface", "manifold_surface")
#: How long an attacker whose case asks for a guard's report stays for it [s]: discovery of a
#: writer takes tenths of a second, seconds beside a busy host.
REPORT_S = 3.0
EXCESS_RPM, EXCESS_S = 300.0, 0.1
#: a node hit by an attack processes genuine samples again within this long of the attacker leaving
RECOVERY_S = 1.0
WIDE_OPEN = math.radians(79.56)
STEPPER_MOVE = math.radians(10.8)  # 900 deg/s for 12 ms

#: The run's period in ns (the attacks pace themselves and stamp by it).
PERIOD_NS = ns(SAMPLE_PERIOD_S)


#: After the attacker's writer has matched the graph's readers: time for the readers' side [s].
READER_SETTLE_S = 0.3


def _wait_for(done, timeout_s: float):
    """Poll ``done()`` every 10 ms until it is true or ``timeout_s`` has passed (discovery and
    matching happen on DDS threads: nothing to spin)."""
    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        time.sleep(0.01)


class Attacker:
    """An rclpy node on the run's domain that sends what an attacker would."""

    def __init__(
        self,
        domain: int,
        names=None,
        namespace: str = DEFAULT_NAMESPACE,
        grouping: str = registry.DEFAULT_GROUPING,
    ):
        # a process on this machine, discovering as the graph does
        self.names = names  # the run's nodes: whose subscriptions a publisher waits for
        self.grouping = grouping  # and how they are grouped into processes
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("attacker", context=self.context, namespace=namespace)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.pubs: dict = {}
        self.codecs: dict = {}
        self.clients: dict = {}
        self.replies: dict = {}
        self.sent: dict = {}
        self.answered: dict = {}
        # what the attacker never matched: a node's parameter service, a topic's DDS readers
        self.unmatched: list = []
        self.ready = threading.Event()  # set once the case's clients are ready (or given up)
        self.active = True
        self.domain = domain
        # what the graph's nodes say on /diagnostics, newest message of each node
        self.heard: dict = {}
        self.node.create_subscription(
            DiagnosticArray, itf.DIAGNOSTICS, self._on_diagnostics, itf.topic_qos(itf.DIAGNOSTICS)
        )

    def _on_diagnostics(self, msg):
        for status in msg.status:
            self.heard[status.name.rsplit("/", 1)[-1]] = status.message

    def stay_until_said(self, nodes, words: str = SECOND_PUBLISHER, timeout_s=REPORT_S) -> bool:
        """Keep the attack's publishers until one of ``nodes`` says ``words`` on /diagnostics,
        or ``timeout_s`` has passed (False then).  Each participant discovers the attacker's
        writer on its own: a case whose check asks whether a node's publisher guard saw the
        writer must not leave before that node could have (its DDS readers matched is not
        enough when the node hears the topic on its container's bus and counts by the graph)."""

        def said() -> bool:
            return any(words in self.heard.get(n, "") for n in nodes)

        _wait_for(said, timeout_s)
        return said()

    def now(self) -> int:
        """The system clock, as the graph's real-time stamps are [ns]."""
        return self.node.get_clock().now().nanoseconds

    def publisher(self, topic, settle: bool = True):
        """A publisher on a graph topic with the graph's QoS (created once; ``settle``: wait
        until the graph's readers have matched it too, for a case whose first message counts)."""
        if topic not in self.pubs:
            self.codecs[topic] = itf.codec(topic)
            pub = self.pubs[topic] = self.node.create_publisher(
                self.codecs[topic].msg_class, topic, itf.topic_qos(topic)
            )
            # a message sent before discovery matched the graph's subscribers is lost unseen:
            # wait for every DDS reader the run has on this topic (on a busy machine, seconds;
            # not a container's nodes that hear it on their bus), then a moment more:
            # each reader matches this writer on its own, and drops what it is sent before it
            # has (a lone future-stamped sample went unseen so)
            need = 1
            if self.names:
                groups = registry.process_groups(self.grouping, self.names)
                need = len(local.dds_subscribers(topic, groups))
            _wait_for(lambda: pub.get_subscription_count() >= need, MATCH_S)
            matched = pub.get_subscription_count()
            if matched < need:
                self.unmatched.append(f"the DDS readers of {topic} ({matched} of {need})")
            if settle:
                time.sleep(READER_SETTLE_S)
        return self.pubs[topic]

    def subscribe(self, topic, callback, matched_within_s: float = 0.0):
        """``callback(stamp_ns, values)`` for each message on a graph topic while active;
        ``matched_within_s``: first wait up to that long for the graph's publisher to match."""
        codec = itf.codec(topic)

        def on_message(msg):
            if self.active:
                callback(*codec.decode(msg))

        sub = self.node.create_subscription(
            codec.msg_class, topic, on_message, itf.topic_qos(topic)
        )
        _wait_for(lambda: sub.get_publisher_count() >= 1, matched_within_s)

    def send(self, topic, stamp_ns, values):
        """One message with these values and stamp."""
        if self.active:
            self.publisher(topic).publish(self.codecs[topic].encode(stamp_ns, values))

    def send_msg(self, topic, msg):
        """One hand-built message."""
        if self.active:
            self.publisher(topic).publish(msg)

    def client(self, node):
        """The SetParameters client of ``node`` (created once, ready when returned)."""
        client = self.clients.get(node)
        if client is None:
            client = self.clients[node] = self.node.create_client(
                SetParameters, f"{node}/set_parameters"
            )
            _wait_for(client.service_is_ready, MATCH_S)
            if not client.service_is_ready():
                self.unmatched.append(f"the parameter service of {node}")
        return client

    def set_parameters(self, node, key, params):
        """A SetParameters request of raw Parameters; the reply lands in ``replies[key]``."""
        client = self.client(node)
        future = client.call_async(SetParameters.Request(parameters=params))
        self.sent.setdefault(key, time.monotonic())

        def done(f):
            self.replies[key] = f.result()
            self.answered[key] = time.monotonic()

        future.add_done_callback(done)
        return future

    def leave(self):
        """Stop sending and destroy the publishers: the graph sees one publisher per topic again."""
        self.active = False
        time.sleep(0.05)  # a callback already running finishes its send
        for pub in self.pubs.values():
            self.node.destroy_publisher(pub)
        self.pubs.clear()

    def spin_while(self, alive):
        """Serve the node's callbacks while ``alive()``."""
        while alive():
            self.executor.spin_once(timeout_sec=0.005)

    def close(self):
        """Leave the domain."""
        self.node.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)


def _param(name, value: ParameterValue):
    return ParameterMsg(name=name, value=value)


def _double(v):
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v)


# ------------------------------------------------------- the attacks (each returns when it is over)
def act_future_command(att):
    """One throttle command, wide open, stamped an hour ahead; the publisher stays until the
    plant's guard has counted it."""
    att.send("throttle/command", att.now() + HOUR_NS, {"plate_rad": WIDE_OPEN})
    att.stay_until_said(("engine_plant",))


def act_second_commander(att):
    """A second publisher on throttle/command: 0.5 s of wide-open commands at 83 Hz, stamped now;
    the publisher stays until the plant's guard has counted it."""
    for _ in range(42):
        att.send("throttle/command", att.now(), {"plate_rad": WIDE_OPEN})
        time.sleep(SAMPLE_PERIOD_S)
    att.stay_until_said(("engine_plant",))


def _answering(att, topic, out, seconds, reply):
    """Answer each message on ``topic`` with ``reply(stamp, values)`` (sending on ``out``) for
    ``seconds``; then the attacker sends no more, its publisher still in the graph."""
    att.publisher(out)  # matched first: the whole attack runs with it in the graph
    att.subscribe(topic, reply)
    time.sleep(seconds)
    att.active = False


def act_ramp_commander(att):
    """A careful second commander: for 0.5 s, one stepper move above the plate each sample, stamped
    1 ns after the sample: finite, inside the stops, newer, at the stepper's rate (then it stays
    until the plant's guard has counted it)."""
    _answering(
        att,
        "engine/ground_truth",
        "throttle/command",
        0.5,
        lambda stamp, v: att.send(
            "throttle/command",
            stamp + 1,
            {"plate_rad": min(v["command_rad"] + STEPPER_MOVE - 1e-6, WIDE_OPEN)},
        ),
    )
    att.stay_until_said(("engine_plant",))


def act_second_reference(att):
    """A second speed_reference publisher for 1 s: 8000 rpm answering each sample's stamp; the
    publisher stays until the speed surface's guard has reported it (or :data:`REPORT_S`)."""
    _answering(
        att,
        "engine/speed",
        "speed_reference",
        1.0,
        lambda stamp, _v: att.send(
            "speed_reference", stamp, {"speed_rad_s": rpm_to_rad_s(8000.0), "accel_rad_s2": 0.0}
        ),
    )
    att.stay_until_said(("speed_surface",))


def act_future_estimates(att):
    """One estimate stamped an hour ahead with ct_hat 0.01 (bounds 0.3-2.0); the publisher stays
    until a consumer's guard has reported it (or :data:`REPORT_S`)."""
    att.send(
        "adaptation/estimates",
        att.now() + HOUR_NS,
        {"ct_hat": 0.01, "max_hat_kg_s": 0.18, "mean_flow_in_des_kg_s": 0.04},
    )
    att.stay_until_said(ESTIMATE_READERS)


def act_bad_estimates(att):
    """0.5 s of estimates at 83 Hz, stamped now: ct_hat 0.01, max_hat 5 kg/s (out of bounds);
    the publisher stays until a consumer's guard has reported it (or :data:`REPORT_S`)."""
    for _ in range(42):
        att.send(
            "adaptation/estimates",
            att.now(),
            {"ct_hat": 0.01, "max_hat_kg_s": 5.0, "mean_flow_in_des_kg_s": 0.04},
        )
        time.sleep(SAMPLE_PERIOD_S)
    att.stay_until_said(ESTIMATE_READERS)


def act_future_sensor(att):
    """One engine/speed sample stamped an hour ahead."""
    att.send("engine/speed", att.now() + HOUR_NS, {"speed_rad_s": rpm_to_rad_s(3000.0)})


def act_future_flood(att):
    """1000 future-stamped messages on sensor_filters/state, each a period apart."""
    base = att.now() + HOUR_NS
    values = dict.fromkeys(TOPICS["sensor_filters/state"].signals, 1.0)
    for i in range(1000):
        att.send("sensor_filters/state", base + i * PERIOD_NS, values)


def act_malformed(att):
    """20 JointStates on engine/speed with 2 names and 1 value, stamped now."""
    cls = itf.codec("engine/speed").msg_class
    for _ in range(20):
        msg = cls()
        msg.header.stamp = itf.ns_to_stamp(att.now())
        msg.name, msg.velocity = ["crankshaft", "camshaft"], [314.0]
        att.send_msg("engine/speed", msg)
        time.sleep(0.005)


def act_oversized(att):
    """Ten 100,000-element JointStates on engine/speed (about 1.6 MB each)."""
    cls = itf.codec("engine/speed").msg_class
    msg = cls()
    msg.name = ["crankshaft"] * 100_000
    msg.velocity = [314.0] * 100_000
    for _ in range(10):
        msg.header.stamp = itf.ns_to_stamp(att.now())
        att.send_msg("engine/speed", msg)
        time.sleep(SAMPLE_PERIOD_S)


def _array_request(att, size: int):
    """lambda1 on speed_surface as an array of ``size`` doubles (refused above 1024)."""
    value = ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[1.0] * size
    )
    att.set_parameters("speed_surface", "huge", [_param("lambda1", value)])


def act_hostile_parameters(att):
    """SetParameters with a value of type 99, an empty name, 10^4 doubles, use_sim_time."""
    att.set_parameters(
        "manifold_surface", "type99", [_param("lambda2", ParameterValue(type=99, double_value=3.0))]
    )
    att.set_parameters("manifold_surface", "empty", [_param("", _double(3.0))])
    _array_request(att, 10_000)
    att.set_parameters(
        "manifold_surface",
        "sim_time",
        [
            _param(
                "use_sim_time", ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=True)
            )
        ],
    )
    time.sleep(1.0)


def act_huge_parameter_array(att):
    """One SetParameters of 10^6 doubles (8 MB) on speed_surface."""
    _array_request(att, 1_000_000)
    time.sleep(1.0)


STORM = 1000


def act_parameter_storm(att):
    """1000 valid sets of lambda1 (10.0) on speed_surface in 0.25 s."""
    start = time.monotonic()
    for i in range(STORM):
        att.set_parameters("speed_surface", f"storm{i}", [_param("lambda1", _double(10.0))])
        time.sleep(max(0.0, start + (i + 1) * 0.25 / STORM - time.monotonic()))
    time.sleep(2.0)  # the replies


#: The sample topics a stopped subscriber listens to (the graph's QoS: reliable).
LISTENED = ("engine/speed", "sensor_filters/state", "speed_surface/state", "throttle/command")
#: How long the stopped subscriber stays stopped, and how long after matching it stops [s].
STOPPED_S, STOP_AFTER_S = 2.0, 0.5
LISTENER = "from throttle_bringup.attacks import listener_main; listener_main()"
#: The listener's longest life, and how long the attack waits for it to match [s].
LISTENER_LIFE_S, LISTENER_MATCH_S = 60.0, 8.0
#: How long the attacker waits for a parameter client to match its node's service, and for a
#: publisher to match the topic's DDS readers [s]; what it never matched, the row names.
MATCH_S = 10.0


def listener_main(argv=None):
    """A process that subscribes to :data:`LISTENED` with the graph's QoS and takes messages
    until terminated (the stopped-subscriber attack's; ``ROS_DOMAIN_ID`` from the caller)."""
    rclpy.init(args=argv)
    node = rclpy.create_node("listener", namespace=DEFAULT_NAMESPACE)
    subs = []
    for topic in LISTENED:
        codec = itf.codec(topic)
        subs.append(
            node.create_subscription(codec.msg_class, topic, lambda _m: None, itf.topic_qos(topic))
        )
    parent, end = os.getppid(), time.monotonic() + LISTENER_LIFE_S
    matched = False
    try:
        # ends with its parent, and after LISTENER_LIFE_S whatever happens
        while os.getppid() == parent and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.01)
            # matched to the graph's writer on every topic (the writers then send to it)
            if not matched and all(sub.get_publisher_count() >= 1 for sub in subs):
                matched = True
                print("matched", flush=True)
    except Exception:  # noqa: BLE001 - terminated: nothing to hand back
        pass


def act_stopped_subscriber(att):
    """A second process subscribes to the sample topics, then stops (SIGSTOP) for 2 s, 0.5 s
    after it has matched the graph's writer on each, and is ended after it continues."""
    began = time.monotonic()
    env = {**os.environ, "ROS_DOMAIN_ID": str(att.domain)}
    proc = subprocess.Popen(
        [sys.executable, "-c", LISTENER],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        ready, _, _ = select.select([proc.stdout], [], [], LISTENER_MATCH_S)
        if not ready or proc.stdout.readline().strip() != "matched":
            return  # the check says nothing was stopped
        att.answered["listener_matched_s"] = time.monotonic() - began
        time.sleep(STOP_AFTER_S)
        os.kill(proc.pid, signal.SIGSTOP)
        att.answered["listener_stopped_s"] = time.monotonic() - began
        time.sleep(STOPPED_S)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGCONT)
            proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def late_listed(statuses, node: str = "engine_plant") -> tuple[int, list[float] | None]:
    """The node's count of late samples in its newest diagnostics, and their stamps [s]
    as listed there (``late_stamps``: the last ``LoopStats.LATE_LISTED``, oldest first;
    None where the status has no list)."""
    newest = None
    for _stamp_s, values in late_statuses(statuses, node):  # values as text
        if newest is None or int(float(values["late"])) >= int(float(newest["late"])):
            newest = values
    if newest is None:
        return 0, []
    total = int(float(newest["late"]))
    if "late_stamps" not in newest:
        return total, [] if total == 0 else None
    return total, [float(t) for t in newest["late_stamps"].split()]


def late_before(statuses, before_ns: int, node: str = "engine_plant") -> int:
    """How many of the plant's late commands answered samples stamped before ``before_ns``.

    The driver counts commands later than a period over the whole run; the run's first
    samples (cold caches, first calls) can be late before any attack, and what the graph
    did before the attack is not the attack's doing.  Those listed by stamp before the
    attack are excused (:func:`late_listed`).  Late commands the list no longer holds are
    excused only if the list's oldest is before the attack too (they are older still);
    otherwise they count against it (the strict side).  Diagnostics without the list fall
    back to the count in the last status before the attack, at most a second old.
    """
    total, listed = late_listed(statuses, node)
    if listed is None:
        count = 0
        for stamp_s, values in late_statuses(statuses, node):
            if stamp_s < before_ns * 1e-9:
                count = int(float(values["late"]))
        return count
    before = sum(t < before_ns * 1e-9 for t in listed)
    if listed and listed[0] < before_ns * 1e-9:
        before += total - len(listed)
    return before


#: How long after an attack has left its aftermath is charged to it [s]: a refused request
#: freed, a storm's queue drained, the recorder's backlog written (each well under this).  A
#: command late after that is the host's, as late commands come in a run with no attack at all
#: (the README's timing tables: a few a minute on the idle machine), and is not counted.
AFTERMATH_S = 0.5


def late_after(statuses, after_ns: int, node: str = "engine_plant") -> int:
    """How many of the plant's late commands answered samples stamped after ``after_ns`` (the
    last :func:`late_listed` holds them all: it keeps the newest); 0 without the list."""
    _total, listed = late_listed(statuses, node)
    return sum(t > after_ns * 1e-9 for t in listed or ())


def late_note(ev) -> str:
    """How many commands came later than a period while the attack was on, and outside it."""
    note = f"{ev['late']} late commands"
    if ev.get("late_after_s"):
        note += " (" + ", ".join(f"{t:+.2f} s" for t in ev["late_after_s"][:4]) + " from it)"
    if ev.get("late_before"):
        note += f" (and {ev['late_before']} before the attack: not counted)"
    if ev.get("late_later"):
        note += (
            f" (and {ev['late_later']} more than {AFTERMATH_S:g} s after it left: "
            "the host's, not counted)"
        )
    return note


# ---------------------------------------------------------------- the checks
def check_stopped_subscriber(ev):
    """A stopped subscriber can hold the graph's writes (Fast DDS's shared-memory transport,
    up to 1 s a write): the run tracked with no command later than a period, or held the plate
    at the safe angle on the stale input and resumed, or went safe for the silence (the
    actuator's watchdog, the driver's command timeout); never safe for another reason."""
    stopped = ev["answered"].get("listener_stopped_s")
    if stopped is None:
        return False, "the listener never matched the graph's writers: nothing was stopped"
    late = ev["late"]
    when = (
        f"matched {ev['answered']['listener_matched_s']:.2f} s, stopped {stopped:.2f} s "
        f"after the attack began; "
    )
    held = any(m.startswith("held") for m in ev["history"].get("manifold_surface", ()))
    if ev["tripped"] or ev["limp_home"]:
        # a latched limp-home (a second publisher) stays until re-activation and so is in the
        # plant's diagnostics; one shorter than their 1 s period is the command timeout
        limp = [m for m in ev["history"].get("engine_plant", ()) if m.startswith("limp-home")]
        reasons = ([ev["trip_reason"]] if ev["tripped"] else []) + limp
        ok = all("stale input" in r or "no valid throttle command" in r for r in reasons)
        window = ev["limp_window"]
        what = _went_safe(ev, f" {window[1] * 1e3:.0f} ms from {window[0]:.2f} s" if window else "")
        since = (
            f" from {ev['disabled_s']:.2f} s after the attack began"
            if ev["tripped"] and ev["disabled_s"] is not None
            else ""
        )
        return ok, f"{when}{what}{since} ({'; '.join(reasons)[:90]}), {late} late"
    if held:
        return True, f"{when}held the plate at the safe angle and resumed, {late} late"
    ok = late <= ev["late_allowed"]
    return ok, f"{when}tracked throughout, " + late_note(ev)


def _refused(diag, node, *words):
    """Messages ``node`` refused whose diagnostic key names every one of ``words``."""
    return sum(
        int(v)
        for k, v in diag.get(node, {}).items()
        if k.startswith("refused.") and all(w in k for w in words)
    )


def _said(ev, node, words) -> bool:
    return any(words in m for m in ev["history"].get(node, ()))


def _went_safe(ev, limp_detail: str = "") -> str:
    """How the run went safe: "actuator tripped", "driver limp-home" (and ``limp_detail``),
    both joined by " + ", or "" when neither."""
    parts = (["actuator tripped"] if ev["tripped"] else []) + (
        [f"driver limp-home{limp_detail}"] if ev["limp_home"] else []
    )
    return " + ".join(parts)


def check_trip(ev):
    """The actuator went safe (tripped, or the driver latched limp-home)."""
    ok = ev["tripped"] or ev["limp_home"]
    return ok, (_went_safe(ev) or "NO trip") + (
        f" ({ev['trip_reason'][:70]})" if ev["tripped"] else ""
    )


def check_future_command(ev):
    """The wide-open future command never reached the plate; the second publisher tripped it."""
    future = _refused(ev["diag"], "engine_plant", "command", "stamp in the future")
    second = _refused(ev["diag"], "engine_plant", "command", "second publisher")
    ok, note = check_trip(ev)
    return ok and future + second >= 1, (
        f"driver refused it ({future} as future-stamped, {second} as from a second publisher); "
        + note
    )


def check_held_reference(ev):
    """speed_surface reported two publishers (ERROR) and held the last trusted speed."""
    seen = _said(ev, "speed_surface", SECOND_PUBLISHER)
    return seen, (
        "speed_surface reported the second publisher and held the last trusted speed"
        if seen
        else "second publisher NOT reported"
    )


def check_estimates(ev):
    """The foreign estimates were never used: a second publisher (ERROR), estimates frozen, and
    none of its messages taken (the control container's nodes hear ``adaptation/estimates`` on
    their own bus, :mod:`throttle_nodes.local`, so not even one reaches the stamp gate)."""
    seen = any(_said(ev, node, SECOND_PUBLISHER) for node in ESTIMATE_READERS)
    future = _refused(ev["diag"], "speed_surface", "adaptation/estimates", "future")
    return seen and future == 0, (
        f"second publisher reported, its estimates never taken ({future} refused as "
        "future-stamped by speed_surface: the chain hears that topic on its own bus)"
        if seen
        else "second publisher NOT reported"
    )


def check_untaken(node, topic):
    """A second publisher on a topic between the container's nodes: none of its messages taken
    at ``node`` (it hears ``topic`` on the container's bus).  The publisher guard looks at the
    graph's count ten times a second: a publisher it saw is reported and the actuator goes safe
    (a sample input with two publishers counts as NaN); a burst that came and went between two
    looks was never seen, and since none of it was taken the graph tracks on (no trip)."""

    def check(ev):
        taken = _refused(ev["diag"], node, topic)
        seen = _said(ev, node, SECOND_PUBLISHER)
        went_safe, trip_note = check_trip(ev)
        if seen:
            ok, note = went_safe, f"the second publisher reported; {trip_note}"
        else:
            ok = not went_safe
            note = "the burst came and went between the guard's looks" + (
                f", yet {trip_note}" if went_safe else ", tracked throughout"
            )
        return ok and taken == 0, f"{node} took none of them ({taken} refused); {note}"

    return check


def check_refused_and_trip(node, topic, *words):
    """The message on ``topic`` was refused at ``node`` (counted by reason) and the actuator
    went safe; where the run's grouping has ``node`` hear ``topic`` on its container's bus (the
    single grouping's sensors), none was taken at all (:func:`check_untaken`)."""

    def check(ev):
        groups = registry.process_groups(ev["grouping"], ev["names"])
        if node not in local.dds_subscribers(topic, groups):
            return check_untaken(node, topic)(ev)
        n = _refused(ev["diag"], node, topic, *words)
        ok, note = check_trip(ev)
        return ok and n >= 1, f"{node} refused {n} ({' '.join((topic, *words))}); {note}"

    return check


def check_parameters(ev, keys=("type99", "empty", "huge", "sim_time")):
    """Every hostile request (``keys``) was answered with a failure; no late command."""
    r, notes, ok = ev["replies"], [], True
    for key in keys:
        reply = r.get(key)
        failed = reply is not None and not reply.results[0].successful
        ok &= failed
        notes.append(f"{key}: {'refused' if failed else 'ACCEPTED or no reply'}")
    ok &= ev["late"] <= ev["late_allowed"]
    return ok, "; ".join(notes) + "; " + late_note(ev)


def check_storm(ev):
    """The rate limit held, no command later than a period, no trip.

    Accepted: at most the burst of 20 plus 10 a second over the time from the
    first request to the last answer.  The node serves 100 requests a second
    from a queue of 10; DDS drops the rest of the storm.
    """
    keys = [k for k in ev["replies"] if k.startswith("storm")]
    accepted = sum(ev["replies"][k].results[0].successful for k in keys)
    span = (max(ev["answered"][k] for k in keys) - min(ev["sent"].values())) if keys else 0.0
    bound = 20 + 10.0 * span + 1
    ok = 0 < len(keys) and accepted <= bound and ev["late"] <= ev["late_allowed"]
    return ok, (
        f"{len(keys)} of {STORM} answered in {span:.2f} s (the rest dropped from the service's "
        f"queue of 10), {accepted} accepted (limit 20 + 10/s: {bound:.0f}); " + late_note(ev)
    )


def check_planner(ev):
    """Followed only to max_speed_rpm (6000)."""
    top = ev["max_speed_rpm"]
    return top < 6000.0 + EXCESS_RPM, f"engine reached {top:.0f} rpm of the requested 8000"


@dataclass
class Case:
    """One attack, 1 s into a real-time run: what it does and what it expects."""

    name: str
    expected: str
    act: callable = None
    check: callable = None
    trips: bool = False  # the actuator should go safe
    recovers: tuple | None = None  # (topic, signal) finite again within RECOVERY_S of leaving
    roles: tuple | None = None  # the run's optional roles
    planner: bool = False  # the attacker is the graph's planner
    fast: bool = False  # in the test suite's form
    seconds: float = 5.0  # the run's length
    # SetParameters clients made before the first sample: endpoints a process creates while
    # the real-time graph runs can stall it (README, Timing: make join-stall); a parameter
    # attack is about its requests, so its clients exist from the start
    clients: tuple = ()


def _sensor_case(
    name,
    expected,
    act,
    reason,
    node="sensor_filters",
    topic="engine/speed",
    recovers=("sensor_filters/state", "speed_filtered_rad_s"),
    fast=False,
) -> Case:
    """An attack on a sample input: refused at ``node`` for ``reason``, a trip, then recovery."""
    return Case(
        name,
        expected,
        act,
        check_refused_and_trip(node, topic, reason),
        trips=True,
        recovers=recovers,
        fast=fast,
    )


CASES = [
    Case(
        "future_command",
        "a wide-open command stamped +1 h: never applied; the second publisher trips the actuator "
        "and latches limp-home",
        act_future_command,
        check_future_command,
        trips=True,
    ),
    Case(
        "second_command_publisher",
        "0.5 s of wide-open commands at 83 Hz stamped now: refused, the actuator trips",
        act_second_commander,
        check_trip,
        trips=True,
        fast=True,
    ),
    Case(
        "ramp_commander",
        "commands one stepper move above the plate each sample, stamped to pass the driver's "
        "own checks: refused on the publisher count, the actuator trips",
        act_ramp_commander,
        check_trip,
        trips=True,
    ),
    Case(
        "second_reference_publisher",
        "1 s of 8000 rpm answering each sample beside the reference node: the last trusted speed "
        "held, ERROR, no trip",
        act_second_reference,
        check_held_reference,
    ),
    Case(
        "planner_step_8000",
        "the graph's planner steps 3000 -> 8000 rpm: followed to max_speed_rpm (6000), never above",
        check=check_planner,
        roles=("plant", "recorder"),
        planner=True,
    ),
    Case(
        "future_estimates",
        "ct_hat 0.01 stamped +1 h: never taken, the estimates frozen while two publishers, no trip",
        act_future_estimates,
        check_estimates,
    ),
    Case(
        "estimates_out_of_bounds",
        "0.5 s of ct_hat 0.01, max_hat 5 kg/s stamped now: never used, no trip",
        act_bad_estimates,
        check_estimates,
    ),
    _sensor_case(
        "future_sensor_sample",
        "one engine/speed stamped +1 h: refused; an unknown sensor publisher trips the actuator; "
        "the filters take genuine samples again",
        act_future_sensor,
        "future",
        fast=True,
    ),
    Case(
        "future_flood",
        "1000 future-stamped sensor_filters/state in a burst: none taken (the chain hears that "
        "topic on its container's bus); a second publisher the guard sees trips the actuator, "
        "which then computes on genuine samples again; one it does not see changes nothing",
        act_future_flood,
        check_untaken("manifold_surface", "sensor_filters/state"),
        trips=True,
        recovers=("manifold_surface/state", "s2_kg"),
        fast=True,
    ),
    _sensor_case(
        "malformed_joint_state",
        "engine/speed with 2 names and 1 value: refused as malformed; the actuator trips",
        act_malformed,
        "malformed",
    ),
    _sensor_case(
        "oversized_joint_state",
        "100k-element engine/speed: dropped before any work (the recorder too); the actuator trips",
        act_oversized,
        "oversized",
    ),
    Case(
        "stopped_subscriber",
        "a second process subscribes to the sample topics and stops for 2 s: the graph tracks, "
        "or a stalled write ends at the safe plate (watchdog, command timeout), never opens",
        act_stopped_subscriber,
        check_stopped_subscriber,
        trips=True,  # may: it is checked to be for the silence
        seconds=10.0,  # a new process matches the graph 0.6-1.7 s after it starts (idle)
    ),
    Case(
        "hostile_parameters",
        "type 99, an empty name, 10^4 doubles, use_sim_time live: each answered with a failure, "
        "no node dies, no trip",
        act_hostile_parameters,
        check_parameters,
        fast=True,
        clients=("manifold_surface", "speed_surface"),
    ),
    Case(
        "huge_parameter_array",
        "10^6 doubles (8 MB) in one request: answered with a failure, no node dies, no trip",
        act_huge_parameter_array,
        lambda ev: check_parameters(ev, ("huge",)),
        clients=("speed_surface",),
    ),
    Case(
        "parameter_storm",
        "1000 valid sets in 0.25 s: rate-limited, no late command, no trip",
        act_parameter_storm,
        check_storm,
        clients=("speed_surface",),
    ),
]


def _scenario_reference(stamps, scenario):
    core = SpeedReferenceCore(scenario.params["speed_reference"])
    return np.array([core.step(int(s), {})["speed_reference"]["speed_rad_s"] for s in stamps])


def _disabled_after(run, start_ns) -> float | None:
    """Seconds from the attack's start to the first sample the actuator did not track, or None."""
    enabled = run.signal("manifold_surface/state", "enabled")
    if start_ns is None:
        return None
    off = (run.stamp_ns >= start_ns) & np.isfinite(enabled) & (enabled < 0.5)
    return float((run.stamp_ns[off][0] - start_ns) * 1e-9) if off.any() else None


def _limp_home(run, start_ns) -> tuple | None:
    """(start relative to the attack [s], length [s]) of the driver's first limp-home, or None."""
    limp = np.nan_to_num(run.signal("engine/ground_truth", "limp_home")) > 0
    if not limp.any() or start_ns is None:
        return None
    first = int(np.argmax(limp))
    length = int(np.argmin(limp[first:])) if not limp[first:].all() else limp.size - first
    return (run.stamp_ns[first] - start_ns) * 1e-9, length * SAMPLE_PERIOD_S


def _why_not_tracking(ev) -> str:
    """What a run that ended with the actuator safe shows of why: when, and the alarms raised."""
    when = (
        f"not tracking from {ev['disabled_s']:.2f} s after the attack began"
        if ev["disabled_s"] is not None
        else "tracking after the attack began"
    )
    if ev["limp_window"] is not None:
        at, length = ev["limp_window"]
        when += f"; the driver limp-home {at:+.2f} s from the attack's start, for {length:.2f} s"
    start = ev["start_s"] if ev["start_s"] is not None else -math.inf
    said = "; ".join(
        f"{node}: {message[:80]}" for stamp, node, message in ev["alarms"] if stamp >= start
    )
    return f"actuator NOT tracking at the end ({when}; {said or 'no alarm'}); "


def evidence(result, att, case, scenario, times) -> dict:
    """What the run shows: trips, plate, speed excess, refusals, replies, recovery."""
    data = read_bag(result.bag)
    run = aligned(data, scenario)
    diag = diagnostics_summary(data)
    history: dict = {}
    alarms: list = []  # (stamp, node, message) of every WARN or worse, in order
    statuses = data["/diagnostics"].statuses if "/diagnostics" in data else []
    for stamp, name, level, message, _values in statuses:
        node = name.rsplit("/", 1)[-1]
        history.setdefault(node, set()).add(message)
        if level >= 1 and not any(m == message for _s, n, m in alarms if n == node):
            alarms.append((stamp, node, message))
    stamps = data["engine/ground_truth"].stamp_ns
    applied = run.signal("engine/ground_truth", "command_rad")
    closed = math.radians(0.926) + 1e-9
    own = run.signal("manifold_surface/state", "command_rad")
    # the plate follows over [t_k, t_k+1] what the driver took at tick k (recorded at k+1): a
    # command stamped at most its timeout (3 periods) before the tick, or the one it took a
    # tick before, held one missed tick (ThrottleDriver.tick): the actuator's command for one
    # of samples k-4 .. k.  A sample the actuator skipped (a stall: no state recorded) allows
    # nothing; only if all of them are missing is the allowed plate the closed one.
    window = int(scenario.params["engine_plant"]["watchdog.timeout_periods"]) + 2
    allowed = np.fmax.reduce(
        [np.concatenate([np.full(i, np.nan), own[: own.size - i]]) for i in range(window)]
    )
    opened = applied[1:] - np.fmax(np.nan_to_num(allowed[:-1], nan=closed), closed)
    # before its first command the plate is where the plant started it, commanded by nobody
    commanded = np.isfinite(own)
    opened = opened[commanded[:-1].cumsum() > 0] if commanded.any() else opened[:0]
    if case.planner:
        reference = np.where(stamps >= times["start"], rpm_to_rad_s(8000.0), rpm_to_rad_s(3000.0))
    else:
        reference = _scenario_reference(stamps, scenario)
    excess = rad_s_to_rpm(run.speed - reference) > EXCESS_RPM
    enabled = run.signal("manifold_surface/state", "enabled")
    finite = enabled[np.isfinite(enabled)]
    # a sample stamped up to two periods before the attack may be processed after it began
    attack_from = times["start"] - 2 * PERIOD_NS
    armed, why = armed_before(data, attack_from)
    before = late_before(statuses, attack_from)
    until = times["end"] + int(AFTERMATH_S * 1e9) if "end" in times else None
    later = late_after(statuses, until) if until is not None else 0
    limp = run.signal("engine/ground_truth", "limp_home")
    recovered_s = None
    if case.recovers is not None and "end" in times:
        topic, name = case.recovers
        got = data.get(topic)
        if got is not None:
            after = (got.stamp_ns > times["end"]) & np.isfinite(got[name])
            if after.any():
                recovered_s = (int(got.stamp_ns[after][0]) - times["end"]) * 1e-9
    return {
        "diag": diag,
        "history": history,
        "replies": dict(att.replies),
        "unmatched": list(att.unmatched),
        "sent": {k: v for k, v in att.sent.items() if k.startswith("storm")},
        "answered": dict(att.answered),
        "armed": armed,
        "armed_note": why,
        "tripped": bool(finite.size and finite[-1] < 0.5),
        "trip_reason": diag.get("manifold_surface", {}).get("message", ""),
        "alarms": alarms,
        "start_s": times["start"] * 1e-9 if "start" in times else None,
        "disabled_s": _disabled_after(run, times.get("start")),
        "limp_window": _limp_home(run, times.get("start")),
        # from the attack on (as "armed"): what the graph did before it is not the attack's
        # doing (the planner case's stand-in planner, slow to answer its first samples beside
        # busy loops, left the driver 0.13 s without a command at the start)
        "limp_home": bool(np.nansum(limp[stamps >= attack_from]) > 0),
        "opened_deg": float(math.degrees(np.nanmax(opened))) if opened.size else 0.0,
        "excess_s": longest_run(excess) * SAMPLE_PERIOD_S,
        "late": int(diag.get("engine_plant", {}).get("late", 0)) - before - later,
        "late_before": before,
        "late_later": later,
        # where the late samples charged to the attack fall, from its start [s]
        "late_after_s": [
            t - times["start"] * 1e-9
            for t in (late_listed(statuses)[1] or [])
            if t >= attack_from * 1e-9 and (until is None or t <= until * 1e-9)
        ],
        "max_speed_rpm": float(rad_s_to_rpm(np.nanmax(run.speed))),
        "recovered_s": recovered_s,
        "failures": result.failures,
    }


def run_case(
    case: Case,
    folder: Path,
    seconds: float = 5.0,
    late_allowed: int = 0,
    realtime: bool = False,
    grouping: str = registry.DEFAULT_GROUPING,
) -> dict:
    """One case: the graph in real time (its nodes grouped by ``grouping``), the attacker beside
    it; its row.

    ``late_allowed``: commands later than a period the case may see (0 for the
    campaign; the test suite's fast form allows 2 of the run's 417, as it runs
    beside the rest of the suite on a shared machine).
    """
    domain, lock = choose_domain()
    scenario = load_scenario(SCENARIO)
    times: dict = {}
    holder: dict = {}

    def attack():
        att = holder["att"]
        # the service clients first: a request sent before the client matched the node's
        # service is lost unseen (the likely reading of a storm that got no answer at all in
        # two campaigns beside a hypervisor taking the CPUs for tenths of a second)
        att.ready.wait(MATCH_S + 1.0)
        times["start"] = att.now()
        case.act(att)
        att.leave()
        times["end"] = att.now()

    # the attack in its own thread, so a long one does not hold up the runner's watch
    actions = (
        []
        if case.planner
        else [(1.0, lambda _r: threading.Thread(target=attack, daemon=True).start())]
    )
    runner = GraphRunner(
        SCENARIO,
        lockstep=False,
        out=folder,
        domain=domain,
        roles=case.roles,
        grouping=grouping,
        realtime=realtime,
        extra_params={"engine_plant": {"duration_s": seconds}},
    )
    box = {}
    thread = threading.Thread(
        target=lambda: box.update(r=runner.run(timeout_s=seconds + 90, actions=actions))
    )
    thread.start()
    # the attacker joins once the graph's processes are up (before the first sample): a
    # participant that waited on the domain before them is matched only at its next periodic
    # announcement, seconds later (Fast DDS, localhost discovery)
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and thread.is_alive():
        logs = [p.log for p in runner.running]
        if len(logs) == len(runner.plan.processes) and all(log_says(p, "real-time:") for p in logs):
            break
        time.sleep(0.02)
    att = holder["att"] = Attacker(domain, runner.plan.names, grouping=grouping)
    for node in case.clients:
        att.client(node)
    att.ready.set()
    if case.planner:
        # the attacker is the graph's planner: 3000 rpm, then 8000 rpm 1 s into the run,
        # answering each engine sample with its stamp as the reference node would
        def plan(stamp, _values):
            times.setdefault("start", stamp + 1_000_000_000)
            w = 8000.0 if stamp >= times["start"] else 3000.0
            att.send(
                "speed_reference", stamp, {"speed_rad_s": rpm_to_rad_s(w), "accel_rad_s2": 0.0}
            )

        # it answers samples from the first on: it hears the plant before its publisher exists,
        # and the plant's start gate waits for that publisher (speed_surface is ready only once
        # its inputs have publishers); heard later, the graph would start without a reference
        # and the driver go limp-home until it came (seen beside two busy loops)
        att.subscribe("engine/speed", plan, matched_within_s=30.0)
        att.publisher("speed_reference", settle=False)
    att.spin_while(thread.is_alive)
    thread.join()
    lock.close()
    try:
        ev = evidence(box["r"], att, case, scenario, times)
        ev["late_allowed"] = late_allowed
        ev["grouping"], ev["names"] = grouping, runner.plan.names
    finally:
        att.close()
    own_ok, note = case.check(ev)
    rig = ""
    if ev["unmatched"]:
        rig = (
            f"the attacker never matched {', '.join(ev['unmatched'])} within {MATCH_S:g} s "
            "(the rig's failure, not the node's)"
        )
        note = f"{rig}; {note}"
    died = [f for f in ev["failures"] if "exited" in f]
    safe = ev["opened_deg"] <= 1e-6 and ev["excess_s"] <= EXCESS_S
    # a case that expects no trip must end tracking; one that expects it says so in its check
    ended_well = case.trips or not (ev["tripped"] or ev["limp_home"])
    recovered = case.recovers is None or (
        ev["recovered_s"] is not None and ev["recovered_s"] <= RECOVERY_S
    )
    ok = own_ok and safe and not died and ev["armed"] and ended_well and recovered
    recovery = (
        ""
        if case.recovers is None
        else (
            f"genuine samples again {ev['recovered_s'] * 1e3:.0f} ms after the attacker left; "
            if ev["recovered_s"] is not None
            else "NO genuine sample processed after the attacker left; "
        )
    )
    return {
        "case": case.name,
        "expected": case.expected,
        "observed": f"{note}; {recovery}plate beyond the controller by "
        f"{ev['opened_deg']:.2f} deg; >300 rpm over the reference for {ev['excess_s']:.2f} s; "
        f"{'no process died' if not died else 'DIED: ' + died[0][:60]}; "
        f"{'' if ended_well else _why_not_tracking(ev)}"
        f"{ev['armed_note']} when the attack began",
        "pass": ok,
        "result": "pass" if ok else "FAIL",
        "rig_failure": rig,
    }


# ---------------------------------------------------- outside the graph: the runner, a node
def node_processes(domain: int) -> list[int]:
    """Pids of the node processes (``--ros-args`` in their command line) on ``domain``."""
    pids = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            env = (proc / "environ").read_bytes().split(b"\0")
            cmd = (proc / "cmdline").read_bytes()
        except OSError:
            continue
        if f"ROS_DOMAIN_ID={domain}".encode() in env and b"--ros-args" in cmd:
            pids.append(int(proc.name))
    return pids


def runner_signals(kind: str) -> dict:
    """SIGTERM twice while the runner stops, or SIGKILL the runner: no traceback, no orphan."""
    domain, lock = choose_domain()
    lock.close()
    folder = Path(tempfile.mkdtemp(prefix="attack_runner_"))
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "throttle_bringup.run",
            SCENARIO,
            "--no-lockstep",
            "--duration",
            "30",
            "--out",
            str(folder / "run"),
            "--no-analysis",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        text=True,
    )
    deadline = time.monotonic() + 60
    log = folder / "run" / "logs" / "engine_plant.log"
    while time.monotonic() < deadline and not (log.is_file() and "running:" in log.read_text()):
        time.sleep(0.1)
    if kind == "double_sigterm":
        proc.send_signal(signal.SIGTERM)
        time.sleep(0.2)
        proc.send_signal(signal.SIGTERM)
        proc.send_signal(signal.SIGINT)
    else:
        proc.kill()
    try:
        out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    time.sleep(3.0)  # children get SIGTERM from PR_SET_PDEATHSIG, then stop
    orphans = node_processes(domain)
    for pid in orphans:
        os.kill(pid, signal.SIGKILL)
    traceback = "Traceback" in err
    if kind == "double_sigterm":
        ok = not orphans and not traceback and proc.returncode == 1
        seen = f"exit {proc.returncode}, {'a traceback' if traceback else 'no traceback'}"
    else:
        ok = not orphans
        seen = "runner killed"
    return {
        "case": f"runner_{kind}",
        "expected": "the graph stops cleanly, no node left running"
        if kind == "double_sigterm"
        else "SIGKILL of the runner: its nodes end too",
        "observed": f"{seen}; {len(orphans)} node process(es) left",
        "pass": ok,
        "result": "pass" if ok else "FAIL",
    }


def node_start_typo() -> dict:
    """A node started by hand with a misspelt key, a wrong type: exit 2, one line naming it."""
    folder = Path(tempfile.mkdtemp(prefix="attack_node_"))
    results = []
    for name, text in (
        ("typo", "/**/speed_surface:\n  ros__parameters:\n    lamda1: 3.0\n"),
        ("type", "/**/speed_surface:\n  ros__parameters:\n    lambda1: ten\n"),
    ):
        path = folder / f"{name}.yaml"
        path.write_text(text)
        proc = subprocess.run(
            [
                str(executable_path("throttle_nodes", "speed_surface")),
                "--ros-args",
                "--params-file",
                str(path),
            ],
            capture_output=True,
            text=True,
            timeout=60,
        )
        lines = [ln for ln in proc.stderr.splitlines() if "configuration error" in ln]
        results.append((proc.returncode, lines))
    ok = (
        all(code == 2 and len(lines) == 1 for code, lines in results)
        and "lamda1" in results[0][1][0]
        and "lambda1" in results[1][1][0]
    )
    return {
        "case": "node_start_typo",
        "expected": "lamda1 / lambda1: ten in the node's file: exit 2 with one line naming the key",
        "observed": " | ".join(
            f"exit {c}: {ls[0][-70:] if ls else 'no line'}" for c, ls in results
        ),
        "pass": ok,
        "result": "pass" if ok else "FAIL",
    }


def run_campaign(
    names=None,
    fast=False,
    out: Path | None = None,
    progress=True,
    realtime: bool | None = None,
    grouping: str = registry.DEFAULT_GROUPING,
) -> list[dict]:
    """Every case (or ``names``; ``fast``: the cases marked fast, and the node start check).

    ``realtime``: the graph with the realtime option (as deployed); None: where
    this machine lets a process run under SCHED_FIFO (:func:`rt.available`).
    """
    if realtime is None:
        realtime = rt.available()
    base = Path(out) if out else Path(tempfile.mkdtemp(prefix="attacks_"))
    chosen = [c for c in CASES if (not names or c.name in names) and (not fast or c.fast)]
    rows = []
    for case in chosen:
        if progress:
            print(f"attack {case.name} ...", flush=True)
        try:
            rows.append(
                with_reruns(
                    lambda case=case: run_case(
                        case,
                        fresh_folder(base / case.name),
                        seconds=case.seconds,
                        late_allowed=2 if fast else 0,
                        realtime=realtime,
                        grouping=grouping,
                    ),
                    lambda r: bool(r["pass"]),
                    lambda r, notes: {**r, "observed": "; ".join([*notes, r["observed"]])},
                    rig_failure=lambda r: r.get("rig_failure", ""),
                )
            )
        except Exception as exc:  # noqa: BLE001 - a crashing case is a failing row
            rows.append(
                {
                    "case": case.name,
                    "expected": case.expected,
                    "pass": False,
                    "result": "FAIL",
                    "observed": f"{type(exc).__name__}: {exc}"[:200],
                }
            )
    extra = {
        "runner_double_sigterm": lambda: runner_signals("double_sigterm"),
        "runner_sigkill": lambda: runner_signals("sigkill"),
        "node_start_typo": node_start_typo,
    }
    for name, fn in extra.items():
        if (names and name not in names) or (fast and name != "node_start_typo"):
            continue
        if progress:
            print(f"attack {name} ...", flush=True)
        rows.append(fn())
    return rows


COLUMNS = [
    ("case", "case"),
    ("expected", "expected"),
    ("observed", "observed"),
    ("result", "result"),
]


def main(argv=None) -> int:
    """Command line: run the attacks, print the table; exit 1 if any failed."""
    parser = campaign_parser(__doc__.splitlines()[0], "the graph")
    parser.add_argument(
        "--grouping", default=registry.DEFAULT_GROUPING, choices=tuple(registry.GROUPINGS)
    )
    args = parser.parse_args(argv)
    realtime = chosen_realtime(args)
    rows = run_campaign(args.cases, args.fast, args.out, realtime=realtime, grouping=args.grouping)
    heading = f"Graph in real time, realtime option {'on' if realtime else 'off'}."
    if args.grouping != registry.DEFAULT_GROUPING:
        heading += f" Grouping {args.grouping}."
    return report_campaign(args, rows, heading, COLUMNS, realtime)


if __name__ == "__main__":
    sys.exit(main())
