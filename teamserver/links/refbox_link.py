"""The referee-box link as a real team has it: the public peer and the team peer.

The team peer switches to AES-128-CBC with the team's key once the public GameState names the
team, and back to plaintext when the name disappears (as robots do, examples/robot_client.py).
Until then the referee box may already encrypt: those datagrams are dropped quietly. Nothing here
talks to the referee box's TCP port.

The first GameState on the public channel and the first message on the team channel are logged
("referee box heard"), and datagrams on the encrypted team channel that do not decrypt are
counted and logged ("team channel undecryptable", the first and then every 100th): a team that
hears nothing can then be told why (``rcll match`` checks it).
"""

from __future__ import annotations

from collections.abc import Callable

import structlog
from google.protobuf.message import Message

from wireformat.errors import ProtocolError
from wireformat.msgs.llsf_msgs import GameState_pb2
from wireformat.team_channel import team_channel_switch
from wireformat.transport import Address, BroadcastPeer, Received

log = structlog.get_logger("teamserver.refbox")


class RefboxLink:
    def __init__(
        self,
        host: str,
        public: tuple[int, int],
        team: tuple[int, int],
        team_name: str,
        team_color: int,
        key: str | None,
        on_message: Callable[[Message], None],
    ) -> None:
        self.team_name = team_name
        self.team_color = team_color
        self.key = key
        self._on_message = on_message
        self.dropped = 0
        self.undecryptable = 0  # team-channel datagrams that failed with our key set
        self.heard: set[str] = set()  # "public" (a GameState), "team" (any message)
        self.public = BroadcastPeer(host, public[0], public[1], on_message=self._on_public)
        self.team = BroadcastPeer(
            host, team[0], team[1], on_message=self._on_team, on_error=self._on_team_error
        )

    async def start(self) -> None:
        await self.public.start()
        await self.team.start()

    def close(self) -> None:
        self.public.close()
        self.team.close()

    def send(self, message: Message) -> None:
        """Send on the team channel (MachineReport, PrepareMachine)."""
        self.team.send(message)

    def _first(self, channel: str, source: Address) -> None:
        if channel not in self.heard:
            self.heard.add(channel)
            log.info("referee box heard", channel=channel, source=f"{source[0]}:{source[1]}")

    def _on_public(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, GameState_pb2.GameState):
            self._first("public", received.source)
            switch = team_channel_switch(
                msg, team_color=self.team_color, team_name=self.team_name, key=self.key,
                encrypted=self.team.crypto.enabled,
            )  # fmt: skip
            if switch is not None:
                self.team.set_crypto(switch)
                log.info("team channel", encrypted=switch.enabled)
        self._on_message(msg)

    def _on_team(self, received: Received) -> None:
        self._first("team", received.source)
        self._on_message(received.message)

    def _on_team_error(self, error: ProtocolError, source: Address) -> None:
        self.dropped += 1  # e.g. encrypted before our name was in GameState
        if self.team.crypto.enabled:
            self.undecryptable += 1
            if self.undecryptable % 100 == 1:
                log.warning(
                    "team channel undecryptable", count=self.undecryptable, error=str(error),
                    source=f"{source[0]}:{source[1]}",
                )  # fmt: skip
