"""Port bases for tests that start a whole environment or match: every port a run uses above
the base is free for TCP and UDP when it is drawn."""

from __future__ import annotations

import random
import socket
from pathlib import Path

#: the ports above a base that a run uses: the environment's (``Ports.offset``: base+1 .. base+21)
#: and the drills' UDP relays and TCP proxies (``match_runner.drills.faults``: base+30 .. base+37)
USED_PORTS = (*range(0, 22), *range(30, 38))


def _ephemeral_low() -> int:
    """The lowest port the kernel hands out to clients (Linux; 32768 elsewhere)."""
    try:
        return int(Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return 32768


def free_port_base() -> int:
    """A base whose used ports (``USED_PORTS`` above it) are free for TCP and UDP right now.
    Bases are drawn at random below the ephemeral range: on a busy host thousands of ephemeral
    ports are taken or in TIME_WAIT, and a run's ports there could be any client's next one."""
    low = min(_ephemeral_low(), 65536) - max(USED_PORTS) - 1
    for _ in range(500):
        base = random.randrange(20000, max(20001, low)) // 20 * 20
        try:
            for port in (base + d for d in USED_PORTS):
                for kind in (socket.SOCK_STREAM, socket.SOCK_DGRAM):
                    with socket.socket(socket.AF_INET, kind) as s:
                        s.bind(("127.0.0.1", port))
        except OSError:
            continue
        return base
    raise RuntimeError("no free port range")
