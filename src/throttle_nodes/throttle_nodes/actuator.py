"""The managed node that owns the throttle plate: lifecycle, watchdog, one commander.

Both controllers that command the throttle (the manifold surface and the PI
baseline) are :class:`ActuatorNode`\\ s, ROS 2 managed nodes:

* **configure** validates the parameters and builds the core;
* **activate** arms the actuator: the next valid sample enables it, the
  stepper starting from the measured plate (bumpless), or from its last
  command where that is more closed (the driver follows the command);
* **deactivate** disables it: every sample is answered with the stepper's
  way to the safe angle (an inactive actuator holds the plate closed, it does
  not go silent);
* a **hold**: an input older than ``watchdog.timeout_periods`` in real
  time commands the safe angle at once, not the stepper's walk there: the
  node has sent no command for about as long, so the throttle driver's own
  timeout (the same 3 periods) is closing the plate, and a walk from the
  stepper's last position would open it again; a valid sample within
  ``watchdog.recover_within_s`` enables the actuator again, from the more
  closed of its last command and the measured plate (a source that paused a
  moment, not one that failed);
* a **trip** (a non-finite or implausible input, a hold that outlasts
  ``watchdog.recover_within_s``, a second publisher on ``throttle/command``)
  is an error transition: ``deactivate`` fails with
  ERROR, ``on_error`` latches the reason, the node lands in *unconfigured*
  and keeps commanding the safe angle.  The way back is explicit:
  ``ros2 lifecycle set <node> configure`` then ``activate``.

The watchdog runs on the steady clock four times a period (real time only;
in lock-step the plant's own timeout covers a silent graph) and does not
trip on its own lateness: the time the node itself was stalled is not counted
against its inputs (:class:`throttle_core.timing.Watchdog`).  While an
input is stale it publishes the safe command every period, stamped now; a
sample stamped at or before a command already sent is then refused ("older
than the last command"), so commands leave in stamp order and the driver never
takes an older decision over a newer one.
Lost adaptation estimates are a WARN: the surfaces go on with the last ones.  They are
lost when the newest sample is more than the watchdog timeout ahead of them (not the clock:
a node that was stalled itself finds every input old but none of them behind).
"""

from __future__ import annotations

import time

from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

from throttle_core.maps import MapError
from throttle_core.parameters import ParameterError
from throttle_core.timing import ERROR, WARN

from . import interfaces as itf
from . import realtime
from .base import CoreNode, transition


