"""Offline closed-loop simulator: the graph's objects wired together without ROS.

It runs the same core objects, in the same order and with the same one-sample
timing as the lock-step node graph:

1. the plant's sample k (true state, noisy sensors) at ``t_k = k*h``;
2. the reference and its preview at ``t_k``;
3. filters -> speed surface (``Ct_hat`` of sample k-1) -> manifold surface
   (``MAX_hat`` of k-1) -> stepper, or the PI baseline -> stepper;
4. adaptation with sample k's ``S1``, ``S2`` (used from sample k+1 on);
5. the plant integrates ``[t_k, t_k+1]`` holding the plate command.

Every signal is an array over draws, so a Monte-Carlo batch is one run with
``n > 1`` and per-draw overrides of the plant's truth.  It is the reference the
graph's bags are checked against, and the fast path for batch work.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import config as cfg
from .plant import samples_in
from .sensors import SensorNoise, measure
from .units import rpm_to_rad_s

#: Signals recorded by default, each (K, n).
SIGNALS = ("speed", "speed_des", "accel_des", "speed_meas", "speed_filtered", "pressure",
           "air_mass", "air_mass_meas", "s1", "s2", "torque_des", "mass_des", "mass_des_filtered",
           "flow_in_des", "plate_des", "plate_cmd", "plate", "ct_hat", "max_hat", "advance",
           "torque_delayed", "load")


@dataclass
class Scenario:
    """A fully defined run: every node's validated parameters, plus its name."""

    name: str
    params: dict
    files: list = field(default_factory=list)

    @property
    def duration(self) -> float:
        return self.params["engine_plant"]["duration_s"]

    @property
    def sample_period(self) -> float:
        return self.params["engine_plant"]["sample_period_s"]

    @property
    def settle_time(self) -> float:
        return self.params["analysis"]["settle_time_s"]


def load_scenario(scenario, *extra_files, overrides: dict | None = None) -> Scenario:
    """Read ``defaults.yaml`` + the scenario (+ extra files), validate every node's section.

    ``overrides`` is ``{node: {name: value}}`` applied last (as a command-line
    parameter would be).
    """
    files = cfg.scenario_files(scenario) + [Path(f) for f in extra_files]
    raw = cfg.read_param_files(*files)
    for node, values in (overrides or {}).items():
        raw.setdefault(node, {}).update(values)
    unknown = set(raw) - set(cfg.SCHEMAS) - {"/**", "recorder"}
    if unknown:
        raise cfg.ParameterError(f"unknown node section(s) {sorted(unknown)} in {files[-1]}")
    params = {node: cfg.node_params(raw, node) for node in cfg.SCHEMAS}
    return Scenario(Path(files[1]).stem, params, [str(f) for f in files])


