"""Monte-Carlo campaign: chunking and executors do not change the results."""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from throttle_core.montecarlo import RANGES, campaign, draw, summary
from throttle_core.config import load_scenario
from throttle_core.simulator import simulate
from throttle_core.metrics import tracking_error

SCENARIO = "model_experiment_adapt_modified"
DURATION = 6.0  # past the scenario's 5 s settling time


def test_draws_lie_in_their_ranges():
    d = draw(5000, seed=3)
    lo, hi = RANGES["ct"]
    assert lo <= d.truth["ct"].min() and d.truth["ct"].max() <= hi
    assert np.all((d.truth["max_flow"] >= 0.09) & (d.truth["max_flow"] <= 0.27))
    assert len(set(d.seeds.tolist())) == 5000


def test_campaign_same_in_process_chunked_and_pooled():
    """One chunk, three chunks in this process, and a process pool give identical results."""
    draws = draw(12, seed=11)
    whole = campaign(SCENARIO, draws, chunk=12, duration=DURATION)
    chunked = campaign(SCENARIO, draws, chunk=5, duration=DURATION)
    with ProcessPoolExecutor(2) as pool:
        pooled = campaign(SCENARIO, draws, chunk=4, duration=DURATION, executor=pool)
    for other in (chunked, pooled):
        np.testing.assert_array_equal(whole["rms_rpm"], other["rms_rpm"])
        np.testing.assert_array_equal(whole["peak_rpm"], other["peak_rpm"])


def test_campaign_draw_equals_a_single_run():
    """Draw i of the campaign equals a scalar run of the simulator with draw i's truth and seed.

    Equal to 1e-12: the signals are identical, but numpy's pairwise sum runs in
    another order over a (K, 3) batch than over (K, 1), which moves the RMS by an ulp.
    """
    draws = draw(3, seed=5)
    result = campaign(SCENARIO, draws, chunk=3, duration=DURATION)
    i = 1
    scenario = load_scenario(SCENARIO)
    out = simulate(
        scenario,
        n=1,
        truth={k: v[i : i + 1] for k, v in draws.truth.items()},
        seeds=draws.seeds[i : i + 1],
        duration=DURATION,
    )
    err = tracking_error(out.t, out.speed, out.speed_des, scenario.settle_time)
    assert result["rms_rpm"][i] == pytest.approx(err["rms_rpm"][0], rel=1e-12)


def test_campaign_on_a_local_dask_cluster_matches():
    """The same draws on a local Dask cluster (Client.get_executor) give the same numbers."""
    distributed = pytest.importorskip("distributed")
    draws = draw(6, seed=13)
    local = campaign(SCENARIO, draws, chunk=3, duration=DURATION)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = campaign(
            SCENARIO, draws, chunk=3, duration=DURATION, executor=client.get_executor()
        )
    np.testing.assert_array_equal(local["rms_rpm"], remote["rms_rpm"])
    np.testing.assert_array_equal(local["peak_rpm"], remote["peak_rpm"])


def test_summary_counts_the_fraction_within_limit():
    result = {
        "rms_rpm": np.array([1.0, 2.0, 3.0, 4.0]),
        "peak_rpm": np.array([5.0, 25.0, 10.0, np.nan]),
    }
    s = summary(result, limit_rpm=20.0)
    assert s["within_limit"] == 0.5 and s["draws"] == 4
    assert s["peak_rpm"]["max"] == 25.0
