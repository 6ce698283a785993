"""Time in the graph without ROS: stamp gate, sample matching under a flood, watchdog, health."""

import pytest

from throttle_core.timing import (
    ERROR,
    OK,
    STALE,
    Health,
    LaggedSampler,
    LoopStats,
    SampleSync,
    StampGate,
    Watchdog,
)

H = 12_000_000  # one period [ns]
HOUR = 3600 * 10**9


def test_gate_refuses_future_and_stale_stamps():
    """Real time: [now - 3 periods, now + 1 period] passes; an hour ahead or 40 ms old does not."""
    gate = StampGate(future_ns=H, max_age_ns=3 * H)
    now = 10**12
    assert gate.check(now, now) is None
    assert gate.check(now + H, now) is None
    assert gate.check(now + HOUR, now) == "future"
    assert gate.check(now - 3 * H - 1, now) == "stale"
    assert gate.refused == {"future": 1, "stale": 1}


def test_gate_in_lockstep_follows_samples_not_a_late_clock():
    """Lock-step: /clock may lag the data it stamps; a sample one period past the newest passes.

    The clock says t_3 but samples t_4, t_5 arrive in turn: each is one period
    past the newest accepted, so each passes; a stamp an hour ahead still does not.
    """
    gate = StampGate(future_ns=H, max_age_ns=None, follow_samples=True)
    assert gate.check(4 * H, 3 * H) is None
    assert gate.check(5 * H, 3 * H) is None
    assert gate.check(5 * H + HOUR, 3 * H) == "future"
    assert gate.check(0, 3 * H) is None  # no staleness in lock-step


def test_sync_completes_in_order_and_drops_late_values():
    """Samples complete when every input has arrived; a value for a completed stamp is late."""
    done, late = [], []
    sync = SampleSync(
        ("a", "b"), lambda s, v: done.append((s, v)), on_late=lambda n, s: late.append(s)
    )
    sync.put("a", H, 1)
    sync.put("b", 2 * H, 2)
    sync.put("b", H, 3)
    assert done == [(H, {"a": 1, "b": 3})]
    sync.put("a", 2 * H, 4)
    assert done[-1] == (2 * H, {"b": 2, "a": 4})
    sync.put("a", H, 5)
    assert late == [H] and sync.late == 1


def test_a_flood_of_incomplete_samples_cannot_starve_genuine_ones():
    """1000 values for stamps that never complete: at most 16 are held, genuine samples complete.

    The gate keeps future stamps out; what reaches the sync within the window
    is bounded by ``max_pending``, the oldest evicted first, so a genuine
    sample whose two inputs arrive back to back always completes.
    """
    done = []
    sync = SampleSync(("a", "b"), lambda s, v: done.append(s), max_pending=16)
    for k in range(1000):
        sync.put("a", 10 * H + k, 0)  # a flood on one input
        if k % 100 == 0:
            stamp = 10 * H + k + 1
            sync.put("a", stamp, 1)
            sync.put("b", stamp, 1)
        assert len(sync.pending) <= 17
    assert len(done) == 10


def test_lagged_sampler_waits_in_lockstep_only():
    """Lock-step: sample k waits for the estimate stamped k-1; real time uses the newest."""
    seen = []
    sampler = LaggedSampler(True, {"e": "nominal"}, lambda s, v, lag: seen.append((s, lag["e"])))
    sampler.sample(0, {})
    sampler.sample(H, {})
    assert seen == [(0, "nominal")]
    sampler.lagged("e", 0, "after 0")
    assert seen[-1] == (H, "after 0")
    free = []
    LaggedSampler(False, {"e": "n"}, lambda s, v, lag: free.append(s)).sample(H, {})
    assert free == [H]


def test_watchdog_trips_on_a_stale_input_within_the_timeout():
    """With a 3-period timeout, an on-time check trips once the newest sample is > 36 ms old."""
    dog = Watchdog(timeout_ns=3 * H)
    dog.feed(0)
    assert not dog.check(3 * H)
    assert dog.check(3 * H + 1)


