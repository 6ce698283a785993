"""What a run of the graph starts: one plan for the launch file and the plain-Python runner.

:func:`plan` turns the run's choices (scenario, controller, timing mode,
process grouping, which optional roles, the bag, the real-time option) into
a :class:`Plan`: the nodes, the processes that host them (one per node, or
composed in ``throttle_container`` processes, :data:`throttle_core.registry.GROUPINGS`),
the parameter files, and the run's own overrides per node.  Both
``launch/throttle_graph.launch.py`` and :mod:`throttle_bringup.run` start
exactly this, so ``ros2 launch`` and the runner run the same graph.

The overrides are written as a parameter file keyed ``/**/<node>``
(:func:`write_overrides`): a file, not ``-p``, because ROS applies ``-p``
like a ``/**`` entry, which a node's own section in an earlier file would
override, and because a container hosts several nodes whose overrides differ.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from throttle_core import registry
from throttle_core.config import config_dir, scenario_files

DEFAULT_NAMESPACE = "/throttle"
#: SCHED_FIFO priority of the control chain and the plant under the realtime option
#: (ros2_control's default controller-manager priority); the recorder and the manager stay
#: on the default scheduler, below them.
REALTIME_PRIORITY = 50
#: The plant's, standing for the engine interface and the throttle driver: above the control
#: chain, so the driver's limp-home preempts a controller (even one whose dying process, its
#: memory locked, is still being torn down on the same CPU: 52 ms to limp-home at one level).
DRIVER_PRIORITY = 60
#: Node roles that run at the real-time priority.
REALTIME_ROLES = registry.PATH_ROLES


@dataclass(frozen=True)
class Process:
    """One process of a run: an executable hosting one or several nodes."""

    name: str
    package: str
    executable: str
    nodes: tuple
    arguments: tuple = ()

    @property
    def composed(self) -> bool:
        """Several nodes in one ``throttle_container``."""
        return len(self.nodes) > 1

    @property
    def realtime(self) -> bool:
        """Hosts a node of the sample's path (:data:`REALTIME_ROLES`): the plant or the chain."""
        return any(registry.NODES[n].role in REALTIME_ROLES for n in self.nodes)


@dataclass
class Plan:
    """The nodes, processes, parameter files and overrides of a run."""

    names: list
    processes: list
    files: list
    overrides: dict = field(default_factory=dict)
    lockstep: bool = True
    controller: str = "sliding"


def parameter_files(scenario: str | None) -> list[Path]:
    """``defaults.yaml`` then the scenario's file (later files override earlier ones)."""
    if scenario:
        return [Path(p) for p in scenario_files(scenario)]
    return [config_dir() / "defaults.yaml"]


def plan(
    scenario: str | None = None,
    *,
    controller: str | None = None,
    lockstep: bool = True,
    grouping: str = registry.DEFAULT_GROUPING,
    roles=None,
    bag_path: str | None = None,
    storage: str = "mcap",
    realtime: bool = False,
    extra_files=(),
) -> Plan:
    """The plan of one run; ``roles`` limits the optional roles (default: all).

    ``extra_files`` are parameter files applied after the scenario's (a
    controller mode such as ``config/modes/robust.yaml``).
    """
    files = parameter_files(scenario) + [Path(f).resolve() for f in extra_files]
    if controller is None:
        controller = _scenario_controller(files)
    present = set(registry.OPTIONAL_ROLES) if roles is None else set(roles)
    wanted_roles = {"sensing", "controller", "manager"} | present
    names = registry.node_names(controller, roles=wanted_roles)
    managed = registry.managed_names(names)
    if not managed:
        names.remove("lifecycle_manager")
    processes = []
    for process, members in registry.process_groups(grouping, names):
        if len(members) == 1:
            spec = registry.NODES[members[0]]
            processes.append(Process(process, spec.package, spec.executable, tuple(members)))
        else:
            processes.append(
                Process(
                    process,
                    "throttle_nodes",
                    "throttle_container",
                    tuple(members),
                    ("--nodes", ",".join(members)),
                )
            )
    pins = cpu_pins(processes, os.cpu_count() or 1) if realtime else {}
    overrides = node_overrides(names, lockstep, bag_path, storage, realtime, pins)
    return Plan(names, processes, files, overrides, lockstep, controller)


