"""Engine/dynamometer plant simulator node: the graph's clock source and its throttle driver.

Publishes every sample k (stamp ``t_k``): ``engine/speed``,
``engine/throttle_position``, ``engine/manifold_pressure``,
``engine/manifold_temperature``, ``engine/throttle_air_flow`` (noisy
sensors) and ``engine/ground_truth`` (noise-free state, for analysis: no
controller reads it); in lock-step also ``/clock``, which from the first
sample on sets its own process's clocks as well, without reading the tick
back (:meth:`NodeBase.take_clock`).  In a container with the control chain (the single
grouping) the samples reach the chain, and its command comes back, over the container's
bus (:mod:`.local`), and the plant's timers publish as callbacks of the bus.  Subscribes to
``throttle/command``, as the throttle body's driver would: a command is taken
only if its stamp lies within ``[now - timeout, now + tolerance]``, is newer
than the last one, and is reachable at the stepper's rate
(:class:`throttle_core.actuator.ThrottleDriver`); with no valid command for
``watchdog.timeout_periods``, or with a second publisher on the command
topic (latched until re-activation), the plate springs closed (limp-home).

A ROS 2 lifecycle node standing for the engine interface: configure builds
the engine, activate starts sampling once the graph is ready, deactivate
stops it.  The start gate waits until every node of ``start_nodes`` reports
``ready`` on ``/diagnostics`` (its inputs have publishers, its outputs have
their subscribers matched, managed nodes are active) and this node's own
outputs are matched: no sample is published into an unmatched reader, so no
transient-local replay is needed.

Timing follows ``use_sim_time`` (set once, in ``/**``): true is lock-step
(deterministic): sample k+1 is computed only when the command for sample k
has arrived or ``lockstep_timeout_s`` of wall time has passed (then the
driver holds the last command, and springs closed after its timeout), and,
when the recorder is one of ``start_nodes``, only while the recorder's
``recorder/progress`` is at most ``registry.RECORDER_LAG`` samples behind (so
a starved recorder slows the run instead of losing samples; if it reports
nothing for ``lockstep_timeout_s`` the plant stops waiting for it and says
so); false
is real time: a steady-clock timer samples every ``sample_period_s``.  The run
ends after ``duration_s`` (0: until stopped) and the process exits.

Parameters: the ``engine_plant`` schema (``engine`` maps or teststand, plant
truth ``plant.*``, load ``load.*``, noise ``noise.*``, faults ``fault.*``).
"""

from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

from throttle_core import registry
from throttle_core.config import load_maps
from throttle_core.maps import MapError
from throttle_core.parameters import ParameterError
from throttle_core.plant import samples_in
from throttle_core.processors import EnginePlantCore
from throttle_core.timing import ERROR, OK, STALE, WARN, LoopStats

from . import interfaces as itf
from . import local, realtime
from .base import ConfigurationError, NodeBase, transition
from .process import main as run_main

#: Longest wait for the graph before the first sample [s].
STARTUP_TIMEOUT_S = 60.0
#: After the last sample: time for the lifecycle manager to deactivate the actuators [s].
END_GRACE_S = 0.3
#: A sample with no command this long after it is counted unanswered [s]: the top of the
#: latency histogram (:class:`throttle_core.timing.LoopStats`), 1 s.
UNANSWERED_AFTER_S = LoopStats.BINS * LoopStats.BIN_S
#: The measured topics, in the order the registry gives (the order of publication).
SENSORS = tuple(
    t for t in registry.NODES["engine_plant"].outputs if registry.TOPICS[t].qos == "sensor"
)


def _count(value) -> int:
    """A count of a start-gate report; -1 for one that is not a whole number: a malformed (or
    foreign) report on ``/diagnostics`` holds the gate, it does not stop the plant."""
    try:
        return int(value)
    except (TypeError, ValueError):
        return -1


