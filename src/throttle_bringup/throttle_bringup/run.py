"""Start the graph as separate processes, watch them, stop them cleanly: no ros2 CLI needed.

``python -m throttle_bringup.run [SCENARIO] [--realtime] [--namespace NS] [--out DIR]``

It starts every node of :data:`throttle_bringup.graph.GRAPH` as its own
process, from the installed executables (``<prefix>/lib/<pkg>/<exe>``, where
``ros2 run`` looks) with the same parameter files and overrides the launch
file uses.  The run ends when the plant has simulated ``duration_s``: the
other nodes then get SIGINT (the recorder last, so it closes a complete bag).
A node that exits early is reported and fails the run; SIGINT or SIGTERM to
the runner stops the whole graph cleanly.

Each run gets a folder ``bags/<scenario>_<time>/`` holding ``bag/`` (rosbag2),
``logs/<node>.log`` and, after the run, ``metrics.json`` and the error table
computed from the bag.
"""
from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from throttle_core.parameters import ParameterError
from throttle_core.simulator import load_scenario

from .graph import DEFAULT_NAMESPACE, GRAPH, NodeSpec, executable_path, node_overrides, parameter_files

STOP_TIMEOUT_S = 10.0


@dataclass
class Process:
    spec: NodeSpec
    popen: subprocess.Popen
    log: Path
    returncode: int | None = None


@dataclass
class RunResult:
    ok: bool
    folder: Path
    bag: Path
    failures: list = field(default_factory=list)
    wall_s: float = 0.0
    processes: list = field(default_factory=list)
    #: CPU seconds (user + system) of each node, read just before the graph is stopped
    cpu_s: dict = field(default_factory=dict)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process [s] (Linux /proc); NaN where unavailable."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


