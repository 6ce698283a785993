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


@pytest.mark.parametrize(
    "grouping, controller, carried",
    [
        ("control", "sliding", {"control": CHAIN}),
        # the plant in the container keeps DDS: engine/* and throttle/command are not carried
        ("single", "sliding", {"graph": CHAIN}),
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
    with pytest.raises(RuntimeError):
        bus.post("a", b"boom")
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
