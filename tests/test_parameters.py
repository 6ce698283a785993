"""Parameter validation: wrong type, NaN, out of range, unknown names; all-or-nothing."""
import math

import pytest

from throttle_core.config import read_param_files
from throttle_core.parameters import ParameterError
from throttle_core.schemas import ADAPTATION, ENGINE_PLANT, SCHEMAS, SPEED_SURFACE
from throttle_core.simulator import load_scenario


@pytest.mark.parametrize("values, message", [
    ({"lambda1": -10.0}, "out of range, it must be > 0.0"),
    ({"lambda1": 0.0}, "out of range"),
    ({"lambda1": float("nan")}, "not a finite number"),
    ({"lambda1": "ten"}, "expected a number"),
    ({"lambda1": True}, "expected a number"),
    ({"time_advance.mode": "sideways"}, "not one of none, extrapolate, preview"),
    ({"lambda_1": 10.0}, "unknown parameter 'lambda_1'"),
])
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


def test_scenario_file_errors_are_clear(tmp_path):
    """A misspelt key or a section without ros__parameters names the file and the key."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**/speed_surface:\n  ros__parameters:\n    lamda1: 3.0\n")
    with pytest.raises(ParameterError, match="unknown parameter 'lamda1'"):
        load_scenario(bad)
    worse = tmp_path / "worse.yaml"
    worse.write_text("/**/speed_surface:\n  lambda1: 3.0\n")
    with pytest.raises(ParameterError, match="no 'ros__parameters'"):
        read_param_files(worse)


def test_every_shipped_scenario_loads():
    """All scenario files in config/scenarios validate against the schemas."""
    from throttle_core.config import config_dir
    names = sorted(p.stem for p in (config_dir() / "scenarios").glob("*.yaml"))
    assert len(names) >= 13
    for name in names:
        load_scenario(name)
