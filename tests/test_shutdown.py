"""Clean shutdown: every node of the graph starts and stops ten times without a traceback.

A ROS user stops a graph with Ctrl-C (SIGINT) or a supervisor does with
SIGTERM; neither may leave a traceback, a ``[FATAL]`` line or rclpy's "Failed
to publish log message to rosout" in any process's log, nor a node behind.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from throttle_bringup.attacks import node_processes
from throttle_bringup.run import choose_domain

CYCLES = int(os.environ.get("THROTTLE_SHUTDOWN_CYCLES", "10"))  # 50 for the long check
BAD = ("Traceback", "[FATAL]", "Failed to publish log message to rosout")


def _wait_for(path: Path, text: str, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.is_file() and text in path.read_text():
            return True
        time.sleep(0.05)
    return False


@pytest.mark.parametrize("cycles", [CYCLES])
def test_graph_starts_and_stops_cleanly_ten_times(tmp_path, cycles):
    """Ten real-time runs of the whole graph (plant, controllers, lifecycle manager, recorder),
    each stopped by a signal to the runner once the plant samples: SIGINT and SIGTERM in turn,
    one process per node and the composed control chain in turn (so every node's own process is
    stopped by both signals).  Every run exits 1 (interrupted), leaves no process of its domain,
    and no process log holds a traceback, a FATAL line or a rosout error."""
    for i in range(cycles):
        domain, lock = choose_domain()  # held while the run uses it
        out = tmp_path / f"run{i}"
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        proc = subprocess.Popen(
            [sys.executable, "-m", "throttle_bringup.run", "fig09_experiment_1hz"]
            + ["--no-lockstep", "--duration", "60", "--out", str(out), "--no-analysis"]
            # every node in a process of its own in half the runs, composed in the other half
            + ["--grouping", "isolated" if i % 4 < 2 else "control"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=env,
            text=True,
        )
        assert _wait_for(out / "logs" / "engine_plant.log", "running:", 60.0), f"run {i} never ran"
        proc.send_signal(signal.SIGINT if i % 2 == 0 else signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 1, (i, err[-500:])
        assert "Traceback" not in err, err[-1500:]
        for log in sorted((out / "logs").glob("*.log")):
            text = log.read_text()
            for bad in BAD:
                assert bad not in text, (i, log.name, text[-1500:])
        # the bag the recorder closed on the way out is readable and listed
        assert (out / "bag" / "metadata.yaml").is_file()
        assert node_processes(domain) == [], f"run {i} left nodes behind"
        lock.close()