class ActuatorNode(CoreNode, LifecycleNode):
    """A controller node owning ``throttle/command``; see the module docstring."""

    def __init__(self, param_files=(), **kwargs):
        LifecycleNode.__init__(self, self.NODE, start_parameter_services=False, **kwargs)
        CoreNode.__init__(self, param_files)
        self.lifecycle_state = "unconfigured"
        self._started = True
        self._trip_reason: str | None = None
        self.trip_reason: str | None = None
        self._last_check: float | None = None
        self._last_safe_ns = 0
        self._last_command_stamp = -1  # stamp of the newest command sent
        self._condition: tuple | None = None
        if not self.lockstep:  # lock-step: the plant's own timeout covers a silent graph
            self.create_timer(self.period_s / 4, self._watchdog_callback, clock=self._wall)
        self.guard_publishers(itf.COMMAND, self._second_commander)

    # ---------------------------------------------------------- lifecycle
    @transition
    def on_configure(self, state):
        """Validate the parameters, build the core (the stepper keeps its position)."""
        try:
            self.params = self.schema.validate({}, base=self.params)
            previous = self.core
            self.build_core()
        except (ParameterError, ValueError, MapError) as exc:
            self.get_logger().error(f"configure refused: {exc}")
            return TransitionCallbackReturn.FAILURE
        if previous is not None:
            self.core.stepper.position = previous.stepper.position
        self.core.deactivate("inactive: configured, not active")
        self.lifecycle_state = "inactive"
        self.get_logger().info("configured")
        return TransitionCallbackReturn.SUCCESS

    @transition
    def on_activate(self, state):
        """Arm: the next valid sample enables the actuator."""
        cleared = self.core.activate()
        if cleared:
            self.get_logger().warning(f"re-armed; the trip was: {cleared}")
        self.trip_reason = None
        self.lifecycle_state = "active"
        self.get_logger().info("active: enables on the next valid sample")
        return TransitionCallbackReturn.SUCCESS

    @transition
    def on_deactivate(self, state):
        """Disable (the plate goes to the safe angle); a pending trip fails it with ERROR."""
        if self._trip_reason is not None:
            self.core.trip(self._trip_reason)
            return TransitionCallbackReturn.ERROR
        self.core.deactivate()
        self.lifecycle_state = "inactive"
        self.get_logger().info("inactive: plate to the safe angle")
        return TransitionCallbackReturn.SUCCESS

    @transition
    def on_error(self, state):
        """A trip: latched, plate to the safe angle, back to unconfigured."""
        reason = self._trip_reason or (self.core.supervisor.reason if self.core else "error")
        self.trip_reason = reason
        if self.core is not None:
            self.core.trip(reason)
        self.lifecycle_state = "unconfigured"
        self.get_logger().error(
            f"tripped, plate to the safe angle: {reason} (way back: "
            "lifecycle configure, then activate)"
        )
        return TransitionCallbackReturn.SUCCESS

    @transition
    def on_cleanup(self, state):
        """Release the core (no commands go out; the throttle driver's timeout closes the plate)."""
        self.core = None
        self.lifecycle_state = "unconfigured"
        return TransitionCallbackReturn.SUCCESS

    @transition
    def on_shutdown(self, state):
        """Finalize: no more commands."""
        if self.core is not None:
            self.core.deactivate("shut down")
        self.lifecycle_state = "finalized"
        return TransitionCallbackReturn.SUCCESS

    def is_ready(self) -> bool:
        """Ready for the first sample once active."""
        return self.lifecycle_state == "active"

    def trip(self, reason: str):
        """Trip: the error transition when active, else latch the reason in the core."""
        if self.lifecycle_state == "active":
            self._trip_reason = reason
            try:
                self.trigger_deactivate()
            finally:
                self._trip_reason = None
        elif self.core is not None:
            self.core.trip(reason)

    # ---------------------------------------------------------- samples
    def step(self, stamp, inputs):
        """The core's step; a trip inside it (an invalid input) becomes the error transition."""
        outputs = self.core.step(stamp, inputs)
        if self.lifecycle_state == "active" and self.core.supervisor.state == "tripped":
            self.trip(self.core.supervisor.reason)
        return outputs

    def accepts(self, stamp) -> bool:
        """A sample stamped at or before a command already sent is refused (see the module)."""
        if stamp <= self._last_command_stamp:
            self.refuse("sample", "older than the last command")
            return False
        return True

    def publish_outputs(self, stamp, outputs):
        """Publish, then let the GC run while the next sample is far (never mid-sample)."""
        super().publish_outputs(stamp, outputs)
        if itf.COMMAND in outputs:
            self._last_command_stamp = max(self._last_command_stamp, stamp)
        realtime.IDLE()

    def _second_commander(self, count):
        if self.core is not None:
            self.trip(f"{count} publishers on throttle/command: another node commands the throttle")

    def health(self):
        """The core's health, or a node-level condition (stale estimates) if worse."""
        level, message = super().health()
        if self._condition is not None and level not in (ERROR,):
            return self._condition
        return level, message

    # ---------------------------------------------------------- watchdog
    def _watchdog_callback(self):
        now_wall = time.monotonic()
        lateness = (
            0
            if self._last_check is None
            else int((now_wall - self._last_check - self.period_s / 4) * 1e9)
        )
        self._last_check = now_wall
        if self.lockstep or self.core is None:
            return
        now = self.get_clock().now().nanoseconds
        if self.watchdog.check(now, lateness):
            age_s = self.watchdog.age_ns(now) * 1e-9  # the node's own stalls not counted
            reason = f"stale input: newest sample {age_s / self.period_s:.1f} periods old"
            if self.lifecycle_state == "active":
                recover_s = self.params["watchdog.recover_within_s"]
                if age_s > self.watchdog.timeout_ns * 1e-9 + recover_s:
                    self.trip(f"{reason} (no fresh sample within {recover_s:g} s)")
                elif self.core.hold(reason):
                    self.core.health.report(WARN, f"held, plate to the safe angle: {reason}")
                    self.get_logger().warning(
                        f"held, plate to the safe angle: {reason}; resumes on the next valid "
                        f"sample within {recover_s:g} s"
                    )
            if now - self._last_safe_ns >= self.period_ns:
                self._last_safe_ns = now
                self.publish_outputs(now, self.core.safe_outputs())
        self._condition = None
        newest = self.watchdog.newest
        for topic, lagged in self.sampler.inputs.items():
            # judged against the newest sample, not the clock: estimates for sample k arrive
            # after its command, so they are one period behind at best, and a check that ran
            # late (its node stalled) finds every input old but none of them behind
            if lagged.stamp is None or newest is None:
                continue
            behind = newest - lagged.stamp
            if behind > self.watchdog.timeout_ns:
                self._condition = (
                    WARN,
                    f"{topic} stale ({behind / self.period_ns:.0f} periods behind the newest "
                    "sample): the last estimates are used (frozen)",
                )
