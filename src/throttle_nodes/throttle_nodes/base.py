"""What every node of the graph shares: parameters, checked inputs, diagnostics, its core.

:class:`NodeBase` (mixed into ``rclpy.node.Node`` or ``LifecycleNode``):

* declares the node's parameters from its schema (description, exact range,
  read-only) and checks its whole start-up configuration, however the node
  was started: unknown or misspelt keys and sections in its parameter files,
  wrong types, invalid values and map files stop it with
  :class:`ConfigurationError` (``main`` prints one line and exits 2);
* serves the parameter services itself (:class:`GuardedParameterService`):
  a malformed request is answered with a failure, never raised into the
  executor; empty names and oversized arrays are refused before any work;
  changes are rate-limited so parameter traffic cannot starve the samples;
  what changes timing or safety (``use_sim_time``, the watchdog, the stamp
  tolerance, read-only parameters) is fixed once the node runs;
* subscribes to serialised messages and refuses, before they reach the
  sample matching, the oversized, the malformed (:mod:`.interfaces`), and
  those stamped too far in the future or (in real time) too long ago;
* reports on ``/diagnostics``: health with hysteresis, STALE without data,
  readiness for the start gate, loop figures, refused messages, the
  real-time settings; once a second on the node's clock (so a lock-step run's
  diagnostics stop with its ``/clock``), at once on a change of readiness;
* watches publisher counts on the topics that must have one publisher, on
  every message and ten times a second: a sample input with a second
  publisher counts as NaN (so the actuator goes safe), unless the node says
  otherwise (:meth:`CoreNode.untrusted`).

:class:`CoreNode` wraps a core of :mod:`throttle_core.processors`: it matches
the inputs of each sample by stamp, calls the core and publishes its outputs.
The node classes are thin subclasses of it.
"""

from __future__ import annotations

import functools
import math
import os
import socket
import sys
import time
import traceback
import weakref

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.srv import (
    DescribeParameters,
    GetParameters,
    GetParameterTypes,
    ListParameters,
    SetParameters,
    SetParametersAtomically,
)
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg
from rclpy.exceptions import ParameterException
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_service import ParameterService
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from throttle_core.config import check_param_files, load_maps, read_param_files
from throttle_core.maps import MapError
from throttle_core.parameters import ParameterError
from throttle_core.processors import core_class
from throttle_core.registry import NODES, SCHEMAS, TOPICS
from throttle_core.schemas import SAMPLE_PERIOD_S
from throttle_core.timing import (
    ERROR,
    OK,
    STALE,
    WARN,
    LaggedSampler,
    LoopStats,
    SampleSync,
    StampGate,
    Watchdog,
)

from . import interfaces as itf
from . import local

LEVELS = {
    OK: DiagnosticStatus.OK,
    WARN: DiagnosticStatus.WARN,
    ERROR: DiagnosticStatus.ERROR,
    STALE: DiagnosticStatus.STALE,
}
#: Parameters whose change on a running node would switch its timing or safety off.
FIXED_AT_START = ("use_sim_time",)
#: Largest array a parameter request may carry.
MAX_PARAMETER_ARRAY = 1024
#: Parameter changes accepted per second (a burst of twice that), beyond which they are refused.
PARAMETER_RATE = 10.0
#: The parameter services are served from a timer this often [s], at most PARAMETER_BUDGET
#: requests a tick: a storm of requests costs the sample path a bounded share of the CPU.
PARAMETER_POLL_S = 0.02
PARAMETER_BUDGET = 2
_VALID_TYPES = {
    ParameterType.PARAMETER_NOT_SET,
    ParameterType.PARAMETER_BOOL,
    ParameterType.PARAMETER_INTEGER,
    ParameterType.PARAMETER_DOUBLE,
    ParameterType.PARAMETER_STRING,
    ParameterType.PARAMETER_BYTE_ARRAY,
    ParameterType.PARAMETER_BOOL_ARRAY,
    ParameterType.PARAMETER_INTEGER_ARRAY,
    ParameterType.PARAMETER_DOUBLE_ARRAY,
    ParameterType.PARAMETER_STRING_ARRAY,
}
_ARRAYS = (
    "byte_array_value",
    "bool_array_value",
    "integer_array_value",
    "double_array_value",
    "string_array_value",
)


