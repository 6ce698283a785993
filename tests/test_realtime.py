"""The node processes' transport: they talk DDS without shared memory by default.

A process joining the domain over Fast DDS's shared-memory transport stalls
the graph about 330 ms beside busy processes (``benchmarks/join_stall.py``),
so a node process leaves shared memory out (``dds.shared_memory`` off, the
default; auto: only with the realtime option).  How depends on the discovery range:
rmw_fastrtps builds LOCALHOST's transports itself, with shared memory,
whatever ``FASTDDS_BUILTIN_TRANSPORTS`` says.
"""

import json
import os
import subprocess
import sys

import pytest

from rosutil import new_domain
from throttle_nodes import realtime

TRANSPORT_VARS = (
    *realtime.TRANSPORT_CHOSEN_BY,
    "ROS_AUTOMATIC_DISCOVERY_RANGE",
    "RMW_IMPLEMENTATION",
)


@pytest.fixture
def clean_env(monkeypatch):
    for name in TRANSPORT_VARS:
        monkeypatch.delenv(name, raising=False)
    return monkeypatch


def test_subnet_range_takes_the_builtin_transports_to_udp(clean_env):
    assert "UDPv4 only" in realtime.choose_transport(shared_memory=False)
    assert os.environ["FASTDDS_BUILTIN_TRANSPORTS"] == "UDPv4"
    assert "ROS_AUTOMATIC_DISCOVERY_RANGE" not in os.environ  # the reach is the user's


def test_localhost_range_becomes_the_loopback_profile(clean_env):
    clean_env.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    assert "loopback only" in realtime.choose_transport(shared_memory=False)
    profile = os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"]
    assert profile.endswith(realtime.LOOPBACK_PROFILE) and os.path.isfile(profile)
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    text = open(profile).read()
    # still nothing off the host: the loopback is the only interface, and no shared memory
    assert "<address>127.0.0.1</address>" in text and "SHM" not in text


@pytest.mark.parametrize(
    "env, shared_memory, said",
    [
        ({}, True, "with shared memory"),
        ({"FASTRTPS_DEFAULT_PROFILES_FILE": "/etc/mine.xml"}, False, "FASTRTPS_DEFAULT_PROFILES"),
        ({"FASTDDS_BUILTIN_TRANSPORTS": "SHM"}, False, "FASTDDS_BUILTIN_TRANSPORTS"),
        ({"ROS_STATIC_PEERS": "10.0.0.2"}, False, "ROS_STATIC_PEERS"),
        ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}, False, "RANGE=OFF"),
        ({"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}, False, "rmw_cyclonedds_cpp"),
    ],
)
def test_what_the_environment_chose_is_left_alone(clean_env, env, shared_memory, said):
    for name, value in env.items():
        clean_env.setenv(name, value)
    assert said in realtime.choose_transport(shared_memory)
    assert {n: os.environ.get(n) for n in TRANSPORT_VARS if os.environ.get(n)} == env


@pytest.mark.parametrize("shared_memory, changed", [("auto", False), ("on", False), ("off", True)])
def test_without_a_priority_only_off_takes_shared_memory_away(clean_env, shared_memory, changed):
    """``dds.shared_memory`` auto means Fast DDS's default for a process on the default
    scheduler (priority 0: nothing else of the realtime option is applied either); off takes
    shared memory away there too."""
    report = realtime.apply(0, shared_memory=shared_memory)
    assert report["realtime"].startswith("off")
    assert ("FASTDDS_BUILTIN_TRANSPORTS" in os.environ) is changed
    assert ("transport" in report) is changed


def test_shared_memory_is_off_by_default(clean_env, tmp_path):
    """A node started from a file that does not name ``dds.shared_memory`` (as
    ``config/defaults.yaml`` and every scenario) leaves shared memory out, realtime option or
    not: the process reads ``off`` from the schema's default and ``apply`` takes UDP."""
    from throttle_nodes.process import realtime_settings
    from throttle_nodes.speed_surface import SpeedSurfaceNode

    empty = tmp_path / "p.yaml"
    empty.write_text("/**:\n  ros__parameters:\n    lambda1: 10.0\n")
    priority, _, _, shared_memory, background = realtime_settings([SpeedSurfaceNode], [str(empty)])
    assert (priority, shared_memory, background) == (0, "off", False)
    assert "transport" in realtime.apply(priority, shared_memory=shared_memory)
    assert os.environ["FASTDDS_BUILTIN_TRANSPORTS"] == "UDPv4"


_PEER = """
import json, os, sys, time
from throttle_nodes import realtime
told = realtime.choose_transport(sys.argv[1] == "shm") if sys.argv[1] != "tool" else "tool"
import rclpy
from std_msgs.msg import UInt32
rclpy.init()
node = rclpy.create_node("peer_" + sys.argv[1])
got = []
if sys.argv[1] == "tool":
    node.create_subscription(UInt32, "count", lambda m: got.append(m.data), 10)
else:
    pub = node.create_publisher(UInt32, "count", 10)
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end:
    if sys.argv[1] != "tool":
        pub.publish(UInt32(data=len(got)))
    rclpy.spin_once(node, timeout_sec=0.02)
segments = sum("/dev/shm/fastrtps" in line for line in open("/proc/self/maps"))
print(json.dumps({"told": told, "segments": segments, "received": len(got)}), flush=True)
# closed as the node processes close (throttle_nodes.process): the node and the context, then
# os._exit, not the interpreter's finalization (a tool that had printed its counts once hung
# there past the test's 30 s)
node.destroy_node()
rclpy.try_shutdown()
os._exit(0)
"""


