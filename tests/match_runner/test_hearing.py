"""Whether each team hears its referee box (rcll match ends a match of a deaf team with the
likely cause), and the exploration verdicts as they stood at the end of EXPLORATION."""

from __future__ import annotations

from pathlib import Path

from match_runner.match.hearing import deafness
from match_runner.match.settings import MatchSettings
from match_runner.match.team_logs import TeamActivity
from match_runner.referee.view import RefereeView
from wireformat.msgs.llsf_msgs import GameState_pb2, MachineInfo_pb2, Team_pb2

GS = GameState_pb2.GameState


def activity(*entries: dict[str, object]) -> TeamActivity:
    a = TeamActivity()
    for entry in ({"event": "teamserver ready"}, *entries):
        a.take(entry)  # type: ignore[arg-type]
    return a


PUBLIC = {"event": "referee box heard", "channel": "public"}
TEAM = {"event": "referee box heard", "channel": "team"}


def test_a_team_that_hears_both_channels_is_fine() -> None:
    s = MatchSettings(run_dir=Path("x"))
    assert deafness(s, {"cyan": activity(PUBLIC, TEAM), "magenta": activity(TEAM, PUBLIC)}) is None


def test_no_game_state_names_unicast_peers() -> None:
    s = MatchSettings(run_dir=Path("x"))
    reason = deafness(s, {"cyan": activity(PUBLIC, TEAM), "magenta": activity()})
    assert reason is not None and "GRIPS" in reason and "unicast" in reason
    assert "127.255.255.255" in reason and "4444" in reason


def test_an_undecryptable_team_channel_names_the_key() -> None:
    s = MatchSettings(run_dir=Path("x"))
    bad_key = {"event": "team channel undecryptable", "count": 101}
    reason = deafness(s, {"cyan": activity(PUBLIC, bad_key), "magenta": activity(PUBLIC, TEAM)})
    assert reason is not None and "wrong key" in reason and "101" in reason
    reason = deafness(s, {"cyan": activity(PUBLIC), "magenta": activity(PUBLIC, TEAM)})
    assert reason is not None and "nothing on its team channel" in reason and "4441" in reason


def game_state(phase: int) -> GameState_pb2.GameState:
    return GameState_pb2.GameState(phase=phase, state=GS.RUNNING)  # type: ignore[arg-type]


def machine_info(zone: int | None, kind: int | None) -> MachineInfo_pb2.MachineInfo:
    msg = MachineInfo_pb2.MachineInfo()
    m = msg.machines.add(name="C-BS", type="BS", team_color=Team_pb2.CYAN)
    if zone is not None:
        m.exploration_zone_state = zone  # type: ignore[assignment]
    if kind is not None:
        m.exploration_type_state = kind  # type: ignore[assignment]
    return msg


def test_the_verdicts_are_those_at_the_end_of_exploration() -> None:
    """A real 2016-1 refbox's MachineInfo has no verdicts in PRODUCTION (unset: NO_REPORT):
    they must not wipe what exploration scored; nor can a later verdict change them."""
    view = RefereeView()
    view.update(game_state(GS.EXPLORATION))
    view.update(machine_info(1, None))
    view.update(machine_info(None, None))  # not reported again in this message: kept
    view.update(machine_info(1, 2))
    assert view.reports["C-BS"] == ("cyan", 1, 2)
    view.update(game_state(GS.PRODUCTION))
    view.update(machine_info(None, None))
    view.update(machine_info(2, 1))
    assert view.reports["C-BS"] == ("cyan", 1, 2)
    view.update(game_state(GS.PRE_GAME))  # a restarted referee box: a new game
    assert view.reports == {}
