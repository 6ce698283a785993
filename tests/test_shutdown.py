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


_PARENT = r"""
import os, subprocess, sys, time
out = open(os.environ["NODE_LOG"], "w")
child = subprocess.Popen(sys.argv[1:], stdout=out, stderr=subprocess.STDOUT)
print(child.pid, flush=True)
time.sleep(60)
"""


def test_a_node_stops_cleanly_when_its_parent_dies_and_survives_a_second_signal(tmp_path):
    """However a node is started, it ends with its parent: a parent (here a plain process standing
    for ``ros2 run``, or ``ros2 launch`` given SIGTERM, which leaves its processes running) is
    SIGKILLed, and the node, told by PR_SET_PDEATHSIG, stops cleanly (exit 0, no traceback) within
    5 s.  Then a node that gets SIGINT twice, 50 ms apart (the terminal's Ctrl-C and the one
    ``ros2 launch`` forwards), also exits 0: once stopping it ignores further signals."""
    from throttle_bringup.graph import executable_path

    exe = str(executable_path("throttle_nodes", "sensor_filters"))
    domain, lock = choose_domain()
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        RCUTILS_LOGGING_BUFFERED_STREAM="0",
        PYTHONUNBUFFERED="1",
    )
    try:
        log = tmp_path / "orphan.log"
        parent = subprocess.Popen(
            [
                sys.executable,
                "-c",
                _PARENT,
                exe,
                "--ros-args",
                "-r",
                f"__node:=n{domain}",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=dict(env, NODE_LOG=str(log)),
        )
        first = parent.stdout.readline()
        assert first.strip().isdigit(), parent.stderr.read()[-800:]
        child = int(first)
        assert _wait_for(log, "real-time:", 20.0)
        parent.kill()
        parent.wait()
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and Path(f"/proc/{child}").exists():
            stat = Path(f"/proc/{child}/stat").read_text().split()
            if stat[2] == "Z":
                break
            time.sleep(0.05)
        state = (
            Path(f"/proc/{child}/stat").read_text().split()[2]
            if Path(f"/proc/{child}").exists()
            else "gone"
        )
        assert state in ("Z", "gone"), f"node still running ({state}) 5 s after its parent died"
        text = log.read_text()
        assert not [b for b in BAD if b in text], text[-500:]
        for _ in range(3):
            twice = tmp_path / "twice.log"
            proc = subprocess.Popen(
                [exe, "--ros-args", "-r", f"__node:=t{domain}"],
                stdout=twice.open("w"),
                stderr=subprocess.STDOUT,
                env=env,
            )
            assert _wait_for(twice, "real-time:", 20.0)
            proc.send_signal(signal.SIGINT)
            time.sleep(0.05)
            proc.send_signal(signal.SIGINT)
            assert proc.wait(timeout=20) == 0, twice.read_text()[-500:]
            assert not [b for b in BAD if b in twice.read_text()]
    finally:
        lock.close()
