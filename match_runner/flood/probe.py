"""What ``rcll flood`` reads from outside a service: its RSS, the kernel's view of a UDP
socket, and the ``transport stats`` lines of its JSON log."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wireformat.transport.report import EVENT


def rss_kib(pid: int) -> int:
    """VmRSS of process ``pid`` in KiB (``/proc/PID/status``)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise ValueError(f"no VmRSS for process {pid}")


@dataclass(frozen=True)
class UdpState:
    """One UDP socket as ``/proc/net/udp`` shows it."""

    rx_queue: int  # bytes received and not yet read by the process
    drops: int  # datagrams the kernel dropped (receive buffer full)


def udp_state(port: int, table: Path = Path("/proc/net/udp")) -> UdpState | None:
    """The socket bound to local ``port`` (any address), or None."""
    want = f"{port:04X}"
    for line in table.read_text().splitlines()[1:]:
        cols = line.split()
        if len(cols) < 13 or cols[1].rsplit(":", 1)[-1] != want:
            continue
        _tx, rx = cols[4].split(":")
        return UdpState(int(rx, 16), int(cols[-1]))
    return None


def transport_stats(log_path: Path, final_only: bool = False) -> dict[str, dict[str, Any]]:
    """The last ``transport stats`` line per socket label in a JSON log (the closing line of
    each socket with ``final_only``)."""
    out: dict[str, dict[str, Any]] = {}
    try:
        lines = log_path.read_text(errors="replace").splitlines()
    except OSError:
        return out
    for line in lines:
        try:
            entry = json.loads(line)
        except ValueError:
            continue
        if not isinstance(entry, dict) or entry.get("event") != EVENT:
            continue
        if final_only and not entry.get("final"):
            continue
        out[str(entry.get("socket"))] = entry
    return out
