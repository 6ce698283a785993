"""Real-time hygiene of a node process, opt-in: scheduler, CPU pinning, memory lock, GC.

Following ros2_control's convention (the controller manager's
``thread_priority``, ``cpu_affinity`` and ``lock_memory``): with
``realtime.priority`` > 0 the process runs under ``SCHED_FIFO`` at that
priority (the control chain above the recorder), is pinned to
``realtime.cpus`` where given, locks its memory (``mlockall``) so no page
fault stalls a sample, and freezes the garbage collector after start-up:
everything allocated so far moves to a generation that is never scanned, and
the cyclic collector runs only when the loop is idle
(:class:`IdleCollector`), never in the middle of a sample.

Every node process, with the option or without it, talks DDS without shared
memory (:func:`choose_transport`) unless ``dds.shared_memory`` keeps it
(``off``, the default; ``on``; ``auto``: off only for a process with a
priority): beside busy processes, a process joining the domain over Fast
DDS's shared-memory transport has been measured to stall the graph about
330 ms (``benchmarks/join_stall.py``), with the option long enough for the
actuator's watchdog to trip when its own process was not held too.  UDP on
the loopback was measured to cost 0.1-0.6 ms of latency median in real time
and nothing in lock-step (README, Timing).

Without a priority, ``realtime.background`` puts a process off the sample's
path under ``SCHED_BATCH`` at nice 10 (:func:`run_in_background`, no
privilege needed): ``config/modes/background.yaml`` sets it for the recorder
and the lifecycle manager, so their wake-ups wait for the plant and the chain
instead of preempting them (opt-in: measured side by side, its effect was
within the host's spread; README, Timing).
``realtime.cpus`` pins a process with a priority or without one (affinity needs
no privilege).

Every step reports what it did or why it could not (not root, no RT budget,
fewer CPUs than asked): :func:`apply` returns the lines, the nodes log them and
put them on ``/diagnostics``.  With priority 0 nothing is changed but the
transport (``dds.shared_memory`` off, the default).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import os
import subprocess
import sys
import time

from throttle_core.config import config_dir
from throttle_core.schemas import RT_BACKGROUND, RT_CPUS, RT_LOCK, RT_SHM

MCL_CURRENT, MCL_FUTURE = 1, 2
#: glibc's mallopt parameters (malloc.h): the heap's trim threshold, the most mmap'd chunks.
M_TRIM_THRESHOLD, M_MMAP_MAX = -1, -4
#: Heap prefaulted and kept when memory is locked [MiB]: a large message's take (the C
#: message, the bytes and the Python array of an 8 MB parameter request: about 3 x 8 MB)
#: then reuses locked pages instead of faulting fresh ones in, with the GIL held and the whole
#: process waiting (what that saves: benchmarks/heap_reserve.py, the README's Safety).
HEAP_RESERVE_MB = 64


def libc():
    """The C library, for the calls Python's ``os`` lacks (``mlockall``, ``prctl``)."""
    return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)


def _cpus(text: str) -> set[int]:
    return {int(c) for c in text.split(",") if c.strip()}


#: Environment variables with which a user already chooses Fast DDS's transports or peers.
TRANSPORT_CHOSEN_BY = (
    "FASTDDS_BUILTIN_TRANSPORTS",
    "FASTRTPS_DEFAULT_PROFILES_FILE",
    "FASTDDS_DEFAULT_PROFILES_FILE",
    "ROS_STATIC_PEERS",
)
#: The participant profile of a real-time process on a LOCALHOST domain (config/dds/).
LOOPBACK_PROFILE = "dds/loopback_udp.xml"


