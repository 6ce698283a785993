"""Lifecycle manager: brings the graph's managed nodes up, in order, as nav2's manager does.

With ``autostart`` it configures every node of ``node_names`` (the
actuators before the plant, as :func:`throttle_core.registry.managed_names`
orders them), then activates them in the same order: the actuators are armed
before the plant, standing for the engine interface, starts sampling.  It
uses the standard ``lifecycle_msgs`` services, so ``ros2 lifecycle set``
works on the same nodes at any time.  A node that cannot be brought up is an
ERROR on ``/diagnostics`` and the manager exits with status 1 (the runner
then fails the run; under ``ros2 launch`` the launch ends).

Parameters: ``node_names``, ``autostart``, ``transition_timeout_s``.
"""

from __future__ import annotations

import time

from lifecycle_msgs.msg import State, Transition, TransitionEvent
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from throttle_core.registry import NODES
from throttle_core.timing import ERROR, OK, WARN

from .base import NodeBase
from .process import main as run_main

#: A request unanswered this long is asked again [s]: a service whose reply writer has not yet
#: matched the client's reader drops the reply ("failed to send response (timeout)", seen on a
#: busy machine right after start-up), so one lost answer must not wait out the timeout.
RETRY_S = 1.0

#: The transitions of bring-up, by the state a node is found in.
_NEXT = {
    State.PRIMARY_STATE_UNCONFIGURED: (Transition.TRANSITION_CONFIGURE, "configure"),
    State.PRIMARY_STATE_INACTIVE: (Transition.TRANSITION_ACTIVATE, "activate"),
}


class LifecycleManagerNode(NodeBase, Node):
    """Configure, then activate, the managed nodes; see the module docstring."""

    NODE = "lifecycle_manager"

    def __init__(self, param_files=(), **kwargs):
        Node.__init__(self, self.NODE, start_parameter_services=False, **kwargs)
        self._setup(param_files)
        self._started = True
        self.names = [n.strip() for n in self.params["node_names"].split(",") if n.strip()]
        self._lifecycle_clients = {
            n: (
                self.create_client(GetState, f"{n}/get_state"),
                self.create_client(ChangeState, f"{n}/change_state"),
            )
            for n in self.names
        }
        self._status = (
            (WARN, "bringing the managed nodes up") if self.names else (OK, "nothing to manage")
        )
        self._phase = "configure"
        self._index = 0
        self._future = None
        self._pending = (None, 0.0)  # (client, sent at) of self._future
        self._deadline = time.monotonic() + self.params["transition_timeout_s"]
        self.done = not (self.params["autostart"] and self.names)
        self._bring_up_timer = None
        if not self.done:
            self._bring_up_timer = self.create_timer(
                0.05, self._bring_up, clock=Clock(clock_type=ClockType.STEADY_TIME)
            )
        for name in self.names:
            if NODES[name].role == "plant":
                self.create_subscription(
                    TransitionEvent, f"{name}/transition_event", self._plant_transition, 10
                )

    def _plant_transition(self, event: TransitionEvent):
        """The plant stopped sampling (end of a run, or deactivated): deactivate the actuators."""
        if event.goal_state.id != State.PRIMARY_STATE_INACTIVE or not self.done:
            return
        self.publish_diagnostics()  # the manager's status at the run's end, into the bag
        for name in self.names:
            if NODES[name].role != "plant":
                self.get_logger().info(f"the plant stopped sampling: deactivate {name}")
                self._lifecycle_clients[name][1].call_async(
                    ChangeState.Request(
                        transition=Transition(
                            id=Transition.TRANSITION_DEACTIVATE, label="deactivate"
                        )
                    )
                )

    def _fail(self, why: str):
        self._status = (ERROR, why)
        self.get_logger().error(why)
        self._finish_bring_up()
        self.exit_code = 1
        self.finished = True

    def _finish_bring_up(self):
        """Bring-up over (done or failed): its timer stops, and a report says how it ended.  The
        start-up reports go on (twice a second): in lock-step this node keeps the wall clock,
        and a short run can end before its diagnostics' first second, out of every bag."""
        self.done = True
        if self._bring_up_timer is not None:
            self._bring_up_timer.cancel()
        self._ready_reported = self.readiness()
        self._ready_sent = time.monotonic()
        self.publish_diagnostics()

    def _bring_up(self):
        if self.done:
            return
        if time.monotonic() > self._deadline:
            return self._fail(
                f"{self.names[self._index]}: no answer within "
                f"{self.params['transition_timeout_s']:g} s ({self._phase})"
            )
        if self._future is not None:
            if not self._future.done():
                client, sent = self._pending
                if time.monotonic() - sent > RETRY_S:
                    # ask for the state again: a transition that did happen is seen there
                    client.remove_pending_request(self._future)
                    self._future = None
                return
            result, self._future = self._future.result(), None
            if isinstance(result, ChangeState.Response) and not result.success:
                return self._fail(f"{self.names[self._index]}: {self._phase} failed")
            if isinstance(result, GetState.Response):
                self._state = result.current_state.id
                return self._transition()
            self._advance()
            return
        get_state, _ = self._lifecycle_clients[self.names[self._index]]
        if get_state.service_is_ready():
            self._future = get_state.call_async(GetState.Request())
            self._pending = (get_state, time.monotonic())

    def _transition(self):
        name = self.names[self._index]
        wanted = (
            State.PRIMARY_STATE_INACTIVE
            if self._phase == "configure"
            else State.PRIMARY_STATE_ACTIVE
        )
        if self._state == wanted or (
            self._phase == "configure" and self._state == State.PRIMARY_STATE_ACTIVE
        ):
            return self._advance()
        if self._state >= State.TRANSITION_STATE_CONFIGURING:
            return  # mid-transition (an earlier request of ours): ask again next tick
        if self._state not in _NEXT:
            return self._fail(f"{name} is in state {self._state}: cannot {self._phase}")
        transition, label = _NEXT[self._state]
        _, change = self._lifecycle_clients[name]
        self._future = change.call_async(
            ChangeState.Request(transition=Transition(id=transition, label=label))
        )
        self._pending = (change, time.monotonic())
        self.get_logger().info(f"{label} {name}")

    def _advance(self):
        self._index += 1
        self._deadline = time.monotonic() + self.params["transition_timeout_s"]
        if self._index < len(self.names):
            return
        if self._phase == "configure":
            self._phase, self._index = "activate", 0
            return
        self._status = (OK, f"{len(self.names)} managed node(s) active")
        self.get_logger().info(self._status[1])
        self._finish_bring_up()

    def health(self):
        """Bring-up progress or its failure."""
        return self._status

    def is_ready(self) -> bool:
        """Ready once every managed node is active."""
        return self.done and self._status[0] == OK


def main(args=None):
    """``ros2 run throttle_nodes lifecycle_manager``."""
    run_main(LifecycleManagerNode, args)


if __name__ == "__main__":
    main()
