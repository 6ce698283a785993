"""The graph's nodes and how each is started: one list for the launch file and the runner.

Both ``launch/throttle_graph.launch.py`` (``ros2 launch``) and
:mod:`throttle_bringup.run` (plain Python, no ros2 CLI) build their processes
from :data:`GRAPH` and :func:`node_overrides`, so the two start the same
nodes with the same parameters.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from throttle_core.config import config_dir, scenario_files


@dataclass(frozen=True)
class NodeSpec:
    """One process of the graph."""

    package: str
    executable: str
    name: str
    #: 'plant' (the clock source, replaced by the engine interface on a car),
    #: 'controller', 'reference' (replaced by an external planner) or 'recorder'
    role: str


GRAPH = (
    NodeSpec("throttle_nodes", "recorder", "recorder", "recorder"),
    NodeSpec("throttle_nodes", "sensor_filters", "sensor_filters", "controller"),
    NodeSpec("throttle_nodes", "speed_reference", "speed_reference", "reference"),
    NodeSpec("throttle_nodes", "speed_surface", "speed_surface", "controller"),
    NodeSpec("throttle_nodes", "manifold_surface", "manifold_surface", "controller"),
    NodeSpec("throttle_nodes", "adaptation", "adaptation", "controller"),
    NodeSpec("throttle_nodes", "engine_plant", "engine_plant", "plant"),
)

DEFAULT_NAMESPACE = "/throttle"


def parameter_files(scenario: str | None) -> list[Path]:
    """``defaults.yaml`` then the scenario's file (later files override earlier ones)."""
    if scenario:
        return [Path(p) for p in scenario_files(scenario)]
    return [config_dir() / "defaults.yaml"]


def node_overrides(spec: NodeSpec, lockstep: bool, bag_path: str | None = None,
                   storage: str = "mcap", roles=("plant", "controller", "reference", "recorder")) -> dict:
    """Parameters set on top of the files: the timing mode and the recorder's bag."""
    if spec.role == "plant":
        # The plant is the clock source: it runs on the wall clock in both modes, and
        # starts once every other node reports its inputs connected.
        values = {"use_sim_time": False, "lockstep": lockstep,
                  "start_nodes": ",".join(s.name for s in GRAPH if s.role in roles and s.role != "plant")}
    else:
        values = {"use_sim_time": lockstep}
    if spec.role == "recorder":
        values.update(bag_path=str(bag_path or ""), storage=storage)
    return values


def executable_path(spec: NodeSpec) -> Path:
    """Where ``ros2 run`` finds the node: ``<prefix>/lib/<package>/<executable>``."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if not prefix:
            continue
        candidate = Path(prefix) / "lib" / spec.package / spec.executable
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(
        f"{spec.package}/{spec.executable} is not installed on AMENT_PREFIX_PATH: "
        "build the workspace (colcon build) and source install/setup.sh")
