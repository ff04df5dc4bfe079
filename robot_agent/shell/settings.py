"""Who the robot is and where its peers are; defaults run a local match (docs/robot-agent.md)."""

from __future__ import annotations

from dataclasses import dataclass

from field_model import Team
from wireformat.team_auth import TEAM_LINK_PORTS
from wireformat.team_channel import TEAM_CHANNEL_PORTS
from wireformat.transport import Backoff

RECONNECT = Backoff(initial=0.1, maximum=1.0)  # wall s between attempts: back soon after a restart


@dataclass(frozen=True)
class AgentSettings:
    """Settings of one agent process (the CLI options of ``rcll agent``)."""

    team_name: str = "Carologistics"
    color: str = "cyan"
    number: int = 1
    key: str = "randomkey"  # the team's key (team channel, team link); "": plaintext only
    sim: tuple[str, int] = ("127.0.0.1", 4450)
    teamserver: tuple[str, int] | None = None  # default: 127.0.0.1 and the colour's port
    refbox_host: str = "127.0.0.1"
    public: tuple[int, int] = (4445, 4444)  # (send to, listen on)
    team_channel: tuple[int, int] | None = None  # default by colour (TEAM_CHANNEL_PORTS)
    reconnect: Backoff = RECONNECT
    welcome_timeout: float = 30.0  # wall seconds to wait for the simulator's welcome

    def __post_init__(self) -> None:
        if self.color not in TEAM_CHANNEL_PORTS:
            raise ValueError(f"colour must be cyan or magenta, not {self.color!r}")
        if self.number < 1:
            raise ValueError("the robot number must be at least 1")

    @property
    def team(self) -> Team:
        return Team.CYAN if self.color == "cyan" else Team.MAGENTA

    @property
    def teamserver_address(self) -> tuple[str, int]:
        return self.teamserver or ("127.0.0.1", TEAM_LINK_PORTS[self.color])

    @property
    def team_ports(self) -> tuple[int, int]:
        return self.team_channel or TEAM_CHANNEL_PORTS[self.color]


def host_port(text: str, what: str) -> tuple[str, int]:
    """``HOST:PORT`` -> (host, port); raises ValueError."""
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"{what} wants HOST:PORT, e.g. 127.0.0.1:4450, got {text!r}")
    return host.strip("[]"), int(port)


def port_pair(text: str, what: str) -> tuple[int, int]:
    """``SEND/RECV`` -> (send, recv); raises ValueError."""
    send, sep, recv = text.partition("/")
    if not sep or not send.isdigit() or not recv.isdigit():
        raise ValueError(f"{what} wants SEND/RECV ports, e.g. 4446/4441, got {text!r}")
    return int(send), int(recv)
