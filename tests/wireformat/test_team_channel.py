"""The team channel's key switch on the public GameState, as the teamserver and agents use it."""

from __future__ import annotations

from wireformat.codec import CryptoSettings
from wireformat.msgs.llsf_msgs import GameState_pb2
from wireformat.team_channel import team_channel_switch, team_named


def state(cyan: str = "", magenta: str = "") -> GameState_pb2.GameState:
    msg = GameState_pb2.GameState()
    msg.team_cyan, msg.team_magenta = cyan, magenta
    return msg


def test_the_name_for_the_colour_counts() -> None:
    assert team_named(state(cyan="Carologistics"), 0, "Carologistics")
    assert not team_named(state(cyan="Carologistics"), 1, "Carologistics")
    assert team_named(state(magenta="Other"), 1, "Other")


def test_named_switches_to_the_key_and_unnamed_back_to_plaintext() -> None:
    named = state(cyan="Carologistics")
    on = team_channel_switch(
        named, team_color=0, team_name="Carologistics", key="randomkey", encrypted=False
    )
    assert on == CryptoSettings("randomkey") and on.enabled
    assert (
        team_channel_switch(
            named, team_color=0, team_name="Carologistics", key="randomkey", encrypted=True
        )
        is None
    )
    off = team_channel_switch(
        state(), team_color=0, team_name="Carologistics", key="randomkey", encrypted=True
    )
    assert off is not None and not off.enabled


def test_without_a_key_the_channel_stays_plaintext() -> None:
    named = state(cyan="Carologistics")
    for key in (None, ""):
        assert (
            team_channel_switch(
                named, team_color=0, team_name="Carologistics", key=key, encrypted=False
            )
            is None
        )