class EnginePlantNode(NodeBase, LifecycleNode):
    """The plant, sampled every period; see the module docstring."""

    NODE = "engine_plant"

    def __init__(self, param_files=(), **kwargs):
        LifecycleNode.__init__(self, self.NODE, start_parameter_services=False, **kwargs)
        self._setup(param_files)
        try:
            self.maps = load_maps(self.params)
        except MapError as exc:
            raise ConfigurationError(str(exc)) from None
        self._started = True
        self.core: EnginePlantCore | None = None
        self.lifecycle_state = "unconfigured"
        self._status = (STALE, "not configured")
        self.create_outputs()
        # None: the command comes over the container's bus (the single grouping)
        self._command_over_bus = self.subscribe_checked(itf.COMMAND, self._command_callback) is None
        self.guard_publishers(itf.COMMAND, self._second_commander)
        self.start_nodes = [n.strip() for n in self.params["start_nodes"].split(",") if n.strip()]
        # lock-step pacing by the recorder (module docstring)
        self.subscribe_checked(itf.PROGRESS, self._progress_callback)
        self._paced = self.lockstep and "recorder" in self.start_nodes
        self._recorded_ns = -1  # the newest sample time the recorder reported
        self._pacing_since: float | None = None  # wall time the plant began to wait for it
        self.recorder_waits = 0
        self.recorder_wait_s = 0.0
        self._reports: dict = {}
        self._diag_sub = None
        self._gate_timer = self._sample_timer = None
        self._feeds_clock = None  # whether this node sets its process's clock (take_clock)
        self.create_timer(0.05, self._lockstep_watchdog, clock=self._wall)
        self.running = False
        self.k = 0
        self.missed = 0
        self._sample_stamp: int | None = None
        self._previous_stamp: int | None = None
        self._sample_wall = 0.0
        self._answered = True
        # samples not answered by the next tick: stamp -> wall time published; a command that
        # comes later is timed from there, one that never comes (1 s) is counted unanswered
        self._unanswered: dict[int, float] = {}
        self._waiting_since = time.monotonic()
        self.warm_up()

    # ---------------------------------------------------------- lifecycle
    @transition
    def on_configure(self, state):
        """Validate the parameters and build the engine, its sensors and driver."""
        try:
            self.params = self.schema.validate({}, base=self.params)
            self.core = EnginePlantCore(self.params, None, self.maps)
        except (ParameterError, ValueError, MapError) as exc:
            self.get_logger().error(f"configure refused: {exc}")
            return TransitionCallbackReturn.FAILURE
        self.samples = (
            samples_in(self.params["duration_s"], self.period_s)
            if self.params["duration_s"] > 0
            else None
        )
        self.lifecycle_state = "inactive"
        self._status = (OK, "configured")
        return TransitionCallbackReturn.SUCCESS

    @transition
    def on_activate(self, state):
        """Start sampling once the graph is ready (the start gate)."""
        self.lifecycle_state = "active"
        self.core.driver.clear()
        if self.start_nodes and self._diag_sub is None and self.k == 0:
            self._diag_sub = self.create_subscription(
                DiagnosticArray,
                itf.DIAGNOSTICS,
                self._diagnostics_callback,
                itf.topic_qos(itf.DIAGNOSTICS),
            )
        self._waiting_since = time.monotonic()
        self._status = (WARN, "waiting for the graph")
        self._gate_timer = self.create_timer(0.02, self._gate_callback, clock=self._wall)
        return TransitionCallbackReturn.SUCCESS

    @transition
    def on_deactivate(self, state):
        """Stop sampling (the engine keeps its state)."""
        self._stop_timers()
        self.running = False
        self.lifecycle_state = "inactive"
        self._status = (WARN, "inactive: not sampling")
        return TransitionCallbackReturn.SUCCESS

    @transition
    def on_cleanup(self, state):
        """Drop the engine."""
        self.core = None
        self.lifecycle_state = "unconfigured"
        return TransitionCallbackReturn.SUCCESS

    @transition
    def on_shutdown(self, state):
        """Stop sampling for good."""
        self._stop_timers()
        self.running = False
        self.lifecycle_state = "finalized"
        return TransitionCallbackReturn.SUCCESS

    def _stop_timers(self):
        self._pacing_since = None  # a wait for the recorder ends with the sampling
        for timer in (self._gate_timer, self._sample_timer):
            if timer is not None:
                timer.cancel()
                self.destroy_timer(timer)
        self._gate_timer = self._sample_timer = None

    # ---------------------------------------------------------- start gate
    def _diagnostics_callback(self, msg: DiagnosticArray):
        namespace = self.get_namespace().rstrip("/")
        for status in msg.status:
            ns, _, name = status.name.rpartition("/")
            if ns == namespace and name in self.start_nodes:
                self._reports[name] = {kv.key: kv.value for kv in status.values}

    def gate_missing(self) -> list[str]:
        """What the first sample still waits for (empty: ready)."""
        names = set(self.start_nodes) | {self.NODE}
        missing = []
        for name in self.start_nodes:
            report = self._reports.get(name)
            if report is None or report.get("ready") != "True":
                missing.append(f"{name} not ready")
                continue
            for topic in registry.NODES[name].outputs:
                key = f"matched.{topic}"
                need = len(registry.subscribers(topic, names))
                if key in report and _count(report[key]) < need:
                    missing.append(f"{name}: {topic} matched {report[key]} of {need}")
            if _count(report.get("clock.heard", 1)) < 1:
                missing.append(f"{name}: its clock hears no {itf.CLOCK}")
            for key, value in report.items():
                topic = key.partition("heard.")[2]
                if not key.startswith("heard.") or topic == itf.DIAGNOSTICS:
                    continue
                need = len(registry.publishers(topic, names))
                if _count(value) < need:
                    missing.append(f"{name}: hears {value} of {need} publishers on {topic}")
        for topic in self._publishers_by_topic:
            need = len(registry.subscribers(topic, names))
            if topic == itf.CLOCK and self.k == 0:
                # the clocks must hear the first tick; on a resume some are fed (take_clock)
                need += len(self.clock_readers())
            matched = self.matched_subscribers(topic)
            if matched < need:
                missing.append(f"{topic} matched {matched} of {need}")
        if self._paced and self._input_subs[itf.PROGRESS].get_publisher_count() < 1:
            missing.append(f"{itf.PROGRESS} not heard")
        return missing

    def clock_readers(self) -> set[str]:
        """The ``/clock`` subscriptions that serve the graph's clocks: one per start node and
        one of this node, except where nodes name the same one (a container shares one,
        ``process.share_clock``); a node that names none counts as one of its own.  (The
        recorder's recording subscription comes on top: ``registry.subscribers``.)"""
        own = self.clock_report().get("clock.reader", f"node:{self.NODE}")
        readers = {own}
        for name in self.start_nodes:
            report = self._reports.get(name) or {}
            readers.add(report.get("clock.reader", f"node:{name}"))
        return readers

    @local.callback
    def _gate_callback(self):
        missing = self.gate_missing() if self.start_nodes else []
        waited = time.monotonic() - self._waiting_since
        if missing and waited < STARTUP_TIMEOUT_S:
            return
        self._gate_timer.cancel()
        self.destroy_timer(self._gate_timer)
        self._gate_timer = None
        if self._diag_sub is not None:
            self.destroy_subscription(self._diag_sub)
            self._diag_sub = None
        if missing:
            self._status = (WARN, f"started before the graph was ready: {missing[:3]}")
            self.get_logger().warning(self._status[1])
        else:
            self._status = (OK, "running")
        self.get_logger().info(
            f"running: {self.samples or 'unlimited'} samples "
            f"({'lock-step' if self.lockstep else 'real time'})"
        )
        self.running = True
        self.core.start(self._now())
        if self.lockstep:
            self.publish_sample()
        else:
            self._sample_timer = self.create_timer(
                self.period_s, self._realtime_callback, clock=self._wall
            )

    def _now(self) -> int:
        if self.lockstep:
            return self.k * self.core.h_ns
        return self.get_clock().now().nanoseconds

    # ---------------------------------------------------------- samples
    def publish_sample(self):
        """Measure and publish sample k (and /clock in lock-step)."""
        stamp = self._now()
        if not self._first_sample:
            self.first_sample()
        self._sample_stamp = stamp
        self._sample_wall = time.monotonic()
        self._answered = False
        self.stats.arrival(self._sample_wall)
        if self.lockstep:
            if self._feeds_clock is None:  # the first sample: the run has started
                self._feeds_clock = self.take_clock()
            if self._feeds_clock:  # this process's clocks before anything reads them
                self.feed_clock(stamp)
            self.publish_values(itf.CLOCK, stamp, {})
        outputs, action = self.core.sample(self.k * self.period_s)
        # out-of-order stamps: the sensors keep the stamp of their last sample (every one a
        # duplicate) until the fault ends
        sensor_stamp = stamp
        if action == "repeat_stamp" and self._previous_stamp is not None:
            sensor_stamp = self._previous_stamp
        else:
            self._previous_stamp = stamp
        if action != "silent":
            for topic in SENSORS:
                self.publish_values(topic, sensor_stamp, outputs[topic])
        self.publish_values("engine/ground_truth", stamp, outputs["engine/ground_truth"])

    def _command_callback(self, stamp, values):
        if self.core is None:
            return
        if itf.COMMAND in self._ambiguous:  # latched by _second_commander; counted here
            self.core.driver.reject("second publisher")
            return
        published = self._unanswered.pop(stamp, None)
        if published is not None:  # later than the next tick: timed, whatever the driver does
            self.stats.answer(time.monotonic() - published, stamp)
        now = (
            self._sample_stamp
            if (self.lockstep and self._sample_stamp is not None)
            else self.get_clock().now().nanoseconds
        )
        why = self.core.offer(stamp, values["plate_rad"], now)
        if why:  # counted by the driver (diagnostics: refused.command)
            self.log_once_a_second(f"command: {why}", f"refused a throttle command: {why}")
            return
        if stamp == self._sample_stamp and not self._answered:
            self._answered = True
            self.stats.done(self._sample_wall, time.monotonic() - self._sample_wall, stamp)
            if self.lockstep and self.running:
                if self._command_over_bus:
                    # the bus delivers the command: the next sample from the executor, not
                    # inside this delivery (and every sample after it inside the one before)
                    self.executor.create_task(self._advance_over_bus)
                else:
                    self._advance()
            realtime.IDLE()

    @local.callback
    def _advance_over_bus(self):
        if self.running:
            self._advance()

    def _advance(self):
        """Integrate one period with the driver's command; the next sample or the end."""
        if not self._answered:
            self.missed += 1
            self._unanswered[self._sample_stamp] = self._sample_wall
        self._expire_unanswered(time.monotonic() - UNANSWERED_AFTER_S)
        self.core.advance(
            self._sample_stamp if self.lockstep else self.get_clock().now().nanoseconds
        )
        driver = self.core.driver
        if driver.limp_home:
            reason = driver.latched or "no valid throttle command within the timeout"
            if self._status[0] != ERROR:
                self.get_logger().error(f"limp-home, plate closed: {reason}")
            self._status = (ERROR, f"limp-home, plate closed: {reason}")
        elif self._status[0] == ERROR:
            self._status = (OK, "throttle commands valid again")
            self.get_logger().info(self._status[1])
        self.k += 1
        if self.samples is not None and self.k >= self.samples:
            self.running = False
            self._expire_unanswered(math.inf)
            self.get_logger().info(
                f"run complete: {self.k} samples, {self.missed} without a command in time"
                f" ({self.stats.never} never answered)"
            )
            self.publish_diagnostics()  # the run's final figures
            # announce the end (the lifecycle manager deactivates the actuators, so no
            # watchdog trips on the silence), then end the process
            self.trigger_deactivate()
            self.create_timer(END_GRACE_S, self._finish, clock=self._wall)
            return
        self._waiting_since = time.monotonic()
        if self.lockstep:
            self._next_sample()

    def _expire_unanswered(self, before: float):
        """Samples published before ``before`` (monotonic s) and still unanswered never will be."""
        while self._unanswered:
            stamp, published = next(iter(self._unanswered.items()))
            if published >= before:
                break
            del self._unanswered[stamp]
            self.stats.unanswered(stamp)

    def _next_sample(self):
        """Lock-step: publish the next sample, unless the recorder is too far behind (then its
        next progress report, or the watchdog after ``lockstep_timeout_s``, publishes it)."""
        if self._paced and self._now() - self._recorded_ns > registry.RECORDER_LAG * self.core.h_ns:
            if self._pacing_since is None:
                self._pacing_since = time.monotonic()
                self.recorder_waits += 1
            return
        if self._pacing_since is not None:
            self.recorder_wait_s += time.monotonic() - self._pacing_since
            self._pacing_since = None
        self.publish_sample()

    def _progress_callback(self, stamp, _values):
        self._recorded_ns = max(self._recorded_ns, stamp)
        if self._pacing_since is not None and self.running:
            self._next_sample()

    def _finish(self):
        self.finished = True

    @local.callback
    def _lockstep_watchdog(self):
        if not (self.lockstep and self.running):
            return
        if self._pacing_since is not None:
            if time.monotonic() - self._pacing_since > self.params["lockstep_timeout_s"]:
                self._paced = False
                self._status = (
                    WARN,
                    f"the recorder reported no progress for "
                    f"{self.params['lockstep_timeout_s']:.2f} s: no longer waiting for it, "
                    "the bag may miss samples",
                )
                self.get_logger().warning(self._status[1])
                self._next_sample()
            return
        if self._answered:
            return
        if time.monotonic() - self._sample_wall > self.params["lockstep_timeout_s"]:
            self.log_once_a_second(
                "lockstep timeout",
                f"no throttle command for sample {self.k} within "
                f"{self.params['lockstep_timeout_s']:.2f} s",
                "error",
            )
            self._advance()

    @local.callback
    def _realtime_callback(self):
        if not self.running:
            return
        if self._sample_stamp is not None:
            self._advance()
            if not self.running:
                return
        self.publish_sample()

    def _second_commander(self, count):
        if self.core is not None:
            self.core.driver.latch(f"{count} publishers on throttle/command")

    # ---------------------------------------------------------- diagnostics
    def health(self):
        """Running, waiting, or limp-home with the reason."""
        return self._status

    def is_ready(self) -> bool:
        """The plant is the one that waits; it reports ready once sampling."""
        return self.running

    def diagnostic_values(self) -> dict:
        """Loop figures plus the driver's view of the commands."""
        values = super().diagnostic_values()
        values.update(sample=self.k, missed_commands=self.missed, lifecycle=self.lifecycle_state)
        if self._paced or self.recorder_waits:
            values.update(recorder_waits=self.recorder_waits, recorder_wait_s=self.recorder_wait_s)
        if self.core is not None:
            values["limp_home"] = self.core.driver.limp_home
            values["limp_home.events"] = self.core.driver.limp_events
            values["limp_home.periods"] = self.core.driver.limp_ticks
            values.update(
                {f"refused.command: {k}": v for k, v in self.core.driver.rejected.items()}
            )
        return values


def main(args=None):
    """``ros2 run throttle_nodes engine_plant``."""
    run_main(EnginePlantNode, args)


if __name__ == "__main__":
    main()
