"""What every node of the graph shares: parameters from a schema, diagnostics, sample sync.

:class:`ThrottleNode` declares the node's parameters from its
``throttle_core`` schema (description, unit, range, read-only), validates
them at start-up and on every change (an invalid change is rejected with the
reason and changes nothing), and reports on ``/diagnostics`` once a second.

:class:`SampleSync` collects the messages of one sample (matched by stamp) and
calls back when a sample is complete; :class:`LaggedInput` is an input used one
sample late (the adaptation estimates), waited for in lock-step mode.

:func:`main` runs a node the way the ROS 2 Jazzy demos do, quietly on Ctrl-C
or SIGTERM, and exits with status 2 and one clear line when the configuration
is invalid.
"""
from __future__ import annotations

import math
import os
import sys
import time
from collections import deque

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from throttle_core.maps import MapError
from throttle_core.parameters import ParameterError, Schema

from . import interfaces as itf

LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN,
          "ERROR": DiagnosticStatus.ERROR, "STALE": DiagnosticStatus.STALE}
_BIG = 1e300


class ConfigurationError(RuntimeError):
    """The node cannot start: a parameter or a map file is invalid."""


def _descriptor(p) -> ParameterDescriptor:
    desc = ParameterDescriptor(description=p.description, read_only=p.read_only)
    if p.choices:
        desc.additional_constraints = "one of: " + ", ".join(p.choices)
    if p.kind is float and (p.low is not None or p.high is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(p.low if p.low is not None else -_BIG),
            to_value=float(p.high if p.high is not None else _BIG), step=0.0)]
    if p.kind is int and (p.low is not None or p.high is not None):
        desc.integer_range = [IntegerRange(from_value=int(p.low if p.low is not None else -2 ** 62),
                                           to_value=int(p.high if p.high is not None else 2 ** 62),
                                           step=1)]
    return desc


class LoopStats:
    """Period, jitter, compute time and latency of a node's per-sample work (wall clock)."""

    def __init__(self, period_s: float, window: int = 2000):
        self.period_s = period_s
        self.arrivals = deque(maxlen=window)
        self.compute = deque(maxlen=window)
        self.latency = deque(maxlen=window)
        self.samples = 0
        self.missed = 0

    def arrival(self, now=None):
        self.arrivals.append(time.monotonic() if now is None else now)
        self.samples += 1

    def done(self, started: float, latency: float | None = None):
        elapsed = time.monotonic() - started
        self.compute.append(elapsed)
        if latency is not None:
            self.latency.append(latency)
            if latency > self.period_s:
                self.missed += 1

    def values(self) -> dict:
        out = {"samples": self.samples, "missed_deadlines": self.missed}
        if len(self.arrivals) > 2:
            periods = np.diff(np.asarray(self.arrivals))
            out["period_mean_ms"] = float(np.mean(periods) * 1e3)
            out["period_jitter_ms"] = float(np.std(periods) * 1e3)
        if self.compute:
            c = np.asarray(self.compute)
            out["compute_median_ms"] = float(np.median(c) * 1e3)
            out["compute_max_ms"] = float(np.max(c) * 1e3)
        if self.latency:
            lat = np.asarray(self.latency)
            out["latency_median_ms"] = float(np.median(lat) * 1e3)
            out["latency_p99_ms"] = float(np.percentile(lat, 99) * 1e3)
            out["latency_max_ms"] = float(np.max(lat) * 1e3)
        return out


class SampleSync:
    """Collect one message per input for each sample stamp; call back when a sample is complete.

    Samples complete in stamp order; an older incomplete sample is dropped
    (and counted) once a newer one completes.
    """

    def __init__(self, required, callback, max_pending: int = 64, on_late=None):
        self.required = tuple(required)
        self.callback = callback
        self.on_late = on_late
        self.max_pending = max_pending
        self.pending: dict[int, dict] = {}
        self.dropped = 0
        self.last_stamp: int | None = None

    def put(self, name: str, stamp_ns: int, value):
        if self.last_stamp is not None and stamp_ns <= self.last_stamp:
            self.dropped += 1              # late or repeated: that sample is done
            if self.on_late is not None:
                self.on_late(name, stamp_ns)
            return
        slot = self.pending.setdefault(stamp_ns, {})
        slot[name] = value
        if len(slot) == len(self.required):
            for stamp in [s for s in self.pending if s < stamp_ns]:
                del self.pending[stamp]
                self.dropped += 1
            del self.pending[stamp_ns]
            self.last_stamp = stamp_ns
            self.callback(stamp_ns, slot)
        elif len(self.pending) > self.max_pending:
            del self.pending[min(self.pending)]
            self.dropped += 1


