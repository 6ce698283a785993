"""Launch the throttle-control graph: ``ros2 launch throttle_bringup throttle_graph.launch.py``.

The nodes, their processes and parameters come from
:func:`throttle_bringup.graph.plan`, shared with the plain-Python runner
(``python -m throttle_bringup.run``), so both start the same graph.  The
lifecycle manager brings the managed nodes (actuator, plant) up.  The launch
ends when the plant ends a finite scenario (all processes stopped, the bag
closed); with ``duration_s:=0`` (or without the plant) it runs until stopped.
``ros2 launch throttle_bringup throttle_graph.launch.py --show-args`` lists
the arguments.
"""

import tempfile
import time
from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from throttle_bringup.graph import DEFAULT_NAMESPACE, plan, remappings, write_overrides
from throttle_core import registry

ARGUMENTS = (
    ("scenario", "", "scenario name of config/scenarios (or a path); empty: defaults.yaml only"),
    ("namespace", DEFAULT_NAMESPACE, "namespace of every node and topic of this graph"),
    (
        "lockstep",
        "true",
        "true: deterministic lock-step on the plant's clock (sim time); "
        "false: real time at 83.3 Hz",
    ),
    (
        "grouping",
        registry.DEFAULT_GROUPING,
        "nodes per process: isolated (one each), control (the control chain "
        "composed in one throttle_container), single (the plant too)",
    ),
    ("controller", "", "sliding or pi; empty: the scenario's analysis.controller"),
    ("duration_s", "", "run length [s] overriding the scenario's; 0 runs until stopped"),
    (
        "bag",
        "",
        "bag folder: absolute, or relative to $THROTTLE_BAG_DIR (else "
        "$ROS_HOME/throttle_bags); empty: <scenario>_<date>_<time> there",
    ),
    ("storage", "mcap", "bag storage: mcap (split files) or sqlite3"),
    (
        "with_plant",
        "true",
        "false on a real engine: its interface publishes engine/* and takes throttle/command",
    ),
    ("with_reference", "true", "false when a planner publishes speed_reference"),
    ("with_recorder", "true", "record the graph to a bag"),
    ("realtime", "false", "SCHED_FIFO priorities, memory lock, CPU pinning, frozen GC (root)"),
    (
        "clock_topic",
        "/clock",
        "lock-step clock of this graph: give each vehicle its own "
        "(e.g. /car1/clock) to run several in one domain",
    ),
)


def _truthy(text):
    return text.strip().lower() in ("1", "true", "yes", "on")


def _launch_setup(context):
    arg = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    scenario = arg("scenario") or None
    lockstep = _truthy(arg("lockstep"))
    roles = [
        role
        for role, flag in (
            ("plant", "with_plant"),
            ("reference", "with_reference"),
            ("recorder", "with_recorder"),
        )
        if _truthy(arg(flag))
    ]
    stem = Path(scenario).stem if scenario else "defaults"
    bag = arg("bag") or f"{stem}_{time.strftime('%Y%m%d_%H%M%S')}"
    graph = plan(
        scenario,
        controller=arg("controller") or None,
        lockstep=lockstep,
        grouping=arg("grouping"),
        roles=roles,
        bag_path=bag,
        storage=arg("storage"),
        realtime=_truthy(arg("realtime")),
    )
    if arg("duration_s") and "engine_plant" in graph.overrides:
        graph.overrides["engine_plant"]["duration_s"] = float(arg("duration_s"))
    if arg("storage") == "sqlite3" and "recorder" in graph.overrides:
        graph.overrides["recorder"]["split_duration_s"] = 0.0
    overrides = write_overrides(
        Path(tempfile.mkdtemp(prefix="throttle_launch_")) / "overrides.yaml", graph.overrides
    )
    files = [str(p) for p in graph.files] + [str(overrides)]
    actions = []
    for process in graph.processes:
        node = Node(
            package=process.package,
            executable=process.executable,
            namespace=arg("namespace"),
            output="screen",
            emulate_tty=True,
            name=None if process.composed else process.nodes[0],
            arguments=list(process.arguments),
            parameters=files,
            remappings=remappings(arg("namespace"), arg("clock_topic"), lockstep),
        )
        actions.append(node)
        if "engine_plant" in process.nodes or "lifecycle_manager" in process.nodes:
            actions.append(
                RegisterEventHandler(
                    OnProcessExit(
                        target_action=node,
                        on_exit=[EmitEvent(event=Shutdown(reason=f"{process.name} ended"))],
                    )
                )
            )
    return actions


def generate_launch_description():
    """The graph, from the shared plan."""
    return LaunchDescription(
        [
            *(
                DeclareLaunchArgument(name, default_value=default, description=text)
                for name, default, text in ARGUMENTS
            ),
            OpaqueFunction(function=_launch_setup),
        ]
    )
