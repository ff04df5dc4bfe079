"""What each robot does, from a teamserver's JSON log as it grows, and the referee's view."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from match_runner.match.team_logs import TeamLog
from match_runner.referee.view import RefereeView
from wireformat.msgs.llsf_msgs import GameState_pb2, MachineInfo_pb2, Team_pb2


def _line(**entry: Any) -> bytes:
    return (json.dumps(entry) + "\n").encode()


def test_a_line_being_written_waits_and_events_become_what_robots_do(tmp_path: Path) -> None:
    path = tmp_path / "ts.log.jsonl"
    log = TeamLog(path)
    assert log.poll().attached == set()  # no file yet
    with path.open("wb") as f:
        f.write(_line(event="teamserver ready") + _line(event="robot attached", robot=1))
        f.write(_line(event="robot attached", robot=2) + b"not json\n")
        f.write(b'{"event": "task", "robot": 1, "what": "explore Z3"')  # half a line
        f.flush()
        a = log.poll()
        assert a.ready and a.attached == {1, 2} and a.doing == {1: "idle", 2: "idle"}
        f.write(b"}\n" + _line(event="task result", robot=1, success=False, reason="NOT_FOUND"))
        f.write(_line(event="robot lost", robot=2) + _line(event="report", machine="C-BS"))
    a = log.poll()
    assert a.tasks == 1 and a.failed == 1 and a.reports == 1
    assert a.doing[1] == "idle (explore Z3: failed NOT_FOUND)"
    assert a.doing[2] == "lost" and a.attached == {1}


def test_the_referee_view_counts_reported_machines_per_team() -> None:
    view = RefereeView()
    info = MachineInfo_pb2.MachineInfo()
    for name, team, zone, kind in [
        ("C-BS", Team_pb2.CYAN, 1, 0),
        ("C-DS", Team_pb2.CYAN, 0, 2),
        ("C-CS1", Team_pb2.CYAN, 0, 0),
        ("M-BS", Team_pb2.MAGENTA, 1, 1),
    ]:
        info.machines.add(
            name=name, type="BS", team_color=team,
            exploration_zone_state=zone, exploration_type_state=kind,  # type: ignore[arg-type]
        )  # fmt: skip
    view.update(info)
    state = GameState_pb2.GameState(
        phase=GameState_pb2.GameState.EXPLORATION, state=GameState_pb2.GameState.RUNNING,
        team_cyan="A", points_cyan=8, points_magenta=3,
    )  # fmt: skip
    state.game_time.sec, state.game_time.nsec = 12, 500_000_000
    view.update(state)
    assert (view.machines_reported("cyan"), view.machines_reported("magenta")) == (2, 1)
    assert (view.phase, view.game_time, view.points) == (
        "EXPLORATION", 12.5, {"cyan": 8, "magenta": 3}
    )  # fmt: skip
