"""ROS-format parameter files, read without ROS, and the objects they configure.

The graph's nodes get their parameters from YAML files in the ROS format
(``/**/node_name: {ros__parameters: {...}}``, with ``/**`` for every node)
through ``--params-file``; the offline simulator reads the same files here,
so a scenario means the same run in both.  Node keys are written ``/**/name``
because ROS matches a key against the node's fully qualified name: a bare
``name`` would not reach a node started under a namespace.  Later files override earlier ones (as
repeated ``--params-file`` arguments do).  Nested mappings are flattened to
dotted names, as ROS does.

The ``build_*`` functions turn one node's validated parameters into the core
object(s) it wraps; the nodes and the simulator both call them.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import yaml

from . import reference as ref
from .actuator import StepperThrottle
from .adaptation import CtAdaptation, MaxAdaptation
from .baseline import PISpeedController
from .maps import EngineMaps
from .parameters import ParameterError
from .plant import EnginePlant, LoadProfile
from .schemas import SCHEMAS
from .sensors import FirstOrderFilter
from .surfaces import ManifoldMassSurface, SpeedSurface
from .units import deg_to_rad, rpm_to_rad_s

#: Environment variable naming the folder of the packaged configuration.
CONFIG_ENV = "THROTTLE_CONFIG_DIR"


def config_dir() -> Path:
    """Folder holding ``defaults.yaml``, ``scenarios/`` and ``engine_maps/``.

    ``$THROTTLE_CONFIG_DIR`` if set; otherwise the workspace's ``config/``
    (source checkout), otherwise the installed ``share/throttle_bringup/config``.
    """
    env = os.environ.get(CONFIG_ENV)
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "config" / "defaults.yaml").is_file():
            return parent / "config"
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory("throttle_bringup")) / "config"
    except Exception:  # noqa: BLE001 - no ament index: not installed
        raise FileNotFoundError("no throttle configuration found; set THROTTLE_CONFIG_DIR") from None


def default_maps_file() -> Path:
    return config_dir() / "engine_maps" / "v6_3800.yaml"


def resolve_path(name: str) -> Path:
    """A config-relative or absolute path; empty means the default maps file."""
    if not name:
        return default_maps_file()
    path = Path(name)
    return path if path.is_absolute() else config_dir() / path


def _flatten(prefix, mapping, out):
    for key, value in mapping.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict):
            _flatten(name, value, out)
        else:
            out[name] = value


def read_param_files(*paths) -> dict:
    """Merge ROS parameter files: ``{node_name: {dotted_name: value}}``, ``/**`` kept as is."""
    merged: dict = {}
    for path in paths:
        path = Path(path)
        try:
            data = yaml.safe_load(path.read_text())
        except OSError as exc:
            raise ParameterError(f"cannot read parameter file '{path}': {exc.strerror}") from None
        except yaml.YAMLError as exc:
            raise ParameterError(f"parameter file '{path}' is not valid YAML: {exc}") from None
        if not isinstance(data, dict):
            raise ParameterError(f"parameter file '{path}' must map node names to sections")
        for node, section in data.items():
            if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
                raise ParameterError(f"{path}: section '{node}' has no 'ros__parameters' mapping")
            flat: dict = {}
            _flatten("", section["ros__parameters"], flat)
            merged.setdefault(node if node == "/**" else str(node).rsplit("/", 1)[-1], {}).update(flat)
    return merged


def node_params(files: dict, node: str) -> dict:
    """Validated parameters of ``node``: defaults, then ``/**`` (where declared), then its section."""
    schema = SCHEMAS[node]
    names = {p.name for p in schema.params}
    values = {k: v for k, v in files.get("/**", {}).items() if k in names}
    values.update(files.get(node, {}))
    return schema.validate(values)


def scenario_files(scenario) -> list:
    """``[defaults.yaml, scenario]``: a scenario file names only what it changes."""
    path = Path(scenario)
    if not path.is_file():
        candidate = config_dir() / "scenarios" / (path.name if path.suffix else f"{path.name}.yaml")
        if not candidate.is_file():
            raise FileNotFoundError(f"no scenario '{scenario}' (looked in {candidate.parent.name}/)")
        path = candidate
    return [config_dir() / "defaults.yaml", path]


# ----------------------------------------------------------------- builders
def load_maps(params) -> EngineMaps:
    return EngineMaps.from_file(resolve_path(params["maps_file"]))


def build_plant(p, maps, n=1, overrides=None) -> EnginePlant:
    """The plant of ``engine_plant`` parameters; ``overrides`` replaces truth values per draw."""
    o = overrides or {}
    load = LoadProfile(torque=o.get("load", p["load.torque_nm"]),
                       step_times=tuple(p["load.step_times_s"]),
                       step_torques=tuple(p["load.step_torques_nm"]),
                       speed_coefficient=p["load.speed_coefficient_nm_s_rad"],
                       speed_ref=rpm_to_rad_s(p["load.speed_ref_rpm"]))
    return EnginePlant(maps, ct=o.get("ct", p["plant.ct"]), max_flow=o.get("max_flow", p["plant.max_kg_s"]),
                       inertia=o.get("inertia", p["plant.inertia_kg_m2"]),
                       fuel_delay=o.get("fuel_delay", p["plant.fuel_delay_s"]),
                       delay_cycles=o.get("delay_cycles", p["plant.delay_cycles"]),
                       temperature=p["plant.temperature_k"], load=load,
                       sample_period=p["sample_period_s"], substeps=p["substeps"],
                       plate_rate=deg_to_rad(p["plant.plate_rate_deg_s"]), n=n)


def noise_sigmas(p, overrides=None) -> dict:
    o = overrides or {}
    return {"speed": o.get("noise_speed", rpm_to_rad_s(p["noise.speed_rpm"])),
            "pressure": p["noise.pressure_pa"], "temperature": p["noise.temperature_k"],
            "flow_in": p["noise.flow_kg_s"]}


def build_reference(p) -> ref.Reference:
    profile = p["profile"]
    if profile == "sine":
        return ref.Sine(rpm_to_rad_s(p["mean_rpm"]), rpm_to_rad_s(p["amplitude_rpm"]),
                        p["frequency_hz"], p["ramp_in_s"])
    if profile == "step":
        return ref.SmoothStep(rpm_to_rad_s(p["step.initial_rpm"]), rpm_to_rad_s(p["step.final_rpm"]),
                              p["step.time_s"], p["step.duration_s"])
    if profile == "table":
        try:
            return ref.Table(p["table.times_s"], rpm_to_rad_s(np.asarray(p["table.speeds_rpm"])))
        except ValueError as exc:
            raise ParameterError(f"speed_reference: {exc}") from None
    return ref.Constant(rpm_to_rad_s(p["mean_rpm"]))


def preview_offsets(p) -> np.ndarray:
    """Offsets [s] of the published preview: every sample period up to the horizon."""
    h = p["sample_period_s"]
    count = int(math.floor(p["preview_horizon_s"] / h + 1e-9)) + 1
    return np.arange(count) * h


def build_speed_filter(p) -> FirstOrderFilter:
    return FirstOrderFilter(p["speed_filter_time_constant_s"], p["sample_period_s"])


def build_speed_surface(p, maps) -> SpeedSurface:
    return SpeedSurface(maps, lambda1=p["lambda1"], inertia=p["model.inertia_kg_m2"],
                        load_torque=p["model.load_torque_nm"], sample_period=p["sample_period_s"],
                        advance=p["time_advance.mode"], fuel_delay=p["time_advance.fuel_delay_s"],
                        delay_cycles=p["time_advance.delay_cycles"],
                        extra_advance=p["time_advance.extra_s"],
                        filter_time_constant=p["speed_filter_time_constant_s"],
                        filter_reference=p["filter_reference"])


def build_manifold_surface(p, maps) -> ManifoldMassSurface:
    return ManifoldMassSurface(maps, lambda2=p["lambda2"],
                               filter_time_constant=p["mass_filter_time_constant_s"],
                               sample_period=p["sample_period_s"], form=p["form"],
                               pri_floor=p["pri_floor"])


def build_stepper(p, n=1) -> StepperThrottle:
    return StepperThrottle(step=deg_to_rad(p["stepper.step_deg"]),
                           max_rate=deg_to_rad(p["stepper.max_rate_deg_s"]),
                           sample_period=p["sample_period_s"],
                           angle_range=(deg_to_rad(p["stepper.min_deg"]), deg_to_rad(p["stepper.max_deg"])),
                           safe_angle=deg_to_rad(p["safe_angle_deg"]), n=n)


def build_adaptation(p, n=1):
    ct = CtAdaptation(law=p["ct.law"], gain=p["ct.gain"], nominal=p["model.ct"],
                      min_ratio=p["ct.min_ratio"], max_ratio=p["ct.max_ratio"],
                      sample_period=p["sample_period_s"], inertia=p["model.inertia_kg_m2"],
                      load_torque=p["model.load_torque_nm"], n=n)
    mx = MaxAdaptation(law=p["max.law"], gain=p["max.gain"], nominal=p["model.max_kg_s"],
                       min_ratio=p["max.min_ratio"], max_ratio=p["max.max_ratio"],
                       sample_period=p["sample_period_s"],
                       average_time_constant=p["max.average_time_constant_s"], n=n)
    return ct, mx


def build_pi(p, maps, angle_range, n=1) -> PISpeedController:
    # deg per rpm -> rad per rad/s: (pi/180) / (pi/30) = 1/6
    return PISpeedController(maps, kp=p["kp_deg_per_rpm"] / 6.0, ki=p["ki_deg_per_rpm_s"] / 6.0,
                             sample_period=p["sample_period_s"], feedforward=p["feedforward"],
                             load_torque=p["model.load_torque_nm"], max_flow=p["model.max_kg_s"],
                             temperature=p["temperature_k"], inertia=p["model.inertia_kg_m2"],
                             angle_range=angle_range, n=n)
