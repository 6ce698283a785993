#!/usr/bin/env python3
"""Start and stop every node (``ros2 run``) and the graph (``ros2 launch``) as a ROS user does.

``python tools/start_stop.py [--count 50] [--seconds 2] [--launch-seconds 6] [--domains 2]``

Needs a ROS 2 Jazzy command line (``ros2``) and the built workspace sourced; it
is a check of the packages on a ROS install, run on demand (the test suite
does ten starts and stops with the plain-Python runner, ``tests/test_shutdown.py``).

Each start runs until it says it runs (a node's ``real-time:`` line, the
launch's first ``health OK``), then ``--seconds`` more (the launch
``--launch-seconds``, with ``duration_s:=0``: until stopped), then gets
SIGINT and SIGTERM in turn, on domains leased as the runner leases them.
SIGINT goes to the process group, as Ctrl-C in a terminal sends it (under
``ros2 launch`` every node then gets it twice: from the terminal and from
launch).  SIGTERM goes to the node itself (the child of ``ros2 run``, which
does not forward it) or to ``ros2 launch`` (which stops its nodes), as a
service manager or supervisor stops one process.  A
stop is clean when the exit status is 0 (``ros2 launch`` ends itself with
-15 on SIGTERM, by its design), the output has no ``Traceback``, ``FATAL``,
``[ERROR]`` or "process has died", and within 10 s none of the processes it
started is still running (``ros2 launch`` leaves them on SIGTERM, "using
SIGTERM can result in orphaned processes"; the nodes end with their parent).
Prints one line per executable and exits 1 if any stop was not clean.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from throttle_bringup.domains import choose_domain

ROOT = Path(__file__).resolve().parents[1]
#: What a started node or launch says once it runs (stop signals before it are a start-up test)
STARTED = {"run": "real-time:", "launch": "health OK"}
#: Process groups started and not yet reaped (killed if this check is stopped)
LIVE: set = set()


def _abandon(signum, _frame):
    for pgid in list(LIVE):
        try:
            os.killpg(pgid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    os._exit(128 + signum)


BAD = ("Traceback", "FATAL", "[ERROR]", "process has died")
NODES = (
    "sensor_filters",
    "speed_reference",
    "speed_surface",
    "manifold_surface",
    "adaptation",
    "pi_controller",
    "engine_plant",
    "lifecycle_manager",
)


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        for child in _children(todo.pop()):
            out.append(child)
            todo.append(child)
    return out


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except (OSError, IndexError):
        return False


def once(command: list[str], seconds: float, sig: int, env: dict) -> str | None:
    """Start ``command`` in its own process group, stop it; None if clean, else why.

    Clean: exit 0 (``ros2 launch`` on SIGTERM: its own -15, by design), no bad
    line in the output, and within 10 s no process it started still running.
    """
    with tempfile.TemporaryFile("w+") as out:
        proc = subprocess.Popen(
            command, stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True
        )
        LIVE.add(proc.pid)
        try:
            return _stop(proc, out, command, seconds, sig)
        finally:
            if proc.poll() is None:  # this check interrupted: leave nothing behind
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
            LIVE.discard(proc.pid)


def _stop(proc, out, command: list[str], seconds: float, sig: int) -> str | None:
    """Wait until ``proc`` runs, ``seconds`` more, signal it; None if it stopped cleanly."""
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and proc.poll() is None:
        out.seek(0)
        if STARTED[command[1]] in out.read():
            break
        time.sleep(0.05)
    time.sleep(seconds)
    if proc.poll() is not None:
        out.seek(0)
        return f"ended by itself (exit {proc.returncode}): {out.read()[-200:]!r}"
    started = _descendants(proc.pid)
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)
    else:
        for pid in _targets(proc.pid, command):
            os.kill(pid, sig)
    name = signal.Signals(sig).name
    try:
        code = proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        return f"did not stop within 30 s of {name}"
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and any(_alive(p) for p in started):
        time.sleep(0.1)
    left = [p for p in started if _alive(p)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    if left:
        return f"{name}: {len(left)} process(es) still running 10 s after it ended"
    out.seek(0)
    text = out.read()
    expected = -signal.SIGTERM if (sig == signal.SIGTERM and command[1] == "launch") else 0
    bad = [b for b in BAD if b in text]
    if code != expected or bad:
        line = next((ln for ln in text.splitlines() if any(b in ln for b in BAD)), text[-160:])
        return f"{name}: exit {code}, {bad}: {line.strip()[:160]}"
    return None


def _targets(pid: int, command: list[str]) -> list[int]:
    """Who gets SIGTERM: the node under ``ros2 run``; ``ros2 launch`` itself."""
    if command[1] != "run":
        return [pid]
    return _children(pid) or [pid]


def run_many(name, command, count, seconds, env, results):
    """``count`` starts and stops of ``command``, SIGINT and SIGTERM in turn; why each failed."""
    failures = []
    for i in range(count):
        why = once(command, seconds, signal.SIGINT if i % 2 == 0 else signal.SIGTERM, env)
        if why:
            failures.append(why)
    results[name] = failures


def main(argv=None) -> int:
    """Run the starts and stops; print a line per executable."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=50)
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--launch-seconds", type=float, default=6.0)
    parser.add_argument("--domains", type=int, default=2, help="nodes started side by side")
    parser.add_argument("--only", choices=("nodes", "launch"), help="default: both")
    parser.add_argument(
        "--out", type=Path, help="also write the lines there (results/start_stop.txt: the README)"
    )
    args = parser.parse_args(argv)
    for sig in (signal.SIGINT, signal.SIGTERM):  # stopped: kill what it started, then exit
        signal.signal(sig, _abandon)
    params = str(ROOT / "config" / "defaults.yaml")
    bags = Path(tempfile.mkdtemp(prefix="start_stop_"))
    base = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", THROTTLE_BAG_DIR=str(bags))
    jobs = [
        (
            node,
            ["ros2", "run", "throttle_nodes", node, "--ros-args", "--params-file", params],
        )
        for node in NODES
    ]
    jobs.append(("recorder", ["ros2", "run", "throttle_bags", "recorder"]))
    results: dict = {}
    started = time.monotonic()
    if args.only == "launch":
        jobs = []
    leases = [choose_domain() for _ in range(args.domains)]  # free ones, held while this runs
    domains = [d for d, _lock in leases]
    for first in range(0, len(jobs), args.domains):
        threads = []
        for k, (name, command) in enumerate(jobs[first : first + args.domains]):
            env = dict(base, ROS_DOMAIN_ID=str(domains[k]))
            t = threading.Thread(
                target=run_many, args=(name, command, args.count, args.seconds, env, results)
            )
            t.start()
            threads.append(t)
        for t in threads:
            t.join()
    launch = [
        "ros2",
        "launch",
        "throttle_bringup",
        "throttle_graph.launch.py",
        "duration_s:=0",
    ]
    if args.only != "nodes":
        run_many(
            "ros2 launch",
            launch,
            args.count,
            args.launch_seconds,
            dict(base, ROS_DOMAIN_ID=str(domains[0])),
            results,
        )
    bad = 0
    lines = [
        f"{args.count} starts and stops each, SIGINT and SIGTERM in turn "
        f"({'ros2 run' if args.only != 'launch' else ''}"
        f"{', ' if args.only is None else ''}{'ros2 launch' if args.only != 'nodes' else ''}):"
    ]
    for name, failures in results.items():
        bad += len(failures)
        lines.append(f"{name:20s} {args.count - len(failures)} of {args.count} stops clean")
        lines += [f"    {why}" for why in failures[:3]]
    lines.append(f"{time.monotonic() - started:.0f} s")
    print("\n".join(lines))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("\n".join(lines) + "\n")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