def choose_transport(shared_memory: bool) -> str:
    """Before rclpy starts: take Fast DDS's shared-memory transport away, unless asked not to.

    ``ROS_AUTOMATIC_DISCOVERY_RANGE`` unset or SUBNET: ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``.
    LOCALHOST: rmw_fastrtps then sets the transports itself (shared memory and loopback UDP)
    and ignores that variable, so the range becomes SYSTEM_DEFAULT with the loopback-only UDP
    profile :data:`LOOPBACK_PROFILE` (still nothing off the host).  Anything the environment
    already chose (a profile, static peers, another range, another RMW) is left as it is.
    """
    rmw = os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    if rmw != "rmw_fastrtps_cpp":
        return f"left to {rmw} (not Fast DDS)"
    if shared_memory:
        return "Fast DDS's default, with shared memory (dds.shared_memory on)"
    chosen = [name for name in TRANSPORT_CHOSEN_BY if os.environ.get(name)]
    if chosen:
        return "left as the environment chooses it (" + ", ".join(chosen) + ")"
    reach = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "")
    if reach in ("", "SUBNET"):
        os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
        return "UDPv4 only, no shared memory (FASTDDS_BUILTIN_TRANSPORTS=UDPv4)"
    if reach == "LOCALHOST":
        profile = config_dir() / LOOPBACK_PROFILE
        if not profile.is_file():
            return f"Fast DDS's default, with shared memory: {profile} is missing"
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
        return (
            f"UDPv4 on the loopback only, no shared memory ({profile.name}; discovery range "
            "SYSTEM_DEFAULT in place of LOCALHOST, which brings shared memory back)"
        )
    return f"left as ROS_AUTOMATIC_DISCOVERY_RANGE={reach} has it"


def pin(cpus: str, report: dict) -> None:
    """Pin this process to ``cpus`` (``realtime.cpus``; no privilege needed), into ``report``."""
    wanted = _cpus(cpus)
    if not wanted:
        return
    available = os.sched_getaffinity(0)
    if not wanted <= available or len(available) < 2:
        report["cpus"] = (
            f"not applied: asked for {sorted(wanted)}, the machine has {sorted(available)}"
        )
    else:
        os.sched_setaffinity(0, wanted)
        report["cpus"] = f"pinned to {sorted(wanted)}"


def apply(
    priority: int,
    cpus: str = RT_CPUS.default,
    lock_memory: bool = RT_LOCK.default,
    shared_memory: str = RT_SHM.default,
    background: bool = RT_BACKGROUND.default,
) -> dict:
    """Apply the settings to this process; return ``{setting: what happened}``.

    ``shared_memory`` (``dds.shared_memory``): ``off`` (the default), ``on``, or ``auto`` (off
    with a priority set, Fast DDS's default otherwise).  ``background``
    (``realtime.background``, without a priority): :func:`run_in_background`."""
    report: dict = {}
    udp = shared_memory == "off" or (shared_memory == "auto" and priority > 0)
    if priority <= 0:
        report["realtime"] = "off (realtime.priority 0)"
        if background:
            report["scheduler"] = run_in_background()
        pin(cpus, report)
        if udp:
            report["transport"] = choose_transport(False)
        return report
    # called before the process starts any thread: every thread it starts inherits these
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        report["scheduler"] = f"SCHED_FIFO priority {priority}"
    except PermissionError:
        report["scheduler"] = "not applied: SCHED_FIFO needs root or CAP_SYS_NICE"
    except OSError as exc:
        report["scheduler"] = (
            f"not applied: {exc.strerror} (is there an RT budget, "
            "/proc/sys/kernel/sched_rt_runtime_us?)"
        )
    pin(cpus, report)
    if lock_memory:
        report["memory"] = lock(HEAP_RESERVE_MB)[1]
    report["transport"] = choose_transport(not udp)
    return report


#: Nice value of a background process (``realtime.background``): a CFS weight of 110 against
#: the chain's 1024 (sched(7)), a tenth of a CPU's share beside it, where the recorder needs less.
BACKGROUND_NICE = 10


def run_in_background() -> str:
    """``SCHED_BATCH`` at nice :data:`BACKGROUND_NICE`, for a process off the sample's path.

    sched(7): the scheduler takes a batch thread for CPU-bound, so its wake-ups do not preempt
    a running thread, and nice 10 gives it a tenth of a default thread's share; neither needs a
    privilege.  The recorder and the lifecycle manager then wait for the plant and the chain
    instead of cutting into their sample (``make timing-background`` compares it with the
    default side by side).  Called before the process starts a thread, so every thread rclpy
    and DDS start inherit it.
    """
    try:
        os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
    except OSError as exc:
        return f"background not applied: SCHED_BATCH refused ({exc.strerror})"
    try:
        os.setpriority(os.PRIO_PROCESS, 0, max(os.getpriority(os.PRIO_PROCESS, 0), BACKGROUND_NICE))
    except OSError as exc:
        return f"SCHED_BATCH (background); nice not applied ({exc.strerror})"
    nice = os.getpriority(os.PRIO_PROCESS, 0)
    return f"SCHED_BATCH, nice {nice} (background: off the sample's path)"


