"""Whether the TCP ports a run's children will listen on are free, checked before any starts.

A port that is taken means another referee box or simulator (or an earlier run) holds it. The
run must stop there: a child that cannot bind would exit, and anything that then probes or
connects to that port would reach the foreign program instead of ours.
"""

from __future__ import annotations

import socket
from dataclasses import dataclass

#: the referee box's broadcast address on loopback: every program of a team on this host (its
#: teamserver and its agents) hears the channels; a unicast datagram reaches only one of the
#: sockets bound to a port
LOOPBACK_BROADCAST = "127.255.255.255"


@dataclass(frozen=True)
class Ports:
    """Every port of one environment; the defaults are the real refbox's local setup."""

    refbox_tcp: int = 4444
    public: tuple[int, int] = (4444, 4445)  # the refbox's send / receive port
    cyan: tuple[int, int] = (4441, 4446)
    magenta: tuple[int, int] = (4442, 4447)
    robots: int = 4450
    teamservers: tuple[int, int] = (4460, 4461)  # the cyan and magenta robot servers (TCP)

    @staticmethod
    def offset(base: int) -> Ports:
        """All ports shifted by ``base - 4440`` (several environments on one host)."""
        d = base - 4440
        return Ports(
            4444 + d,
            (4444 + d, 4445 + d),
            (4441 + d, 4446 + d),
            (4442 + d, 4447 + d),
            4450 + d,
            (4460 + d, 4461 + d),
        )


class PortInUse(RuntimeError):
    """A port a child needs is held by another program."""

    def __init__(self, port: int, role: str) -> None:
        super().__init__(
            f"port {port} ({role}) is already in use, probably by another referee box or "
            f"simulator; stop it, or move every port of this run with --port-base "
            f"(e.g. --port-base {4440 + 100 * (1 + (port - 4440) // 100)})"
        )
        self.port = port
        self.role = role


def tcp_port_free(port: int) -> bool:
    """True if a listening socket could bind ``port`` as our servers do ('::' dual-stack with
    SO_REUSEADDR; IPv4 all-addresses without IPv6): a listener on any local address blocks it."""
    family, host = (socket.AF_INET6, "::") if socket.has_ipv6 else (socket.AF_INET, "0.0.0.0")
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if family == socket.AF_INET6:
            sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 0)
        try:
            sock.bind((host, port))
        except OSError:
            return False
    return True


def check_free(ports: dict[int, str]) -> None:
    """Raise :class:`PortInUse` for the first taken port of ``{port: role}``."""
    for port, role in ports.items():
        if not tcp_port_free(port):
            raise PortInUse(port, role)
