"""The runner's referee decisions without processes: which phase change the match's settings ask
for at which game state, each asked once; and the per-team options of ``rcll match``."""

from __future__ import annotations

from pathlib import Path

import click
import pytest

from match_runner.match import Match
from match_runner.match_cli import per_team
from match_runner.match_settings import MatchSettings, TeamEntry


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
