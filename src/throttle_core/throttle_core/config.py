"""ROS-format parameter files, read without ROS: checking them, and scenarios built on them.

The graph's nodes get their parameters from YAML files in the ROS format
(``/**/node_name: {ros__parameters: {...}}``, ``/**`` for every node) through
``--params-file``; the offline simulator reads the same files here, so a
scenario means the same run in both.  Node keys are written ``/**/name``
because ROS matches a key against the node's fully qualified name: a bare
``name`` would not reach a node started under a namespace.  Later files
override earlier ones (as repeated ``--params-file`` arguments do).  Nested
mappings are flattened to dotted names, as ROS does.

:func:`check_param_files` is the one check of a set of files, used by the
runner and the offline loader (``strict``: every section must be one of ours)
and by every node at start, however it was started (``ros2 run``, ``ros2
launch``, the runner): a section, key or value it cannot use stops it with one
line naming the key.  A node sharing a vehicle-wide file with other packages'
nodes ignores their sections, unless a name is so close to one of ours that it
is surely a misspelling.

The configuration folder (``defaults.yaml``, ``scenarios/``,
``engine_maps/``) is installed to ``share/throttle_core/config``.
"""

from __future__ import annotations

import difflib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from .maps import EngineMaps
from .parameters import ParameterError
from .registry import SCHEMAS

#: Environment variable naming the folder of the configuration.
CONFIG_ENV = "THROTTLE_CONFIG_DIR"
#: Parameters every rclpy node declares itself (allowed in every section).
ROS_PARAMETERS = ("use_sim_time", "start_type_description_service")
#: Prefixes of parameters rclpy declares for QoS overrides.
ROS_PREFIXES = ("qos_overrides.",)


def config_dir() -> Path:
    """Folder holding ``defaults.yaml``, ``scenarios/`` and ``engine_maps/``.

    ``$THROTTLE_CONFIG_DIR`` if set; otherwise the workspace's ``config/``
    (a source checkout), otherwise the installed ``share/throttle_core/config``.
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
    except ImportError:
        raise FileNotFoundError(
            "no throttle configuration found; set THROTTLE_CONFIG_DIR"
        ) from None
    return Path(get_package_share_directory("throttle_core")) / "config"


def default_maps_file() -> Path:
    """The packaged 3.8 L V6 maps."""
    return config_dir() / "engine_maps" / "v6_3800.yaml"


def resolve_path(name: str) -> Path:
    """A config-relative or absolute path; empty means the default maps file."""
    if not name:
        return default_maps_file()
    path = Path(name)
    return path if path.is_absolute() else config_dir() / path


def load_maps(params: dict) -> EngineMaps:
    """The engine maps a node's ``maps_file`` names (validated)."""
    return EngineMaps.from_file(resolve_path(params["maps_file"]))


def _flatten(prefix, mapping, out):
    for key, value in mapping.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict):
            _flatten(name, value, out)
        else:
            out[name] = value


def section_node(key: str) -> str:
    """The node a section key addresses: ``'/**'`` for every node, else its last name."""
    key = str(key)
    return "/**" if key in ("/**", "**") else key.rstrip("/").rsplit("/", 1)[-1]


def read_param_files(*paths) -> dict:
    """Merge ROS parameter files: ``{node_name or '/**': {dotted_name: value}}``."""
    merged: dict = {}
    for path in paths:
        path = Path(path)
        try:
            data = yaml.safe_load(path.read_text())
        except OSError as exc:
            raise ParameterError(f"cannot read parameter file '{path}': {exc.strerror}") from None
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            raise ParameterError(f"parameter file '{path}' is not valid YAML: {exc}") from None
        if data is None:
            continue
        if not isinstance(data, dict):
            raise ParameterError(f"parameter file '{path}' must map node names to sections")
        for key, section in data.items():
            if not isinstance(section, dict) or not isinstance(
                section.get("ros__parameters"), dict
            ):
                raise ParameterError(f"{path}: section '{key}' has no 'ros__parameters' mapping")
            extra = sorted(set(section) - {"ros__parameters"})
            if extra:
                raise ParameterError(
                    f"{path}: section '{key}' has '{extra[0]}' beside 'ros__parameters'"
                )
            flat: dict = {}
            _flatten("", section["ros__parameters"], flat)
            merged.setdefault(section_node(key), {}).update(flat)
    return merged


