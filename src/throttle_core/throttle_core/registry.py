"""The graph's topics and nodes, declared once.

Everything that names a node or a topic reads it from here: the packages'
``setup.py`` (console scripts), the launch files and the plain-Python runner
(which nodes, in which processes), the nodes themselves (inputs, outputs,
signal layouts, QoS), the offline simulator (the order it runs the nodes'
cores in), the bag tools (re-run, offline bags) and the README's topic table
(``tools/topic_table.py``).  Adding a node is one :class:`NodeSpec` here and
one class (README, "Adding a node").

This module imports nothing but the parameter schemas, so ``setup.py`` can
read it at build time.

Signals are named with their unit (``s1_rad_s``, ``torque_des_nm``); the
cores' result dicts, the messages, the bag reader and the analysis all use
these names.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from . import schemas
from .parameters import Schema
from .timing import LoopStats

JOINT_STATE = "sensor_msgs/msg/JointState"
FLUID_PRESSURE = "sensor_msgs/msg/FluidPressure"
TEMPERATURE = "sensor_msgs/msg/Temperature"
JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
CLOCK_MSG = "rosgraph_msgs/msg/Clock"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"

CRANKSHAFT = "crankshaft"
THROTTLE_PLATE = "throttle_plate"

#: QoS of each kind of topic: (reliability, durability, history depth).  Data streams are
#: volatile (a node that joins late is not replayed old samples) and reliable (lock-step must
#: not lose a sample; a best-effort subscriber such as ``qos_profile_sensor_data`` still
#: matches); depth 10 is ten periods, 120 ms, beyond which a sample is stale anyway.
#: Writers keep :data:`WRITER_DEPTH` instead: what a reliable reader that fell behind (the
#: recorder, starved on a busy machine) can still be resent; volatile, so nobody is replayed.
QOS = {
    "sensor": ("reliable", "volatile", 10),
    "command": ("reliable", "volatile", 10),
    "state": ("reliable", "volatile", 10),
    "clock": ("reliable", "volatile", 10),
    "diagnostics": ("reliable", "volatile", 10),
}

#: History of the graph's writers of data streams: 100 samples, 1.2 s (a recorder starved for
#: about 0.1 s of wall time beside a lock-step graph lost 20 samples of every topic at 10).
WRITER_DEPTH = 100

#: Lock-step pacing of the plant by the recorder (``recorder/progress``): the recorder reports
#: the newest sample time it holds every :data:`PROGRESS_EVERY` samples, and the plant publishes
#: sample k only when that report is at most :data:`RECORDER_LAG` samples behind: at most 15
#: samples (about 200 messages) the recorder has not taken, well inside :data:`WRITER_DEPTH`.
#: Measured with the recorder frozen 1 s mid-run: at 40 + 10, 2 of 8 runs lost 2-4 samples of
#: the control chain's topics (DDS resent them only about 100 samples later, past the writers'
#: history); at 10 + 5, 10 of 10 runs lost none.
PROGRESS_EVERY = 5
RECORDER_LAG = 10


@dataclass(frozen=True)
class Topic:
    """One topic: its message type, how values map onto the message, QoS and meaning.

    ``layout`` says how the signals sit in the message: ``signals`` (a
    named-signal vector: JointState ``name`` = signal names, ``position`` =
    values), ``joint_velocity`` / ``joint_position`` (one joint of a
    JointState), ``pressure`` (FluidPressure, Pa), ``temperature``
    (Temperature; deg C in the message, K in the signal), ``trajectory``
    (JointTrajectory: point 0 now, the rest the preview), ``clock``,
    ``diagnostics``.
    """

    name: str
    msg_type: str
    layout: str
    signals: tuple
    qos: str
    description: str
    joint: str = ""
    rate: str = "one per sample: 83.3 Hz in real time, as fast as the graph runs in lock-step"
    relative: bool = True


TOPICS = {
    t.name: t
    for t in (
        Topic(
            "engine/speed",
            JOINT_STATE,
            "joint_velocity",
            ("speed_rad_s",),
            "sensor",
            "crankshaft speed, measured (noisy) [rad/s]",
            joint=CRANKSHAFT,
        ),
        Topic(
            "engine/throttle_position",
            JOINT_STATE,
            "joint_position",
            ("plate_rad",),
            "sensor",
            "throttle plate angle, measured [rad]",
            joint=THROTTLE_PLATE,
        ),
        Topic(
            "engine/manifold_pressure",
            FLUID_PRESSURE,
            "pressure",
            ("pressure_pa",),
            "sensor",
            "manifold pressure [Pa]",
        ),
        Topic(
            "engine/manifold_temperature",
            TEMPERATURE,
            "temperature",
            ("temperature_k",),
            "sensor",
            "manifold air temperature (deg C in the message)",
        ),
        Topic(
            "engine/throttle_air_flow",
            JOINT_STATE,
            "signals",
            ("flow_in_kg_s",),
            "sensor",
            "throttle-body air flow, measured",
        ),
        Topic(
            "engine/ground_truth",
            JOINT_STATE,
            "signals",
            (
                "speed_rad_s",
                "air_mass_kg",
                "pressure_pa",
                "temperature_k",
                "plate_rad",
                "torque_delayed_nm",
                "torque_now_nm",
                "load_nm",
                "flow_in_kg_s",
                "flow_out_kg_s",
                "delay_s",
                "command_rad",
                "limp_home",
                "fault_active",
            ),
            "state",
            "the simulated engine's true state (no controller reads it)",
        ),
        Topic(
            "speed_reference",
            JOINT_TRAJECTORY,
            "trajectory",
            ("speed_rad_s", "accel_rad_s2"),
            "state",
            "point i at time_from_start i*h: velocities [w_des rad/s], accelerations "
            "[wdot_des rad/s^2]; point 0 now, the rest the preview",
            joint=CRANKSHAFT,
        ),
        Topic(
            "sensor_filters/state",
            JOINT_STATE,
            "signals",
            (
                "speed_filtered_rad_s",
                "air_mass_kg",
                "pressure_pa",
                "temperature_k",
                "speed_measured_rad_s",
            ),
            "state",
            "filtered speed, air mass by the gas law",
        ),
        Topic(
            "speed_surface/state",
            JOINT_STATE,
            "signals",
            (
                "s1_rad_s",
                "torque_des_nm",
                "mass_des_kg",
                "accel_used_rad_s2",
                "advance_s",
                "speed_ref_used_rad_s",
                "speed_des_rad_s",
                "accel_des_rad_s2",
                "ct_hat",
                "switching_nm",
                "integral_nm",
                "inertia_hat_kg_m2",
                "saturated",
                "reference_limited",
            ),
            "state",
            "S1, desired torque and air mass, the terms of eqs (9), (20)-(23)",
        ),
        Topic(
            "manifold_surface/state",
            JOINT_STATE,
            "signals",
            (
                "s2_kg",
                "mass_des_filtered_kg",
                "mass_des_rate_kg_s",
                "flow_out_hat_kg_s",
                "flow_in_des_kg_s",
                "plate_des_rad",
                "command_rad",
                "max_hat_kg_s",
                "saturated",
                "enabled",
                "held",
            ),
            "state",
            "S2, desired throttle flow, the terms of eqs (15)-(18); enabled: the actuator "
            "tracks; held: plate to the safe angle on a stale input, resumes on a valid sample",
        ),
        Topic(
            "adaptation/estimates",
            JOINT_STATE,
            "signals",
            ("ct_hat", "max_hat_kg_s", "mean_flow_in_des_kg_s"),
            "state",
            "C_t and MAX estimates after sample k, used from sample k+1",
        ),
        Topic(
            "pi_controller/state",
            JOINT_STATE,
            "signals",
            (
                "error_rad_s",
                "feedforward_rad",
                "plate_des_rad",
                "command_rad",
                "speed_des_rad_s",
                "accel_des_rad_s2",
                "enabled",
                "held",
            ),
            "state",
            "the PI baseline's terms",
        ),
        Topic(
            "throttle/command",
            JOINT_STATE,
            "joint_position",
            ("plate_rad",),
            "command",
            "throttle plate angle after the stepper [rad]",
            joint=THROTTLE_PLATE,
        ),
        Topic(
            "recorder/progress",
            CLOCK_MSG,
            "clock",
            (),
            "state",
            "the newest sample time the recorder has received; in lock-step the plant runs at "
            f"most {RECORDER_LAG} samples ahead of it",
            rate=f"every {PROGRESS_EVERY} samples, lock-step only",
        ),
        Topic(
            "/clock",
            CLOCK_MSG,
            "clock",
            (),
            "clock",
            "sample time; remap it per vehicle",
            rate="one per sample, lock-step only",
            relative=False,
        ),
        Topic(
            "/diagnostics",
            DIAGNOSTIC_ARRAY,
            "diagnostics",
            (),
            "diagnostics",
            "one status per node: health, loop period, jitter, compute time, latency, late and "
            "refused messages (the plant: the stamps of its last "
            f"{LoopStats.LATE_LISTED} late samples, late_stamps; the samples never answered, "
            "unanswered; the times its driver closed the plate and the periods closed, "
            "limp_home.events / .periods)",
            rate="1 Hz",
            relative=False,
        ),
    )
}


@dataclass(frozen=True)
class Input:
    """An input of a node: ``sample`` inputs are matched by stamp (all of sample k, then the
    node runs), a ``lagged`` input is the value of the previous sample (waited for in
    lock-step), a ``trigger`` starts the node's sample on its own, an ``event`` is taken as it
    comes, a ``pacing`` input is optional (read only when its publisher is in the run)."""

    topic: str
    kind: str = "sample"


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph.

    ``core`` is the rclpy-free object that does the node's per-sample work
    (``module:Class``); ``node_class`` the rclpy node that wraps it.  ``role``
    groups nodes for the launch switches and the process groupings; a
    ``controller`` node belongs to one of the controllers a run can choose.
    """

    name: str
    package: str
    module: str
    node_class: str
    role: str
    schema: Schema
    inputs: tuple = ()
    outputs: tuple = ()
    core: str | None = None
    managed: bool = False
    controller: str | None = None
    description: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def executable(self) -> str:
        """The console script (``ros2 run <package> <executable>``)."""
        return self.name

    @property
    def entry_point(self) -> str:
        """``setup.py`` console_scripts entry."""
        return f"{self.name} = {self.module}:main"

    def input_topics(self, kind=None) -> tuple:
        """Topics of the inputs of ``kind`` (all if None)."""
        return tuple(i.topic for i in self.inputs if kind is None or i.kind == kind)


