"""Launch the throttle-control graph: ``ros2 launch throttle_bringup throttle_graph.launch.py``.

Arguments:
  scenario:=NAME        a file of config/scenarios (default: only defaults.yaml)
  namespace:=/throttle  namespace of every node and topic
  lockstep:=true        sim-time lock-step (deterministic) or false (real time, 83.3 Hz)
  bag:=PATH             where the recorder writes (empty: bags/<scenario>_<time>)
  storage:=mcap         mcap or sqlite3
  with_plant:=true      false on a real engine: the engine interface publishes engine/*
  with_reference:=true  false when a planner publishes speed_reference
  with_recorder:=true

The node list and parameters come from throttle_bringup.graph, shared with the
plain-Python runner (python -m throttle_bringup.run).
"""
import time

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from throttle_bringup.graph import DEFAULT_NAMESPACE, GRAPH, node_overrides, parameter_files


def _truthy(text):
    return text.strip().lower() in ("1", "true", "yes", "on")


def _launch_setup(context):
    arg = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    scenario = arg("scenario")
    lockstep = _truthy(arg("lockstep"))
    bag = arg("bag") or f"bags/{scenario or 'defaults'}_{time.strftime('%Y%m%d_%H%M%S')}/bag"
    skip = {role for role, flag in (("plant", "with_plant"), ("reference", "with_reference"),
                                    ("recorder", "with_recorder")) if not _truthy(arg(flag))}
    files = [str(p) for p in parameter_files(scenario or None)]
    roles = {spec.role for spec in GRAPH} - skip
    nodes = []
    for spec in GRAPH:
        if spec.role in skip:
            continue
        nodes.append(Node(
            package=spec.package, executable=spec.executable, name=spec.name,
            namespace=arg("namespace"), output="screen", emulate_tty=True,
            parameters=files + [node_overrides(spec, lockstep, bag, arg("storage"), roles)]))
    return nodes


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value=""),
        DeclareLaunchArgument("namespace", default_value=DEFAULT_NAMESPACE),
        DeclareLaunchArgument("lockstep", default_value="true"),
        DeclareLaunchArgument("bag", default_value=""),
        DeclareLaunchArgument("storage", default_value="mcap"),
        DeclareLaunchArgument("with_plant", default_value="true"),
        DeclareLaunchArgument("with_reference", default_value="true"),
        DeclareLaunchArgument("with_recorder", default_value="true"),
        OpaqueFunction(function=_launch_setup),
    ])