def _close(name: str, known) -> str | None:
    match = difflib.get_close_matches(name, list(known), n=1, cutoff=0.8)
    return match[0] if match else None


def _ros_key(name: str) -> bool:
    return name in ROS_PARAMETERS or name.startswith(ROS_PREFIXES)


def check_param_files(raw: dict, nodes=None, strict: bool = False) -> None:
    """Check merged parameter files for the nodes ``nodes`` (all of ours if None).

    Unknown sections, unknown keys (in a node's own section, or in ``/**``
    where no node of ours declares them) and invalid values raise
    :class:`ParameterError` naming the first.  Not ``strict`` (a node at start),
    sections and ``/**`` keys that belong to other packages are ignored unless
    a name is a near miss of one of ours.
    """
    nodes = list(SCHEMAS) if nodes is None else list(nodes)
    all_params = {p.name for schema in SCHEMAS.values() for p in schema.params}
    for section, values in raw.items():
        if section == "/**":
            for key in values:
                if key in all_params or _ros_key(key):
                    continue
                near = _close(key, all_params)
                if strict or near:
                    hint = f" (did you mean '{near}'?)" if near else ""
                    raise ParameterError(f"/**: unknown parameter '{key}'{hint}")
            continue
        if section not in SCHEMAS:
            near = _close(section, SCHEMAS)
            if strict or near:
                hint = f" (did you mean '{near}'?)" if near else ""
                raise ParameterError(f"unknown node section '{section}'{hint}")
    for node in nodes:
        node_values(raw, node)


def node_values(raw: dict, node: str) -> dict:
    """Validated parameters of ``node``: defaults, then ``/**`` (where declared), its section."""
    schema = SCHEMAS[node]
    names = {p.name for p in schema.params}
    values = {k: v for k, v in raw.get("/**", {}).items() if k in names}
    own = {k: v for k, v in raw.get(node, {}).items() if not _ros_key(k)}
    for key in own:
        if key not in names:
            near = _close(key, names)
            hint = f" (did you mean '{near}'?)" if near else ""
            raise ParameterError(f"{node}: unknown parameter '{key}'{hint}")
    values.update(own)
    return schema.validate(values)


def scenario_files(scenario) -> list:
    """``[defaults.yaml, (base,) scenario]``: a scenario file names only what it changes.

    A scenario whose ``analysis.base`` names a file of ``scenarios/base/``
    (the test-stand engine, say) builds on it: the base's parameters come
    between the defaults and the scenario's own, so the facts several
    scenarios share live in one file.  The list is what a launch file hands
    every node as ``--params-file``.
    """
    path = Path(scenario)
    if not path.is_file():
        candidate = config_dir() / "scenarios" / (path.name if path.suffix else f"{path.name}.yaml")
        if not candidate.is_file():
            raise FileNotFoundError(f"no scenario '{scenario}' (looked in {candidate.parent}/)")
        path = candidate
    files = [config_dir() / "defaults.yaml", path]
    try:
        analysis = (yaml.safe_load(path.read_text()) or {}).get("/**/analysis", {})
    except (OSError, yaml.YAMLError, AttributeError):
        return files  # the strict check of the file reports what is wrong with it
    section = analysis.get("ros__parameters") if isinstance(analysis, dict) else None
    base = (section or {}).get("base", "")
    if base:
        base_path = config_dir() / "scenarios" / "base" / f"{Path(str(base)).stem}.yaml"
        if not base_path.is_file():
            raise FileNotFoundError(f"scenario {path.name}: no base '{base}' ({base_path})")
        files.insert(1, base_path)
    return files


