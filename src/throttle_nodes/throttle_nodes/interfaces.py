"""The graph's topics: names, message types, QoS, signal layouts and conversions.

Standard messages only (common_interfaces), so any ROS 2 stack can read every
topic without our packages:

* measurements and commands use the type that fits: ``sensor_msgs/JointState``
  for the crankshaft (velocity, rad/s) and the throttle plate (position, rad),
  ``sensor_msgs/FluidPressure`` (Pa) and ``sensor_msgs/Temperature`` (deg C, as
  that message defines it), ``trajectory_msgs/JointTrajectory`` for the speed
  reference with its preview;
* signals with no standard type (controller internals, ground truth, air
  flows) are *named signal vectors*: a ``sensor_msgs/JointState`` whose
  ``name`` lists the signals, each name ending in its unit, and whose
  ``position`` holds the values (``velocity``, ``effort`` empty).  It is the
  stamped, self-describing float vector that common_interfaces offers.

Every message is stamped with the sample time it belongs to (``header.stamp``
= ``t_k``), so latency, delay compensation and analysis work from data alone.
All names are relative (the graph runs under any namespace) except ``/clock``
and ``/diagnostics``, which ROS fixes.

QoS: every data topic is RELIABLE, KEEP_LAST(200), TRANSIENT_LOCAL.  Reliable
because lock-step mode must not lose a sample; transient-local so a node or
recorder that joins late still gets the start of a run (depth 200 = 2.4 s).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState

DATA_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      depth=200, durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: /clock: reliable and transient-local like the data (a recorder that matches late still
#: gets every tick); rclpy's own best-effort /clock subscriptions are compatible with it.
CLOCK_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                       depth=200, durability=DurabilityPolicy.TRANSIENT_LOCAL)
DIAGNOSTICS_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                             history=HistoryPolicy.KEEP_LAST, depth=50,
                             durability=DurabilityPolicy.VOLATILE)

# ------------------------------------------------------------------ topics
SPEED = "engine/speed"
THROTTLE_POSITION = "engine/throttle_position"
MANIFOLD_PRESSURE = "engine/manifold_pressure"
MANIFOLD_TEMPERATURE = "engine/manifold_temperature"
AIR_FLOW = "engine/throttle_air_flow"
GROUND_TRUTH = "engine/ground_truth"
REFERENCE = "speed_reference"
FILTERED = "sensor_filters/state"
SPEED_STATE = "speed_surface/state"
MANIFOLD_STATE = "manifold_surface/state"
ESTIMATES = "adaptation/estimates"
COMMAND = "throttle/command"
CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"

CRANKSHAFT = "crankshaft"
THROTTLE_PLATE = "throttle_plate"

# ------------------------------------------------- named-signal layouts
AIR_FLOW_SIGNALS = ("throttle_air_flow_kg_s",)
GROUND_TRUTH_SIGNALS = ("speed_rad_s", "air_mass_kg", "manifold_pressure_pa", "plate_rad",
                        "torque_delayed_nm", "torque_now_nm", "load_nm", "flow_in_kg_s",
                        "flow_out_kg_s", "delay_s", "plate_command_rad", "fault_active")
FILTERED_SIGNALS = ("speed_filtered_rad_s", "air_mass_kg", "manifold_pressure_pa",
                    "manifold_temperature_k", "speed_measured_rad_s")
SPEED_STATE_SIGNALS = ("s1_rad_s", "torque_des_nm", "mass_des_kg", "accel_used_rad_s2",
                       "advance_s", "speed_ref_used_rad_s", "speed_des_rad_s", "accel_des_rad_s2",
                       "ct_hat", "saturated")
MANIFOLD_STATE_SIGNALS = ("s2_kg", "mass_des_filtered_kg", "mass_des_rate_kg_s",
                          "flow_out_hat_kg_s", "flow_in_des_kg_s", "plate_des_rad",
                          "plate_command_rad", "max_hat_kg_s", "saturated", "enabled")
ESTIMATE_SIGNALS = ("ct_hat", "max_hat_kg_s", "mean_flow_in_des_kg_s")


@dataclass(frozen=True)
class Topic:
    """One row of the topic table in the docs."""

    name: str
    msg_type: str
    fields: str
    publisher: str
    subscribers: str
    rate: str = "83.3 Hz (every sample)"
    qos: str = "reliable, keep-last 200, transient-local"


TOPICS = (
    Topic(SPEED, "sensor_msgs/msg/JointState", "name=[crankshaft], velocity [rad/s] (measured, noisy)",
          "engine_plant", "sensor_filters, speed_reference"),
    Topic(THROTTLE_POSITION, "sensor_msgs/msg/JointState", "name=[throttle_plate], position [rad]",
          "engine_plant", "manifold_surface"),
    Topic(MANIFOLD_PRESSURE, "sensor_msgs/msg/FluidPressure", "fluid_pressure [Pa], variance [Pa^2]",
          "engine_plant", "sensor_filters"),
    Topic(MANIFOLD_TEMPERATURE, "sensor_msgs/msg/Temperature", "temperature [deg C], variance",
          "engine_plant", "sensor_filters"),
    Topic(AIR_FLOW, "sensor_msgs/msg/JointState", "named signals: " + ", ".join(AIR_FLOW_SIGNALS),
          "engine_plant", "(analysis)"),
    Topic(GROUND_TRUTH, "sensor_msgs/msg/JointState",
          "named signals: " + ", ".join(GROUND_TRUTH_SIGNALS), "engine_plant", "(analysis)"),
    Topic(REFERENCE, "trajectory_msgs/msg/JointTrajectory",
          "joint [crankshaft]; point i: time_from_start = i*h, velocities [w_des, rad/s], "
          "accelerations [wdot_des, rad/s^2] (point 0 = now, the rest the preview)",
          "speed_reference (or an external planner)", "speed_surface"),
    Topic(FILTERED, "sensor_msgs/msg/JointState", "named signals: " + ", ".join(FILTERED_SIGNALS),
          "sensor_filters", "speed_surface, manifold_surface"),
    Topic(SPEED_STATE, "sensor_msgs/msg/JointState",
          "named signals: " + ", ".join(SPEED_STATE_SIGNALS), "speed_surface",
          "manifold_surface, adaptation"),
    Topic(MANIFOLD_STATE, "sensor_msgs/msg/JointState",
          "named signals: " + ", ".join(MANIFOLD_STATE_SIGNALS), "manifold_surface", "adaptation"),
    Topic(ESTIMATES, "sensor_msgs/msg/JointState", "named signals: " + ", ".join(ESTIMATE_SIGNALS),
          "adaptation", "speed_surface, manifold_surface"),
    Topic(COMMAND, "sensor_msgs/msg/JointState",
          "name=[throttle_plate], position [rad] (after the stepper)", "manifold_surface",
          "engine_plant (or the real throttle driver)"),
    Topic(CLOCK, "rosgraph_msgs/msg/Clock", "clock (sample time)", "engine_plant (lock-step only)",
          "every node (use_sim_time)"),
    Topic(DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray",
          "one status per node: loop period, jitter, compute time, latency, missed deadlines, health",
          "every node", "(monitoring)", rate="1 Hz", qos="reliable, keep-last 50, volatile"),
)


# ------------------------------------------------------------ conversions
def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds -> builtin_interfaces/Time."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds (exact, for matching samples)."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def signals(stamp_ns: int, names, values, frame_id: str = "") -> JointState:
    """A named-signal vector (JointState with ``name`` and ``position``)."""
    msg = JointState()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = [float(v) for v in values]
    return msg


def read_signals(msg: JointState) -> dict:
    """Named-signal vector -> ``{name: value}``."""
    return dict(zip(msg.name, msg.position))


def joint(stamp_ns: int, name: str, position=None, velocity=None) -> JointState:
    """A one-joint JointState (a measurement or a command)."""
    msg = JointState()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.name = [name]
    if position is not None:
        msg.position = [float(position)]
    if velocity is not None:
        msg.velocity = [float(velocity)]
    return msg


def joint_value(msg: JointState, name: str, field: str) -> float:
    """The ``field`` ('position' or 'velocity') of joint ``name``; NaN if absent."""
    try:
        return float(getattr(msg, field)[list(msg.name).index(name)])
    except (ValueError, IndexError):
        return math.nan
