"""Re-run one controller node against the sensor data of a recorded run, into a new bag.

``python -m throttle_bags.rerun RUN NODE OUT [-p name=value ...]``

``RUN`` is a run folder (``bag/`` and the ``params/`` the run was started
with).  The node (one of :data:`INPUTS`) is created in this process with the
run's parameters plus the ``-p`` changes, and fed the recorded messages of its
input topics sample by sample: all inputs of sample k, then wait for its
output for sample k, as in lock-step.  The new bag holds the node's outputs
under their usual topics plus the recorded inputs and ground truth, so the
analysis reads it like any run.  It is an open-loop comparison: the engine
does not respond to the new outputs, which is what "compare a new tuning with
what was recorded" needs (closed loop means a new run of the graph).
"""
from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path

import rclpy
import rclpy.serialization
import yaml
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock

from throttle_core.schemas import SCHEMAS
from throttle_nodes import interfaces as itf

from .bagio import TYPESTORE, BagWriter, message_class
from .reader import bag_parts, graph_namespace

#: node -> (class path, input topics, output topics)
INPUTS = {
    "sensor_filters": ("throttle_nodes.sensor_filters:SensorFiltersNode",
                       (itf.SPEED, itf.MANIFOLD_PRESSURE, itf.MANIFOLD_TEMPERATURE), (itf.FILTERED,)),
    "speed_surface": ("throttle_nodes.speed_surface:SpeedSurfaceNode",
                      (itf.FILTERED, itf.REFERENCE, itf.ESTIMATES), (itf.SPEED_STATE,)),
    "manifold_surface": ("throttle_nodes.manifold_surface:ManifoldSurfaceNode",
                         (itf.FILTERED, itf.SPEED_STATE, itf.THROTTLE_POSITION, itf.ESTIMATES),
                         (itf.COMMAND, itf.MANIFOLD_STATE)),
    "adaptation": ("throttle_nodes.adaptation:AdaptationNode",
                   (itf.SPEED_STATE, itf.MANIFOLD_STATE), (itf.ESTIMATES,)),
}
CONTEXT_TOPICS = (itf.GROUND_TRUTH,)


def rerun(run_folder, node_name: str, out, changes: dict | None = None, timeout_s: float = 5.0) -> Path:
    """Re-run ``node_name`` on ``run_folder``'s bag; write the new bag at ``out``; return it."""
    run_folder, out = Path(run_folder), Path(out)
    class_path, inputs, outputs = INPUTS[node_name]
    module, cls_name = class_path.split(":")
    node_class = getattr(__import__(module, fromlist=[cls_name]), cls_name)
    param_files = sorted((run_folder / "params").glob("*.yaml"))
    args = ["--ros-args", "-r", "__ns:=/throttle"]
    for path in param_files:
        args += ["--params-file", str(path)]
    schema = SCHEMAS[node_name]
    values = {}
    for name, value in (changes or {}).items():
        if name in {p.name for p in schema.params} and schema[name].kind is float \
                and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        values[name] = value
    schema.validate(values)        # a bad change fails here, with its reason, before any ROS work
    context = rclpy.context.Context()
    rclpy.init(args=args, context=context)           # domain from ROS_DOMAIN_ID, as for any node
    node = node_class(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
    probe = rclpy.create_node("rerun_player", context=context, namespace="/throttle")
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(probe)
    samples: dict = defaultdict(list)
    types: dict = {}
    with AnyReader(bag_parts(run_folder / "bag"), default_typestore=TYPESTORE) as reader:
        prefix = graph_namespace([c.topic for c in reader.connections]) + "/"
        wanted = {prefix + t: t for t in inputs + CONTEXT_TOPICS}
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, _, data in reader.messages(connections=conns):
            msg = reader.deserialize(data, conn.msgtype)
            stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
            samples[stamp].append((wanted[conn.topic], bytes(data)))
            types[wanted[conn.topic]] = conn.msgtype
    qos = itf.DATA_QOS
    pubs = {t: probe.create_publisher(message_class(types[t]), t, qos) for t in inputs if t in types}
    clock = probe.create_publisher(Clock, "/clock", itf.CLOCK_QOS)
    got: dict = defaultdict(dict)

    def keep(topic):
        def callback(data):
            msg = rclpy.serialization.deserialize_message(data, _msg_class(node, topic))
            got[topic][itf.stamp_to_ns(msg.header.stamp)] = data
        return callback

    out_types = {}
    for topic in outputs:
        cls = _msg_class(node, topic)
        out_types[topic] = f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"
        probe.create_subscription(cls, topic, keep(topic), QoSProfile(
            depth=1000, reliability=qos.reliability, durability=qos.durability), raw=True)
    with BagWriter(out) as bag:
        for stamp in sorted(samples):
            clock.publish(Clock(clock=itf.ns_to_stamp(stamp)))
            for topic, data in samples[stamp]:
                bag.write(prefix + topic, stamp, data, types[topic])
                if topic in pubs:
                    pubs[topic].publish(data)
            end = time.monotonic() + timeout_s
            while time.monotonic() < end and not all(stamp in got[t] for t in outputs):
                executor.spin_once(timeout_sec=0.01)
            for topic in outputs:
                if stamp in got[topic]:
                    bag.write(prefix + topic, stamp, got[topic][stamp], out_types[topic])
    node.destroy_node()
    probe.destroy_node()
    rclpy.shutdown(context=context)
    return out


def _msg_class(node, topic):
    for pub in node.publishers:
        if pub.topic_name.endswith("/" + topic):
            return pub.msg_type
    raise KeyError(topic)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="run folder with bag/ and params/")
    parser.add_argument("node", choices=sorted(INPUTS))
    parser.add_argument("out", help="new bag folder (must not exist)")
    parser.add_argument("-p", action="append", default=[], metavar="NAME=VALUE")
    args = parser.parse_args(argv)
    changes = {k: yaml.safe_load(v) for k, v in (item.split("=", 1) for item in args.p)}
    path = rerun(args.run, args.node, args.out, changes)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
