"""Running nodes in a process: one node (``ros2 run``) or several on one executor (the container).

:func:`main` is every executable's ``main``: it creates the node(s), applies
the real-time settings (:mod:`.realtime`) of the highest-priority node, spins
them on one EventsExecutor until SIGINT/SIGTERM or until a node says it has
finished (the plant at the end of a scenario), then closes them in order
(files first, then the nodes, the executor, the context) and leaves with
``os._exit`` (:func:`_exit`).  Signals are handled here,
not by rclpy: a second signal while stopping is ignored, so repeated Ctrl-C
never interrupts the close with a traceback.  A configuration error exits
with status 2 and one line.

``throttle_container`` (:func:`container_main`) is the composition: like a ROS
component container it hosts several of the graph's nodes, named by
``--nodes a,b,c``, in one process, on one executor.  The nodes stay separate
classes with their own names, parameters and topics; only the process is
shared (and the per-sample hops become in-process deliveries), and with it
one ``/clock`` subscription (:func:`share_clock`).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import signal
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rclpy.utilities import remove_ros_args

from throttle_core.config import node_values, read_param_files
from throttle_core.maps import MapError
from throttle_core.parameters import ParameterError
from throttle_core.registry import NODES
from throttle_core.schemas import INTRA_PROCESS, REALTIME, RT_BACKGROUND

from . import local, realtime
from .base import ConfigurationError, param_files_in


def node_class(name: str):
    """The rclpy node class of registry node ``name`` (a node of this package)."""
    spec = NODES[name]
    if spec.package != "throttle_nodes":
        raise ValueError(f"{name} is a node of {spec.package}; the container hosts throttle_nodes'")
    return getattr(importlib.import_module(spec.module), spec.node_class)


def _executor():
    """The executor named by ``$THROTTLE_EXECUTOR``: events (default) or single.

    rclpy 7.1's EventsExecutor delivers a message to a callback several times
    faster than the SingleThreadedExecutor (``benchmarks/graph_timing.py``).
    """
    kind = os.environ.get("THROTTLE_EXECUTOR", "events")
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    if kind != "single":
        raise ConfigurationError(f"THROTTLE_EXECUTOR must be events or single, not {kind!r}")
    return SingleThreadedExecutor()


class _Stop:
    """SIGINT/SIGTERM set a flag (the first one; later ones are ignored while stopping)."""

    def __init__(self):
        self.signal = None
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handler)

    def _handler(self, signum, _frame):
        if self.signal is None:
            self.signal = signum


_PR_SET_PDEATHSIG = 1


def die_with_parent():
    """Receive SIGTERM (a clean stop) when the parent process goes, however it goes.

    Called first thing in every node process, so it holds however the node
    was started: the runner (which also calls it between fork and exec),
    ``ros2 run``, ``ros2 launch`` (which on SIGTERM exits without stopping
    its processes: "using SIGTERM can result in orphaned processes").  A
    controller left running without its supervisor, still commanding the
    throttle, is what this prevents.
    """
    realtime.libc().prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _settings(classes, files, params) -> list[dict]:
    """Each node's values of ``params`` from the files (the schema's defaults where a file says
    nothing), read before rclpy starts (a node's parameters exist only once it does); invalid
    files give the defaults and are left to the nodes' own start-up check."""
    defaults = {p.name: p.default for p in params}
    try:
        raw = read_param_files(*files)
        return [{**defaults, **node_values(raw, cls.NODE)} for cls in classes]
    except (ParameterError, OSError):
        return [dict(defaults) for _ in classes]


def intra_process_names(classes, files) -> list[str]:
    """The nodes of the process whose ``use_intra_process_comms`` is true in the files (the
    schema's default: true)."""
    values = _settings(classes, files, (INTRA_PROCESS,))
    return [cls.NODE for cls, v in zip(classes, values) if v[INTRA_PROCESS.name] is True]


def realtime_settings(classes, files) -> tuple:
    """(priority, cpus, lock_memory, shared_memory, background) of the process, from the files:
    its highest-priority node's, and ``background`` only where every node of the process asks
    for it (a container that also hosts a node of the sample's path stays on its scheduler)."""
    values = _settings(classes, files, REALTIME)
    best = dict(max(values, key=lambda v: v["realtime.priority"]))
    best[RT_BACKGROUND.name] = all(v[RT_BACKGROUND.name] is True for v in values)
    return tuple(best[p.name] for p in REALTIME)


#: Stopping: how long a node that drains (the recorder) may take what has already arrived [s]
#: (a graph that runs on keeps sending: the recorder then stops this much later), and the
#: quiet that ends it early (the graph has stopped).
DRAIN_MAX_S = 0.5
DRAIN_QUIET_S = 0.1
#: At exit, how long a process waits in all for its subscribers to acknowledge what its
#: writers sent (:func:`wait_for_acks`): above two heartbeat periods of the DDS profile (0.1 s)
#: and a busy recorder's lag, below the runner's stop timeout (10 s)
ACK_WAIT_S = 2.0


def drain(executor, nodes):
    """Before the nodes exit: serve what has already arrived for nodes with ``drain_progress()``
    (the recorder: its message count) until it stops changing, so a stop loses nothing that had
    reached the process (on a busy machine the recorder runs behind).  Only in a process of
    drainers alone: a process that also holds the plant or a controller stops at once."""
    drainers = [n for n in nodes if hasattr(n, "drain_progress")]
    if not drainers or len(drainers) < len(nodes) or executor is None:
        return
    deadline = time.monotonic() + DRAIN_MAX_S
    last, quiet_since = None, time.monotonic()
    while time.monotonic() < deadline and rclpy.ok():
        executor.spin_once(timeout_sec=0.02)
        progress = tuple(n.drain_progress() for n in drainers)
        if progress != last:
            last, quiet_since = progress, time.monotonic()
        elif time.monotonic() - quiet_since >= DRAIN_QUIET_S:
            return


def wait_for_acks(nodes, budget_s: float = ACK_WAIT_S) -> bool:
    """Before the writers go: wait until every reliable subscriber has acknowledged what the
    nodes' writers sent, ``budget_s`` at most in all; True if all were acknowledged in time.

    A writer deleted with samples its readers have not acknowledged takes them along: a
    recorder that ran behind on a busy machine, or one whose datagram was lost and awaits its
    repair, then misses the tail of the run (seen: the last 58 of 167 samples of the control
    chain's topics, beside two busy loops).  A reader that never answers (frozen, gone) costs
    the budget once, not per writer."""
    deadline = time.monotonic() + budget_s
    for node in nodes:
        for pub in list(node.publishers):
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            try:
                acked = pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
            except Exception:  # noqa: BLE001 - a writer the node already destroyed
                continue
            if not acked:
                return False
    return True


def share_clock(nodes) -> bool:
    """One ``/clock`` subscription for the nodes of a process, not one per node.

    With ``use_sim_time`` every rclpy node's time source subscribes to
    ``/clock``, so a container of five nodes took each lock-step sample's
    clock message five times, each a Python callback ahead of the sample's
    sensor messages on the one executor.  Here the first node's time source
    serves every node's clock (rclpy's ``TimeSource.attach_clock``), the
    others' subscriptions go (``detach_node``), and each node's
    ``clock_source`` names the source that serves it (its start-gate report
    counts that source's subscription, :meth:`NodeBase.clock_report`).
    ``use_sim_time`` is fixed at start (``base.FIXED_AT_START``), so no
    detached source is asked to switch later.  Once the run has started, a
    node that has each tick anyway feeds the shared source itself and its
    subscription goes too (:meth:`NodeBase.take_clock`: the plant, in the
    single grouping).  rclpy 7.1 keeps a node's time
    source in ``Node._time_source``, with no public accessor; where that is
    not so, each node keeps its own subscription and this returns False.
    """
    sources = [getattr(node, "_time_source", None) for node in nodes]
    if len(nodes) < 2 or not all(
        hasattr(s, "detach_node") and hasattr(s, "attach_clock") for s in sources
    ):
        return False
    for node, source in zip(nodes[1:], sources[1:]):
        source.detach_node()
        sources[0].attach_clock(node.get_clock())
    for node in nodes:
        node.clock_source = sources[0]
    return True


def run(classes, args=None) -> int:
    """Create ``classes`` (node classes) in one process and spin them; return the exit status."""
    args = list(sys.argv if args is None else args)
    stop = _Stop()
    die_with_parent()
    files = param_files_in(args)
    gc_monitor = realtime.GcMonitor()
    # before rclpy starts its threads (DDS receive, timers): they inherit scheduler and CPUs
    settings = realtime_settings(classes, files)
    report = realtime.apply(*settings)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes = []
    code = 0
    executor = None
    bus = local.install(intra_process_names(classes, files))
    try:
        executor = _executor()
        for cls in classes:
            node = cls(param_files=files)
            nodes.append(node)
            executor.add_node(node)
        share_clock(nodes)
        if bus.topics:
            parted = bus.unpublished()
            if parted:
                raise ConfigurationError(
                    "remapped apart from their publishers in this container: " + ", ".join(parted)
                )
            report["intra-process"] = ", ".join(sorted(bus.topics)) + " (the container's bus)"
        # everything allocated at start-up moves out of the collector's way: later collections
        # scan only what the samples allocate, which is little and short-lived
        gc.collect()
        gc.freeze()
        gc_monitor.reset()
        if settings[0] > 0:
            report["gc"] = realtime.freeze_gc()
        for node in nodes:
            node.realtime_report = report
            node.gc_monitor = gc_monitor
            node.get_logger().info("real-time: " + "; ".join(f"{k} {v}" for k, v in report.items()))
        # in 0.1 s slices, not one callback at a time: the loop's own checks cost a callback
        # a few us more (the future is never done)
        slice_ = Future()
        while stop.signal is None and not any(n.finished for n in nodes) and rclpy.ok():
            executor.spin_until_future_complete(slice_, timeout_sec=0.1)
        drain(executor, nodes)
        code = max((n.exit_code for n in nodes), default=0)
    except (ConfigurationError, MapError, ParameterError) as exc:
        name = classes[len(nodes)].NODE if len(nodes) < len(classes) else "node"
        lines = str(exc).splitlines() or [type(exc).__name__]
        for line in lines:
            print(f"[{name}] configuration error: {line}", file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    finally:
        for node in nodes:
            node.on_exit()
        if rclpy.ok():
            wait_for_acks(nodes)
        for node in nodes:
            if executor is not None:
                executor.remove_node(node)
            node.destroy_node()
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        executor = None  # (the EventsExecutor's C++ half is released here, not at exit)
        rclpy.try_shutdown()
        # the context's DDS participant is deleted now (other participants are told it left)
        # rather than by the interpreter's finalization, after which nothing runs: see _exit
        rclpy.get_default_context().destroy()
        # stopping already: a later SIGINT/SIGTERM (ros2 launch forwards the Ctrl-C that the
        # terminal also sent) must not kill the exit half-way.  Ignored, not handled: Python
        # resets its own handlers to the default (death) while it finalizes, not SIG_IGN
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
    return code


def _exit(code: int):
    """Leave the process with ``code`` once :func:`run` has closed everything it opened (files,
    nodes, executor, context): flush Python's streams, then ``os._exit``.

    Not ``sys.exit``: the interpreter's finalization and the C++ static destructors after it
    (rclpy, rcl, Fast DDS) have nothing of ours left to close, and a crash in them turned a
    clean run into a failure: a plant that had logged "run complete" exited with SIGSEGV
    (status -11) once in a CI run, with no Python traceback although the EventsExecutor
    enables faulthandler, so past the point where the interpreter runs Python."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def main(cls, args=None):
    """``main`` of a single-node executable."""
    _exit(run([cls], args))


def container_main(args=None):
    """``throttle_container --nodes a,b,c [--ros-args ...]``: several nodes in one process."""
    argv = list(sys.argv if args is None else args)
    parser = argparse.ArgumentParser(prog="throttle_container", description=container_main.__doc__)
    parser.add_argument(
        "--nodes",
        required=True,
        help="comma-separated node names of the registry, e.g. "
        "sensor_filters,speed_reference,speed_surface",
    )
    ours = parser.parse_args(remove_ros_args(argv)[1:])
    names = [n.strip() for n in ours.nodes.split(",") if n.strip()]
    unknown = [n for n in names if n not in NODES or NODES[n].package != "throttle_nodes"]
    if unknown or not names:
        print(
            f"throttle_container: unknown node(s) {unknown}; known: {', '.join(NODES)}",
            file=sys.stderr,
        )
        sys.exit(2)
    _exit(run([node_class(n) for n in names], argv))
