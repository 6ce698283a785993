"""The container's bus (:mod:`throttle_nodes.local`): which topics it carries, and its order."""

import pytest

from throttle_core import registry
from throttle_nodes.local import LocalBus, local_topics

#: The sliding-mode chain's topics between its own nodes (registry: each is an output of one
#: chain node and an input of another).
CHAIN = {
    "sensor_filters/state",  # filters -> speed and manifold surfaces
    "speed_reference",  # reference -> speed surface
    "speed_surface/state",  # speed surface -> manifold surface, adaptation
    "manifold_surface/state",  # manifold surface -> adaptation
    "adaptation/estimates",  # adaptation -> both surfaces (next sample)
}

#: What the chain reads of the plant (registry: the inputs of sensor_filters, speed_reference
#: and manifold_surface among the plant's outputs).
PLANT_TO_CHAIN = {
    "engine/speed",
    "engine/throttle_position",
    "engine/manifold_pressure",
    "engine/manifold_temperature",
}


@pytest.mark.parametrize(
    "grouping, controller, carried",
    [
        ("control", "sliding", {"control": CHAIN}),
        # the plant in the container: the sensors the chain reads and the command it answers
        # with; the air flow and the ground truth, which only the recorder reads, are not
        ("single", "sliding", {"graph": CHAIN | PLANT_TO_CHAIN | {"throttle/command"}}),
        ("control", "pi", {"control": {"sensor_filters/state", "speed_reference"}}),
        # one node per process: nothing to carry
        ("isolated", "sliding", {}),
    ],
)
def test_the_bus_carries_only_the_chains_own_topics(grouping, controller, carried):
    names = registry.node_names(controller)
    got = {
        process: set(local_topics(members))
        for process, members in registry.process_groups(grouping, names)
        if local_topics(members)
    }
    assert got == carried


def test_a_message_is_delivered_after_the_callback_that_published_it():
    """A callback that publishes goes on to its end before any node takes the message, and the
    messages of one callback arrive first in, first out, also those published while they are
    delivered: so no node is entered again in the middle of its own sample."""
    bus = LocalBus({"a", "b"}, ["sensor_filters", "speed_surface"])
    assert bus.takes("a", "speed_surface") and not bus.takes("a", "recorder")
    assert not bus.takes("c", "speed_surface")
    seen = []

    def node_b(data):
        seen.append(("b got", data))

    def node_a(data):
        seen.append(("a got", data))
        bus.post("b", data + b"1")
        bus.post("b", data + b"2")
        seen.append(("a done", data))

    bus.subscribe("a", node_a)
    bus.subscribe("b", node_b)
    bus.advertise("a")
    bus.advertise("b")
    # a DDS callback (the filters' sample) publishes on a
    bus.enter()
    bus.post("a", b"x")
    seen.append(("dds done", b""))
    assert seen == [("dds done", b"")]  # nothing yet: the callback still runs
    bus.leave()
    assert seen == [
        ("dds done", b""),
        ("a got", b"x"),
        ("a done", b"x"),
        ("b got", b"x1"),
        ("b got", b"x2"),
    ]
    assert bus.delivered == 3
    # outside any callback (a timer's safe command): at once
    bus.post("b", b"t")
    assert seen[-1] == ("b got", b"t")
    assert bus.unpublished() == []


class _Writer:
    """A DDS publisher's stand-in: what it writes goes into one log, in order."""

    def __init__(self, topic, log):
        self.topic, self.log = topic, log

    def publish(self, data):
        self.log.append((self.topic, data))


def test_the_command_goes_out_before_the_chains_messages_reach_dds():
    """The sample's path first: the filters' state and the speed surface's state reach the
    next node on the bus at once, but their DDS writes (the recorder's copy) wait until the
    bus has delivered everything, so the throttle command (no node of the container takes it,
    DDS only) is written first.  The writes keep the order of their publication."""
    bus = LocalBus({"filters", "speed"}, ["sensor_filters", "speed_surface", "manifold_surface"])
    log = []
    writers = {t: _Writer(t, log) for t in ("filters", "speed", "command")}

    def speed_surface(data):
        log.append(("speed surface got", data))
        bus.post("speed", data + b">s", writers["speed"])

    def manifold_surface(data):
        log.append(("manifold surface got", data))
        writers["command"].publish(data + b">c")  # not a bus topic: written at once

    bus.subscribe("filters", speed_surface)
    bus.subscribe("speed", manifold_surface)
    bus.enter()  # the filters' DDS callback
    bus.post("filters", b"k", writers["filters"])
    assert log == []  # neither delivered nor written while the filters' callback runs
    bus.leave()
    assert log == [
        ("speed surface got", b"k"),
        ("manifold surface got", b"k>s"),
        ("command", b"k>s>c"),
        ("filters", b"k"),
        ("speed", b"k>s"),
    ]
    # a timer's publication (depth 0): delivered, then written, before post returns
    del log[:]
    bus.post("speed", b"t", writers["speed"])
    assert log == [("manifold surface got", b"t"), ("command", b"t>c"), ("speed", b"t")]