class LaggedInput:
    """An input used one sample late (the estimates from the previous sample).

    In lock-step mode (``wait=True``) a sample is processed only once the value
    stamped with the previous sample has arrived, so runs are deterministic;
    in real time the latest value is used.
    """

    def __init__(self, wait: bool, initial):
        self.wait = wait
        self.value = initial
        self.stamp: int | None = None

    def update(self, stamp_ns: int, value):
        if self.stamp is None or stamp_ns > self.stamp:
            self.stamp, self.value = stamp_ns, value

    def ready(self, previous_stamp: int | None) -> bool:
        if not self.wait or previous_stamp is None:
            return True
        return self.stamp is not None and self.stamp >= previous_stamp


class LaggedSampler:
    """Process complete samples in order, each with the estimate of the sample before.

    ``sample(stamp, values)`` queues a complete sample; ``estimate(stamp, value)``
    records an estimate.  In lock-step mode a sample waits until the estimate
    stamped with the previously processed sample has arrived.
    """

    def __init__(self, wait: bool, initial, process):
        self.gate = LaggedInput(wait, initial)
        self.process = process
        self.pending: deque = deque()
        self.previous: int | None = None

    def sample(self, stamp_ns: int, values: dict):
        self.pending.append((stamp_ns, values))
        self._drain()

    def estimate(self, stamp_ns: int, value):
        self.gate.update(stamp_ns, value)
        self._drain()

    def _drain(self):
        while self.pending and self.gate.ready(self.previous):
            stamp, values = self.pending.popleft()
            self.previous = stamp
            self.process(stamp, values, self.gate.value)