def simulate(scenario: Scenario, *, controller: str | None = None, n: int = 1,
             truth: dict | None = None, seeds=None, duration: float | None = None,
             record=SIGNALS, pi_gains: dict | None = None) -> dict:
    """Run the closed loop; return ``{'t': (K,), signal: (K, n), ...}`` in SI.

    Parameters
    ----------
    scenario : Scenario
    controller : 'sliding' or 'pi'; default: the scenario's ``analysis.controller``
    n : int; number of parallel draws
    truth : dict of (n,) arrays, optional
        Per-draw plant truth: ``ct``, ``max_flow``, ``inertia``, ``fuel_delay``,
        ``delay_cycles``, ``load``, ``noise_speed`` (rad/s).
    seeds : sequence of n ints, optional; default ``seed, seed+1, ...``
    duration : float, s; default the scenario's
    record : names of the signals to keep
    pi_gains : dict with (n,) arrays ``kp`` [rad per rad/s], ``ki`` [rad per rad], optional
        Per-draw PI gains (the baseline's tuning searches a grid in one batch).
    """
    p = scenario.params
    pp = p["engine_plant"]
    controller = controller or p["analysis"]["controller"]
    h = pp["sample_period_s"]
    steps = samples_in(scenario.duration if duration is None else duration, h)
    maps = cfg.load_maps(pp)
    plant = cfg.build_plant(pp, maps, n=n, overrides=truth)
    plant.reset(rpm_to_rad_s(pp["initial_speed_rpm"]))
    seeds = [pp["seed"] + i for i in range(n)] if seeds is None else list(seeds)
    noise = SensorNoise(cfg.noise_sigmas(pp, truth), seeds)
    reference = cfg.build_reference(p["speed_reference"])
    offsets = cfg.preview_offsets(p["speed_reference"])
    speed_filter = cfg.build_speed_filter(p["sensor_filters"])
    stepper = cfg.build_stepper(p["manifold_surface"], n=n)
    if controller == "sliding":
        speed_surface = cfg.build_speed_surface(p["speed_surface"], maps)
        manifold = cfg.build_manifold_surface(p["manifold_surface"], maps)
        ct_est, max_est = cfg.build_adaptation(p["adaptation"], n=n)
    elif controller == "pi":
        pi = cfg.build_pi(p["pi_controller"], maps, (stepper.min_angle, stepper.max_angle), n=n)
        if pi_gains:
            pi.kp, pi.ki = np.asarray(pi_gains["kp"], float), np.asarray(pi_gains["ki"], float)
    else:
        raise ValueError(f"controller must be 'sliding' or 'pi', got {controller!r}")

    out = {name: np.empty((steps, n)) for name in record}
    t_axis = np.arange(steps) * h
    nan = np.full(n, np.nan)
    for k in range(steps):
        t = t_axis[k]
        truth_k = plant.truth()
        meas = measure(truth_k, noise.sample(), pp["plant.temperature_k"])
        speed_des, accel_des = reference.sample(t)
        speed_f = speed_filter.update(meas["speed"])
        air_mass_meas = maps.air_mass(meas["pressure"], meas["temperature"])
        if k == 0:
            stepper.reset(meas["plate"])
            if controller == "pi":
                pi.reset(meas["plate"], speed_des, accel_des)
        row = {"speed": truth_k["speed"], "speed_des": speed_des, "accel_des": accel_des,
               "speed_meas": meas["speed"], "speed_filtered": speed_f,
               "pressure": truth_k["pressure"], "air_mass": truth_k["air_mass"],
               "air_mass_meas": air_mass_meas, "plate": truth_k["plate"],
               "torque_delayed": truth_k["torque_delayed"], "load": truth_k["load"]}
        if controller == "sliding":
            ct_hat, max_hat = ct_est.value, max_est.value
            sp = speed_surface.update(speed_f, speed_des, accel_des, ct_hat,
                                      (offsets, reference.preview(t, offsets)))
            mf = manifold.update(air_mass_meas, speed_f, meas["pressure"], sp["mass_des"], max_hat)
            plate_cmd = stepper.update(mf["plate_des"])
            hold = mf["saturated"]
            ct_est.update(sp["s1"], sp["torque_des"], hold)
            max_est.update(mf["s2"], mf["flow_in_des"], hold)
            row.update(s1=sp["s1"], s2=mf["s2"], torque_des=sp["torque_des"],
                       mass_des=sp["mass_des"], mass_des_filtered=mf["mass_des_filtered"],
                       flow_in_des=mf["flow_in_des"], plate_des=mf["plate_des"],
                       ct_hat=ct_hat, max_hat=max_hat, advance=sp["advance"])
        else:
            res = pi.update(speed_f, speed_des, accel_des)
            plate_cmd = stepper.update(res["plate_des"])
            row.update(s1=speed_f - speed_des, s2=nan, torque_des=nan, mass_des=nan,
                       mass_des_filtered=nan, flow_in_des=nan, plate_des=res["plate_des"],
                       ct_hat=nan, max_hat=nan, advance=nan)
        row["plate_cmd"] = plate_cmd
        for name in record:
            out[name][k] = row[name]
        plant.step(plate_cmd)
    out["t"] = t_axis
    return out

