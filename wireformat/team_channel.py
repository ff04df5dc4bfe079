"""A team's channel to the referee box as a team program sees it: its local-mode ports and the
key switch on the public GameState (rules-2016.md section 3.4). No I/O.

The referee box encrypts a team's channel with the team's key (AES-128-CBC) once its public
GameState names the team for that colour, and goes back to plaintext when the name disappears.
The teamserver and every robot agent follow it with :func:`team_channel_switch`.
"""

from __future__ import annotations

from wireformat.codec import CryptoSettings
from wireformat.msgs.llsf_msgs import GameState_pb2

#: (send to, listen on) of a team channel by colour, local mode: the referee box's pair mirrored
TEAM_CHANNEL_PORTS = {"cyan": (4446, 4441), "magenta": (4447, 4442)}


def team_named(state: GameState_pb2.GameState, team_color: int, team_name: str) -> bool:
    """Whether the public GameState names ``team_name`` for ``team_color`` (0 cyan, 1 magenta)."""
    named = state.team_cyan if team_color == 0 else state.team_magenta
    return named == team_name


def team_channel_switch(
    state: GameState_pb2.GameState,
    *,
    team_color: int,
    team_name: str,
    key: str | None,
    encrypted: bool,
) -> CryptoSettings | None:
    """The crypto the team channel must switch to after ``state``, or None while it stays as
    it is (``encrypted``): the team's key once the GameState names the team, plaintext (no
    key) when it no longer does; always plaintext without a key."""
    want = bool(key) and team_named(state, team_color, team_name)
    if want == encrypted:
        return None
    return CryptoSettings(key) if want else CryptoSettings()
