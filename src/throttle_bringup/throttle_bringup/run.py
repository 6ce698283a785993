"""Start the graph as processes, watch them, stop them cleanly: no ros2 CLI needed.

``python -m throttle_bringup.run [SCENARIO] [--no-lockstep] [--grouping G] [--controller C]
[--realtime] [--namespace NS] [--out DIR] [--storage S] [--domain N]``

It starts the processes of :func:`throttle_bringup.graph.plan` (the same the
launch file starts), from the installed executables (``<prefix>/lib/<pkg>/<exe>``,
where ``ros2 run`` looks), with the same parameter files and overrides.  The
lifecycle manager brings the managed nodes up; the plant samples once the
graph is ready.  The run ends when the plant has simulated ``duration_s``:
the other processes then get SIGINT (the recorder last, so it closes a
complete bag).

Supervision: a process that exits early is reported and fails the run;
SIGINT or SIGTERM to the runner stop the whole graph cleanly (more signals
while stopping are ignored); every child gets ``PR_SET_PDEATHSIG``, so if the
runner is killed its nodes end too.  The run has its own DDS domain
(:func:`choose_domain`, printed) unless ``ROS_DOMAIN_ID`` or ``--domain`` is
given, so a second run beside it is not disturbed.

Each run gets a folder ``bags/<scenario>_<time>/`` holding ``bag/``
(rosbag2), ``logs/<process>.log``, ``params/`` (the run's parameter files)
and, after the run, ``metrics.json``, the figure and the error table from the
bag.  Exit status: 0 healthy, 1 failed (a process died, the graph did not
finish), 2 invalid configuration, 3 DEGRADED (finished, but the actuator
tripped, the engine stalled or samples were lost; the reasons are printed).
"""

from __future__ import annotations

import argparse
import bisect
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from throttle_bags.analysis import analyse_run
from throttle_core import registry
from throttle_core.config import load_scenario
from throttle_core.maps import MapError
from throttle_core.parameters import ParameterError
from throttle_nodes.process import die_with_parent

from .domains import DOMAIN_RANGE, choose_domain, domain_in_use  # noqa: F401 - re-exported
from .graph import DEFAULT_NAMESPACE, Process, executable_path, plan, remappings, write_overrides

STOP_TIMEOUT_S = 10.0
#: After a process dies: how long the rest runs on (its safe reaction is recorded) [s].
FAILURE_GRACE_S = 0.5


@dataclass
class Running:
    """One started process."""

    process: Process
    popen: subprocess.Popen
    log: Path
    returncode: int | None = None


@dataclass
class RunResult:
    """How a run went."""

    ok: bool
    folder: Path
    bag: Path
    failures: list = field(default_factory=list)
    wall_s: float = 0.0
    processes: list = field(default_factory=list)
    #: CPU seconds (user + system) of each process, read while it lived
    cpu_s: dict = field(default_factory=dict)
    domain: int | None = None
    #: wall time from the plant's first sample to its last (its log's stamps; without them:
    #: to its exit, as the runner saw it) [s]
    loop_s: float | None = None
    #: samples the plant published, from its log's "run complete: N samples" (None: no end)
    samples: int | None = None
    #: seconds the main thread of each process was runnable but waited for a CPU from the
    #: plant's first sample on (:func:`wait_seconds`), last read while it lived
    wait_s: dict = field(default_factory=dict)
    #: CPU seconds of each process from the plant's first sample on, last read while it lived
    #: (its stop included: a process's last figures come from before its exit)
    loop_cpu_s: dict = field(default_factory=dict)

    @property
    def plant_log(self) -> Path | None:
        """The log of the process hosting the plant (None without a plant)."""
        return next((p.log for p in self.processes if "engine_plant" in p.process.nodes), None)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process [s] (Linux /proc); NaN where unavailable."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def wait_seconds(pid: int) -> float:
    """Time the main thread of a process has been runnable but waiting for a CPU [s] (the run
    delay of Linux's ``/proc/<pid>/schedstat``); NaN where unavailable.

    The main thread is where a node process runs its callbacks: woken by a message, it waits
    this long for a CPU that another thread holds before the sample's work begins (the DDS
    threads that receive the message wait too, but for each other as much as for the node).
    """
    try:
        return int(Path(f"/proc/{pid}/schedstat").read_text().split()[1]) * 1e-9
    except (OSError, IndexError, ValueError):
        return float("nan")