_NODES = "throttle_nodes"
NODES = {
    n.name: n
    for n in (
        NodeSpec(
            "engine_plant",
            _NODES,
            "throttle_nodes.engine_plant",
            "EnginePlantNode",
            "plant",
            schemas.ENGINE_PLANT,
            inputs=(Input("throttle/command", "event"), Input("recorder/progress", "pacing")),
            # in the order of publication: every input of the chain before the recorder's, so
            # the container has the whole sample when its chain runs (the plate after the
            # filters' inputs made the manifold surface wait for it behind the chain's deferred
            # DDS writes: the command 0.01-0.57 ms later in 4 of 4 pairs of real-time runs)
            outputs=(
                "engine/speed",
                "engine/throttle_position",
                "engine/manifold_pressure",
                "engine/manifold_temperature",
                "engine/throttle_air_flow",
                "engine/ground_truth",
                "/clock",
            ),
            core="throttle_core.processors:EnginePlantCore",
            managed=True,
            description="engine/dynamometer simulator and throttle driver; the clock source",
        ),
        NodeSpec(
            "sensor_filters",
            _NODES,
            "throttle_nodes.sensor_filters",
            "SensorFiltersNode",
            "sensing",
            schemas.SENSOR_FILTERS,
            inputs=(
                Input("engine/speed"),
                Input("engine/manifold_pressure"),
                Input("engine/manifold_temperature"),
            ),
            outputs=("sensor_filters/state",),
            core="throttle_core.processors:SensorFiltersCore",
            description="speed filter, air mass from the gas law, plausibility of the sensors",
        ),
        NodeSpec(
            "speed_reference",
            _NODES,
            "throttle_nodes.speed_reference",
            "SpeedReferenceNode",
            "reference",
            schemas.SPEED_REFERENCE,
            inputs=(Input("engine/speed", "trigger"),),
            outputs=("speed_reference",),
            core="throttle_core.processors:SpeedReferenceCore",
            description="the scenario's desired speed with its preview (or a planner instead)",
        ),
        NodeSpec(
            "speed_surface",
            _NODES,
            "throttle_nodes.speed_surface",
            "SpeedSurfaceNode",
            "controller",
            schemas.SPEED_SURFACE,
            inputs=(
                Input("sensor_filters/state"),
                Input("speed_reference"),
                Input("adaptation/estimates", "lagged"),
            ),
            outputs=("speed_surface/state",),
            core="throttle_core.processors:SpeedSurfaceCore",
            controller="sliding",
            description="S1, time advance, reference guard, m_a_des",
        ),
        NodeSpec(
            "manifold_surface",
            _NODES,
            "throttle_nodes.manifold_surface",
            "ManifoldSurfaceNode",
            "controller",
            schemas.MANIFOLD_SURFACE,
            inputs=(
                Input("sensor_filters/state"),
                Input("speed_surface/state"),
                Input("engine/throttle_position"),
                Input("adaptation/estimates", "lagged"),
            ),
            outputs=("throttle/command", "manifold_surface/state"),
            core="throttle_core.processors:ManifoldSurfaceCore",
            managed=True,
            controller="sliding",
            description="S2, TC inversion, stepper actuator",
        ),
        NodeSpec(
            "adaptation",
            _NODES,
            "throttle_nodes.adaptation",
            "AdaptationNode",
            "controller",
            schemas.ADAPTATION,
            inputs=(Input("speed_surface/state"), Input("manifold_surface/state")),
            outputs=("adaptation/estimates",),
            core="throttle_core.processors:AdaptationCore",
            controller="sliding",
            description="C_t and MAX estimates (original or modified laws)",
        ),
        NodeSpec(
            "pi_controller",
            _NODES,
            "throttle_nodes.pi_controller",
            "PIControllerNode",
            "controller",
            schemas.PI_CONTROLLER,
            inputs=(
                Input("sensor_filters/state"),
                Input("speed_reference"),
                Input("engine/throttle_position"),
            ),
            outputs=("throttle/command", "pi_controller/state"),
            core="throttle_core.processors:PIControllerCore",
            managed=True,
            controller="pi",
            description="the PI baseline with feedforward and anti-windup, stepper actuator",
        ),
        NodeSpec(
            "recorder",
            "throttle_bags",
            "throttle_bags.recorder",
            "RecorderNode",
            "recorder",
            schemas.RECORDER,
            outputs=("recorder/progress",),
            description="every topic of the graph into a rosbag2 bag",
        ),
        NodeSpec(
            "lifecycle_manager",
            _NODES,
            "throttle_nodes.lifecycle_manager",
            "LifecycleManagerNode",
            "manager",
            schemas.LIFECYCLE_MANAGER,
            description="configures and activates the managed nodes, in order",
        ),
    )
}

