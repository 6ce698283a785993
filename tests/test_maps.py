"""Engine maps: inversions, validation at load, and a plausible operating point."""

import math

import numpy as np
import pytest
import yaml

from throttle_core import ops
from throttle_core.config import default_maps_file
from throttle_core.maps import EngineMaps, MapError
from throttle_core.plant import EnginePlant
from throttle_core.units import rpm_to_rad_s


@pytest.fixture(scope="module")
def maps():
    """The packaged maps, evaluated on the vector backend (arrays of any shape)."""
    return EngineMaps.from_file(default_maps_file()).on(ops.vector(1))


@pytest.fixture()
def raw():
    return yaml.safe_load(default_maps_file().read_text())


@pytest.mark.parametrize("rpm", [800.0, 2000.0, 3000.0, 4500.0, 6000.0])
def test_torque_inverse_reapplied_gives_input(maps, rpm):
    """T'_net(w, T'_net^-1(w, T)) = T over the achievable range at each speed."""
    w = rpm_to_rad_s(rpm)
    lo, hi = maps.torque(w, maps.mass_grid[0]), maps.torque(w, maps.mass_grid[-1])
    torques = np.linspace(lo, hi, 57)
    back = maps.torque(np.full_like(torques, w), maps.mass_for_torque(w, torques))
    np.testing.assert_allclose(back, torques, rtol=0, atol=1e-9)


def test_flow_and_tc_inverses_reapplied(maps):
    """mdot_ao and TC inverses re-applied give back their inputs."""
    w = rpm_to_rad_s(3000.0)
    flows = np.linspace(
        maps.flow_out(w, maps.mass_grid[0]), maps.flow_out(w, maps.mass_grid[-1]), 31
    )
    np.testing.assert_allclose(maps.flow_out(w, maps.mass_for_flow(w, flows)), flows, atol=1e-12)
    tc = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(maps.tc(maps.tc_inverse(tc)), tc, atol=1e-12)


def test_inverse_saturates_outside_the_map(maps):
    """A torque beyond wide-open throttle maps to the top of the air-mass grid, not beyond."""
    w = rpm_to_rad_s(3000.0)
    assert maps.mass_for_torque(w, 1e4) == pytest.approx(maps.mass_grid[-1])
    assert maps.mass_for_torque(w, -1e4) == pytest.approx(maps.mass_grid[0])


@pytest.mark.parametrize("rpm", [2000.0, 3000.0])
def test_steady_state_at_paper_load_is_plausible(maps, rpm):
    """At 67.7 N m the equilibrium is a part-load point and dw/dt = dm_a/dt = 0 there.

    Expected ranges: part-load SI operation at 67.7 N m (about 30 % of this
    engine's full-load torque) sits at 0.35-0.6 bar manifold pressure, with
    speed-density air flow ``eta_v*V_d*w*P_m/(4*pi*R*T)`` of 20-60 g/s (3.8 L,
    eta_v about 0.8: 3000 rpm, 0.48 bar gives 45 g/s), and a plate angle
    between 15 and 50 degrees for a 0.18 kg/s throttle body.
    """
    plant = EnginePlant(maps.maps, fuel_delay=0.01, delay_cycles=1.0)
    w = rpm_to_rad_s(rpm)
    plant.reset(w)
    truth = plant.truth()
    assert 0.35e5 < truth["pressure_pa"] < 0.6e5
    assert 0.020 < truth["flow_out_kg_s"] < 0.060
    assert 15.0 < math.degrees(truth["plate_rad"]) < 50.0
    dx = plant.dynamics(
        0.0, (plant.speed, plant.mass), (plant.plate, truth["torque_delayed_nm"], truth["load_nm"])
    )
    # dw/dt in rad/s^2 against 193 rad/s^2 of load alone; dm/dt against 45 g/s of flow
    assert abs(dx[0]) < 1e-6 * 67.7 / 0.35
    assert abs(dx[1]) < 1e-3 * truth["flow_out_kg_s"]


def test_rejects_non_monotonic_torque_table(raw):
    """A torque row that falls with air mass is rejected, naming the speed."""
    raw["net_torque_nm"][5][10] = raw["net_torque_nm"][5][9] - 1.0
    with pytest.raises(MapError, match="not strictly increasing in air mass at speed"):
        EngineMaps.from_dict(raw)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d.pop("cylinder_flow_kg_s"), "no 'cylinder_flow_kg_s'"),
        (lambda d: d["speed_grid_rad_s"].reverse(), "strictly increasing"),
        (lambda d: d["tc_value"].__setitem__(3, float("nan")), "not finite"),
        (lambda d: d.__setitem__("net_torque_nm", [[1.0, 2.0]]), "shape"),
        (lambda d: d.__setitem__("pri_value", sorted(d["pri_value"])), "strictly decreasing"),
        (lambda d: d.__setitem__("manifold_volume_m3", -1.0), "positive"),
        (lambda d: d.__setitem__("mass_grid_kg", "many"), "not numeric"),
    ],
)
def test_rejects_malformed_maps(raw, mutate, message):
    """Missing, unordered, non-finite, mis-shaped or negative entries each give a clear error."""
    mutate(raw)
    with pytest.raises(MapError, match=message):
        EngineMaps.from_dict(raw)


def test_rejects_missing_and_invalid_files(tmp_path):
    """A missing, binary or truncated file is a MapError with the path, not a traceback."""
    with pytest.raises(MapError, match="cannot read"):
        EngineMaps.from_file(tmp_path / "none.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("speed_grid_rad_s: [1, 2\n")
    with pytest.raises(MapError, match="not valid YAML"):
        EngineMaps.from_file(bad)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(MapError, match="not a text file"):
        EngineMaps.from_file(binary)
    truncated = tmp_path / "truncated.yaml"
    truncated.write_text(default_maps_file().read_text()[:5000])
    with pytest.raises(MapError, match=str(truncated)):
        EngineMaps.from_file(truncated)


def test_every_problem_is_one_line(raw):
    """A map with three problems reports all three, one line each, so one fix cycle suffices."""
    raw["tc_value"][3] = float("nan")
    raw["pri_value"] = sorted(raw["pri_value"])
    raw["manifold_volume_m3"] = -1.0
    with pytest.raises(MapError) as info:
        EngineMaps.from_dict(raw)
    lines = str(info.value).splitlines()
    assert len(lines) == 3
    assert any("tc_value" in ln for ln in lines) and any("pri_value" in ln for ln in lines)
    assert any("manifold_volume_m3" in ln for ln in lines)
