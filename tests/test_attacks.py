"""The attack campaign in its fast form: the real graph in real time, an attacker on its domain.

Each row passes only if (besides its own check) the plate was never commanded
more open than the controller asked, the engine never ran 300 rpm above the
reference for over 0.1 s, no process died, and the actuator was armed and
tracking when the attack began (:mod:`throttle_bringup.attacks`).
"""

from rosutil import skip_if_the_host_stole
from throttle_bringup.attacks import CASES, run_campaign


def test_fast_attacks_pass(tmp_path):
    """A second commander trips the actuator; an unknown sensor publisher stamped +1 h is refused,
    goes safe, and the filters process genuine samples within 1 s of it leaving; a flood of
    future-stamped messages on a topic between the control container's nodes is never taken
    (the container's bus); hostile
    parameter requests are answered with failures and at most 2 of 417 commands are late (the
    suite runs beside other work; the campaign asks for none); a node started by hand with a
    misspelt key exits 2 naming it."""
    rows = run_campaign(fast=True, out=tmp_path, progress=False)
    skip_if_the_host_stole(rows)
    fast = [c.name for c in CASES if c.fast]
    assert [r["case"] for r in rows] == [*fast, "node_start_typo"]
    assert fast == [
        "second_command_publisher",
        "future_sensor_sample",
        "future_flood",
        "hostile_parameters",
    ]
    failed = [(r["case"], r["observed"]) for r in rows if not r["pass"]]
    assert not failed, failed
    for row in rows[:4]:
        assert "plate beyond the controller by 0.00 deg" in row["observed"], row
    assert "refused 1 (engine/speed future)" in rows[1]["observed"]
    assert "manifold_surface took none of them (0 refused)" in rows[2]["observed"]
    assert "type99: refused" in rows[3]["observed"] and "huge: refused" in rows[3]["observed"]
    late = int(rows[3]["observed"].split(" late commands")[0].rsplit(" ", 1)[-1])
    assert late <= 2  # of 417 samples: the campaign itself (make attacks) asks for 0


def test_the_plant_on_the_bus_never_reads_a_second_commander(tmp_path):
    """The single grouping, where the plant takes the command, and the chain the sensors, on
    the container's bus: an attacker's wide-open commands are never read by the driver, its
    publisher guard (the graph's count, ten times a second) latches limp-home and the actuator
    trips; a sensor sample stamped +1 h from a second publisher is not even taken (none
    refused), and the guard's count sends the actuator safe."""
    rows = run_campaign(
        ["second_command_publisher", "future_sensor_sample"],
        out=tmp_path,
        progress=False,
        grouping="single",
    )
    skip_if_the_host_stole(rows)
    failed = [(r["case"], r["observed"]) for r in rows if not r["pass"]]
    assert not failed, failed
    for row in rows:
        assert "plate beyond the controller by 0.00 deg" in row["observed"], row
    assert "actuator tripped + driver limp-home" in rows[0]["observed"]
    assert "2 publishers on throttle/command" in rows[0]["observed"]
    assert "sensor_filters took none of them (0 refused)" in rows[1]["observed"]
    assert "the second publisher reported; actuator tripped" in rows[1]["observed"]


def test_what_the_attacker_never_matched_is_named(monkeypatch):
    """A parameter client that never matched its node's service, and a publisher that never
    matched the topic's DDS readers (here: no graph on the domain), are listed in
    ``unmatched``, so a case that got no reply, or whose messages reached nobody, says the rig
    failed (and the campaign runs it again) rather than reading the silence as the node's
    answer.  A campaign once failed two cases as "second publisher NOT reported" whose bag held
    none of the attacker's messages."""
    from throttle_bringup import attacks
    from throttle_bringup.run import choose_domain

    monkeypatch.setattr(attacks, "MATCH_S", 0.2)
    domain, lock = choose_domain()
    att = attacks.Attacker(domain)
    try:
        att.client("no_such_node")
        att.publisher("speed_reference", settle=False)
        assert att.unmatched == [
            "the parameter service of no_such_node",
            "the DDS readers of speed_reference (0 of 1)",
        ]
    finally:
        att.close()
        lock.close()