def cpu_pins(processes, cpus: int) -> dict:
    """``realtime.cpus`` of each node under the realtime option ({} for no pinning).

    Only where the real-time processes are at most two (the plant and the control
    container, or one process of both): six single-node processes at one SCHED_FIFO
    priority on one CPU cannot be moved when one of them keeps it, and a bring-up starved
    that way (the fault campaign, isolated grouping).  The control chain runs alone on the
    last CPU; a plant process of its own goes on the first, with the processes on the
    default scheduler (recorder, lifecycle manager), which its priority preempts: so the
    chain works on sample k while the plant still publishes it, and the command wakes the
    plant on its own CPU.  Measured, control grouping, paired 20 s runs against both on the
    last CPU: latency median 1.5-1.7 against 1.6-1.9 ms beside two to four busy loops (5 of
    5 pairs lower), 2.0-2.1 against 1.8-2.2 ms on the idle machine (3 pairs, no difference).
    """
    fast = [p for p in processes if p.realtime]
    if cpus < 2 or len(fast) > 2:
        return {}
    last, first = str(cpus - 1), "0"
    pins = {}
    for process in processes:
        plant_apart = len(fast) == 2 and any(
            registry.NODES[n].role == "plant" for n in process.nodes
        )
        cpu = first if process not in fast or plant_apart else last
        pins.update(dict.fromkeys(process.nodes, cpu))
    return pins


def _scenario_controller(files) -> str:
    controller = "sliding"
    for path in files:
        data = yaml.safe_load(Path(path).read_text()) or {}
        section = data.get("/**/analysis", {}).get("ros__parameters", {})
        controller = section.get("controller", controller)
    return controller


def node_overrides(
    names, lockstep: bool, bag_path=None, storage="mcap", realtime=False, pins=None
) -> dict:
    """Parameters a run sets on top of the files: timing mode, start gate, bring-up, bag, RT
    (``pins``: node -> ``realtime.cpus``, :func:`cpu_pins`)."""
    out = {}
    for name in names:
        spec = registry.NODES[name]
        # the lifecycle manager keeps the wall clock in lock-step: it times its requests on the
        # steady clock and takes no sample, and a /clock subscription cost its process 0.3 ms
        # of CPU a sample (0.37 against 0.06 ms, one process per node; measured)
        values = {"use_sim_time": bool(lockstep) and spec.role != "manager"}
        if spec.role == "plant":
            values["start_nodes"] = ",".join(
                n for n in names if registry.NODES[n].role not in ("plant", "manager")
            )
        if spec.role == "manager":
            values["node_names"] = ",".join(registry.managed_names(names))
        if spec.role == "recorder":
            values.update(bag_path=str(bag_path or ""), storage=storage)
        if realtime:
            fast = spec.role in REALTIME_ROLES
            values["realtime.priority"] = (
                DRIVER_PRIORITY if spec.role == "plant" else REALTIME_PRIORITY if fast else 0
            )
            if pins and name in pins:
                values["realtime.cpus"] = pins[name]
        out[name] = values
    return out


def write_overrides(path: Path, overrides: dict) -> Path:
    """The overrides as a parameter file, one ``/**/<node>`` section each."""
    sections = {f"/**/{name}": {"ros__parameters": values} for name, values in overrides.items()}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(sections, sort_keys=True))
    return path


def executable_path(package: str, executable: str) -> Path:
    """Where ``ros2 run`` finds an executable: ``<prefix>/lib/<package>/<executable>``."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidate = Path(prefix) / "lib" / package / executable
            if candidate.is_file():
                return candidate
    raise FileNotFoundError(
        f"{package}/{executable} is not installed on AMENT_PREFIX_PATH: build the workspace "
        "(colcon build) and source install/setup.sh"
    )


def remappings(namespace: str, clock_topic: str | None, lockstep: bool) -> list[tuple[str, str]]:
    """Remappings of every process: ``/clock`` to the vehicle's own clock, if asked."""
    if lockstep and clock_topic and clock_topic != "/clock":
        return [("/clock", clock_topic)]
    return []