def steal_ms() -> list[float]:
    """Time each CPU of this machine has been taken away by its hypervisor [ms] (``/proc/stat``'s
    steal time, in whole clock ticks, 10 ms at the usual 100 a second); [] where unavailable."""
    tick_ms = 1000.0 / os.sysconf("SC_CLK_TCK")
    out = []
    try:
        for line in Path("/proc/stat").read_text().splitlines():
            fields = line.split()
            if fields[0].startswith("cpu") and fields[0] != "cpu" and len(fields) > 8:
                out.append(int(fields[8]) * tick_ms)
    except OSError:
        pass
    return out


class HostSteal:
    """What the hypervisor takes of this machine's CPUs from now on (:func:`steal_ms`).

    With ``every_s``, also when: a thread reads the counters that often, on the wall clock (a
    real-time run's stamps), until :meth:`stop`; :meth:`most_between` then says what any one
    CPU lost in a window (``/proc/stat`` counts whole ticks, so a loss is known to within a
    tick, and a window to within ``every_s`` on each side).  A read costs about 70 us of CPU
    here: at 50 a second a third of a per cent of one CPU, in the process that runs it.
    """

    def __init__(self, every_s: float | None = None):
        self._before = steal_ms()
        self.times: list[float] = []  # wall-clock time of each read [s]
        self.reads: list[list[float]] = []  # steal_ms() at each
        self._stop = threading.Event()
        self._thread = None
        if every_s is not None and self._before:
            self._record()
            self._thread = threading.Thread(target=self._sample, args=(every_s,), daemon=True)
            self._thread.start()

    def _record(self):
        self.reads.append(steal_ms())
        self.times.append(time.time())

    def _sample(self, every_s: float):
        while not self._stop.wait(every_s):
            self._record()

    def stop(self):
        """End the timeline (one last read)."""
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None
            self._record()

    def most_ms(self, default: float = 0.0) -> float:
        """The most time any one CPU was taken away so far [ms]; ``default`` where the machine
        does not say."""
        return max((b - a for a, b in zip(self._before, steal_ms())), default=default)

    def most_between(self, start_s: float, end_s: float) -> float:
        """The most time any one CPU was taken away from the last read at or before ``start_s``
        to the first at or after ``end_s`` (wall clock) [ms]; NaN outside the timeline."""
        first = bisect.bisect_right(self.times, start_s) - 1
        last = bisect.bisect_left(self.times, end_s)
        if first < 0 or last >= len(self.times):
            return float("nan")
        return max(b - a for a, b in zip(self.reads[first], self.reads[last]))


def fresh_folder(folder: Path) -> Path:
    """A run's folder, emptied of an earlier run's (a recorder never writes over a bag): the
    campaigns and the figures own their output folders and rerun into them."""
    if folder.is_dir():
        shutil.rmtree(folder)
    return folder


