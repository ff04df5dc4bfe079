"""What the engine is fed from (origins) and what it asks the network shell to do (effects)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

from google.protobuf.message import Message

from field_model import Team


class Channel(enum.Enum):
    """A UDP broadcast peer of the refbox."""

    PUBLIC = "public"
    CYAN = "cyan"
    MAGENTA = "magenta"

    @property
    def team(self) -> Team | None:
        """The team of a private channel (None for PUBLIC)."""
        return {Channel.CYAN: Team.CYAN, Channel.MAGENTA: Team.MAGENTA}.get(self)

    @staticmethod
    def of(team: Team) -> Channel:
        """The private channel of a team."""
        return Channel.CYAN if team is Team.CYAN else Channel.MAGENTA


@dataclass(frozen=True, slots=True)
class FromUdp:
    """A message received on a UDP peer; ``host`` is the sender's address if known."""

    channel: Channel
    host: str = ""


@dataclass(frozen=True, slots=True)
class TcpClient:
    """One TCP client of the refbox server (shell, referee tool, simulator), by the shell's id."""

    client: int


class AllTcp(enum.Enum):
    """Every connected TCP client."""

    ALL = "all-tcp"


ALL_TCP = AllTcp.ALL

Origin = FromUdp | TcpClient
Destination = Channel | AllTcp | TcpClient


@dataclass(frozen=True, slots=True)
class Outgoing:
    """Send ``message`` to ``destination`` (a UDP channel, every TCP client, or one client).
    One message object may go to several destinations and be sent again later: read-only."""

    destination: Destination
    message: Message


@dataclass(frozen=True, slots=True)
class RekeyTeamChannel:
    """Switch the team's private UDP peer to ``cipher`` with ``key``, or to plaintext if
    ``key`` is None (SetTeamName, wire-spec section 5.1). Applies to every later frame."""

    team: Team
    key: str | None
    cipher: str = "aes-128-cbc"


@dataclass(frozen=True, slots=True)
class LogEntry:
    """A line for the shell's structured log (the core never logs itself)."""

    level: str
    event: str
    fields: dict[str, Any] = field(default_factory=dict)


Effect = Outgoing | RekeyTeamChannel | LogEntry
