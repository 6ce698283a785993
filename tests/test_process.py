"""The node processes: the exit (waiting for the subscribers' acknowledgements, no ROS graph), the
container's shared clock (a private domain) and the plant's start gate that counts its readers."""

import rclpy
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from rosutil import Ros
from throttle_nodes.process import ACK_WAIT_S, share_clock, wait_for_acks


class _Writer:
    def __init__(self, acks: bool):
        self.acks, self.timeouts = acks, []

    def wait_for_all_acked(self, timeout):
        self.timeouts.append(timeout.nanoseconds * 1e-9)
        return self.acks


class _Node:
    def __init__(self, *writers):
        self.publishers = list(writers)


def test_every_writer_is_waited_for_within_one_budget():
    """All acknowledged: each writer is asked once, with what is left of the budget (2 s)."""
    writers = [_Writer(True) for _ in range(4)]
    assert wait_for_acks([_Node(*writers[:2]), _Node(*writers[2:])])
    for w in writers:
        assert len(w.timeouts) == 1 and 0 < w.timeouts[0] <= ACK_WAIT_S


def test_a_reader_that_never_answers_costs_the_budget_once():
    """The first writer whose reader does not acknowledge ends the wait: the writers after it
    are not waited for (a frozen recorder costs 2 s at exit, not 2 s per writer)."""
    first, dead, after = _Writer(True), _Writer(False), _Writer(True)
    assert not wait_for_acks([_Node(first, dead), _Node(after)], budget_s=1.5)
    assert dead.timeouts and dead.timeouts[0] <= 1.5
    assert after.timeouts == []


def test_an_exhausted_budget_asks_no_writer():
    w = _Writer(True)
    assert not wait_for_acks([_Node(w)], budget_s=0.0)
    assert w.timeouts == []


def test_a_containers_nodes_share_one_clock_subscription():
    """Three nodes with ``use_sim_time`` in one context: rclpy gives each its own ``/clock``
    subscription (3 on the graph); after ``share_clock`` one remains, and a clock message
    sets every node's clock to its time (12 ms, the lock-step sample period)."""
    ros = Ros()
    try:
        sim = [Parameter("use_sim_time", value=True)]
        nodes = [
            ros.add(rclpy.create_node(f"member_{i}", context=ros.context, parameter_overrides=sim))
            for i in range(3)
        ]
        assert ros.spin_until(lambda: ros.node.count_subscribers("/clock") == 3)
        assert share_clock(nodes)
        assert ros.spin_until(lambda: ros.node.count_subscribers("/clock") == 1)
        pub = ros.node.create_publisher(Clock, "/clock", 10)
        msg = Clock()
        msg.clock.nanosec = 12_000_000

        def all_set():
            pub.publish(msg)
            return all(n.get_clock().now().nanoseconds == 12_000_000 for n in nodes)

        assert ros.spin_until(all_set)
        # every node names the one source that serves it (what its start-gate report counts)
        assert all(n.clock_source is nodes[0]._time_source for n in nodes)
    finally:
        ros.close()


def test_one_node_keeps_its_own_clock_subscription():
    """A process of one node has nothing to share: ``share_clock`` leaves it alone."""

    class _Plain:
        _time_source = None

    assert not share_clock([_Plain()])


class _Gate:
    """The plant's start-gate state without a ROS graph (its own outputs left out)."""

    NODE = "plant"
    _publishers_by_topic: dict = {}
    _paced = False

    def __init__(self, start_nodes, reports):
        self.start_nodes, self._reports = list(start_nodes), reports

    def clock_report(self):
        return {"clock.reader": "host:9:c"}

    def clock_readers(self):
        from throttle_nodes.engine_plant import EnginePlantNode

        return EnginePlantNode.clock_readers(self)


def test_a_malformed_report_holds_the_gate_and_a_full_one_opens_it():
    """With the adaptation the only start node, its report as the node sends it opens the gate
    (its inputs' publishers heard, its writer matched, its clock hearing the plant).  The same
    report with one count that is not a whole number (a foreign publisher on /diagnostics)
    holds the gate and says which node's report it was; ``int()`` raised there, out of the
    gate's timer, and stopped the plant."""
    from throttle_nodes.engine_plant import EnginePlantNode

    full = {
        "ready": "True",
        "heard.speed_surface/state": "1",
        "heard.manifold_surface/state": "1",
        "matched.adaptation/estimates": "3",  # speed surface, manifold surface, recorder
        "clock.heard": "1",
        "clock.reader": "host:7:a",
    }
    names = ["adaptation", "speed_surface", "manifold_surface", "recorder"]
    assert EnginePlantNode.gate_missing(_Gate(["adaptation"], {"adaptation": full})) == []
    malformed = {
        "heard.speed_surface/state": "one",
        "clock.heard": "",
        "matched.adaptation/estimates": "3.5",
    }
    for key, bad in malformed.items():
        report = {**full, key: bad}
        missing = EnginePlantNode.gate_missing(_Gate(["adaptation"], {"adaptation": report}))
        assert len(missing) == 1 and missing[0].startswith("adaptation: "), (key, missing)
    # the counts are of the graph's nodes among those named: with the three readers named,
    # two matched leaves the estimates' writer short
    short = {**full, "matched.adaptation/estimates": "2"}
    missing = EnginePlantNode.gate_missing(_Gate(names, {"adaptation": short}))
    assert "adaptation: adaptation/estimates matched 2 of 3" in missing


def test_the_start_gate_counts_one_clock_reader_per_subscription():
    """The plant's gate wants its ``/clock`` writer matched by every subscription that serves a
    clock.  The control grouping: four nodes of one container name its one shared subscription,
    the recorder its own, the plant its own: 3 readers (with the recorder's recording
    subscription, ``registry.subscribers``, the writer needs 4 matches, not the 7 that one
    subscription per node would make); a node that names none counts as one of its own."""
    start_nodes = ["sensor_filters", "speed_surface", "manifold_surface", "adaptation", "recorder"]
    reports = {n: {"clock.reader": "host:7:a"} for n in start_nodes[:4]}
    reports["recorder"] = {"clock.reader": "host:8:b"}
    gate = _Gate(start_nodes, reports)
    assert gate.clock_readers() == {"host:7:a", "host:8:b", "host:9:c"}
    del reports["adaptation"]["clock.reader"]
    assert len(gate.clock_readers()) == 4  # adaptation's own: node:adaptation


def test_the_lifecycle_manager_keeps_the_wall_clock_in_lock_step():
    """In lock-step every node runs on ``/clock`` but the lifecycle manager: it takes no sample
    and times its requests on the steady clock, and a ``/clock`` reader cost its process about
    0.3 ms of CPU a sample.  In real time none is on sim time."""
    from throttle_bringup.graph import node_overrides
    from throttle_core import registry

    names = registry.node_names("sliding")
    lock = node_overrides(names, lockstep=True)
    assert "lifecycle_manager" in lock and lock["lifecycle_manager"]["use_sim_time"] is False
    assert all(v["use_sim_time"] for n, v in lock.items() if n != "lifecycle_manager")
    assert not any(v["use_sim_time"] for v in node_overrides(names, lockstep=False).values())