@dataclass
class Scenario:
    """A fully defined run: every section's validated parameters, plus its name and files."""

    name: str
    params: dict
    files: list = field(default_factory=list)
    use_sim_time: bool = True

    @property
    def duration(self) -> float:
        """Simulated run length [s]."""
        return self.params["engine_plant"]["duration_s"]

    @property
    def sample_period(self) -> float:
        """The control period [s]."""
        return self.params["engine_plant"]["sample_period_s"]

    @property
    def settle_time(self) -> float:
        """Metrics ignore the run before this [s]."""
        return self.params["analysis"]["settle_time_s"]

    @property
    def controller(self) -> str:
        """The controller of the run ('sliding' or 'pi')."""
        return self.params["analysis"]["controller"]


#: Parameters several nodes must agree on (declared by each; set them in ``/**``).
AGREED = (
    "sample_period_s",
    "stepper.step_deg",
    "stepper.max_rate_deg_s",
    "stepper.min_deg",
    "stepper.max_deg",
    "safe_angle_deg",
    "watchdog.timeout_periods",
    "stamps.future_tolerance_periods",
    "maps_file",
    "model.ct",
    "model.max_kg_s",
    "ct.min_ratio",
    "ct.max_ratio",
    "max.min_ratio",
    "max.max_ratio",
)


def check_cross_node(params: dict) -> None:
    """Rules between nodes.

    * Shared facts agree: the stepper the throttle driver judges commands by
      is the actuators' stepper, the adaptation's bounds are those the
      surfaces check estimates against, one sample period (:data:`AGREED`).
    * The reference's preview covers the speed surface's advance
      ``fuel_delay + cycles*4*pi/w + extra``, longest at the lowest reference
      speed the surface follows; beyond the preview the surface would fall
      back to eq (22).
    """
    for name in AGREED:
        values = {node: p[name] for node, p in params.items() if name in p}
        if len(set(map(repr, values.values()))) > 1:
            raise ParameterError(
                f"{name} differs between nodes ({values}): it is one fact, set "
                "it once in the /** section"
            )
    sp, ref = params["speed_surface"], params["speed_reference"]
    if sp["time_advance.mode"] != "preview":
        return
    w_min = max(sp["reference.min_speed_rpm"], 1.0) * math.pi / 30.0
    advance = (
        sp["time_advance.fuel_delay_s"]
        + sp["time_advance.delay_cycles"] * 4.0 * math.pi / w_min
        + sp["time_advance.extra_s"]
    )
    if ref["preview_horizon_s"] + 1e-9 < min(advance, 0.3 + sp["time_advance.extra_s"]):
        raise ParameterError(
            f"speed_reference: preview_horizon_s {ref['preview_horizon_s']} does not cover the "
            "speed "
            f"surface's advance of {advance:.3f} s at reference.min_speed_rpm "
            f"{sp['reference.min_speed_rpm']:g}"
        )


def merge_overrides(*overrides) -> dict:
    """``{section: {name: value}}`` overrides in one, later ones added to earlier ones section
    by section (a new dict: none of the arguments changes)."""
    out: dict = {}
    for each in overrides:
        for node, values in (each or {}).items():
            out.setdefault(node, {}).update(values)
    return out


def load_scenario(
    scenario, *extra_files, overrides: dict | None = None, check_maps: bool = True
) -> Scenario:
    """Read ``defaults.yaml`` + the scenario (+ extra files) strictly; validate every section.

    ``overrides`` is ``{section: {name: value}}`` applied last (as a
    command-line parameter would be).  The maps files the nodes name are
    loaded and validated too, so a broken map stops a run before any process
    starts.
    """
    own = scenario_files(scenario)
    files = own + [Path(f) for f in extra_files]
    raw = merge_overrides(read_param_files(*files), overrides)
    check_param_files(raw, strict=True)
    params = {node: node_values(raw, node) for node in SCHEMAS}
    check_cross_node(params)
    if check_maps:
        for name in {p["maps_file"] for p in params.values() if "maps_file" in p}:
            EngineMaps.from_file(resolve_path(name))
    sim_time = raw.get("/**", {}).get("use_sim_time", True)
    return Scenario(Path(own[-1]).stem, params, [str(f) for f in files], bool(sim_time))