class ConfigurationError(RuntimeError):
    """The node cannot start: a parameter, a parameter file or a map file is invalid."""


def descriptor(p) -> ParameterDescriptor:
    """The ROS descriptor of a schema parameter; an open bound becomes the next float inside it."""
    desc = ParameterDescriptor(description=p.description, read_only=p.read_only)
    if p.choices:
        desc.additional_constraints = "one of: " + ", ".join(p.choices)
    if p.kind is float and (p.low is not None or p.high is not None):
        low = -sys.float_info.max if p.low is None else float(p.low)
        if p.open_low and p.low is not None:
            low = math.nextafter(low, math.inf)
        high = sys.float_info.max if p.high is None else float(p.high)
        desc.floating_point_range = [FloatingPointRange(from_value=low, to_value=high, step=0.0)]
    if p.kind is int and (p.low is not None or p.high is not None):
        desc.integer_range = [
            IntegerRange(
                from_value=int(p.low if p.low is not None else -(2**62)),
                to_value=int(p.high if p.high is not None else 2**62),
                step=1,
            )
        ]
    return desc


def transition(method):
    """A lifecycle callback whose exception is logged with its traceback (rclpy drops it)."""

    @functools.wraps(method)
    def wrapper(self, state):
        try:
            return method(self, state)
        except Exception:  # noqa: BLE001 - reported, and the transition fails with ERROR
            self.get_logger().error(f"{method.__name__} failed:\n{traceback.format_exc()}")
            return TransitionCallbackReturn.ERROR

    return wrapper


def param_files_in(args) -> list[str]:
    """The ``--params-file`` arguments of a ROS command line."""
    args = list(args or [])
    return [args[i + 1] for i, a in enumerate(args[:-1]) if a == "--params-file"]


class TokenBucket:
    """At most ``rate`` events a second, in bursts of up to ``burst``."""

    def __init__(self, rate: float, burst: float):
        self.rate, self.burst = rate, burst
        self.tokens = burst
        self.last = time.monotonic()

    def take(self) -> bool:
        """Spend a token if one is left."""
        now = time.monotonic()
        self.tokens = min(self.burst, self.tokens + (now - self.last) * self.rate)
        self.last = now
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False


class GuardedParameterService(ParameterService):
    """rclpy's parameter services, with every request checked before rclpy sees it.

    The six services are not handed to the executor (which would take every
    request the moment it arrives, thousands a second in a storm, each ahead
    of the samples queued behind it); a timer on the steady clock serves them
    instead, :data:`PARAMETER_BUDGET` requests every :data:`PARAMETER_POLL_S`
    (100 a second, within 20 ms each): the sample path never waits behind more
    than two.  The excess waits in, or is dropped from, the service's queue.
    """

    #: A short request queue: a storm beyond it is dropped by DDS, not served for minutes after.
    QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)

    def __init__(self, node, clock=None):
        # rclpy's ParameterService callbacks, on services of our own (queue of 10, not 1000)
        self._node_weak_ref = weakref.ref(node)
        before = len(node._services)
        for kind, name, callback in (
            (DescribeParameters, "describe_parameters", self._describe_parameters_callback),
            (GetParameters, "get_parameters", self._get_parameters_callback),
            (GetParameterTypes, "get_parameter_types", self._get_parameter_types_callback),
            (ListParameters, "list_parameters", self._list_parameters_callback),
            (SetParameters, "set_parameters", self._set_parameters_callback),
            (
                SetParametersAtomically,
                "set_parameters_atomically",
                self._set_parameters_atomically_callback,
            ),
        ):
            node.create_service(kind, f"{node.get_name()}/{name}", callback, qos_profile=self.QOS)
        # rclpy keeps a node's services in ``Node._services``; the executor waits on those
        self.services = node._services[before:]
        del node._services[before:]
        self.bucket = TokenBucket(PARAMETER_RATE, 2 * PARAMETER_RATE)
        self.refused = 0
        self.served = 0
        self.failed = 0
        self._next = 0
        node.create_timer(PARAMETER_POLL_S, self.serve, clock=clock)

    def serve(self):
        """Answer at most :data:`PARAMETER_BUDGET` waiting requests, the services in turn."""
        done, looked = 0, 0
        while done < PARAMETER_BUDGET and looked < len(self.services):
            srv = self.services[self._next]
            try:
                with srv.handle:
                    request, header = srv.handle.service_take_request(srv.srv_type.Request)
            except Exception:  # noqa: BLE001 - undecodable request bytes from a foreign client
                request, header = None, None
                self.failed += 1
            if header is None:
                self._next = (self._next + 1) % len(self.services)
                looked += 1
                continue
            looked = 0
            done += 1
            try:
                response = srv.callback(request, srv.srv_type.Response())
            except Exception:  # noqa: BLE001 - a request rclpy's handler cannot answer
                self.failed += 1
                continue
            srv.send_response(response, header)
            self.served += 1

    @staticmethod
    def malformed(p) -> str | None:
        """Why a ``rcl_interfaces/Parameter`` of a request is unusable, or None."""
        if not p.name:
            return "empty parameter name"
        if p.value.type not in _VALID_TYPES:
            return f"parameter {p.name}: invalid type {p.value.type}"
        for field in _ARRAYS:
            if len(getattr(p.value, field)) > MAX_PARAMETER_ARRAY:
                return f"parameter {p.name}: array longer than {MAX_PARAMETER_ARRAY}"
        return None

    def _set(self, params) -> SetParametersResult:
        for p in params:
            reason = self.malformed(p)
            if reason:
                self.refused += 1
                return SetParametersResult(successful=False, reason=reason)
        if not self.bucket.take():
            self.refused += 1
            return SetParametersResult(
                successful=False,
                reason=f"too many parameter changes: at most {PARAMETER_RATE:g} a second",
            )
        node = self._get_node()
        try:
            return node.set_parameters_atomically([Parameter.from_parameter_msg(p) for p in params])
        except (ParameterException, ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))

    def _set_parameters_callback(self, request, response):
        for p in request.parameters[:MAX_PARAMETER_ARRAY]:
            response.results.append(self._set([p]))
        return response

    def _set_parameters_atomically_callback(self, request, response):
        response.result = self._set(list(request.parameters[:MAX_PARAMETER_ARRAY]))
        return response