class GraphRunner:
    """Start, watch and stop the processes of one run."""

    def __init__(
        self,
        scenario: str | None,
        *,
        lockstep: bool = True,
        grouping: str = registry.DEFAULT_GROUPING,
        controller: str | None = None,
        namespace: str = DEFAULT_NAMESPACE,
        out: Path | None = None,
        storage: str = "mcap",
        roles=None,
        extra_params=None,
        env=None,
        label: str | None = None,
        realtime: bool = False,
        clock_topic: str | None = None,
        domain: int | None = None,
        extra_files=(),
    ):
        self.scenario = scenario
        self.lockstep = lockstep
        self.namespace = namespace
        stem = label or (Path(scenario).stem if scenario else "defaults")
        self.folder = (
            Path(out) if out else Path("bags") / f"{stem}_{time.strftime('%Y%m%d_%H%M%S')}"
        )
        self.bag = self.folder / "bag"
        self.plan = plan(
            scenario,
            controller=controller,
            lockstep=lockstep,
            grouping=grouping,
            roles=roles,
            bag_path=str(self.bag.resolve()),
            storage=storage,
            realtime=realtime,
            extra_files=extra_files,
        )
        for node, values in (extra_params or {}).items():
            self.plan.overrides.setdefault(node, {}).update(values)
        self.env = dict(os.environ if env is None else env)
        # node logs straight to their files, so a crash leaves its last words
        self.env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
        self.env.setdefault("PYTHONUNBUFFERED", "1")
        self.env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        self._domain_lock = None
        if domain is not None:
            self.env["ROS_DOMAIN_ID"] = str(domain)
        elif "ROS_DOMAIN_ID" not in self.env:
            chosen, self._domain_lock = choose_domain()
            self.env["ROS_DOMAIN_ID"] = str(chosen)
        self.domain = int(self.env["ROS_DOMAIN_ID"])
        self.remap = remappings(namespace, clock_topic, lockstep)
        self.running: list[Running] = []
        self.cpu_s: dict = {}
        self.wait_s: dict = {}
        self.loop_cpu_s: dict = {}
        self._at_first_sample: dict = {}
        self.loop_s: float | None = None
        self._stopping = False

    def parameter_files(self) -> list[Path]:
        """Copy the run's parameter files into ``params/`` and add the overrides, last."""
        folder = self.folder / "params"
        folder.mkdir(parents=True, exist_ok=True)
        files = []
        for i, source in enumerate(self.plan.files):
            files.append(Path(shutil.copyfile(source, folder / f"{i}_{Path(source).name}")))
        files.append(
            write_overrides(folder / f"{len(files)}_run_overrides.yaml", self.plan.overrides)
        )
        return files

    def command(self, process: Process, files) -> list[str]:
        """The command line of one process (``ros2 run`` would build the same)."""
        args = [
            str(executable_path(process.package, process.executable)),
            *process.arguments,
            "--ros-args",
            "-r",
            f"__ns:={self.namespace}",
        ]
        if not process.composed:
            args += ["-r", f"__node:={process.nodes[0]}"]
        for source, target in self.remap:
            args += ["-r", f"{source}:={target}"]
        for path in files:
            args += ["--params-file", str(path)]
        return args

    def start(self):
        """Start every process of the plan."""
        (self.folder / "logs").mkdir(parents=True, exist_ok=True)
        files = self.parameter_files()
        for process in self.plan.processes:
            log = self.folder / "logs" / f"{process.name}.log"
            with open(log, "w") as handle:
                popen = subprocess.Popen(
                    self.command(process, files),
                    stdout=handle,
                    stderr=subprocess.STDOUT,
                    env=self.env,
                    start_new_session=True,
                    preexec_fn=die_with_parent,
                )
            self.running.append(Running(process, popen, log))

    def _signal(self, proc: Running, sig):
        if proc.popen.poll() is None:
            try:
                proc.popen.send_signal(sig)
            except ProcessLookupError:
                pass

    def stop(self, first=signal.SIGINT):
        """SIGINT (then SIGTERM, then SIGKILL) every process; the recorder last."""
        self._stopping = True
        order = sorted(self.running, key=lambda p: "recorder" in p.process.nodes)
        for proc in order:
            if "recorder" in proc.process.nodes:
                time.sleep(0.3)  # let the last messages reach it
            self._signal(proc, first)
            self._wait(proc)

    def _wait(self, proc: Running):
        for sig in (None, signal.SIGTERM, signal.SIGKILL):
            if sig is not None:
                self._signal(proc, sig)
            try:
                proc.returncode = proc.popen.wait(timeout=STOP_TIMEOUT_S)
                return
            except subprocess.TimeoutExpired:
                continue

    def request_stop(self):
        """Ask a :meth:`run` in another thread to stop the graph; the exits are then no failure."""
        self._stopping = True

    def process(self, node: str) -> Running:
        """The running process hosting ``node``."""
        return next(p for p in self.running if node in p.process.nodes)

    def watch(self, timeout_s: float | None = None, actions=()) -> list[str]:
        """Wait until the plant finishes (or ``timeout_s``); return the failures.

        ``actions`` are ``(seconds, callable(runner))`` pairs, each called once
        that long after the plant's first sample (fault injection).
        """
        failures = []
        start = time.monotonic()
        pending = sorted(actions, key=lambda a: a[0])
        plant = next((p for p in self.running if "engine_plant" in p.process.nodes), None)
        sampling_since = None
        while not self._stopping:
            for proc in self.running:  # CPU time and waits, last read while each was alive
                if proc.popen.poll() is None:
                    name, pid = proc.process.name, proc.popen.pid
                    self.cpu_s[name] = cpu_seconds(pid)
                    if sampling_since is not None:
                        cpu0, wait0 = self._at_first_sample.get(name, (math.nan, math.nan))
                        self.loop_cpu_s[name] = self.cpu_s[name] - cpu0
                        self.wait_s[name] = wait_seconds(pid) - wait0
            if sampling_since is None and plant is not None and log_says(plant.log, "running:"):
                sampling_since = time.monotonic()
                # start-up (every process importing at once) is not the sample loop's
                self._at_first_sample = {
                    p.process.name: (cpu_seconds(p.popen.pid), wait_seconds(p.popen.pid))
                    for p in self.running
                }
            while (
                pending
                and sampling_since is not None
                and time.monotonic() - sampling_since >= pending[0][0]
            ):
                pending.pop(0)[1](self)
            for proc in self.running:
                code = proc.popen.poll()
                if code is None or proc.returncode is not None:
                    continue
                proc.returncode = code
                if proc is plant and code == 0:
                    continue
                failures.append(
                    f"{proc.process.name} exited with status {code} "
                    f"(log: {proc.log}):\n    " + _tail(proc.log)
                )
            if plant is not None and plant.returncode == 0:
                if sampling_since is not None:
                    self.loop_s = time.monotonic() - sampling_since
                return failures
            if failures:
                # keep the rest of the graph running a moment: its safety reaction to the loss
                # (watchdog trip, the driver's limp-home) gets recorded, then stop
                deadline = time.monotonic() + FAILURE_GRACE_S
                while time.monotonic() < deadline and not self._stopping:
                    time.sleep(0.02)
                return failures
            if timeout_s is not None and time.monotonic() - start > timeout_s:
                if plant is not None:
                    failures.append(f"the plant did not finish within {timeout_s:g} s")
                return failures
            time.sleep(0.02)
        return failures

    def run(self, timeout_s: float | None = None, actions=()) -> RunResult:
        """Start, watch until done, stop; signals to this process stop the graph cleanly."""
        started = time.monotonic()
        main_thread = threading.current_thread() is threading.main_thread()
        previous = (
            {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)} if main_thread else {}
        )
        interrupted = []

        def on_signal(signum, _frame):
            if not interrupted:
                interrupted.append(signum)
                self._stopping = True

        for s in previous:
            signal.signal(s, on_signal)
        failures = []
        try:
            self.start()
            failures = self.watch(timeout_s, actions)
        finally:
            self.stop()
            for s, handler in previous.items():
                signal.signal(s, handler)
            if self._domain_lock is not None:
                self._domain_lock.close()
        if interrupted:
            failures.append(f"interrupted by signal {interrupted[0]}")
        for proc in self.running:
            if "recorder" in proc.process.nodes and proc.returncode not in (0, None):
                failures.append(f"recorder exited with status {proc.returncode} (log: {proc.log})")
        result = RunResult(
            not failures,
            self.folder,
            self.bag,
            failures,
            time.monotonic() - started,
            self.running,
            self.cpu_s,
            self.domain,
            self.loop_s,
            wait_s=self.wait_s,
            loop_cpu_s=self.loop_cpu_s,
        )
        if result.plant_log is not None:
            log = _read(result.plant_log)
            found = re.search(r"run complete: (\d+) samples", log)
            result.samples = int(found.group(1)) if found else None
            # the sample loop itself: the plant's own log stamps (wall clock, also in
            # lock-step) of its first and its last sample, without the process's exit
            first, last = _logged_at(log, "running: "), _logged_at(log, "run complete: ")
            if first is not None and last is not None and last > first:
                result.loop_s = last - first
        return result


