"""Offline closed-loop simulator: the graph's node cores wired together without ROS.

Per sample k, as the lock-step graph does:

1. the plant's sample k (true state, noisy sensors) at ``t_k = k*h``;
2. every other node's core, in the order of
   :func:`throttle_core.registry.run_order`, with the outputs of sample k as
   its inputs and the previous sample's for its lagged inputs (the adaptation
   estimates of sample k are used from sample k+1);
3. the plant integrates ``[t_k, t_k+1]`` with the command its throttle driver
   lets through.

It runs the very cores the nodes wrap (:mod:`throttle_core.processors`), so
the lock-step graph reproduces it to the last bit.  With ``n`` draws it runs
them on numpy arrays, one entry per draw, with per-draw plant truth: a
Monte-Carlo batch is one run.

The result is a :class:`Run`: ``run[topic][signal]`` arrays of shape ``(K,)``
(one engine) or ``(K, n)``, named as the topics are, the same structure the
bag reader gives (:func:`throttle_bags.reader.aligned`).
"""

from __future__ import annotations

import numpy as np

from . import registry
from .config import Scenario, load_maps, load_scenario
from .plant import samples_in
from .processors import EnginePlantCore, core_class

__all__ = ["Run", "Scenario", "load_scenario", "simulate"]


class Run(dict):
    """``{topic: {signal: array}}`` of a run, with ``t`` [s] (K,) and the scenario."""

    def __init__(self, t, topics: dict, scenario: Scenario | None = None):
        super().__init__(topics)
        self.t = np.asarray(t, dtype=float)
        self.scenario = scenario

    def signal(self, topic: str, name: str) -> np.ndarray:
        """One signal (NaN where the run does not have it)."""
        values = self.get(topic, {}).get(name)
        if values is None:
            return np.full(self.t.shape, np.nan)
        return values

    @property
    def speed(self) -> np.ndarray:
        """True engine speed [rad/s]."""
        return self.signal("engine/ground_truth", "speed_rad_s")

    @property
    def speed_des(self) -> np.ndarray:
        """The reference the controller was asked to follow [rad/s]."""
        return self.signal("speed_reference", "speed_rad_s")

    def draw(self, i: int) -> "Run":
        """Draw ``i`` of a batch as a one-engine run."""
        topics = {
            t: {s: v[:, i] if v.ndim == 2 else v for s, v in sig.items()} for t, sig in self.items()
        }
        return Run(self.t, topics, self.scenario)


def _wanted(record):
    if record is None:
        return None
    out: dict = {}
    for item in record:
        topic, _, signal = item.rpartition(":") if ":" in item else (item, "", "")
        out.setdefault(topic, set())
        if signal:
            out[topic].add(signal)
    return out


def simulate(
    scenario: Scenario,
    *,
    controller: str | None = None,
    n: int | None = None,
    truth: dict | None = None,
    seeds=None,
    duration: float | None = None,
    record=None,
    configure=None,
) -> Run:
    """Run the closed loop offline.

    Parameters
    ----------
    scenario : Scenario (``load_scenario``)
    controller : 'sliding' or 'pi'; default the scenario's ``analysis.controller``
    n : None (one engine, Python floats, what the graph computes) or the number of draws
    truth : dict of (n,) arrays, optional
        Per-draw plant truth: ``ct``, ``max_flow``, ``inertia``, ``fuel_delay``,
        ``delay_cycles``, ``load``, ``noise_speed`` (rad/s).
    seeds : noise seeds, one per draw (default ``seed, seed+1, ...``)
    duration : float, s; default the scenario's
    record : topics (``"engine/ground_truth"``) or signals
        (``"engine/ground_truth:speed_rad_s"``) to keep; default all
    configure : callable(cores), optional; adjusts the cores before the run
        (a batch's per-draw gains)
    """
    p = scenario.params
    controller = controller or scenario.controller
    h = scenario.sample_period
    h_ns = int(round(h * 1e9))
    steps = samples_in(scenario.duration if duration is None else duration, h)
    names = registry.node_names(controller, roles=registry.PATH_ROLES)
    order = registry.run_order(names)
    maps = load_maps(p["engine_plant"])
    plant = EnginePlantCore(p["engine_plant"], n, maps, truth=truth, seeds=seeds)
    cores = {
        name: core_class(name)(
            p[name], n, maps if p[name].get("maps_file") == p["engine_plant"]["maps_file"] else None
        )
        for name in order
    }
    for core in cores.values():
        if hasattr(core, "activate"):
            core.activate()
    if configure is not None:
        configure(cores)
    wanted = _wanted(record)
    rows: dict = {}
    lagged: dict = {}
    plant.start(0)
    for k in range(steps):
        stamp = k * h_ns
        outs, _action = plant.sample(k * h)
        for name in order:
            spec = registry.NODES[name]
            core = cores[name]
            inputs = {t: outs[t] for t in spec.input_topics() if t in outs}
            for t in spec.input_topics("lagged"):
                inputs[t] = lagged.get(t) or core.lagged_initials()[t]
            outs.update(core.step(stamp, inputs))
        for topic, values in outs.items():
            if wanted is not None and topic not in wanted:
                continue
            keep = rows.setdefault(topic, {})
            for signal, value in values.items():
                if signal.startswith("preview_") or (
                    wanted and wanted[topic] and signal not in wanted[topic]
                ):
                    continue
                keep.setdefault(signal, []).append(value)
        lagged = {t: outs[t] for t in ("adaptation/estimates",) if t in outs}
        command = outs["throttle/command"]["plate_rad"]
        if n is None:
            plant.offer(stamp, command, stamp)
            plant.advance(stamp)
        else:
            plant.advance(stamp, command)
    topics = {t: {s: _stack(v, n, steps) for s, v in sig.items()} for t, sig in rows.items()}
    return Run(np.arange(steps) * h, topics, scenario)


def _stack(values: list, n, steps) -> np.ndarray:
    if n is None:
        return np.asarray(values, dtype=float)
    out = np.empty((steps, n))
    for k, v in enumerate(values):
        out[k] = v
    return out
