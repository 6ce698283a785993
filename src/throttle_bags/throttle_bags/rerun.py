"""Re-run one controller node against the recorded inputs of a run, into a new bag.

``python -m throttle_bags.rerun RUN NODE OUT [-p name=value ...]``

``RUN`` is a run folder (``bag/`` and the ``params/`` the run was started
with).  The node (any node of the registry with a core, but the plant) is
created in this process with the run's parameters plus the ``-p`` changes,
brought up if it is a managed node, and fed the recorded messages of its
input topics sample by sample: all inputs of sample k, then wait for its
outputs for sample k, as in lock-step.  The new bag holds the node's outputs
under their usual topics plus the recorded inputs and ground truth, so the
analysis reads it like any run.  It is an open-loop comparison: the engine
does not respond to the new outputs, which is what "compare a new tuning
with what was recorded" needs (closed loop means a new run of the graph).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path

import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message

from throttle_core.registry import NODES
from throttle_nodes import interfaces as itf
from throttle_nodes.process import node_class

from .bagio import BagWriter, message_class
from .reader import graph_namespace, raw_messages

CONTEXT_TOPICS = ("engine/ground_truth",)


def rerunnable() -> list[str]:
    """Nodes a recorded run can be re-run through."""
    return [n for n, s in NODES.items() if s.core and s.role != "plant"]


def _typed(schema, name, value):
    if (
        name in {p.name for p in schema.params}
        and schema[name].kind is float
        and isinstance(value, int)
        and not isinstance(value, bool)
    ):
        return float(value)
    return value


def rerun(
    run_folder, node_name: str, out, changes: dict | None = None, timeout_s: float = 5.0
) -> Path:
    """Re-run ``node_name`` on ``run_folder``'s bag; write the new bag at ``out``; return it."""
    run_folder, out = Path(run_folder), Path(out)
    spec = NODES[node_name]
    inputs, outputs = spec.input_topics(), spec.outputs
    values = {k: _typed(spec.schema, k, v) for k, v in (changes or {}).items()}
    spec.schema.validate(values)  # a bad change fails here, with its reason, before any ROS work
    files = [str(p) for p in sorted((run_folder / "params").glob("*.yaml"))]
    args = ["--ros-args", "-r", "__ns:=/throttle"] + [
        a for f in files for a in ("--params-file", f)
    ]
    context = rclpy.context.Context()
    rclpy.init(args=args, context=context)  # domain from ROS_DOMAIN_ID, as for any node
    node = node_class(node_name)(
        param_files=files,
        context=context,
        parameter_overrides=[Parameter(k, value=v) for k, v in values.items()],
    )
    if spec.managed:
        node.trigger_configure()
        node.trigger_activate()
    probe = rclpy.create_node("rerun_player", context=context, namespace="/throttle")
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(probe)
    samples: dict = defaultdict(list)
    types: dict = {}
    messages = list(raw_messages(run_folder / "bag"))
    prefix = graph_namespace({m[0] for m in messages}) + "/"
    wanted = {prefix + t: t for t in (*inputs, *CONTEXT_TOPICS)}
    clock_codec = itf.codec(itf.CLOCK)
    for full, msgtype, _, data in messages:
        if full in wanted:
            topic = wanted[full]
            stamp, _values = itf.codec(topic).decode(
                deserialize_message(data, message_class(msgtype))
            )
            samples[stamp].append((topic, data))
            types[topic] = msgtype
    pubs = {
        t: probe.create_publisher(message_class(types[t]), t, itf.writer_qos(t))
        for t in inputs
        if t in types
    }
    clock = probe.create_publisher(
        message_class("rosgraph_msgs/msg/Clock"), itf.CLOCK, itf.topic_qos(itf.CLOCK)
    )
    got: dict = defaultdict(dict)
    decoders = {t: itf.codec(t) for t in outputs}

    def keep(topic):
        def callback(data):
            stamp, _ = decoders[topic].decode(deserialize_message(data, decoders[topic].msg_class))
            got[topic][stamp] = data

        return callback

    for topic in outputs:
        probe.create_subscription(
            decoders[topic].msg_class,
            topic,
            keep(topic),
            QoSProfile(depth=1000, reliability=itf.topic_qos(topic).reliability),
            raw=True,
        )
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not all(p.get_subscription_count() for p in pubs.values()):
        executor.spin_once(timeout_sec=0.01)
    with BagWriter(out) as bag:
        for stamp in sorted(samples):
            clock.publish(clock_codec.encode(stamp, {}))
            for topic, data in samples[stamp]:
                bag.write(prefix + topic, stamp, data, types[topic])
                if topic in pubs:
                    pubs[topic].publish(data)
            end = time.monotonic() + timeout_s
            while time.monotonic() < end and not all(stamp in got[t] for t in outputs):
                executor.spin_once(timeout_sec=0.01)
            for topic in outputs:
                if stamp in got[topic]:
                    bag.write(
                        prefix + topic, stamp, got[topic][stamp], decoders[topic].topic.msg_type
                    )
    node.destroy_node()
    probe.destroy_node()
    rclpy.shutdown(context=context)
    return out


def main(argv=None) -> int:
    """Command line: re-run a node on a recorded run."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="run folder with bag/ and params/")
    parser.add_argument("node", choices=rerunnable())
    parser.add_argument("out", help="new bag folder (must not exist)")
    parser.add_argument("-p", action="append", default=[], metavar="NAME=VALUE")
    args = parser.parse_args(argv)
    changes = {k: yaml.safe_load(v) for k, v in (item.split("=", 1) for item in args.p)}
    print(f"wrote {rerun(args.run, args.node, args.out, changes)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
