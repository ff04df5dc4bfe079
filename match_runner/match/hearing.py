"""Whether each team hears its referee box, and if not, why (no I/O).

A team's programs hear the referee box on two UDP channels: the public one (GameState once a
second) and the team's own (AES with the team's key once the team is named; MachineReportInfo
during exploration, MachineInfo and RingInfo in production, each at least every 2 s). A team
that hears neither plays blind and scores nothing, and a match that goes on anyway says nothing
of it; so once the game has run ``HEARING_GAME_TIME`` game seconds and ``HEARING_WALL_TIME``
wall seconds, the runner checks every teamserver's log ("referee box heard") and ends the match
with the likely cause.
"""

from __future__ import annotations

from match_runner.match.settings import MatchSettings
from match_runner.match.team_logs import TeamActivity

HEARING_GAME_TIME = 10.0
"""Game seconds a running game may go before each team must have heard its channels."""
HEARING_WALL_TIME = 5.0
"""And wall seconds: a real refbox sends GameState once per wall second at any game speed."""


def deafness(settings: MatchSettings, teams: dict[str, TeamActivity]) -> str | None:
    """Why a team does not hear its referee box, or None if every team hears both channels."""
    address = settings.udp_host
    for t in settings.teams:
        activity = teams.get(t.color)
        if activity is None or not activity.ready:
            continue
        public_send = settings.ports.public[0]
        team_send = settings.ports.cyan[0] if t.color == "cyan" else settings.ports.magenta[0]
        if "public" not in activity.heard:
            return (
                f"team {t.name} ({t.color}) hears no GameState from the referee box on its "
                f"public port {public_send} (teamserver-{t.color}'s log has no 'referee box "
                f"heard'). Likely: the referee box sends its public channel to a unicast "
                f"address (a real 2016-1 refbox's shipped config sends to 127.0.0.1, and on one "
                f"host only one socket of a port gets a unicast datagram: set its public-peer, "
                f"cyan-peer and magenta-peer host to {address}, docs/match.md), or to other "
                f"ports than ours (--refbox-public SEND/RECV)"
            )
        if "team" not in activity.heard:
            if activity.undecryptable:
                return (
                    f"team {t.name} ({t.color}) hears its team channel but cannot decrypt it "
                    f"({activity.undecryptable} datagrams): wrong key (--key; the referee "
                    f"box's game/crypto-keys entry for {t.name})"
                )
            return (
                f"team {t.name} ({t.color}) hears GameState but nothing on its team channel "
                f"(port {team_send}): the referee box sends that channel to a unicast address "
                f"or other ports (--refbox-{t.color} SEND/RECV), or it does not know the team "
                f"name {t.name!r}"
            )
    return None
