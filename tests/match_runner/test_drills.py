"""The drills' fault injection and their reading of what happened, from hand-made logs and
stores (the drills against real processes: tests/e2e/test_drills.py)."""

from __future__ import annotations

import datetime
import sqlite3
from pathlib import Path
from typing import Any

import pytest

from match_runner.drill_rows import (
    lossy_row,
    robot_crash_row,
    table,
    teamserver_crash_row,
)
from match_runner.drill_specs import DRILLS
from match_runner.faults import CrashHook
from match_runner.referee import RefereeView
from match_runner.relay import RelayStats


class _Match:
    """The part of a Match a hook uses: the referee's view, crash and restart."""

    def __init__(self) -> None:
        self.referee = type("R", (), {"view": RefereeView()})()
        self.acts: list[tuple[str, str, float]] = []

    async def crash(self, name: str) -> None:
        self.acts.append(("crash", name, self.referee.view.game_time))

    async def restart(self, name: str) -> None:
        self.acts.append(("restart", name, self.referee.view.game_time))


@pytest.mark.asyncio
async def test_the_hook_crashes_at_the_phase_time_and_restarts_after_the_delay() -> None:
    spec = DRILLS["robot-crash-production"]  # production +60, restart 30 s later
    hook, match = CrashHook(spec.fault), _Match()
    view = match.referee.view
    view.state = "RUNNING"
    for phase, t in [("EXPLORATION", 100.0), ("PRODUCTION", 240.0), ("PRODUCTION", 299.9)]:
        view.phase, view.game_time = phase, t
        await hook.poll(match)  # type: ignore[arg-type]
    assert match.acts == []
    view.game_time = 300.0
    await hook.poll(match)  # type: ignore[arg-type]
    view.game_time = 329.9
    await hook.poll(match)  # type: ignore[arg-type]
    view.state = "PAUSED"
    view.game_time = 331.0
    await hook.poll(match)  # type: ignore[arg-type]  # nothing while paused
    view.state = "RUNNING"
    await hook.poll(match)  # type: ignore[arg-type]
    await hook.poll(match)  # type: ignore[arg-type]
    assert match.acts == [
        ("crash", "agent-cyan-1", 300.0),
        ("restart", "agent-cyan-1", 331.0),
    ]
    assert (hook.crashed_at, hook.restarted_at) == (300.0, 331.0)


def _summary(points: int, rz: int, rl: int) -> dict[str, Any]:
    return {
        "teams": {
            "cyan": {
                "points": points,
                "exploration": {"Rz": rz, "Rl": rl, "Zr": rz, "Lr": rl},
                "products_delivered": 0,
            }
        }
    }


def _decision(t: float, kind: str, robot: int | None) -> dict[str, Any]:
    return {"game_time": t, "kind": kind, "robot": robot, "task": 1, "reason": ""}


def _task(robot: int, sent: float, finished: float | None) -> dict[str, Any]:
    return {"task": 1, "robot": robot, "sent_at": sent, "status": "", "finished_at": finished}


def _at(wall: float, **fields: Any) -> dict[str, Any]:
    """A teamserver log entry written at wall second ``wall`` of a day."""
    stamp = datetime.datetime.fromtimestamp(DAY + wall, datetime.UTC).isoformat()
    return {"timestamp": stamp.replace("+00:00", "Z"), **fields}


DAY = 1_800_000_000.0


def test_a_robot_crash_row_times_detection_requeue_and_rejoin() -> None:
    spec = DRILLS["robot-crash"]
    # the referee's view said 40.9 at the kill; the teamserver's clock said 40.0 (it lags)
    hook = CrashHook(spec.fault, phase_started=0.0, crashed_at=40.9, restarted_at=70.0,
                     crashed_wall=DAY + 100.0, restarted_wall=DAY + 130.0)  # fmt: skip
    log = [
        _at(90.0, event="robot attached", robot=1, game_time=12.0),  # before the crash
        _at(100.01, event="robot link down", robot=1, game_time=40.0),
        _at(101.0, event="robot link down", robot=2, game_time=41.0),  # another robot
        _at(102.0, event="robot lost", robot=1, game_time=42.0),
        _at(130.5, event="task", robot=2, game_time=70.5),
        _at(132.0, event="robot attached", robot=1, game_time=72.5),
        _at(132.5, event="task", robot=1, game_time=73.0),
    ]
    decisions = [_decision(30.0, "task", 1), _decision(42.0, "requeue", 1)]
    held = [_task(1, 30.0, 42.0), _task(2, 20.0, None), _task(1, 10.0, 25.0)]
    row = robot_crash_row(spec, hook, log, decisions, held, _summary(40, 6, 5), _summary(48, 6, 6))
    assert (row["detection"], row["recovery"]) == (0.0, 2.0)
    assert (row["rejoined"], row["work_after_rejoin"]) == (2.0, 2.5)
    assert row["lost"] == {"Rl": 1, "Lr": 1}
    assert (row["points_with_fault"], row["points_without"]) == (40, 48)
    assert all(row["checks"].values()), row["checks"]
    # re-queued too late, and only five machines reported
    late = [_decision(30.0, "task", 1), _decision(43.5, "requeue", 1)]
    row = robot_crash_row(spec, hook, log, late, held, _summary(30, 5, 5), _summary(48, 6, 6))
    assert row["checks"]["re-queued in bound"] is False
    assert row["checks"]["all six machines reported"] is False
    assert "FAILED: re-queued in bound, all six machines reported" in table([row])
    # no task held at the crash: nothing to re-queue, the bound does not apply
    done = [_task(1, 30.0, 39.0), _task(1, 41.0, None)]  # finished before, a new one after
    row = robot_crash_row(spec, hook, log, [], done, _summary(48, 6, 6), _summary(48, 6, 6))
    assert row["task_held"] is False and row["recovery"] is None
    assert row["checks"]["re-queued in bound"] is True
    # never noticed
    quiet = [e for e in log if e.get("robot") != 1 or e["game_time"] < 40]
    row = robot_crash_row(spec, hook, quiet, [], held, _summary(48, 6, 6), _summary(48, 6, 6))
    assert row["checks"]["detected"] is False and row["checks"]["re-joined and got work"] is False