class ThrottleNode(Node):
    """Base of every node: schema parameters, validation on change, diagnostics."""

    def __init__(self, node_name: str, schema: Schema, **kwargs):
        super().__init__(node_name, **kwargs)
        self.schema = schema
        self.params = self._declare_schema()
        self.period_s = float(self.params.get("sample_period_s", 0.012))
        self.stats = LoopStats(self.period_s)
        self._health = ("OK", "starting")
        self._diag_pub = self.create_publisher(DiagnosticArray, itf.DIAGNOSTICS, itf.DIAGNOSTICS_QOS)
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0, self._diagnostics_callback, clock=self._wall)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.inputs_connected = False
        self._inputs: tuple = ()
        self._inputs_timer = None
        self._stale = False
        if "watchdog.timeout_periods" in self.params:
            self.create_timer(self.period_s, self._staleness_callback, clock=self._wall)

    def _staleness_callback(self):
        """Real time: report ERROR when no sample arrived for ``watchdog.timeout_periods``.

        Every node watches its inputs this way; the actuator also acts on it
        (see manifold_surface).  In lock-step the plant's timeout covers a silent graph.
        """
        if self.lockstep or not self.stats.arrivals:
            return
        silent = (time.monotonic() - self.stats.arrivals[-1]) / self.period_s
        if silent > self.params["watchdog.timeout_periods"] and not self._stale:
            self._stale = True
            if self._health[0] != "ERROR":          # a node's own fault report stays first
                self.set_health("ERROR", f"stale input: no complete sample for {silent:.1f} periods")
        elif silent <= self.params["watchdog.timeout_periods"] and self._stale:
            self._stale = False
            if self._health[1].startswith("stale input: no complete sample"):
                self.set_health("OK", "samples arriving again")

    # ------------------------------------------------------------ inputs
    def subscribe_sample(self, sync: "SampleSync", name: str, msg_type, topic: str, value=None):
        """Feed ``topic`` into ``sync`` as input ``name``, keyed by each message's stamp.

        ``value(msg)`` extracts what the sample keeps (the message itself if None).
        """
        extract = value or (lambda msg: msg)
        return self.create_subscription(
            msg_type, topic, lambda msg: sync.put(name, itf.stamp_to_ns(msg.header.stamp), extract(msg)),
            itf.DATA_QOS)

    def watch_inputs(self, topics):
        """Report ``inputs_connected`` once every topic in ``topics`` has a publisher.

        The plant starts its first sample only when every node of the graph
        reports its inputs connected (on /diagnostics, sent at once when it
        becomes true), so no node misses the start of a run to slow discovery.
        """
        self._inputs = tuple(self.resolve_topic_name(t) for t in topics)
        self._inputs_timer = self.create_timer(0.05, self._inputs_callback, clock=self._wall)

    def _inputs_callback(self):
        if all(self.count_publishers(t) > 0 for t in self._inputs):
            self.inputs_connected = True
            self._inputs_timer.cancel()
            self._diagnostics_callback()

    # ------------------------------------------------------------ params
    def _declare_schema(self) -> dict:
        values = {}
        for p in self.schema.params:
            default = p.default
            if isinstance(default, (list, tuple)) and not default:
                default = Parameter.Type.DOUBLE_ARRAY
            try:
                param = self.declare_parameter(p.name, default, _descriptor(p))
            except ParameterException as exc:
                raise ConfigurationError(f"{self.get_name()}: parameter {p.name}: {exc}") from None
            value = param.value
            if p.kind is list:
                value = [] if value is None else [float(v) for v in value]
            values[p.name] = value
        try:
            return self.schema.validate(values)
        except ParameterError as exc:
            raise ConfigurationError(str(exc)) from None

    def _on_set_parameters(self, changes) -> SetParametersResult:
        own = {c.name: c.value for c in changes if c.name in {p.name for p in self.schema.params}}
        if not own:
            return SetParametersResult(successful=True)
        for name, value in list(own.items()):
            if self.schema[name].kind is list and value is not None:
                own[name] = [float(v) for v in value]
        try:
            merged = self.schema.validate(own, base=self.params)
            self.apply_parameters(merged, set(own))
        except (ParameterError, ValueError) as exc:
            self.get_logger().warning(f"rejected parameter change: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self.params = merged
        self.get_logger().info("parameters changed: " + ", ".join(
            f"{k}={merged[k]}" for k in sorted(own)))
        return SetParametersResult(successful=True)

    def apply_parameters(self, params: dict, changed: set):
        """Hand accepted values to the core; raise ValueError to reject. Default: nothing live."""
        live = {p.name for p in self.schema.params if not p.read_only}
        if changed - live:
            raise ValueError(f"cannot change {sorted(changed - live)} on a running node")

    # ------------------------------------------------------- diagnostics
    def set_health(self, level: str, message: str):
        if (level, message) != self._health:
            # rclpy ties a severity to each call site, hence three calls
            text = f"health {level}: {message}"
            if level == "ERROR":
                self.get_logger().error(text)
            elif level == "WARN":
                self.get_logger().warning(text)
            else:
                self.get_logger().info(text)
        self._health = (level, message)

    def diagnostic_values(self) -> dict:
        return {**self.stats.values(), "inputs_connected": self.inputs_connected}

    def _diagnostics_callback(self):
        status = DiagnosticStatus()
        status.level = LEVELS[self._health[0]]
        status.name = f"{self.get_namespace().rstrip('/')}/{self.get_name()}"
        status.message = self._health[1]
        status.hardware_id = "throttle_control"
        status.values = [KeyValue(key=k, value=(f"{v:.4g}" if isinstance(v, float) else str(v)))
                         for k, v in sorted(self.diagnostic_values().items())]
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [status]
        self._diag_pub.publish(msg)

    @property
    def lockstep(self) -> bool:
        return bool(self.get_parameter("use_sim_time").value)

    @staticmethod
    def finite(*values) -> bool:
        return all(math.isfinite(v) for v in values)


def _executor():
    """The executor named by ``$THROTTLE_EXECUTOR``: events (default), single or multi.

    rclpy 7.1's EventsExecutor halves the graph's per-hop latency against the
    SingleThreadedExecutor on this workload (see benchmarks/graph_timing.py).
    """
    kind = os.environ.get("THROTTLE_EXECUTOR", "events")
    if kind == "events":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    if kind == "multi":
        from rclpy.executors import MultiThreadedExecutor
        return MultiThreadedExecutor(num_threads=2)
    if kind != "single":
        raise ConfigurationError(f"THROTTLE_EXECUTOR must be events, single or multi, not {kind!r}")
    return SingleThreadedExecutor()


def main(node_class, args=None):
    """Run ``node_class`` until Ctrl-C, SIGTERM or the node's own ``finished`` flag."""
    rclpy.init(args=args)
    node = None
    try:
        executor = _executor()
        node = node_class()
        executor.add_node(node)
        while rclpy.ok() and not getattr(node, "finished", False):
            executor.spin_once(timeout_sec=0.1)
        code = getattr(node, "exit_code", 0)
    except (ConfigurationError, MapError, ParameterError) as exc:
        print(f"[{node_class.__name__}] configuration error: {exc}", file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    finally:
        if node is not None:
            try:
                node.on_shutdown()
            except AttributeError:
                pass
            node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(code)