def test_the_plants_sample_reaches_the_chain_after_its_timer_and_the_recorder_after_the_command():
    """The single grouping: the plant's timer publishes a sample as a callback of the bus
    (``local.callback``), so the chain runs once the timer has returned, never inside it; the
    command comes back over the bus; every DDS write, the ground truth's too (no node of the
    path takes it: ``write_after``), follows the command's delivery to the plant."""
    from throttle_nodes import local

    bus = local.install(registry.node_names("sliding", roles=registry.PATH_ROLES))
    try:
        assert {"engine/speed", "throttle/command"} <= bus.topics
        assert not local.path_takes("engine/ground_truth")  # the recorder's only
        assert local.path_takes("throttle/command") and local.path_takes("engine/speed")
        log = []
        writers = {t: _Writer(t, log) for t in ("speed", "truth", "command")}

        def chain(data):  # the chain's whole sample, ending in the command
            log.append(("chain got", data))
            bus.post("command", data + b">c", writers["command"])

        def plant_command(data):
            log.append(("plant got", data))

        bus.subscribe("speed", chain)
        bus.subscribe("command", plant_command)

        @local.callback
        def timer():
            bus.post("speed", b"k", writers["speed"])
            bus.write_after(writers["truth"], b"k truth")
            log.append(("timer done", b""))

        timer()
        assert log == [
            ("timer done", b""),
            ("chain got", b"k"),
            ("plant got", b"k>c"),
            ("speed", b"k"),
            ("truth", b"k truth"),
            ("command", b"k>c"),
        ]
        # outside a callback a write that waits for nothing is made at once
        bus.write_after(writers["truth"], b"now")
        assert log[-1] == ("truth", b"now")
    finally:
        local.install([])


def test_a_subscriber_whose_name_no_node_of_the_bus_publishes_is_named():
    """A remapping that parts a subscriber from its publisher in the container (it would never
    get a message): the container refuses to start, naming it (``process.run``)."""
    bus = LocalBus({"sensor_filters/state"})
    bus.subscribe("/car1/sensor_filters/state", lambda _d: None)
    bus.advertise("/throttle/sensor_filters/state")
    assert bus.unpublished() == ["/car1/sensor_filters/state"]


def test_a_failing_subscriber_leaves_the_bus_usable():
    """An exception in a delivered callback reaches the executor (the process fails as with a
    DDS callback), and the bus's depth is restored, so a later message is not held forever."""
    bus = LocalBus({"a"})
    got = []

    def bad(data):
        if data == b"boom":
            raise RuntimeError("core failed")
        got.append(data)

    bus.subscribe("a", bad)
    log = []
    with pytest.raises(RuntimeError):
        bus.post("a", b"boom", _Writer("a", log))
    assert log == [("a", b"boom")]  # the other processes still get the message
    bus.post("a", b"ok")
    assert got == [b"ok"]


def test_a_node_with_intra_process_comms_off_keeps_dds(tmp_path):
    """``use_intra_process_comms`` false (rclcpp's option): that node is left out of the bus,
    so the topics only it publishes or only it takes go back to DDS; the rest stay carried."""
    from throttle_nodes.process import intra_process_names

    files = tmp_path / "p.yaml"
    files.write_text("/**/speed_surface:\n  ros__parameters:\n    use_intra_process_comms: false\n")
    chain = ["sensor_filters", "speed_reference", "speed_surface", "manifold_surface", "adaptation"]
    classes = [type(n, (), {"NODE": n}) for n in chain]
    on = intra_process_names(classes, [str(files)])
    assert on == [n for n in chain if n != "speed_surface"]
    # speed_reference had one taker (speed_surface), speed_surface/state one maker (itself)
    assert set(local_topics(on)) == CHAIN - {"speed_reference", "speed_surface/state"}
    assert intra_process_names(classes, []) == chain  # the default: on
