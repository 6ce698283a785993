"""Parameters: schema validation, parameter files checked however a node starts, exact ranges."""

import math

import pytest

from throttle_core.config import check_param_files, load_scenario, read_param_files
from throttle_core.parameters import ParameterError
from throttle_core.registry import SCHEMAS
from throttle_core.schemas import ADAPTATION, ENGINE_PLANT, SPEED_SURFACE


@pytest.mark.parametrize(
    "values, message",
    [
        ({"lambda1": -10.0}, "out of range, it must be > 0.0"),
        ({"lambda1": 0.0}, "out of range"),
        ({"lambda1": float("nan")}, "not a finite number"),
        ({"lambda1": "ten"}, "expected a number"),
        ({"lambda1": True}, "expected a number"),
        ({"time_advance.mode": "sideways"}, "not one of none, extrapolate, preview"),
        ({"lambda_1": 10.0}, "unknown parameter 'lambda_1'"),
    ],
)
def test_speed_surface_rejects_bad_values(values, message):
    """Each bad value is rejected with its reason."""
    with pytest.raises(ParameterError, match=message):
        SPEED_SURFACE.validate(values)


def test_validation_is_all_or_nothing():
    """An update with one bad value changes nothing: validate returns a new set or raises."""
    current = SPEED_SURFACE.validate({"lambda1": 12.0})
    with pytest.raises(ParameterError):
        SPEED_SURFACE.validate({"lambda1": 20.0, "time_advance.extra_s": math.inf}, base=current)
    assert current["lambda1"] == 12.0


def test_cross_parameter_rules():
    """Load step times and torques must pair up; integers must be whole."""
    with pytest.raises(ParameterError, match="same length"):
        ENGINE_PLANT.validate({"load.step_times_s": [1.0, 2.0], "load.step_torques_nm": [5.0]})
    with pytest.raises(ParameterError, match="whole number"):
        ENGINE_PLANT.validate({"substeps": 2.5})
    assert ADAPTATION.validate({"ct.law": "modified"})["ct.law"] == "modified"


def test_every_schema_default_is_valid():
    """The defaults themselves pass their own checks (no node can start half-configured)."""
    for schema in SCHEMAS.values():
        schema.validate({})


def _file(tmp_path, text, name="p.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return read_param_files(path)


@pytest.mark.parametrize(
    "text, message",
    [
        (
            "/**/speed_surface:\n  ros__parameters:\n    lamda1: 3.0\n",
            "unknown parameter 'lamda1' \\(did you mean 'lambda1'\\?\\)",
        ),
        (
            "/**/speed_surfac:\n  ros__parameters:\n    lambda1: 3.0\n",
            "unknown node section 'speed_surfac' \\(did you mean 'speed_surface'\\?\\)",
        ),
        ("/**:\n  ros__parameters:\n    sample_periods: 0.012\n", "did you mean 'sample_period_s'"),
        ("/**/speed_surface:\n  ros__parameters:\n    lambda1: \"ten\"\n", "expected a number"),
        ("/**/recorder:\n  ros__parameters:\n    storage: tape\n", "not one of mcap, sqlite3"),
    ],
)
def test_node_start_check_catches_misspellings(tmp_path, text, message):
    """At start (not strict): a misspelt key, section or a wrong type is refused with its name."""
    with pytest.raises(ParameterError, match=message):
        check_param_files(_file(tmp_path, text), strict=False)


def test_node_start_check_ignores_other_packages_sections(tmp_path):
    """A vehicle-wide file's sections for other packages' nodes are not ours to judge."""
    raw = _file(
        tmp_path,
        "/**/planner:\n  ros__parameters:\n    horizon: 3.0\n"
        "/**:\n  ros__parameters:\n    planner_rate_hz: 10.0\n",
    )
    check_param_files(raw, strict=False)
    with pytest.raises(ParameterError, match="unknown node section 'planner'"):
        check_param_files(raw, strict=True)


@pytest.mark.parametrize(
    "text, message",
    [
        ("/**/speed_surface:\n  lambda1: 3.0\n", "no 'ros__parameters'"),
        ("/**/speed_surface:\n  ros_parameters:\n    lambda1: 3.0\n", "no 'ros__parameters'"),
        ("/**/speed_surface:\n  ros__parameters: {lambda1: 3.0}\n  extra: 1\n", "'extra' beside"),
        ("[1, 2, 3]\n", "must map node names"),
    ],
)
def test_malformed_parameter_files(tmp_path, text, message):
    """No (or a misspelt) ros__parameters, extra keys, a list: refused, naming the file."""
    with pytest.raises(ParameterError, match=message):
        _file(tmp_path, text)


def test_a_shared_fact_set_for_one_node_only_is_refused(tmp_path):
    """The stepper the plant's driver judges commands by must be the actuator's: one place."""
    path = tmp_path / "s.yaml"
    path.write_text(
        "/**/manifold_surface:\n  ros__parameters:\n    stepper:\n      max_rate_deg_s: 9000.0\n"
    )
    with pytest.raises(ParameterError, match="stepper.max_rate_deg_s differs between nodes"):
        load_scenario(path)


def test_preview_must_cover_the_time_advance(tmp_path):
    """At 600 rpm the advance is 10 ms + 200 ms + 18 ms: a 0.12 s preview does not cover it."""
    path = tmp_path / "s.yaml"
    path.write_text("/**/speed_reference:\n  ros__parameters:\n    preview_horizon_s: 0.12\n")
    with pytest.raises(ParameterError, match="does not cover the speed surface's advance"):
        load_scenario(path)


def test_every_shipped_scenario_loads():
    """All scenario files in config/scenarios validate strictly against the schemas."""
    from throttle_core.config import config_dir

    names = sorted(p.stem for p in (config_dir() / "scenarios").glob("*.yaml"))
    assert len(names) >= 13
    for name in names:
        load_scenario(name)