@pytest.mark.parametrize(
    "transport, tool_range", [("udp", "LOCALHOST"), ("udp", "SUBNET"), ("shm", "LOCALHOST")]
)
def test_a_realtime_process_reaches_a_tool_without_shared_memory(transport, tool_range):
    """A publisher after ``choose_transport`` on the runner's LOCALHOST range, a subscriber as a
    user's tool starts (Fast DDS's default transports; LOCALHOST, or SUBNET: the ROS default).
    With shared memory left out the publisher maps no Fast DDS segment (/dev/shm/fastrtps_*:
    the transport's ports and buffers) and the tool still hears it; with
    ``dds.shared_memory`` on both map segments, which shows the count can see them."""
    base = {k: v for k, v in os.environ.items() if k not in TRANSPORT_VARS}
    base["ROS_DOMAIN_ID"] = str(new_domain())
    tool_env = {**base, "ROS_AUTOMATIC_DISCOVERY_RANGE": tool_range}
    run = [sys.executable, "-c", _PEER]
    tool = subprocess.Popen([*run, "tool", "6"], env=tool_env, stdout=subprocess.PIPE, text=True)
    peer = subprocess.run(
        [*run, transport, "6"],
        env={**base, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
        capture_output=True,
        text=True,
    )
    heard = json.loads(tool.communicate(timeout=30)[0])
    assert peer.returncode == 0, peer.stderr
    said = json.loads(peer.stdout)
    if transport == "udp":
        assert "loopback only" in said["told"]
        assert said["segments"] == 0
    else:
        assert said["segments"] > 0
    assert heard["segments"] > 0  # the tool keeps Fast DDS's default
    assert heard["received"] > 0


@pytest.mark.parametrize(
    "grouping, pins",
    [
        # the plant apart: on the first CPU with the recorder and the manager, which its
        # SCHED_FIFO priority preempts; the control container alone on the last
        ("control", {"engine_plant": "0", "recorder": "0", "speed_surface": "1"}),
        # one real-time process: on the last CPU, the rest on the first
        ("single", {"engine_plant": "1", "speed_surface": "1"}),
        # six real-time processes at one priority are not pinned (see cpu_pins)
        ("isolated", {}),
    ],
)
def test_the_realtime_option_pins_the_chain_alone_on_the_last_cpu(monkeypatch, grouping, pins):
    """Priorities as ros2_control sets them (driver 60 above the chain's 50, the rest 0), and
    the CPUs of :func:`graph.cpu_pins` on a 2-CPU machine."""
    from throttle_bringup import graph

    monkeypatch.setattr(graph.os, "cpu_count", lambda: 2)
    run = graph.plan("fig11_experiment_3hz", grouping=grouping, realtime=True)
    got = run.overrides
    assert got["engine_plant"]["realtime.priority"] == graph.DRIVER_PRIORITY == 60
    assert got["speed_surface"]["realtime.priority"] == graph.REALTIME_PRIORITY == 50
    assert got["recorder"]["realtime.priority"] == 0
    cpus = {name: values.get("realtime.cpus") for name, values in got.items()}
    if not pins:
        assert set(cpus.values()) == {None}
    for name, cpu in pins.items():
        assert cpus[name] == cpu, name
    # every node of a process has the same CPUs (a process takes its highest-priority node's)
    for process in run.processes:
        assert len({cpus[n] for n in process.nodes}) == 1, process.name


_FAULTS = """
import resource, sys
from throttle_nodes import realtime
said = realtime.keep_heap(int(sys.argv[1])) if sys.argv[1] != "0" else "none"
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
block = bytearray(16 << 20)   # 16 MiB, zero-filled: every page written once
block[::4096] = b"x" * (len(block) // 4096)
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before, said)
"""


def test_the_heap_reserve_leaves_a_large_message_no_page_to_fault_in():
    """What ``realtime.lock_memory`` adds to mlockall (:func:`realtime.keep_heap`).

    A fresh 16 MiB block is 16 MiB / 4 KiB = 4096 pages: without the reserve each is
    faulted in when first written (at least 4096 minor faults).  After 64 MiB of heap has
    been prefaulted and kept (no trim, no mmap for large blocks), the block is carved from
    present pages: no fault per page (allowing 100 for the interpreter's own small
    allocations).  Counted, not timed (the time this saves: ``benchmarks/heap_reserve.py``).
    """
    counts = {}
    for reserve in (0, realtime.HEAP_RESERVE_MB):
        out = subprocess.run(
            [sys.executable, "-c", _FAULTS, str(reserve)],
            capture_output=True,
            text=True,
            check=True,
        )
        faults, said = out.stdout.split(" ", 1)
        counts[reserve] = int(faults)
    assert counts[0] >= 4096, counts
    assert counts[realtime.HEAP_RESERVE_MB] < 100, (counts, said)
    assert "prefaulted and kept" in said


_BACKGROUND = """
import json, os, sys, threading
from throttle_nodes import realtime
said = realtime.apply(0, background=sys.argv[1] == "on")
seen = {}
def look():
    tid = threading.get_native_id()
    seen["thread"] = [os.sched_getscheduler(tid), os.getpriority(os.PRIO_PROCESS, tid)]
t = threading.Thread(target=look)
t.start()
t.join()
seen["main"] = [os.sched_getscheduler(0), os.getpriority(os.PRIO_PROCESS, 0)]
seen["said"] = said.get("scheduler", "")
print(json.dumps(seen))
"""


def _in_a_process(code: str, arg: str) -> dict:
    """What ``code`` (given ``arg``) prints as JSON, run in a fresh Python process."""
    out = subprocess.run(
        [sys.executable, "-c", code, arg],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"},
    )
    return json.loads(out.stdout)


@pytest.mark.parametrize("background", ["on", "off"])
def test_a_background_process_and_the_threads_it_starts_run_batch_at_nice_10(background):
    """``realtime.background`` (sched(7)): SCHED_BATCH, so the process's wake-ups do not
    preempt a running thread, and nice 10, a CFS weight of 110 against a default thread's
    1024.  Applied before the process starts a thread, so a thread started later (rclpy's and
    DDS's) inherits both; without it the process stays SCHED_OTHER at the nice it was given."""
    seen = _in_a_process(_BACKGROUND, background)
    inherited = os.getpriority(os.PRIO_PROCESS, 0)
    if background == "on":
        want = [os.SCHED_BATCH, max(inherited, realtime.BACKGROUND_NICE)]
        assert seen["said"].startswith("SCHED_BATCH, nice"), seen
    else:
        want = [os.SCHED_OTHER, inherited]
        assert seen["said"] == ""
    assert seen["main"] == seen["thread"] == want, seen


_PIN = """
import json, os, sys
from throttle_nodes import realtime
said = realtime.apply(0, cpus=sys.argv[1])
print(json.dumps({"said": said.get("cpus", ""), "cpus": sorted(os.sched_getaffinity(0))}))
"""


def test_a_process_without_a_priority_is_pinned_where_asked():
    """``realtime.cpus`` without a priority pins the process (sched_setaffinity needs no
    privilege), and says so; a CPU the process may not use is refused with the reason, the
    affinity left as it was.  Each in a process of its own, as a node process applies it."""
    have = sorted(os.sched_getaffinity(0))
    last = have[-1]
    got = _in_a_process(_PIN, str(last))
    if len(have) >= 2:
        assert got == {"said": f"pinned to [{last}]", "cpus": [last]}
    else:
        assert got["said"].startswith("not applied") and got["cpus"] == have
    missing = max(have) + 1 + os.cpu_count()
    got = _in_a_process(_PIN, str(missing))
    assert got["said"] == f"not applied: asked for [{missing}], the machine has {have}"
    assert got["cpus"] == have


def test_only_a_process_of_background_nodes_goes_to_the_background(tmp_path):
    """A container hosting a node of the sample's path stays on its scheduler even if another
    of its nodes asks for the background (the chain must not be slowed by its neighbour)."""
    from throttle_nodes.process import realtime_settings

    files = tmp_path / "p.yaml"
    files.write_text(
        "/**/recorder:\n  ros__parameters:\n    realtime.background: true\n"
        "/**/lifecycle_manager:\n  ros__parameters:\n    realtime.background: true\n"
    )

    def node(name):
        return type(name, (), {"NODE": name})

    recorder, manager, surface = node("recorder"), node("lifecycle_manager"), node("speed_surface")
    assert realtime_settings([recorder], [str(files)])[4] is True
    assert realtime_settings([recorder, manager], [str(files)])[4] is True
    assert realtime_settings([surface, recorder], [str(files)])[4] is False
    assert realtime_settings([surface], [str(files)])[4] is False


@pytest.mark.parametrize("grouping", ["isolated", "control", "single"])
def test_the_background_mode_file_moves_only_the_processes_off_the_path(grouping):
    """``config/modes/background.yaml`` names the recorder and the lifecycle manager; every
    process of the plan that hosts a node of the sample's path stays on its scheduler (in the
    single grouping the plant and the chain share one process, the recorder has its own), and
    without the file nothing moves (the default graph)."""
    from throttle_bringup import graph
    from throttle_core.config import config_dir
    from throttle_nodes.process import realtime_settings

    mode = config_dir() / "modes" / "background.yaml"

    def background(extra):
        run = graph.plan("fig11_experiment_3hz", grouping=grouping, extra_files=extra)
        files = [str(f) for f in run.files]
        out = set()
        for process in run.processes:
            classes = [type(n, (), {"NODE": n}) for n in process.nodes]
            if realtime_settings(classes, files)[4]:
                out.add(process.name)
        return out

    assert background([mode]) == {"recorder", "lifecycle_manager"}
    assert background([]) == set()