def _logged_at(log: str, text: str) -> float | None:
    """The time stamp [s] of the first line of an rclpy log that says ``text``, or None."""
    found = re.search(r"^\[\w+\] \[(\d+\.\d+)\] \[[^\]]*\]: " + re.escape(text), log, re.M)
    return float(found.group(1)) if found else None


def _read(path: Path) -> str:
    try:
        return path.read_text()
    except OSError:
        return ""


def log_says(path: Path, text: str) -> bool:
    """Does the log file at ``path`` contain ``text`` (False while it does not exist)?"""
    return text in _read(path)


def _tail(path: Path, lines: int = 5) -> str:
    try:
        return "\n    ".join(path.read_text().strip().splitlines()[-lines:])
    except OSError:
        return "(no log)"


def main(argv=None) -> int:
    """Command line: one run of the graph, its error table and outcome."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="fig11_experiment_3hz")
    parser.add_argument(
        "--no-lockstep",
        action="store_true",
        help="real time on the wall clock at 83.3 Hz, not the deterministic lock-step",
    )
    parser.add_argument(
        "--grouping",
        choices=tuple(registry.GROUPINGS),
        default=registry.DEFAULT_GROUPING,
        help="nodes per process (default: the control chain composed)",
    )
    parser.add_argument(
        "--controller",
        choices=("sliding", "pi"),
        help="default: the scenario's analysis.controller",
    )
    parser.add_argument(
        "--realtime",
        action="store_true",
        help="SCHED_FIFO, memory lock, CPU pinning, frozen GC (needs root)",
    )
    parser.add_argument("--namespace", default=DEFAULT_NAMESPACE)
    parser.add_argument("--out", type=Path, help="run folder (default bags/<scenario>_<time>)")
    parser.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    parser.add_argument("--domain", type=int, help="ROS domain id (default: a free one)")
    parser.add_argument(
        "--duration", type=float, help="simulated seconds (default: the scenario's)"
    )
    parser.add_argument(
        "--params-file",
        action="append",
        default=[],
        type=Path,
        help="a parameter file applied after the scenario's (repeatable), e.g. "
        "config/modes/robust.yaml",
    )
    parser.add_argument("--no-analysis", action="store_true")
    args = parser.parse_args(argv)
    duration = {"engine_plant": {"duration_s": args.duration}} if args.duration is not None else {}
    try:
        # fail fast, with the reason, before any process starts
        scenario = load_scenario(args.scenario, *args.params_file, overrides=duration)
    except (ParameterError, FileNotFoundError, MapError) as exc:
        for line in str(exc).splitlines():
            print(f"error: {line}", file=sys.stderr)
        return 2
    extra = dict(duration)
    if args.storage == "sqlite3":
        extra["recorder"] = {"split_duration_s": 0.0}
    runner = GraphRunner(
        args.scenario,
        lockstep=not args.no_lockstep,
        grouping=args.grouping,
        controller=args.controller,
        namespace=args.namespace,
        out=args.out,
        storage=args.storage,
        realtime=args.realtime,
        domain=args.domain,
        extra_params=extra,
        extra_files=args.params_file,
    )
    mode = "real time" if args.no_lockstep else "lock-step"
    print(
        f"running {scenario.name} through the node graph ({mode}, {len(runner.plan.names)} nodes "
        f"in {len(runner.plan.processes)} processes, {args.grouping} grouping, "
        f"{scenario.duration:.1f} s simulated, ROS_DOMAIN_ID {runner.domain}) -> {runner.folder}"
    )
    result = runner.run()
    loop = f", sample loop {scenario.duration / result.loop_s:.2f} x" if result.loop_s else ""
    print(
        f"graph finished in {result.wall_s:.1f} s wall "
        f"({scenario.duration / result.wall_s:.2f} x real time{loop})"
    )
    if not result.ok:
        for failure in result.failures:
            print(f"FAILED: {failure}", file=sys.stderr)
        return 1
    if args.no_analysis:
        return 0
    metrics = analyse_run(result.folder, scenario, print_table=True, published=result.samples)
    return 0 if metrics["outcome"]["ok"] else 3


if __name__ == "__main__":
    sys.exit(main())