def _store(path: Path, reports: list[tuple[str, int | None, str | None]],
           prepares: list[tuple[int, str]]) -> Path:  # fmt: skip
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE machine_reports (match_id, machine, zone, type)")
        db.execute("CREATE TABLE prepares (match_id, task_id, machine)")
        db.executemany("INSERT INTO machine_reports VALUES (1, ?, ?, ?)", reports)
        db.executemany("INSERT INTO prepares VALUES (1, ?, ?)", prepares)
    return path


def test_a_teamserver_crash_row_checks_resume_reattach_and_nothing_done_twice(
    tmp_path: Path,
) -> None:
    spec = DRILLS["teamserver-crash"]
    hook = CrashHook(spec.fault, phase_started=0.0, crashed_at=60.0, restarted_at=60.0,
                     crashed_wall=DAY + 200.0, restarted_wall=DAY + 200.5)  # fmt: skip
    log = [
        _at(10.0, event="teamserver ready", resumed=False),
        _at(150.0, event="robot attached", robot=1, game_time=30.0),  # before the crash
        _at(199.0, event="task", robot=2, game_time=60.1),
        _at(205.0, event="teamserver ready", resumed=True),
        _at(205.1, event="phase", game_time=60.5),
        *(_at(205.0 + n, event="robot link up", robot=n) for n in (1, 2, 3)),
    ]
    once = _store(
        tmp_path / "a.sqlite",
        [("C-BS", 3, None), ("C-BS", None, "BS"), ("C-DS", 7, "DS")],
        [(4, "C-BS"), (5, "C-BS")],
    )
    row = teamserver_crash_row(spec, hook, log, once, _summary(48, 6, 6), _summary(48, 6, 6), 3)
    assert row["recovery"] == 3.0 and all(row["checks"].values()), row["checks"]
    # a clock that started again from 0 (a teamserver that forgot where the game was)
    restarted_at_zero = [*log[:4], _at(205.1, event="phase", game_time=0.0), *log[5:]]
    row = teamserver_crash_row(
        spec, hook, restarted_at_zero, once, _summary(48, 6, 6), _summary(48, 6, 6), 3
    )
    assert row["checks"]["its clock went on"] is False
    twice = _store(
        tmp_path / "b.sqlite", [("C-BS", 3, None), ("C-BS", 4, None)], [(4, "C-BS"), (4, "C-BS")]
    )
    row = teamserver_crash_row(spec, hook, log[:5], twice, _summary(1, 1, 1), _summary(2, 2, 2), 3)
    assert row["checks"] == {
        "resumed its match": True,
        "its clock went on": True,
        "robots re-attached in bound": False,  # robots 2 and 3 never came back
        "no machine reported twice": False,
        "no product prepared twice": False,
    }


def test_a_lossy_channel_row_judges_the_prepares_that_had_time_to_take(tmp_path: Path) -> None:
    store = tmp_path / "s.sqlite"
    with sqlite3.connect(store) as db:
        db.execute("CREATE TABLE game_states (phase, game_time_nano_seconds)")
        db.execute("CREATE TABLE prepares (first_sent_at_game, took_state)")
        # exploration to 150 s, production to 120 s: the game ended at 270 s
        db.executemany("INSERT INTO game_states VALUES (?, ?)",
                       [(20, 149 * 10**9), (20, 150 * 10**9), (30, 120 * 10**9)])  # fmt: skip
        db.executemany("INSERT INTO prepares VALUES (?, ?)",
                       [(152.0, "PREPARED"), (200.0, "PROCESSED"), (269.5, None)])  # fmt: skip
    spec = DRILLS["lossy-channel"]
    stats = {"cyan to team": RelayStats(10, 8, 2), "cyan to refbox": RelayStats(10, 9, 1)}
    row = lossy_row(spec, store, _summary(50, 6, 6), _summary(50, 6, 6), stats)
    assert (row["prepares"], row["prepares_took"], row["prepares_at_the_end"]) == (2, 2, 1)
    assert all(row["checks"].values()), row["checks"]
    with sqlite3.connect(store) as db:
        db.execute("INSERT INTO prepares VALUES (230.0, NULL)")  # lost, with time to take
    row = lossy_row(spec, store, _summary(50, 6, 6), _summary(50, 6, 6), stats)
    assert row["checks"]["every prepare took effect"] is False
