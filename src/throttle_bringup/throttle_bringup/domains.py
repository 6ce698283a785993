"""ROS domain ids for runs on a shared machine: one per run, nobody else's.

Light on purpose (standard library only): the runner, the tests and
``tools/start_stop.py`` (under any Python with the workspace sourced) lease
domains here.
"""

from __future__ import annotations

import fcntl
import os
import socket
import tempfile
from pathlib import Path

#: Domains the runner picks from (Fast DDS uses domain ids up to 232).
DOMAIN_RANGE = range(110, 230)


def domain_in_use(domain: int) -> bool:
    """Whether a DDS participant of this host (any run, any vendor) is on ``domain``.

    RTPS' default port mapping (DDSI-RTPS 2.x, 9.6.1.1: PB 7400, DG 250, PG 2,
    d1 10) gives participant ``i`` of domain ``d`` the unicast discovery port
    7400 + 250 d + 10 + 2 i; a port of that series that cannot be bound is held.
    """
    base = 7400 + 250 * domain + 10
    for participant in range(120):  # (DG - d1) / PG ids fit between two domains
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            probe.bind(("0.0.0.0", base + 2 * participant))
        except OSError:
            return True
        finally:
            probe.close()
    return False


def choose_domain(start: int | None = None) -> tuple[int, object]:
    """A ROS domain nobody on this machine uses: (id, lock to keep while it runs).

    Runs of this project hold a lock file per domain; a domain whose discovery
    ports are held (:func:`domain_in_use`: someone else's ROS or DDS) is skipped.
    """
    folder = Path(tempfile.gettempdir()) / "throttle_domains"
    folder.mkdir(exist_ok=True)
    start = os.getpid() if start is None else start
    for i in range(len(DOMAIN_RANGE)):
        domain = DOMAIN_RANGE[(start + i) % len(DOMAIN_RANGE)]
        handle = open(folder / f"{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        if domain_in_use(domain):
            handle.close()
            continue
        return domain, handle
    raise RuntimeError(f"no free ROS domain id in {DOMAIN_RANGE.start}-{DOMAIN_RANGE.stop - 1}")