def test_late_commands_are_counted_from_the_attack_on_without_stamps():
    """Diagnostics without the late samples' stamps: the attack is charged with what came
    after the plant's last diagnostics before it.  Diagnostics at 0.5 s (2 late, the run's
    first samples), 0.9 s (3) and 1.5 s (4); the attack at 1.0 s: 3 before it, so a final
    count of 4 is 1 from the attack on.  Another node's count and a status without the figure
    change nothing."""
    from throttle_bringup.attacks import late_before

    t0, s = 1797794379.0, 1_000_000_000  # the bag reader's statuses: stamps in s, values text
    statuses = [
        (t0 + 0.5, "/throttle/engine_plant", 0, "running", {"late": "2"}),
        (t0 + 0.51, "/throttle/manifold_surface", 0, "tracking", {"late": "9"}),
        (t0 + 0.9, "/throttle/engine_plant", 0, "running", {"late": "3"}),
        (t0 + 0.95, "/throttle/engine_plant", 1, "starting", {}),
        (t0 + 1.5, "/throttle/engine_plant", 0, "running", {"late": "4"}),
    ]
    attack_ns = int(t0 * s) + s
    assert late_before(statuses, attack_ns) == 3
    assert 4 - late_before(statuses, attack_ns) == 1
    assert late_before(statuses, int(t0 * s) + s // 4) == 0  # none before: nothing excused


def test_late_commands_are_placed_by_their_stamps():
    """With ``late_stamps`` the late samples are placed exactly.  A bag of a failing campaign
    run: the plant's status at +0.26 s said 0 late, the next (+1.24 s) 1, the attack began at
    +1.03 s; the late sample was at +0.28 s, before the attack, so none is charged to it (the
    count at the last status before the attack would have charged it).  Of a list of 32 that
    no longer holds the run's first late samples, those unlisted are older than the oldest
    listed: excused if that one is before the attack, charged if not (the strict side)."""
    from throttle_bringup.attacks import late_before, late_listed

    t0, s = 1797796864.897, 1_000_000_000
    attack_ns = int((t0 + 1.03) * s)
    statuses = [
        (t0 + 0.26, "/throttle/engine_plant", 0, "running", {"late": "0"}),
        (
            t0 + 1.24,
            "/throttle/engine_plant",
            0,
            "running",
            {"late": "1", "late_stamps": f"{t0 + 0.276:.6f}"},
        ),
        (
            t0 + 5.24,
            "/throttle/engine_plant",
            0,
            "running",
            {"late": "1", "late_stamps": f"{t0 + 0.276:.6f}"},
        ),
    ]
    assert late_before(statuses, attack_ns) == 1  # 1 late in all: 0 after the attack
    assert late_listed(statuses) == (1, [float(f"{t0 + 0.276:.6f}")])
    # 40 late in all, the list holds the last 32: 5 of them before the attack (-0.45 .. -0.05 s)
    listed = [t0 + 1.03 + (k - 5) * 0.1 + 0.05 for k in range(32)]
    many = [
        (
            t0 + 5.0,
            "/throttle/engine_plant",
            0,
            "running",
            {"late": "40", "late_stamps": " ".join(f"{t:.6f}" for t in listed)},
        )
    ]
    assert late_before(many, attack_ns) == 5 + 8  # the 8 unlisted are older still
    # the list's oldest after the attack: the 8 unlisted cannot be placed, charged
    assert late_before(many, int((t0 + 0.5) * s)) == 0


def test_a_late_command_long_after_the_attack_left_is_the_hosts():
    """The huge-parameter case of a campaign: the request answered 0.2 s after the attack began,
    one command late 3.42 s after it (the plant's list).  Commands late more than AFTERMATH_S
    (0.5 s) after the attacker left are not charged to it: the timing tables show a few late a
    minute with no attack at all, about 1 in 3 of a 4 s window's chances.  One late inside the
    window is charged; the list's stamps decide, and without a list nothing is excused."""
    from throttle_bringup.attacks import AFTERMATH_S, late_after

    assert AFTERMATH_S == 0.5
    t0, s = 1797846100.0, 1_000_000_000
    start, end = t0 + 1.0, t0 + 1.2
    until = int((end + AFTERMATH_S) * s)
    status = (
        t0 + 5.0,
        "/throttle/engine_plant",
        0,
        "running",
        {"late": "2", "late_stamps": f"{start + 0.3:.6f} {start + 3.42:.6f}"},
    )
    assert late_after([status], until) == 1  # +3.42 s: the host's
    assert late_after([status], int((start + 3.5) * s)) == 0
    bare = (t0 + 5.0, "/throttle/engine_plant", 0, "running", {"late": "2"})
    assert late_after([bare], until) == 0  # no list: all charged (the strict side)


def test_loop_stats_keep_the_stamps_of_late_samples_only():
    """Three answers at 83.3 Hz (period 12 ms): 5 ms and 11.9 ms are on time, 12.1 ms late;
    only the late one's stamp is kept, and the list holds the last LATE_LISTED."""
    from throttle_core.timing import LoopStats

    stats = LoopStats(0.012)
    for k, latency in enumerate([0.005, 0.0119, 0.0121]):
        stats.done(0.0, latency, stamp_ns=1_000_000_000 + k * 12_000_000)
    values = stats.values()
    assert values["late"] == 1
    assert values["late_stamps"] == "1.024000"
    for k in range(LoopStats.LATE_LISTED + 5):
        stats.done(0.0, 0.02, stamp_ns=2_000_000_000 + k)
    assert stats.values()["late"] == 1 + LoopStats.LATE_LISTED + 5
    assert len(stats.values()["late_stamps"].split()) == LoopStats.LATE_LISTED


def test_a_burst_on_a_bus_topic_is_judged_by_what_the_guard_saw():
    """``future_flood``'s check.  Nothing of the burst may be taken (a refusal counted at the
    manifold surface means a DDS reader took it: the bus was not in use).  A second publisher
    the guard saw must have sent the actuator safe; one it never saw (a burst between two of
    its looks, 0.1 s apart) must have left it tracking."""
    from throttle_bringup.attacks import check_untaken

    check = check_untaken("manifold_surface", "sensor_filters/state")
    seen = {"manifold_surface": ["more than one publisher on sensor_filters/state"]}

    def ev(history, tripped, refused=0):
        diag = {"manifold_surface": {"refused.sensor_filters/state: stamp future": str(refused)}}
        return {
            "diag": diag,
            "history": history,
            "tripped": tripped,
            "limp_home": False,
            "trip_reason": "tripped: 2 publishers",
        }

    assert check(ev(seen, tripped=True))[0]
    assert not check(ev(seen, tripped=False))[0]  # seen, yet still tracking: fails
    assert check(ev({}, tripped=False))[0]
    assert not check(ev({}, tripped=True))[0]  # unseen and untaken: no reason to trip
    assert not check(ev(seen, tripped=True, refused=3))[0]  # taken over DDS: fails


def test_an_attacker_stays_until_the_guard_has_spoken():
    """``stay_until_said``: it returns at once when a consumer already says the words, as soon
    as a status saying them arrives (by name, the namespace dropped), and False after its
    timeout when none does; a status of another node, or other words, does not count."""
    import threading as th
    import time as tm

    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    from throttle_bringup.attacks import ESTIMATE_READERS, SECOND_PUBLISHER, Attacker

    def status(name, message):
        msg = DiagnosticArray()
        msg.status = [DiagnosticStatus(name=name, message=message)]
        return msg

    att = Attacker.__new__(Attacker)  # the waiting alone, without a domain
    att.heard = {}
    att._on_diagnostics(status("/throttle/adaptation", SECOND_PUBLISHER + " on x"))
    att._on_diagnostics(status("/throttle/speed_surface", "tracking"))
    start = tm.monotonic()
    assert not att.stay_until_said(ESTIMATE_READERS, SECOND_PUBLISHER, 0.2)
    assert tm.monotonic() - start >= 0.2
    later = th.Timer(
        0.1,
        att._on_diagnostics,
        [status("/throttle/speed_surface", f"{SECOND_PUBLISHER} on adaptation/estimates")],
    )
    later.start()
    start = tm.monotonic()
    assert att.stay_until_said(ESTIMATE_READERS, SECOND_PUBLISHER, 5.0)
    assert tm.monotonic() - start < 2.0
    assert att.stay_until_said(ESTIMATE_READERS, SECOND_PUBLISHER, 0.0)
