"""One place for each fact: the registry, the layering of the packages, defaults, lint."""

import ast
import importlib.util
import shutil
import subprocess
from pathlib import Path

import pytest

from throttle_core import registry
from throttle_core.config import load_scenario
from throttle_core.processors import check_outputs
from throttle_core.simulator import simulate

ROOT = Path(__file__).resolve().parents[1]
#: The packages, lowest first: a package may import only those before it.
LAYERS = ("throttle_core", "throttle_nodes", "throttle_bags", "throttle_bringup")


def _load_tool(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_run_order_follows_the_topics():
    """Filters and reference first, then the speed surface, the manifold surface, adaptation."""
    sliding = registry.run_order(registry.node_names("sliding"))
    assert sliding.index("sensor_filters") < sliding.index("speed_surface")
    assert sliding.index("speed_reference") < sliding.index("speed_surface")
    assert (
        sliding.index("speed_surface")
        < sliding.index("manifold_surface")
        < sliding.index("adaptation")
    )
    assert registry.run_order(registry.node_names("pi"))[-1] == "pi_controller"


def test_every_input_has_exactly_one_publisher_in_a_run():
    """In both controllers' graphs, every topic a node reads has one publisher node."""
    for controller in ("sliding", "pi"):
        names = registry.node_names(controller)
        for name in names:
            for topic in registry.NODES[name].input_topics():
                assert len(registry.publishers(topic, names)) == 1, (controller, name, topic)


@pytest.mark.parametrize("controller", ["sliding", "pi"])
def test_every_core_publishes_exactly_its_declared_signals(controller):
    """Each core's outputs, sample after sample, hold the declared signals, no more, no less."""
    checked = set()

    def wrap(cores):
        for name, core in cores.items():
            step = core.step

            def checked_step(stamp, inputs, name=name, step=step):
                out = step(stamp, inputs)
                check_outputs(name, out)
                checked.add(name)
                return out

            core.step = checked_step

    sc = load_scenario("fig09_experiment_1hz", overrides={"engine_plant": {"duration_s": 0.5}})
    simulate(sc, controller=controller, configure=wrap)
    assert checked == set(registry.run_order(registry.node_names(controller)))


def test_check_outputs_refuses_a_missing_or_unknown_signal():
    """A renamed signal is an error, not a silently mislabelled bag."""
    good = dict.fromkeys(registry.TOPICS["adaptation/estimates"].signals, 1.0)
    check_outputs("adaptation", {"adaptation/estimates": good})
    with pytest.raises(ValueError, match="missing"):
        check_outputs("adaptation", {"adaptation/estimates": {"max_hat_kg_s": 1.0}})
    with pytest.raises(ValueError, match="unknown"):
        check_outputs("adaptation", {"adaptation/estimates": {**good, "ct_hat_typo": 1.0}})


def test_groupings():
    """control: the chain in one container; single: the plant too; isolated: one per node."""
    names = registry.node_names("sliding")
    control = dict(registry.process_groups("control", names))
    assert set(control["control"]) == {
        "sensor_filters",
        "speed_reference",
        "speed_surface",
        "manifold_surface",
        "adaptation",
    }
    assert control["engine_plant"] == ["engine_plant"] and control["recorder"] == ["recorder"]
    single = dict(registry.process_groups("single", names))
    assert "engine_plant" in single["graph"]
    assert all(len(m) == 1 for _, m in registry.process_groups("isolated", names))


def test_console_scripts_come_from_the_registry():
    """Every node of the registry has its executable in its package's setup.py entry points."""
    for spec in registry.NODES.values():
        text = (ROOT / "src" / spec.package / "setup.py").read_text()
        assert "NODES" in text, spec.package
        assert spec.module.startswith(spec.package + "."), spec.name


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    top, nested = [], []
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
            )
            bucket = top if node in tree.body else nested
            bucket.extend((n.split(".")[0], node.lineno) for n in names)
    return top, nested


def test_packages_layer_one_way():
    """core <- nodes <- bags <- bringup: no package imports one above it, at any depth.

    An import inside a function to dodge a loop is a loop all the same, so
    imports of our packages must be at module level.
    """
    for level, package in enumerate(LAYERS):
        for path in sorted((ROOT / "src" / package / package).rglob("*.py")):
            top, nested = _imports(path)
            for name, line in top + nested:
                if name in LAYERS:
                    assert LAYERS.index(name) <= level, f"{path.name}:{line} imports {name}"
            for name, line in nested:
                assert name not in LAYERS, f"{path.name}:{line}: import of {name} inside a function"


def test_package_xml_declares_what_the_code_imports():
    """Every ROS package a module imports is an exec_depend of its package.xml."""
    ros = {
        "rclpy",
        "sensor_msgs",
        "trajectory_msgs",
        "diagnostic_msgs",
        "rosgraph_msgs",
        "rcl_interfaces",
        "lifecycle_msgs",
        "builtin_interfaces",
        "launch",
        "launch_ros",
        *LAYERS,
    }
    for package in LAYERS:
        xml = (ROOT / "src" / package / "package.xml").read_text()
        for path in (ROOT / "src" / package).rglob("*.py"):
            if path.name == "setup.py":
                continue
            for name, _ in sum(_imports(path), []):
                if name in ros and name != package:
                    assert f"<exec_depend>{name}</exec_depend>" in xml, (package, path.name, name)


def test_defaults_yaml_is_generated_from_the_schemas():
    """config/defaults.yaml is exactly what tools/generate_defaults.py writes."""
    assert (ROOT / "config" / "defaults.yaml").read_text() == _load_tool(
        "generate_defaults"
    ).defaults_yaml()


def test_readme_topic_table_is_current():
    """The README's topic table is what tools/topic_table.py prints from the registry."""
    readme = (ROOT / "README.md").read_text()
    start = readme.index("<!-- topic-table -->") + len("<!-- topic-table -->")
    end = readme.index("<!-- /topic-table -->")
    assert readme[start:end].strip() == _load_tool("topic_table").table().strip()


def test_lint():
    """ruff (line length 100, pycodestyle, pyflakes, docstrings of modules, classes, functions)."""
    ruff = shutil.which("ruff")
    assert ruff, "ruff is not installed (requirements-dev.txt)"
    result = subprocess.run(
        [ruff, "check", "--no-cache", str(ROOT)], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