class NodeBase:
    """Shared plumbing of every node; call :meth:`_setup` right after the rclpy constructor."""

    NODE = ""

    # ------------------------------------------------------------ set-up
    def _setup(self, param_files=()):
        self.spec = NODES[self.NODE]
        self.schema = self.spec.schema
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.params = self._declare_parameters(param_files)
        self.lockstep = bool(self.get_parameter("use_sim_time").value)
        self.period_s = float(self.params.get("sample_period_s", SAMPLE_PERIOD_S))
        self.period_ns = int(round(self.period_s * 1e9))
        self.stats = LoopStats(self.period_s)
        self.refused: dict = {}
        self._warned: dict = {}
        self.finished = False
        self.exit_code = 0
        self.realtime_report: dict = {}
        self.gc_monitor = None
        self._ready_reported = None
        self._ready_sent = 0.0
        self._first_sample = False
        # the time source serving this node's clock (a container shares one: process.share_clock)
        self.clock_source = getattr(self, "_time_source", None)
        self._publisher_guards: dict = {}  # topic -> (expected publishers, reaction)
        self._ambiguous: set = set()
        self._resolved: dict = {}
        self._input_subs: dict = {}  # input topic -> its subscription
        self._diag_pub = self.create_publisher(
            DiagnosticArray, itf.DIAGNOSTICS, itf.topic_qos(itf.DIAGNOSTICS)
        )
        self._param_service = GuardedParameterService(self, clock=self._wall)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._post_set_parameters)
        # diagnostics once a second of the node's own clock: they stop with a lock-step run
        self.create_timer(1.0, self.publish_diagnostics)
        self._startup_timer = self.create_timer(0.05, self._startup_callback, clock=self._wall)
        self.create_timer(0.1, self._guard_callback, clock=self._wall)

    def _declare_parameters(self, param_files) -> dict:
        values = {}
        for p in self.schema.params:
            default = p.default
            if isinstance(default, (list, tuple)) and not default:
                default = Parameter.Type.DOUBLE_ARRAY
            try:
                value = self.declare_parameter(p.name, default, descriptor(p)).value
            except ParameterException as exc:
                raise ConfigurationError(f"{self.get_name()}: parameter {p.name}: {exc}") from None
            if p.kind is list:
                value = [] if value is None else [float(v) for v in value]
            values[p.name] = value
        declared = {p.name for p in self.schema.params}
        known = {p.name for schema in SCHEMAS.values() for p in schema.params}
        for name in self._parameter_overrides:
            if (
                name not in declared
                and name not in known
                and name not in ("use_sim_time",)
                and not name.startswith(("qos_overrides.", "start_type_description"))
            ):
                raise ConfigurationError(f"{self.get_name()}: unknown parameter '{name}'")
        try:
            if param_files:
                check_param_files(read_param_files(*param_files), nodes=(), strict=False)
                own = read_param_files(*param_files).get(self.NODE, {})
                unknown = [
                    k
                    for k in own
                    if k not in declared
                    and k != "use_sim_time"
                    and not k.startswith(("qos_overrides.", "start_type_description"))
                ]
                if unknown:
                    raise ParameterError(f"{self.NODE}: unknown parameter '{unknown[0]}'")
            return self.schema.validate(values)
        except ParameterError as exc:
            raise ConfigurationError(str(exc)) from None

    # ------------------------------------------------------------ parameters
    def _on_set_parameters(self, changes) -> SetParametersResult:
        if getattr(self, "_started", False):
            for c in changes:
                if c.name in FIXED_AT_START:
                    return SetParametersResult(
                        successful=False,
                        reason=(
                            f"{c.name} is fixed once the node runs: it switches its timing and "
                            "safety checks"
                        ),
                    )
        names = {p.name for p in self.schema.params}
        own = {c.name: c.value for c in changes if c.name in names}
        if not own:
            return SetParametersResult(successful=True)
        for name, value in list(own.items()):
            if self.schema[name].kind is list and value is not None:
                own[name] = [float(v) for v in value]
        try:
            merged = self.schema.validate(own, base=self.params)
            self.check_parameters(merged, set(own))
        except (ParameterError, ValueError) as exc:
            self.log_once_a_second("parameters refused", f"refused parameter change: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self._pending_params = (merged, set(own))
        return SetParametersResult(successful=True)

    def _post_set_parameters(self, changes):
        pending = getattr(self, "_pending_params", None)
        if pending is None:
            return
        self._pending_params = None
        merged, changed = pending
        self.params = merged
        self.apply_parameters(merged, changed)
        self.log_once_a_second(
            "parameters changed",
            "parameters changed: " + ", ".join(f"{k}={merged[k]}" for k in sorted(changed)),
            "info",
        )

    def check_parameters(self, params: dict, changed: set):
        """Raise ValueError to refuse a change (after the schema accepted it)."""

    def apply_parameters(self, params: dict, changed: set):
        """Hand accepted values to the core."""

    # ------------------------------------------------------------ outputs and inputs
    def create_outputs(self):
        """A codec and a publisher per output of the node's spec (``/clock`` in lock-step only);
        the outputs the container's own nodes take go on its bus as well (:mod:`.local`)."""
        self._codecs, self._publishers_by_topic = {}, {}
        self._local_outputs: dict = {}  # topic -> resolved name on the process's bus
        self._after_bus: set = set()  # outputs written once the bus has delivered the sample
        bus = local.BUS
        for topic in self.spec.outputs:
            if topic == itf.CLOCK and not self.lockstep:
                continue
            self._codecs[topic] = itf.codec(topic)
            self._publishers_by_topic[topic] = self.create_publisher(
                self._codecs[topic].msg_class, topic, itf.writer_qos(topic)
            )
            if bus.takes(topic, self.NODE):
                self._local_outputs[topic] = resolved = self.resolve_topic_name(topic)
                bus.advertise(resolved)
            elif self.NODE in bus.members and topic != itf.CLOCK and not local.path_takes(topic):
                self._after_bus.add(topic)

    def publish_values(self, topic: str, stamp_ns: int, values: dict):
        """Publish ``values`` on ``topic`` (an output made by :meth:`create_outputs`) as bytes:
        to DDS; a topic the container's nodes take goes to them first (after the present
        callback), to DDS once the bus has delivered all (:meth:`local.LocalBus.post`), and so
        does, from a node of the bus, a topic no node of the sample's path takes (the plant's
        ground truth: :meth:`local.LocalBus.write_after`)."""
        data = self._codecs[topic].encode_bytes(stamp_ns, values)
        resolved = self._local_outputs.get(topic)
        if resolved is not None:
            local.BUS.post(resolved, data, self._publishers_by_topic[topic])
        elif topic in self._after_bus:
            local.BUS.write_after(self._publishers_by_topic[topic], data)
        else:
            self._publishers_by_topic[topic].publish(data)

    def subscribe_checked(self, topic: str, callback, gate: StampGate | None = None):
        """Subscribe to ``topic``; ``callback(stamp_ns, values)`` gets only messages that pass.

        Oversized (bytes), malformed (codec) and, with ``gate``, future or
        stale messages are refused and counted per reason.  A topic that another node of the
        container publishes comes over the container's bus, with no DDS reader
        (:mod:`.local`; returns None then).
        """
        decoder = itf.codec(topic)
        cls = decoder.msg_class
        bus = local.BUS
        is_local = bus.takes(topic, self.NODE)

        def on_bytes(data):
            if len(data) > itf.MAX_BYTES:
                return self.refuse(topic, "oversized")
            if topic in self._publisher_guards and not is_local:
                # on every message: a reader has matched a writer before it accepts its first
                # message, so none gets in unnoticed
                self._check_publishers(topic)
            try:
                stamp, values = decoder.decode_bytes(data)
            except itf.InvalidMessage as exc:
                return self.refuse(topic, f"malformed: {exc}")
            except Exception:  # noqa: BLE001 - undecodable bytes from a foreign publisher
                return self.refuse(topic, "undecodable")
            if gate is not None:
                why = gate.check(stamp, self._now_ns)
                if why:
                    return self.refuse(topic, f"stamp {why}")
            callback(stamp, values)

        if is_local:
            bus.subscribe(self.resolve_topic_name(topic), on_bytes)
            return None

        def from_dds(data):
            # what the callback publishes for the container's nodes goes out once it returns
            bus.enter()
            try:
                on_bytes(data)
            finally:
                bus.leave()

        reader = from_dds if bus.topics else on_bytes
        sub = self.create_subscription(cls, topic, reader, itf.topic_qos(topic), raw=True)
        self._input_subs[topic] = sub
        return sub

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def refuse(self, topic: str, why: str):
        """Count a refused message (logged at most once a second)."""
        key = f"{topic}: {why.split(':')[0]}"
        self.refused[key] = self.refused.get(key, 0) + 1
        self.log_once_a_second(key, f"refused a message on {topic}: {why}")

    def log_once_a_second(self, key: str, text: str, level: str = "warning"):
        """Log ``text`` at ``level`` at most once a second per ``key``, decided before any
        logging work.

        (rclpy's ``throttle_duration_sec`` inspects the caller's frame on every
        call, with file-system lookups, before it decides not to log: 1.6 ms of
        the 2.1 ms an accepted parameter change cost (profiled), too dear under
        a flood or a storm of requests.)
        """
        now = time.monotonic()
        if now - self._warned.get(key, -1e9) >= 1.0:
            self._warned[key] = now
            getattr(self.get_logger(), level)(text)

    def stamp_gate(self) -> StampGate:
        """The gate of one input: future stamps always, stale ones in real time."""
        future = int(self.params["stamps.future_tolerance_periods"] * self.period_ns)
        max_age = (
            None if self.lockstep else int(self.params["watchdog.timeout_periods"] * self.period_ns)
        )
        return StampGate(future, max_age, follow_samples=self.lockstep)

    def guard_publishers(self, topic: str, reaction, expected: int = 1):
        """Call ``reaction(count)`` while ``topic`` has more than ``expected`` publishers."""
        self._publisher_guards[topic] = (expected, reaction)

    def _check_publishers(self, topic: str) -> bool:
        """Count ``topic``'s publishers now; react if more than expected (True then).

        On an input: the publishers its reader has matched, the ones whose
        messages it can receive (about 1 us; checked on every message and every
        0.1 s).  On a topic the node only publishes: the graph's count (a graph
        query, tens of us on a busy graph; every 0.1 s).
        """
        expected, reaction = self._publisher_guards[topic]
        sub = self._input_subs.get(topic)
        if sub is not None:
            count = sub.get_publisher_count()
        else:
            resolved = self._resolved.get(topic)
            if resolved is None:
                resolved = self._resolved[topic] = self.resolve_topic_name(topic)
            count = self.count_publishers(resolved)
        if count > expected:
            if topic not in self._ambiguous:
                self._ambiguous.add(topic)
                self.get_logger().error(f"{count} publishers on {topic}, {expected} expected")
                self.publish_diagnostics()  # the ERROR goes out now, not at the next second
            reaction(count)
            return True
        if topic in self._ambiguous:
            self._ambiguous.discard(topic)
            self.get_logger().warning(f"{topic} has {count} publisher(s) again")
            self.publish_diagnostics()
        return False

    def _guard_callback(self):
        for topic in self._publisher_guards:
            self._check_publishers(topic)

    # ------------------------------------------------------------ readiness
    def readiness(self) -> dict:
        """Start-gate report: inputs connected, and matched at both ends: the publishers each
        input's reader has matched (``heard.<topic>``) and the subscribers each output's writer
        has (``matched.<topic>``).  Both ends match on their own in DDS; a writer that has
        matched a reader whose side has not matched it yet sends samples the reader drops."""
        out = {}
        for topic in (i.topic for i in self.spec.inputs if i.kind != "pacing"):
            sub = self._input_subs.get(topic)
            out[f"heard.{topic}"] = (
                sub.get_publisher_count()
                if sub is not None
                else self.count_publishers(self.resolve_topic_name(topic))
            )
        out.update(self.clock_report())
        out = {"inputs_connected": all(v > 0 for k, v in out.items() if k != "clock.reader"), **out}
        for topic in getattr(self, "_publishers_by_topic", {}):
            if TOPICS[topic].relative or topic == itf.CLOCK:
                out[f"matched.{topic}"] = self.matched_subscribers(topic)
        out["ready"] = out["inputs_connected"] and self.is_ready()
        return out

    def matched_subscribers(self, topic: str) -> int:
        """The subscribers the writer of output ``topic`` has matched, and the container's
        nodes that take it over the bus (they have no DDS reader)."""
        resolved = self._local_outputs.get(topic)
        on_bus = len(local.BUS.subscribers.get(resolved, ())) if resolved else 0
        return self._publishers_by_topic[topic].get_subscription_count() + on_bus

    def take_clock(self) -> bool:
        """In lock-step, take this process's clock off its ``/clock`` subscription: from now on
        :meth:`feed_clock` sets it.  For a node that has each tick anyway (the plant publishes
        it, the recorder records it): a second reader of the same tick cost its process about
        0.3 ms of CPU a sample (measured, one process per node).  Called once the run has
        started, so the start gate counted the subscription as before.  True if this node now
        feeds the clock; False in real time, where rclpy keeps the time source elsewhere than
        ``Node._time_source`` (7.1), or where another node of the process already feeds it."""
        source = self.clock_source
        if not self.lockstep or not hasattr(source, "clock_callback"):
            return False
        owner = getattr(source, "fed_by", None)
        if owner is None:
            source.detach_node()  # its /clock subscription goes
            source.fed_by = owner = self.NODE
        if owner != self.NODE:
            return False
        self._clock_msg = ClockMsg()
        return True

    def feed_clock(self, stamp_ns: int):
        """Set the clocks of this node's time source to ``stamp_ns`` (see :meth:`take_clock`)."""
        msg = self._clock_msg
        msg.clock.sec, msg.clock.nanosec = divmod(int(stamp_ns), 1_000_000_000)
        self.clock_source.clock_callback(msg)

    def clock_report(self) -> dict:
        """In lock-step, the ``/clock`` subscription serving this node's clock: the publishers
        it has matched (``clock.heard``) and a name for it (``clock.reader``: host, process,
        object), the same for every node it serves; the plant's start gate wants its ``/clock``
        writer matched by as many readers as the nodes name.  Empty in real time (no
        ``/clock``), and where rclpy keeps the subscription elsewhere than
        ``TimeSource._clock_sub`` (7.1)."""
        sub = getattr(self.clock_source, "_clock_sub", None) if self.lockstep else None
        if sub is None:
            return {}
        return {
            "clock.heard": sub.get_publisher_count(),
            "clock.reader": f"{socket.gethostname()}:{os.getpid()}:{id(sub):x}",
        }

    def is_ready(self) -> bool:
        """Beyond connected inputs: is the node ready for the first sample (managed: active)?"""
        return True

    def _startup_callback(self):
        """Until the first sample: report readiness on /diagnostics at once when it changes, and
        twice a second anyway (the plant may subscribe late; /diagnostics is not latched)."""
        if self._first_sample:
            return
        report = self.readiness()
        now = time.monotonic()
        if report != self._ready_reported or now - self._ready_sent >= 0.5:
            self._ready_reported = report
            self._ready_sent = now
            self.publish_diagnostics()

    def first_sample(self):
        """Called on the first sample: from now on diagnostics follow the node's clock (the
        start-up reports, which only the plant's start gate reads, stop)."""
        self._first_sample = True
        self._startup_timer.cancel()

    # ------------------------------------------------------------ diagnostics
    def health(self):
        """(level, message) of the node (from its core, where it has one)."""
        return (STALE, "no data yet")

    def diagnostic_values(self) -> dict:
        """Figures for /diagnostics."""
        values = {**self.stats.values(), **(self._ready_reported or self.readiness())}
        values.update({f"refused.{k}": v for k, v in self.refused.items()})
        values.update({f"realtime.{k}": v for k, v in self.realtime_report.items()})
        if self.gc_monitor is not None:
            values.update(self.gc_monitor.values())
        values["lockstep"] = self.lockstep
        return values

    def publish_diagnostics(self):
        """One DiagnosticStatus of this node on /diagnostics."""
        level, message = self.health()
        if self._ambiguous:
            level, message = (
                ERROR,
                f"more than one publisher on {', '.join(sorted(self._ambiguous))}",
            )
        status = DiagnosticStatus()
        status.level = LEVELS[level]
        status.name = f"{self.get_namespace().rstrip('/')}/{self.get_name()}"
        status.message = message
        status.hardware_id = "throttle_control"
        status.values = [
            KeyValue(key=k, value=(f"{v:.4g}" if isinstance(v, float) else str(v)))
            for k, v in sorted(self.diagnostic_values().items())
        ]
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [status]
        self._diag_pub.publish(msg)

    def log_health_change(self, level, message):
        """Log a change of level (once per change, not per sample)."""
        text = f"health {level}: {message}"
        if level == ERROR:
            self.get_logger().error(text)
        elif level in (WARN, STALE):
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    def on_exit(self):
        """Called once before the node is destroyed (close files, log the last words)."""

    def warm_up(self):
        """Load the C type support of every message type the node sends or receives.

        rclpy loads it on a type's first (de)serialisation, about 40 ms a type
        here: done at start, not on the first sample, where it would delay the
        sample past the watchdog.  So is the process's first log call (33-72 ms
        here, against about 1 ms for the next), which would otherwise be the
        first sample's health change.
        """
        topics = (*self.spec.input_topics(), *self.spec.outputs, itf.DIAGNOSTICS)
        types = {TOPICS[topic].msg_type for topic in topics}
        for msg_type in types:
            cls = itf.message_class(msg_type)
            deserialize_message(serialize_message(cls()), cls)
        self.get_logger().info(f"warmed up: {len(types)} message types loaded")


class CoreNode(NodeBase):
    """A node that wraps a core: match inputs by stamp, step the core, publish its outputs.

    Subclasses set ``NODE`` (the registry name) and mix in ``rclpy.node.Node``
    or ``LifecycleNode``.  Cores are built by :meth:`build_core` (for managed
    nodes, on configure).
    """

    def __init__(self, param_files=(), **kwargs):
        self._setup(param_files)
        try:
            self.maps = load_maps(self.params) if "maps_file" in self.params else None
        except MapError as exc:
            raise ConfigurationError(str(exc)) from None
        self.core = None
        self._last_health = None
        self.create_outputs()
        self.watchdog = Watchdog(
            int(self.params["watchdog.timeout_periods"] * self.period_ns), late_ns=self.period_ns
        )
        self._setup_inputs()
        self.warm_up()

    # ---------------------------------------------------------- core
    def build_core(self):
        """Build the core from the present parameters."""
        self.core = core_class(self.NODE)(self.params, None, self.maps)
        if self.sampler is not None:
            for topic, value in self.core.lagged_initials().items():
                self.sampler.inputs[topic].value = value

    def check_parameters(self, params, changed):
        """A core may refuse values the schema accepts (a table reference that goes back)."""
        if self.core is not None and hasattr(self.core, "preflight"):
            self.core.preflight(params)

    def apply_parameters(self, params, changed):
        """Live changes go to the live core; its state (filters, integrators) carries on."""
        if self.core is not None:
            self.core.configure(params, changed)

    def health(self):
        """The core's health, or STALE before it exists."""
        if self.core is None:
            return (STALE, "not configured")
        return (self.core.health.level, self.core.health.message)

    # ---------------------------------------------------------- inputs
    def _setup_inputs(self):
        sample = self.spec.input_topics("sample")
        lagged = self.spec.input_topics("lagged")
        self.sync = SampleSync(sample, self._complete, on_late=self.on_late) if sample else None
        self.sampler = (
            LaggedSampler(self.lockstep, {t: None for t in lagged}, self._process)
            if sample
            else None
        )
        for topic in sample:
            self.subscribe_checked(
                topic, lambda s, v, t=topic: self._sample_input(t, s, v), self.stamp_gate()
            )
            self.guard_publishers(topic, lambda count, t=topic: self.on_ambiguous(t, count))
        for topic in lagged:
            self.subscribe_checked(
                topic, lambda s, v, t=topic: self._lagged_input(t, s, v), self.stamp_gate()
            )
            self.guard_publishers(topic, lambda count, t=topic: self.on_ambiguous(t, count))
        for topic in self.spec.input_topics("trigger"):
            self.subscribe_checked(topic, self._trigger, self.stamp_gate())

    def _sample_input(self, topic, stamp, values):
        if self.core is not None:
            if topic in self._ambiguous:
                values = self.untrusted(topic, values)
            self.sync.put(topic, stamp, values)

    def untrusted(self, topic: str, values: dict) -> dict:
        """What a sample input with more than one publisher counts as: NaN (the actuator trips)."""
        return dict.fromkeys(values, math.nan)

    def _lagged_input(self, topic, stamp, values):
        if self.core is None or topic in self._ambiguous:
            return
        reason = self.core.check_lagged(topic, values)
        if reason:
            return self.refuse(topic, reason)
        self.sampler.lagged(topic, stamp, values)

    def _complete(self, stamp, values):
        self.sampler.sample(stamp, values)

    def _trigger(self, stamp, values):
        if self.core is not None:
            self._process(stamp, {}, {})

    def on_late(self, topic, stamp):
        """A sample input stamped at or before the last complete sample (dropped)."""
        self.refuse(topic, "out of order")

    def on_ambiguous(self, topic, count):
        """More than one publisher on an input that must have one: its values are not used."""

    # ---------------------------------------------------------- samples
    def accepts(self, stamp) -> bool:
        """Whether a complete sample is processed (the actuator refuses some; see there)."""
        return True

    def _process(self, stamp, values, lagged):
        if not self.accepts(stamp):
            return
        started = time.monotonic()
        if not self._first_sample:
            self.first_sample()
        self.stats.arrival(started)
        self.watchdog.feed(stamp)
        outputs = self.step(stamp, {**values, **lagged})
        self.publish_outputs(stamp, outputs)
        self.stats.done(started)
        self._report_health()

    def step(self, stamp, inputs) -> dict:
        """The core's step (actuators wrap it)."""
        return self.core.step(stamp, inputs)

    def publish_outputs(self, stamp, outputs: dict):
        """Encode and publish every output topic of a sample."""
        for topic, values in outputs.items():
            self.publish_values(topic, stamp, values)

    def _report_health(self):
        """Log a change of level; a worse level goes out on /diagnostics at once, not at the
        next second (after the sample's outputs, so the command is not delayed by it)."""
        state = self.health()
        if self._last_health is None or state[0] != self._last_health[0]:
            self.log_health_change(*state)
            worse = (
                self._last_health is not None and LEVELS[state[0]] > LEVELS[self._last_health[0]]
            )
            if worse:
                self.publish_diagnostics()
        self._last_health = state


class ThrottleNode(CoreNode, Node):
    """A plain (unmanaged) node of the graph around its core."""

    def __init__(self, param_files=(), **kwargs):
        Node.__init__(self, self.NODE, start_parameter_services=False, **kwargs)
        CoreNode.__init__(self, param_files)
        self.build_core()
        self._started = True