class GraphRunner:
    """Start, watch and stop the node processes of one run."""

    def __init__(self, scenario: str | None, *, lockstep: bool = True, namespace: str = DEFAULT_NAMESPACE,
                 out: Path | None = None, storage: str = "mcap", roles=None, extra_params=None,
                 env=None, label: str | None = None):
        self.scenario = scenario
        self.lockstep = lockstep
        self.namespace = namespace
        self.storage = storage
        self.roles = set(roles) if roles else {"plant", "controller", "reference", "recorder"}
        self.extra_params = extra_params or {}
        self.env = dict(os.environ if env is None else env)
        # node logs straight to their files, so a crash leaves its last words
        self.env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
        self.env.setdefault("PYTHONUNBUFFERED", "1")
        stem = label or (Path(scenario).stem if scenario else "defaults")
        self.folder = Path(out) if out else Path("bags") / f"{stem}_{time.strftime('%Y%m%d_%H%M%S')}"
        self.bag = self.folder / "bag"
        self.files = parameter_files(scenario)
        self.processes: list[Process] = []
        self.cpu_s: dict = {}
        self._stopping = False       # set by request_stop() or stop()

    def overrides_file(self) -> Path:
        """Write the run's own parameters (mode, bag, extra) as the last parameter file.

        A file rather than ``-p``: ROS applies ``-p`` like a ``/**`` entry, which a
        node's own section in an earlier file would override.
        """
        sections = {}
        for spec in GRAPH:
            values = node_overrides(spec, self.lockstep, self.bag, self.storage, self.roles)
            values.update(self.extra_params.get(spec.name, {}))
            sections[f"/**/{spec.name}"] = {"ros__parameters": values}
        folder = self.folder / "params"
        folder.mkdir(parents=True, exist_ok=True)
        for i, source in enumerate(self.files):      # the run keeps its own copy of its parameters
            shutil.copyfile(source, folder / f"{i}_{Path(source).name}")
        path = folder / f"{len(self.files)}_run_overrides.yaml"
        path.write_text(yaml.safe_dump(sections, sort_keys=True))
        return path

    def command(self, spec: NodeSpec, overrides: Path) -> list[str]:
        args = [str(executable_path(spec)), "--ros-args", "-r", f"__ns:={self.namespace}",
                "-r", f"__node:={spec.name}"]
        for path in [*self.files, overrides]:
            args += ["--params-file", str(path)]
        return args

    def start(self):
        (self.folder / "logs").mkdir(parents=True, exist_ok=True)
        overrides = self.overrides_file()
        for spec in GRAPH:
            if spec.role not in self.roles:
                continue
            log = self.folder / "logs" / f"{spec.name}.log"
            handle = open(log, "w")
            popen = subprocess.Popen(self.command(spec, overrides), stdout=handle, stderr=subprocess.STDOUT,
                                     env=self.env, start_new_session=True)
            handle.close()
            self.processes.append(Process(spec, popen, log))

    def _signal(self, proc: Process, sig):
        if proc.popen.poll() is None:
            try:
                proc.popen.send_signal(sig)
            except ProcessLookupError:
                pass

    def stop(self, first=signal.SIGINT):
        """SIGINT (then SIGTERM, then SIGKILL) every node; the recorder last."""
        self._stopping = True
        order = sorted(self.processes, key=lambda p: p.spec.role == "recorder")
        for proc in order:
            if proc.spec.role == "recorder":
                time.sleep(0.5)             # let the last messages reach it
            self._signal(proc, first)
            self._wait(proc)

    def _wait(self, proc: Process):
        for sig in (None, signal.SIGTERM, signal.SIGKILL):
            if sig is not None:
                self._signal(proc, sig)
            try:
                proc.returncode = proc.popen.wait(timeout=STOP_TIMEOUT_S)
                return
            except subprocess.TimeoutExpired:
                continue

    def request_stop(self):
        """Ask a running :meth:`run` (in another thread) to stop the graph; exits are then no failure."""
        self._stopping = True

    def process(self, name: str) -> Process:
        return next(p for p in self.processes if p.spec.name == name)

    def watch(self, timeout_s: float | None = None, actions=()) -> list[str]:
        """Wait until the plant finishes (or ``timeout_s``); return the failures.

        ``actions`` are ``(seconds, callable(runner))`` pairs, each called once
        that long after the plant's first sample (fault injection).
        """
        failures = []
        start = time.monotonic()
        pending = sorted(actions, key=lambda a: a[0])
        plant = next((p for p in self.processes if p.spec.role == "plant"), None)
        sampling_since = None
        while not self._stopping:
            for proc in self.processes:        # CPU time, last read while each node was alive
                if proc.popen.poll() is None:
                    self.cpu_s[proc.spec.name] = cpu_seconds(proc.popen.pid)
            if pending and sampling_since is None and plant is not None and _log_says(plant.log, "running"):
                sampling_since = time.monotonic()
            while pending and sampling_since is not None and time.monotonic() - sampling_since >= pending[0][0]:
                pending.pop(0)[1](self)
            for proc in self.processes:
                code = proc.popen.poll()
                if code is None or proc.returncode is not None:
                    continue
                proc.returncode = code
                if proc is plant and code == 0:
                    continue
                failures.append(f"node {proc.spec.name} exited with status {code} "
                                f"(log: {proc.log}):\n    " + _tail(proc.log))
            if failures or (plant is not None and plant.returncode == 0):
                return failures
            if timeout_s is not None and time.monotonic() - start > timeout_s:
                return failures if plant is not None else []
            time.sleep(0.05)
        return failures

    def run(self, timeout_s: float | None = None, actions=()) -> RunResult:
        started = time.monotonic()
        # signal handlers belong to the main thread; a runner in another thread leaves them be
        main_thread = threading.current_thread() is threading.main_thread()
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)} if main_thread else {}

        def interrupted(signum, _frame):
            raise KeyboardInterrupt(signum)

        for s in previous:
            signal.signal(s, interrupted)
        failures = []
        try:
            self.start()
            failures = self.watch(timeout_s, actions)
        except KeyboardInterrupt:
            failures = ["interrupted"]
        finally:
            self.stop()
            for s, handler in previous.items():
                signal.signal(s, handler)
        for proc in self.processes:
            if proc.spec.role == "recorder" and proc.returncode not in (0, None):
                failures.append(f"recorder exited with status {proc.returncode} (log: {proc.log})")
        return RunResult(not failures, self.folder, self.bag, failures, time.monotonic() - started,
                         self.processes, self.cpu_s)


def _log_says(path: Path, text: str) -> bool:
    try:
        return text in path.read_text()
    except OSError:
        return False


def _tail(path: Path, lines: int = 5) -> str:
    try:
        return "\n    ".join(path.read_text().strip().splitlines()[-lines:])
    except OSError:
        return "(no log)"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="fig11_experiment_3hz")
    parser.add_argument("--realtime", action="store_true", help="83.3 Hz wall clock, not lock-step")
    parser.add_argument("--namespace", default=DEFAULT_NAMESPACE)
    parser.add_argument("--out", type=Path, help="run folder (default bags/<scenario>_<time>)")
    parser.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    parser.add_argument("--no-analysis", action="store_true")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)     # fail fast, with the reason, before any process
    except (ParameterError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    runner = GraphRunner(args.scenario, lockstep=not args.realtime, namespace=args.namespace,
                         out=args.out, storage=args.storage)
    mode = "real time" if args.realtime else "lock-step"
    print(f"running {scenario.name} through the node graph ({mode}, {len(GRAPH)} processes, "
          f"{scenario.duration:.1f} s simulated) -> {runner.folder}")
    result = runner.run()
    print(f"graph finished in {result.wall_s:.1f} s wall "
          f"({scenario.duration / result.wall_s:.2f} x real time)")
    if not result.ok:
        for failure in result.failures:
            print(f"FAILED: {failure}", file=sys.stderr)
        return 1
    if not args.no_analysis:
        from throttle_bags.analysis import analyse_run
        analyse_run(result.folder, scenario, print_table=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
