"""Safety: the fault campaign's fast cases through the real graph, and fuzzed inputs of the cores.

The campaign's slow, real-time cases (stale sensors, out-of-order stamps, node
kills, recorder SIGKILL, CPU load) run with ``python -m throttle_bringup.faults``;
the attacks with ``python -m throttle_bringup.attacks``.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings, strategies as st

from rosutil import skip_if_the_host_stole
from throttle_bringup.faults import run_campaign
from throttle_core.config import load_scenario
from throttle_core.processors import (
    AdaptationCore,
    ManifoldSurfaceCore,
    SensorFiltersCore,
    SpeedSurfaceCore,
)
from throttle_core.registry import TOPICS
from throttle_nodes import interfaces as itf

SAFE = math.radians(0.926)
OPEN = math.radians(79.56)
PARAMS = load_scenario("fig09_experiment_1hz").params


def test_fast_fault_cases(tmp_path):
    """NaN speed and 3 bar pressure meet an armed actuator and are safe in the fault's own sample
    (0 ms, within the 36 ms of 3 periods); the plate is commanded closed within 48 ms (37 deg at
    10.8 deg a period: 4 periods); lambda1 = -10 and a broken map are refused with the reason;
    a recorder stopped by SIGTERM leaves a complete bag."""
    campaign = run_campaign(fast=True, out=tmp_path, progress=False)
    skip_if_the_host_stole(campaign)
    rows = {r["case"]: r for r in campaign}
    assert set(rows) == {
        "nan_speed",
        "pressure_out_of_range",
        "bad_parameter",
        "bad_map",
        "recorder_sigterm",
    }
    for name, row in rows.items():
        assert row["pass"], (name, row)
    for name in ("nan_speed", "pressure_out_of_range"):
        assert rows[name]["armed"]
        assert rows[name]["safe_cmd_ms"] == 0.0
        assert rows[name]["closed_ms"] <= 4 * 12.0


values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -1.0, 1e-300, 5e-324, 1e300, -1e300, 314.0, 0.003, 0.18, 48000.0]),
)
FUZZ = settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@pytest.fixture(scope="module")
def cores():
    return {
        "filters": SensorFiltersCore(PARAMS["sensor_filters"]),
        "speed": SpeedSurfaceCore(PARAMS["speed_surface"]),
        "manifold": ManifoldSurfaceCore(PARAMS["manifold_surface"]),
        "adaptation": AdaptationCore(PARAMS["adaptation"]),
    }


@FUZZ
@given(speed=values, pressure=values, temperature=values)
def test_fuzz_sensor_filters(cores, speed, pressure, temperature):
    """Any measurement: no exception; the output is finite and physical, or all NaN."""
    out = cores["filters"].step(
        0,
        {
            "engine/speed": {"speed_rad_s": speed},
            "engine/manifold_pressure": {"pressure_pa": pressure},
            "engine/manifold_temperature": {"temperature_k": temperature},
        },
    )
    position = np.array(list(out["sensor_filters/state"].values()))
    assert np.all(np.isfinite(position)) or np.all(np.isnan(position))


def _filtered(v):
    return dict(zip(TOPICS["sensor_filters/state"].signals, v))


@FUZZ
@given(filtered=st.lists(values, min_size=5, max_size=5), w_des=values, a_des=values, ct=values)
def test_fuzz_speed_surface(cores, filtered, w_des, a_des, ct):
    """Any filtered state, reference and estimate: no exception; m_a_des finite and inside the
    map, or NaN (which the actuator treats as a fault)."""
    core = cores["speed"]
    out = core.step(
        0,
        {
            "sensor_filters/state": _filtered(filtered),
            "speed_reference": {"speed_rad_s": w_des, "accel_rad_s2": a_des},
            "adaptation/estimates": {
                "ct_hat": ct,
                "max_hat_kg_s": 0.18,
                "mean_flow_in_des_kg_s": 0.0,
            },
        },
    )
    mass = out["speed_surface/state"]["mass_des_kg"]
    grid = core.maps.mass_grid
    assert math.isnan(mass) or grid[0] <= mass <= grid[-1]


@FUZZ
@given(
    filtered=st.lists(values, min_size=5, max_size=5), mass_des=values, plate=values, max_hat=values
)
# once found: a denormal MAX estimate made TC's divisor 0 (ZeroDivisionError on scalars)
@example(filtered=[0.0, 0.0, 93512.0, 0.0, 0.0], mass_des=0.0, plate=0.0, max_hat=5e-324)
def test_fuzz_manifold_surface_never_commands_unsafe(cores, filtered, mass_des, plate, max_hat):
    """Any inputs: no exception, the command stays between the plate stops, and after any
    non-finite input, or a MAX estimate outside the adaptation's bounds (0.3-2 x 0.18 kg/s;
    5e-324 once divided by zero), the plate only moves towards the safe angle (never opens)."""
    core = cores["manifold"]
    core.activate()
    before = core.stepper.angle
    speed_state = dict.fromkeys(TOPICS["speed_surface/state"].signals, 0.0)
    speed_state["mass_des_kg"] = mass_des
    out = core.step(
        0,
        {
            "sensor_filters/state": _filtered(filtered),
            "speed_surface/state": speed_state,
            "engine/throttle_position": {"plate_rad": plate},
            "adaptation/estimates": {
                "ct_hat": 1.0,
                "max_hat_kg_s": max_hat,
                "mean_flow_in_des_kg_s": 0.0,
            },
        },
    )
    command = out["throttle/command"]["plate_rad"]
    assert SAFE - 1e-12 <= command <= OPEN + 1e-12
    lo, hi = core.max_bounds
    if not all(math.isfinite(v) for v in [*filtered, mass_des, plate, max_hat]) or not (
        lo <= max_hat <= hi
    ):
        assert command <= before + 1e-12
        assert not core.supervisor.enabled


@FUZZ
@given(s1=values, torque=values, s2=values, flow=values, saturated=values)
def test_fuzz_adaptation_stays_in_bounds(cores, s1, torque, s2, flow, saturated):
    """Any surfaces and regressors, at any gain: the estimates stay inside their bounds."""
    core = cores["adaptation"]
    core.ct.configure(law="original", gain=1.0, min_ratio=0.3, max_ratio=2.0)
    core.max.configure(law="modified", gain=1e6, min_ratio=0.3, max_ratio=2.0)
    sp = dict.fromkeys(TOPICS["speed_surface/state"].signals, 0.0)
    sp.update(s1_rad_s=s1, torque_des_nm=torque)
    mf = dict.fromkeys(TOPICS["manifold_surface/state"].signals, 0.0)
    mf.update(s2_kg=s2, flow_in_des_kg_s=flow, saturated=saturated, enabled=1.0)
    est = core.step(0, {"speed_surface/state": sp, "manifold_surface/state": mf})[
        "adaptation/estimates"
    ]
    assert 0.3 - 1e-12 <= est["ct_hat"] <= 2.0 + 1e-12
    assert 0.3 * 0.18 - 1e-12 <= est["max_hat_kg_s"] <= 2.0 * 0.18 + 1e-12


names = st.lists(
    st.sampled_from(
        ["crankshaft", "throttle_plate", "s1_rad_s", "ct_hat", "", "max_hat_kg_s", "x" * 300]
    ),
    max_size=8,
)
floats = st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=8)


@FUZZ
@given(names=names, position=floats, velocity=floats)
def test_fuzz_codecs_refuse_malformed_joint_states(names, position, velocity):
    """Any JointState on a joint or signal topic decodes to the declared signals or is refused with
    InvalidMessage; nothing else escapes (the node counts the refusal and goes on)."""
    for topic in ("engine/speed", "throttle/command", "adaptation/estimates"):
        codec = itf.codec(topic)
        msg = codec.msg_class()
        msg.name, msg.position, msg.velocity = names, position, velocity
        try:
            _, decoded = codec.decode(msg)
        except itf.InvalidMessage:
            continue
        assert set(TOPICS[topic].signals) <= set(decoded)


def test_a_failed_case_is_rerun_only_when_the_host_or_the_rig_left_it_untested(monkeypatch):
    """The campaigns rerun a failing case at most three times (``RERUNS``), and only when some
    CPU lost at least 36 ms (the watchdog's 3 periods) to the hypervisor during its run, or the
    rig says it did not test the case; each rerun is said."""
    from throttle_bringup import faults

    clock = {"steal": [0.0, 0.0], "per_run": 0.0}

    def steal():
        return list(clock["steal"])

    def run(results):
        def once():
            clock["steal"][1] += clock["per_run"]
            return {"pass": results.pop(0), "note": "n"}

        return once

    def say(row, notes):
        return {**row, "note": "; ".join([*notes, row["note"]])}

    from throttle_bringup import run as runner

    monkeypatch.setattr(runner, "steal_ms", steal)  # what HostSteal reads
    passed = lambda r: r["pass"]  # noqa: E731
    # no steal: a failure stands, run once
    results = [False, True]
    assert faults.with_reruns(run(results), passed, say) == {"pass": False, "note": "n"}
    assert results == [True]
    # 35 ms stolen: below the timeout, no rerun
    clock["per_run"] = 35.0
    results = [False, True]
    assert not faults.with_reruns(run(results), passed, say)["pass"] and results == [True]
    # 40 ms stolen each run: rerun until it passes, said
    clock["per_run"] = 40.0
    results = [False, True]
    row = faults.with_reruns(run(results), passed, say)
    assert row["pass"] and row["note"] == "run 1 failed while a CPU lost 40 ms to the hypervisor; n"
    # failing every time: four runs in all (RERUNS 3), then the failure stands, every run
    # said, and the row marked as one the host kept from being measured
    results = [False, False, False, False, True]
    row = faults.with_reruns(run(results), passed, say)
    assert not row["pass"] and results == [True] and row["note"].count("hypervisor") == 4
    assert row["host_stole_every_run"]
    # a rerun that fails without the loss: an ordinary failure, not marked
    clock["per_run"], results = 40.0, [False, False]
    steals = iter([40.0, 0.0])

    def once_then_calm():
        clock["steal"][1] += next(steals)
        return {"pass": results.pop(0), "note": "n"}

    row = faults.with_reruns(once_then_calm, passed, say)
    assert not row["pass"] and "host_stole_every_run" not in row
    assert row["note"] == "run 1 failed while a CPU lost 40 ms to the hypervisor; n"
    # a row the rig did not test (the attacker never matched the graph): run again with no
    # loss, said; one it failed every time stays an ordinary failure, not marked as the host's
    clock["per_run"] = 0.0
    results = [False, True]
    row = faults.with_reruns(run(results), passed, say, rig_failure=lambda r: "never matched")
    assert row["pass"] and row["note"] == "run 1 failed untested: never matched; n"
    results = [False] * 4 + [True]
    row = faults.with_reruns(run(results), passed, say, rig_failure=lambda r: "never matched")
    assert not row["pass"] and results == [True] and row["note"].count("untested") == 4
    assert "host_stole_every_run" not in row
    # only rows failed in every run beside a loss make a campaign unmeasured
    stolen = {"pass": False, "host_stole_every_run": True}
    assert faults.host_stolen_failures([{"pass": True}, stolen]) == [stolen]
    assert faults.host_stolen_failures([stolen, {"pass": False}]) == []
    assert faults.host_stolen_failures([{"pass": True}]) == []


def test_armed_before_tells_a_hold_from_a_trip():
    """The campaigns' "armed" check on recorded actuator states, 12 ms apart, fault at sample 10.
    A trip (enabled 0, held 0) before the fault fails it; a hold (enabled 0, held 1: the plate at
    the safe angle for a sample on a stale input, then resumed) is said and passes; a hold still
    on at the fault fails it (the fault met a plate already safe); never enabled fails."""
    from throttle_bags.reader import Signals
    from throttle_bringup.faults import armed_before

    period = 12_000_000
    stamps = np.arange(12, dtype=np.int64) * period
    fault = int(stamps[10])

    def states(enabled, held):
        return {
            "manifold_surface/state": Signals(
                "sensor_msgs/msg/JointState",
                stamps,
                stamps,
                {"enabled": np.array(enabled, float), "held": np.array(held, float)},
            )
        }

    tracking = [0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
    assert armed_before(states(tracking, [0] * 12), fault) == (True, "armed and tracking")
    trip = [0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    ok, why = armed_before(states(trip, [0] * 12), fault)
    assert not ok and why == "the actuator had tripped 84 ms before the fault"  # (10 - 3) * 12
    hold = [0, 1, 1, 0, 1, 1, 1, 1, 1, 1, 1, 1]
    ok, why = armed_before(states(hold, [0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0]), fault)
    assert ok and "held 1 time(s)" in why and "84 ms before the fault" in why
    held_at_fault = [0, 1, 1, 1, 1, 1, 1, 1, 1, 0, 1, 1]
    ok, why = armed_before(states(held_at_fault, [0] * 9 + [1, 0, 0]), fault)
    assert not ok and "held" in why
    ok, why = armed_before(states([0] * 12, [0] * 12), fault)
    assert not ok and "never enabled" in why