#: Scenario sections that are no node's: read by the runner and the analysis.
SECTIONS = {"analysis": schemas.ANALYSIS}

#: Every schema a parameter file may address, by section name.
SCHEMAS = {**{n.name: n.schema for n in NODES.values()}, **SECTIONS}

#: Roles a run can leave out (a real engine interface, a planner, no bag).
OPTIONAL_ROLES = ("plant", "reference", "recorder")

#: How the nodes are grouped into processes.  ``isolated``: one process per node;
#: ``control``: the control chain (filters, reference, controller) in one process, the plant,
#: the recorder and the lifecycle manager apart; ``single``: the plant joins the control chain.
#: The control chain's roles: the nodes between the engine's samples and its throttle command.
CHAIN_ROLES = ("sensing", "reference", "controller")
#: The roles of the sample's path: the plant (standing for the engine interface) and the chain.
PATH_ROLES = ("plant", *CHAIN_ROLES)
#: The grouping of a run that names none: the control chain composed, the plant and the
#: recorder apart (the runner, the launch file, the campaigns).
DEFAULT_GROUPING = "control"
GROUPINGS = {
    "isolated": {},
    "control": {"control": CHAIN_ROLES},
    "single": {"graph": PATH_ROLES},
}


def node_names(controller: str = "sliding", roles=None) -> list[str]:
    """The nodes of a run: every role (or ``roles``), the chosen controller's nodes only."""
    out = []
    for spec in NODES.values():
        if roles is not None and spec.role not in roles:
            continue
        if spec.controller is not None and spec.controller != controller:
            continue
        out.append(spec.name)
    return out