def lock(reserve_mb: int = HEAP_RESERVE_MB) -> tuple[bool, str]:
    """Lock the process's memory (mlockall) and, with ``reserve_mb`` > 0, keep a prefaulted heap
    reserve (:func:`keep_heap`); (locked, what happened)."""
    if libc().mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        return False, f"not locked: {os.strerror(ctypes.get_errno())} (RLIMIT_MEMLOCK?)"
    if reserve_mb <= 0:
        return True, "locked (mlockall)"
    return True, "locked (mlockall); " + keep_heap(reserve_mb)


def keep_heap(reserve_mb: int) -> str:
    """With memory locked: keep what the heap frees, serve large blocks from it, prefault it.

    The real-time Linux convention for locked memory (mlockall(2), mallopt(3)): freed memory is
    never returned to the kernel (``M_TRIM_THRESHOLD`` off) and large blocks come from the heap,
    not from fresh mappings (``M_MMAP_MAX`` 0), so after ``reserve_mb`` MiB is allocated, touched
    and freed once, an allocation of that order finds locked, present pages.
    """
    c = libc()
    c.malloc.restype = ctypes.c_void_p
    c.malloc.argtypes = [ctypes.c_size_t]
    c.free.argtypes = [ctypes.c_void_p]
    if not (c.mallopt(M_TRIM_THRESHOLD, -1) and c.mallopt(M_MMAP_MAX, 0)):
        return "heap reserve not applied: mallopt refused"
    size = reserve_mb << 20
    block = c.malloc(size)
    if not block:
        return f"heap reserve not applied: {reserve_mb} MiB not available"
    ctypes.memset(block, 0, size)
    c.free(block)
    return f"{reserve_mb} MiB of heap prefaulted and kept (mallopt: no trim, no mmap)"


def available() -> bool:
    """Whether a process of this machine may run under SCHED_FIFO (tried in a child process)."""
    probe = "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True).returncode == 0


def freeze_gc() -> str:
    """After start-up (the heap is already frozen): stop automatic collections altogether."""
    gc.disable()
    return "automatic garbage collection off; collects only right after a sample's command"


class IdleCollector:
    """With automatic collection off: collect where a sample's work has just ended.

    Called right after a node has sent its sample's output (the command, for
    the actuator; the plant after taking it), at most once every
    ``min_interval_s``, and only while automatic collection is off.  Young
    objects every time, everything every tenth time, so no cycle outlives
    ten seconds.
    """

    def __init__(self, min_interval_s: float = 1.0):
        self.min_interval_s = min_interval_s
        self._last = time.monotonic()
        self.collections = 0

    def __call__(self):
        """Collect if automatic collection is off and enough time has passed."""
        if gc.isenabled():
            return
        now = time.monotonic()
        if now - self._last >= self.min_interval_s:
            gc.collect(2 if self.collections % 10 == 9 else 0)
            self._last = now
            self.collections += 1


#: The process's collector (the garbage collector is process-wide).
IDLE = IdleCollector()


class GcMonitor:
    """Counts the cyclic garbage collector's pauses and keeps the longest (for diagnostics)."""

    def __init__(self):
        self.pauses = 0
        self.longest_ms = 0.0
        self.slow = 0
        self._start = 0.0
        gc.callbacks.append(self._callback)

    def _callback(self, phase, info):
        if phase == "start":
            self._start = time.perf_counter()
            return
        ms = (time.perf_counter() - self._start) * 1e3
        self.pauses += 1
        self.slow += ms > 5.0
        self.longest_ms = max(self.longest_ms, ms)

    def reset(self):
        """Count from now on (the end of start-up)."""
        self.pauses, self.longest_ms, self.slow = 0, 0.0, 0

    def values(self) -> dict:
        """Pauses since start-up, those over 5 ms, and the longest [ms]."""
        return {
            "gc.pauses": self.pauses,
            "gc.over_5ms": self.slow,
            "gc.longest_ms": self.longest_ms,
        }
