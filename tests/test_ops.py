"""The two numerical backends give the same numbers; the cores run on either.

Every core algorithm is written once against the primitives of a backend
(Python floats for the graph, numpy arrays for batches); these tests hold the
primitives, and then whole closed-loop runs, to agreement.
"""

import math

import numpy as np
import pytest

from throttle_core import ops
from throttle_core.config import default_maps_file, load_scenario
from throttle_core.maps import EngineMaps
from throttle_core.simulator import simulate

MAPS = EngineMaps.from_file(default_maps_file())
S, V = ops.SCALAR, ops.vector(1)
RNG = np.random.default_rng(4)


def _both(fn, *args):
    scalar = fn(S, *[float(a) for a in args])
    vector = fn(V, *[np.array([a], dtype=float) for a in args])
    return scalar, float(np.asarray(vector)[0])


@pytest.mark.parametrize("x", [-1.0, 0.0, 0.3, 0.5, 0.999, 1.0, 1.2])
def test_interp_agrees_inside_and_beyond_the_table(x):
    """TC^-1 on both backends: equal to 1e-15 rad inside, the edge values beyond."""
    table = MAPS.tc_inverse_table
    s, v = _both(lambda xp, x: xp.interp(x, table), x)
    assert s == pytest.approx(v, abs=1e-15)


def test_bilinear_and_inverse_agree_over_the_map():
    """300 random (speed, mass) points: T'_net and its inverse agree to 1e-12 relative."""
    speeds = RNG.uniform(20.0, 700.0, 300)
    masses = RNG.uniform(0.0, 0.007, 300)
    vec = MAPS.on(ops.vector(300))
    torque_v = vec.torque(speeds, masses)
    torque_s = [MAPS.on(S).torque(float(w), float(m)) for w, m in zip(speeds, masses)]
    np.testing.assert_allclose(torque_s, torque_v, rtol=1e-12, atol=1e-12)
    back_v = vec.mass_for_torque(speeds, torque_v)
    back_s = [MAPS.on(S).mass_for_torque(float(w), float(t)) for w, t in zip(speeds, torque_v)]
    np.testing.assert_allclose(back_s, back_v, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("a, b", [(1.0, 2.0), (2.0, 1.0), (math.nan, 1.0), (1.0, math.nan)])
def test_minimum_maximum_propagate_nan_like_numpy(a, b):
    """min/max of the scalar backend are numpy's: NaN in, NaN out."""
    for name in ("minimum", "maximum"):
        s = getattr(S, name)(a, b)
        v = float(getattr(V, name)(np.array([a]), np.array([b]))[0])
        assert (math.isnan(s) and math.isnan(v)) or s == v


@pytest.mark.parametrize("x, expected", [(2.5, 2), (3.5, 4), (-1.0, 0), (99.0, 87), (math.nan, 0)])
def test_quantize_rounds_half_to_even_and_clamps(x, expected):
    """Stepper quantisation: round half to even (2.5 -> 2, 3.5 -> 4), inside [0, 87] steps."""
    assert S.quantize(x, 87) == expected
    assert int(V.quantize(np.array([x]), 87)[0]) == expected


@pytest.mark.parametrize("scenario", ["model_experiment_3hz", "fig05_06_sim_adapt_original"])
def test_closed_loop_scalar_equals_vector(scenario):
    """A whole 2 s closed-loop run on Python floats equals the numpy run of one draw.

    Only np.interp's rounding differs from the scalar interpolation (about an
    ulp per call); through the loop it stays below 1e-9 of each signal's scale.
    """
    sc = load_scenario(scenario, overrides={"engine_plant": {"duration_s": 2.0}})
    scalar, vector = simulate(sc), simulate(sc, n=1)
    for topic, signal, scale in (
        ("engine/ground_truth", "speed_rad_s", 300.0),
        ("speed_surface/state", "s1_rad_s", 10.0),
        ("manifold_surface/state", "s2_kg", 1e-3),
        ("throttle/command", "plate_rad", 1.0),
        ("adaptation/estimates", "ct_hat", 1.0),
    ):
        np.testing.assert_allclose(
            scalar[topic][signal],
            vector[topic][signal][:, 0],
            rtol=0,
            atol=1e-9 * scale,
            err_msg=f"{topic} {signal}",
        )