def managed_names(names) -> list[str]:
    """Managed (lifecycle) nodes among ``names``, in bring-up order: actuators before the plant."""
    managed = [n for n in names if NODES[n].managed]
    return sorted(managed, key=lambda n: NODES[n].role == "plant")


def publishers(topic: str, names=None) -> list[str]:
    """Nodes (among ``names``) publishing ``topic``."""
    return [n for n, s in NODES.items() if topic in s.outputs and (names is None or n in names)]


def subscribers(topic: str, names=None) -> list[str]:
    """Nodes (among ``names``) subscribing to ``topic`` (the recorder: every graph topic)."""
    out = [
        n for n, s in NODES.items() if topic in s.input_topics() and (names is None or n in names)
    ]
    if names is None or "recorder" in names:
        out.append("recorder")
    return out


def run_order(names) -> list[str]:
    """The per-sample order of the nodes' cores (plant, recorder and manager excluded).

    A node runs after every node publishing one of its ``sample`` or
    ``trigger`` inputs; ``lagged`` inputs come from the previous sample.
    """
    pending = [n for n in names if NODES[n].core and NODES[n].role != "plant"]
    done: list[str] = []
    produced = {t for n in names if NODES[n].role == "plant" for t in NODES[n].outputs}
    while pending:
        for name in pending:
            needs = [
                t for t in NODES[name].input_topics() if t not in NODES[name].input_topics("lagged")
            ]
            if all(t in produced for t in needs):
                done.append(name)
                produced.update(NODES[name].outputs)
                pending.remove(name)
                break
        else:
            raise ValueError(f"nodes {pending} wait for topics nobody publishes first")
    return done


def process_groups(grouping: str, names) -> list[tuple[str, list[str]]]:
    """``(process name, [node names])`` of a run under ``grouping`` (see :data:`GROUPINGS`)."""
    if grouping not in GROUPINGS:
        raise ValueError(f"grouping must be one of {', '.join(GROUPINGS)}, not {grouping!r}")
    groups: list[tuple[str, list[str]]] = []
    taken: set = set()
    for process, roles in GROUPINGS[grouping].items():
        members = [n for n in names if NODES[n].role in roles]
        if len(members) > 1:
            groups.append((process, members))
            taken.update(members)
    groups += [(n, [n]) for n in names if n not in taken]
    return groups
