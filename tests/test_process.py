"""The node processes' exit: waiting for the subscribers' acknowledgements (no ROS graph)."""

from throttle_nodes.process import ACK_WAIT_S, wait_for_acks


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