def test_watchdog_does_not_blame_its_inputs_for_its_own_lateness():
    """The time the node itself was stalled since the newest sample is not counted against it.

    Newest sample at 0; a check due at 24 ms runs at 64 ms, 40 ms late: the
    samples of those 40 ms are still queued behind it, so of the 64 ms only
    24 ms were running time: no trip (deferred).  The checks right after it,
    on time, still see 4 ms of the node's running time stolen by nothing:
    no trip at 66 ms; with nothing arriving, the input is stale once it has
    been silent 36 ms of running time, at 36 + 40 = 76 ms (+1 ns).  A stall of
    300 ms (a machine that stopped every process) followed by on-time checks
    3 ms apart gives no trip until 36 ms of running time have passed.  A new
    sample clears the credit: sample at 600 ms, an on-time check 37 ms later: stale.
    """
    dog = Watchdog(timeout_ns=3 * H)
    dog.feed(0)
    assert not dog.check(2 * H + 40_000_000, lateness_ns=40_000_000) and dog.deferred == 1
    assert not dog.check(66_000_000)
    assert not dog.check(76_000_000)
    assert dog.check(76_000_001)
    dog.feed(100_000_000)  # then a check at 103 ms, and the one due at 106 ms runs at 406 ms
    assert not dog.check(103_000_000)
    assert not dog.check(406_000_000, lateness_ns=300_000_000)
    assert not dog.check(409_000_000) and not dog.check(436_000_000)
    assert dog.check(436_000_001)
    dog.feed(600_000_000)
    assert dog.check(600_000_000 + 3 * H + 1_000_000)


def test_unanswered_samples_are_late_and_slower_than_every_answer():
    """100 samples at 83.3 Hz (period 12 ms): 98 answered in 3 ms, one in 20 ms (after the next
    tick, so late), one never.  Late: 2, the unanswered one's stamp listed.  Percentiles over
    all 100: the median is the 3 ms bin's upper edge (3.1 ms), the 99th is the 98th + 1 = 99th
    latency, the 20 ms one (its bin's edge, 20.1 ms); above it only the unanswered sample is
    left, so p100 and the maximum are infinite.  A second unanswered sample in place of an
    answer leaves 98 latencies under the p99's 99: it is infinite too."""
    stats = LoopStats(0.012)
    for k in range(98):
        stats.answer(0.003, stamp_ns=k * H)
    stats.answer(0.020, stamp_ns=98 * H)
    stats.unanswered(stamp_ns=99 * H)
    values = stats.values()
    assert values["late"] == 2 and values["unanswered"] == 1
    assert values["late_stamps"] == f"{98 * 0.012:.6f} {99 * 0.012:.6f}"
    assert values["latency_median_ms"] == pytest.approx(3.1)
    assert values["latency_p99_ms"] == pytest.approx(20.1)
    assert stats.latency_percentile(100) == float("inf")
    assert values["latency_max_ms"] == float("inf")
    worse = LoopStats(0.012)
    for k in range(97):
        worse.answer(0.003, stamp_ns=k * H)
    worse.answer(0.020)
    worse.unanswered()
    worse.unanswered()
    assert worse.values()["latency_p99_ms"] == float("inf") and worse.values()["late"] == 3
    # an unanswered sample is known late a second after it: the list stays in stamp order
    listed = LoopStats(0.012)
    for k in range(LoopStats.LATE_LISTED):
        listed.answer(0.020, stamp_ns=(100 + k) * H)
    listed.unanswered(stamp_ns=99 * H)  # older than every listed one: not among the newest
    listed.unanswered(stamp_ns=(100 + LoopStats.LATE_LISTED // 2) * H + 1)
    stamps = [round(float(t) / 0.012, 3) for t in listed.values()["late_stamps"].split()]
    assert stamps == sorted(stamps) and len(stamps) == LoopStats.LATE_LISTED
    assert stamps[0] == 101 and listed.values()["late"] == LoopStats.LATE_LISTED + 2


def test_health_changes_only_on_a_change_of_state():
    """STALE until data; an ERROR stays until 25 good samples in a row; then OK once."""
    health = Health(clear_after=25)
    assert health.level == STALE
    assert health.good("tracking") and health.level == OK
    assert health.report(ERROR, "NaN pressure")
    assert not health.report(ERROR, "NaN pressure")
    for _ in range(24):
        assert not health.good("tracking")
    assert health.level == ERROR
    health.report(ERROR, "NaN again")  # a relapse restarts the count
    for _ in range(24):
        health.good("tracking")
    assert health.level == ERROR
    assert health.good("tracking") and health.level == OK
    assert health.changes == 3


@pytest.mark.parametrize("periods, expected", [(2.5, 0.03), (3.0, 0.036)])
def test_timeout_in_seconds(periods, expected):
    """The watchdog timeout of 2.5 / 3 periods of 12 ms is 30 / 36 ms."""
    assert Watchdog(int(periods * H)).timeout_ns == pytest.approx(expected * 1e9)
