"""The runner's referee decisions without processes: which phase change the match's settings ask
for at which game state, each asked once; and the per-team options of ``rcll match``."""

from __future__ import annotations

from pathlib import Path

import click
import pytest

from match_runner.match.cli import per_team
from match_runner.match.match import Match
from match_runner.match.settings import MatchSettings, TeamEntry


def _referee(tmp_path: Path, **changes: object) -> tuple[Match, list[str]]:
    settings = MatchSettings(run_dir=tmp_path, **changes)  # type: ignore[arg-type]
    game = Match(settings)
    sent: list[str] = []
    game.referee.set_phase = sent.append  # type: ignore[method-assign]
    return game, sent


def _at(game: Match, phase: str, t: float, delivered: int = 0) -> None:
    game.referee.view.phase, game.referee.view.game_time = phase, t
    game.referee.view.delivered = {"cyan": delivered, "magenta": 0}
    game._referee_decides()


def test_durations_end_phases_and_each_change_is_asked_once(tmp_path: Path) -> None:
    game, sent = _referee(tmp_path, exploration_time=30.0, production_time=100.0)
    for t in (0.0, 29.9):
        _at(game, "EXPLORATION", t)
    assert sent == []
    _at(game, "EXPLORATION", 30.0)
    _at(game, "EXPLORATION", 30.2)  # the referee box has not switched yet: not asked again
    assert sent == ["production"]
    _at(game, "PRODUCTION", 50.0)
    _at(game, "PRODUCTION", 100.0)
    _at(game, "PRODUCTION", 100.1)
    assert sent == ["production", "post_game"]


def test_an_exploration_only_match_ends_when_the_referee_box_moves_on(tmp_path: Path) -> None:
    game, sent = _referee(tmp_path, phases=("exploration",))
    _at(game, "EXPLORATION", 239.0)
    assert sent == []  # the rules' 240 s: the referee box moves to production itself
    _at(game, "PRODUCTION", 0.04)
    assert sent == ["post_game"]


def test_the_game_ends_after_the_deliveries_asked_for(tmp_path: Path) -> None:
    game, sent = _referee(tmp_path, phases=("production",), end_after_deliveries=2)
    _at(game, "PRODUCTION", 300.0, delivered=1)
    assert sent == []
    _at(game, "PRODUCTION", 400.0, delivered=2)
    assert sent == ["post_game"]


def test_per_team_values_apply_to_both_or_to_one_colour() -> None:
    assert per_team(("0.5", "magenta=1"), "--k") == {"cyan": "0.5", "magenta": "1"}
    assert per_team(("cyan=random",), "--scheduler") == {"cyan": "random"}
    with pytest.raises(click.BadParameter, match="cyan=VALUE"):
        per_team(("green=1",), "--k")


def test_settings_refuse_what_cannot_be_a_match(tmp_path: Path) -> None:
    cyan = TeamEntry("A", "cyan")
    with pytest.raises(ValueError, match="different colours"):
        MatchSettings(run_dir=tmp_path, teams=(cyan, TeamEntry("B", "cyan")))
    with pytest.raises(ValueError, match="different names"):
        MatchSettings(run_dir=tmp_path, teams=(cyan, TeamEntry("A", "magenta")))
    with pytest.raises(ValueError, match="phases"):
        MatchSettings(run_dir=tmp_path, phases=())


def _state(phase: int, state: int, cyan: str = "", magenta: str = "") -> object:
    from wireformat.msgs.llsf_msgs import GameState_pb2

    return GameState_pb2.GameState(phase=phase, state=state, team_cyan=cyan, team_magenta=magenta)


def test_a_restarted_referee_box_is_asked_again_for_names_state_and_phase() -> None:
    from match_runner.referee.client import GS, Wanted, restore

    wanted = Wanted(names={"cyan": "Carologistics"}, running=True, phase="exploration")
    fresh = restore(wanted, _state(GS.PRE_GAME, GS.INIT))  # type: ignore[arg-type]
    assert [type(m).__name__ for m in fresh] == ["SetTeamName", "SetGameState", "SetGamePhase"]
    name, state, phase = fresh
    assert (name.team_name, name.team_color) == ("Carologistics", 0)  # type: ignore[attr-defined]
    assert state.state == GS.RUNNING and phase.phase == GS.EXPLORATION  # type: ignore[attr-defined]
    # a referee box that kept the game (the link was cut, not the process): nothing to ask
    kept = _state(GS.EXPLORATION, GS.RUNNING, cyan="Carologistics")
    assert restore(wanted, kept) == []  # type: ignore[arg-type]
    # a referee who had not started yet asks nothing but the names
    assert len(restore(Wanted(names={"cyan": "X"}), _state(GS.PRE_GAME, GS.INIT))) == 1  # type: ignore[arg-type]


def test_the_referee_asks_for_what_it_wanted_when_the_link_is_back(tmp_path: Path) -> None:
    from match_runner.referee.client import GS, Referee
    from wireformat.transport import Received

    referee = Referee("127.0.0.1", 1)
    sent: list[object] = []
    referee._client.send = sent.append  # type: ignore[method-assign]
    referee.name_team("cyan", "Carologistics")
    referee.start_game()
    referee.set_phase("exploration")
    sent.clear()
    referee._on_connect()  # the first connection: no restore
    referee._on_connect()  # a reconnect
    referee.view.robots[("cyan", 1)] = "ACTIVE"
    referee._on_message(Received(_state(GS.PRE_GAME, GS.INIT), ("127.0.0.1", 1)))  # type: ignore[arg-type]
    assert [type(m).__name__ for m in sent] == ["SetTeamName", "SetGameState", "SetGamePhase"]
    assert [names for _, names in referee.restores] == [
        ["SetTeamName", "SetGameState", "SetGamePhase"]
    ]
    referee._on_message(Received(_state(GS.PRE_GAME, GS.INIT), ("127.0.0.1", 1)))  # type: ignore[arg-type]
    assert len(sent) == 3  # once per reconnect


def test_requests_without_a_link_wait_for_the_restore() -> None:
    from match_runner.referee.client import Referee

    referee = Referee("127.0.0.1", 1)  # never started: not connected
    referee.set_phase("post_game")  # no NotConnected: kept in wanted
    assert referee.wanted.phase == "post_game"
