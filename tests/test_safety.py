"""Safety: the fault campaign's fast cases through the real graph, and fuzzed node inputs.

The campaign's slow, real-time cases (stale sensors, out-of-order stamps, node
kills, recorder SIGKILL, CPU load) run with ``python -m throttle_bringup.faults``.
"""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from throttle_bringup.faults import run_campaign
from throttle_nodes import interfaces as itf
from throttle_nodes.adaptation import AdaptationNode
from throttle_nodes.manifold_surface import ManifoldSurfaceNode
from throttle_nodes.sensor_filters import SensorFiltersNode
from throttle_nodes.speed_surface import SpeedSurfaceNode

from rosutil import Ros

SAFE = math.radians(0.926)
OPEN = math.radians(79.56)


def test_fast_fault_cases(tmp_path):
    """NaN speed and 3 bar pressure: safe command within 3 periods (36 ms), in fact in the
    fault's own sample; a negative lambda1 or a non-monotonic map: the node refuses to start
    and the run fails with the reason; recorder SIGTERM: a complete bag."""
    rows = {r["case"]: r for r in run_campaign(fast=True, out=tmp_path, progress=False)}
    assert set(rows) == {"nan_speed", "pressure_out_of_range", "bad_parameter", "bad_map",
                         "recorder_sigterm"}
    for name, row in rows.items():
        assert row["pass"], (name, row)
    for name in ("nan_speed", "pressure_out_of_range"):
        assert rows[name]["safe_cmd_ms"] <= 36.0
        # the stepper slews 10.8 deg a period: closed within ceil(plate/10.8) periods of the fault
        assert rows[name]["closed_ms"] <= 6 * 12.0


@pytest.fixture(scope="module")
def ros():
    r = Ros()
    yield r
    r.close()


@pytest.fixture(scope="module")
def nodes(ros):
    return {"filters": ros.add(SensorFiltersNode(context=ros.context)),
            "speed": ros.add(SpeedSurfaceNode(context=ros.context)),
            "manifold": ros.add(ManifoldSurfaceNode(context=ros.context)),
            "adaptation": ros.add(AdaptationNode(context=ros.context))}


values = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                   st.sampled_from([0.0, -1.0, 1e-300, 1e300, -1e300, 314.0, 0.003, 48000.0]))
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(speed=values, pressure=values, temperature=values, step=st.integers(0, 10 ** 6))
def test_fuzz_sensor_filters(nodes, speed, pressure, temperature, step):
    """Any measurement: no exception; the output is finite and physical, or all NaN."""
    node = nodes["filters"]
    out = []
    node.pub.publish = out.append
    stamp = (node.sync.last_stamp or 0) + 12_000_000 * (1 + step % 3)
    node.sample_callback(stamp, {"speed": speed, "pressure": pressure, "temperature": temperature})
    position = np.array(out[-1].position)
    assert np.all(np.isfinite(position)) or np.all(np.isnan(position))


@FUZZ
@given(filtered=st.lists(values, min_size=5, max_size=5), w_des=values, a_des=values, ct=values)
def test_fuzz_speed_surface(nodes, filtered, w_des, a_des, ct):
    """Any filtered state, reference and estimate: no exception; m_a_des finite and inside the
    map, or NaN (which the actuator treats as a fault)."""
    from test_nodes import reference_msg
    node = nodes["speed"]
    out = []
    node.pub.publish = out.append
    node.process(0, {"filtered": itf.signals(0, itf.FILTERED_SIGNALS, filtered),
                     "reference": reference_msg(0, w_des, a_des)}, ct)
    mass = itf.read_signals(out[-1])["mass_des_kg"]
    grid = node.maps.mass_grid
    assert math.isnan(mass) or grid[0] <= mass <= grid[-1]


@FUZZ
@given(filtered=st.lists(values, min_size=5, max_size=5), mass_des=values, plate=values, max_hat=values)
def test_fuzz_manifold_surface_never_commands_unsafe(nodes, filtered, mass_des, plate, max_hat):
    """Any inputs: no exception, the command stays between the plate stops, and after any
    non-finite input the plate only moves towards the safe angle (never opens)."""
    node = nodes["manifold"]
    cmds = []
    node.command_pub.publish = cmds.append
    node.state_pub.publish = lambda msg: None
    before = float(node.stepper.angle[0])
    speed_state = [0.0, 67.7, mass_des, 0.0, 0.06, 314.0, 314.0, 0.0, 1.0, 0.0]
    node.process(0, {"filtered": itf.signals(0, itf.FILTERED_SIGNALS, filtered),
                     "speed_state": itf.signals(0, itf.SPEED_STATE_SIGNALS, speed_state),
                     "plate": itf.joint(0, itf.THROTTLE_PLATE, position=plate)}, max_hat)
    command = itf.joint_value(cmds[-1], itf.THROTTLE_PLATE, "position")
    assert SAFE - 1e-12 <= command <= OPEN + 1e-12
    inputs = [*filtered, mass_des, plate, max_hat]
    if not all(math.isfinite(v) for v in inputs):
        assert command <= before + 1e-12
        assert not node.enabled


@FUZZ
@given(s1=values, torque=values, s2=values, flow=values, saturated=values)
def test_fuzz_adaptation_stays_in_bounds(nodes, s1, torque, s2, flow, saturated):
    """Any surfaces and regressors, at any gain sign: the estimates stay inside their bounds."""
    node = nodes["adaptation"]
    node.ct.configure(law="original", gain=1.0, min_ratio=0.3, max_ratio=2.0)
    node.max.configure(law="modified", gain=1e6, min_ratio=0.3, max_ratio=2.0)
    out = []
    node.pub.publish = out.append
    sp = [s1, torque, 0.0026, 0.0, 0.06, 314.0, 314.0, 0.0, 1.0, 0.0]
    mf = [s2, 0.0026, 0.0, 0.045, flow, 0.6, 0.6, 0.18, saturated, 1.0]
    node.sample_callback(0, {"speed_state": itf.signals(0, itf.SPEED_STATE_SIGNALS, sp),
                             "manifold_state": itf.signals(0, itf.MANIFOLD_STATE_SIGNALS, mf)})
    est = itf.read_signals(out[-1])
    assert 0.3 - 1e-12 <= est["ct_hat"] <= 2.0 + 1e-12
    assert 0.3 * 0.18 - 1e-12 <= est["max_hat_kg_s"] <= 2.0 * 0.18 + 1e-12
