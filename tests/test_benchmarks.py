"""The benchmark command runs on a tiny configuration and writes valid JSON (no timing asserted)."""
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_benchmark_command_tiny(tmp_path):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    result = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run_all.py"), "--tiny",
                             "--out", str(tmp_path)], capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    data = json.loads((tmp_path / "benchmarks.json").read_text())
    assert {r["controller"] for r in data["accuracy"]} >= {"sliding, preview", "PI baseline"}
    assert all(r["rms_rpm"] >= 0 for r in data["accuracy"])
    assert data["graph"]["realtime"]["rate_hz"] > 0 and data["offline"]["single_x_real_time"] > 0
    assert (tmp_path / "benchmarks.md").read_text().startswith("# Benchmarks")
