"""The drills' fault injection and their reading of what happened, from hand-made logs and
stores (the drills against real processes: tests/e2e/test_drills.py)."""

from __future__ import annotations

import datetime
import sqlite3
import time
from pathlib import Path
from typing import Any

import pytest

from match_runner.drills.faults import CrashHook
from match_runner.drills.relay import RelayStats
from match_runner.drills.rows import (
    lossy_row,
    robot_crash_row,
    table,
    teamserver_crash_row,
)
from match_runner.drills.specs import DRILLS
from match_runner.referee.view import RefereeView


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
    # re-joined when nothing was left to do: no robot got a task after it, which is no failure;
    # re-joined while others got tasks and it got none is one
    idle = [e for e in log if e.get("event") != "task"]
    row = robot_crash_row(spec, hook, idle, decisions, held, _summary(48, 6, 6), _summary(48, 6, 6))
    assert row["work_left"] is False and row["checks"]["re-joined and got work"] is True
    others = [e for e in log if not (e.get("event") == "task" and e["robot"] == 1)]
    others.append(_at(133.0, event="task", robot=3, game_time=74.0))
    row = robot_crash_row(
        spec, hook, others, decisions, held, _summary(48, 6, 6), _summary(48, 6, 6)
    )
    assert row["work_left"] is True and row["checks"]["re-joined and got work"] is False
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


def _refbox_hook(**times: float | None) -> Any:
    from match_runner.drills.faults import RefboxCrashHook

    hook = RefboxCrashHook(DRILLS["refbox-restart"].fault, robots=3)  # type: ignore[arg-type]
    hook.crashed_at, hook.restarted_at, hook.points_at_crash = 40.0, 40.0, 27
    hook.crashed_wall, hook.restarted_wall = DAY + 100.0, DAY + 100.3
    hook.robots_back_wall = times.get("robots", DAY + 103.0)
    hook.reports_at_crash = {"C-BS": (1, 1), "C-DS": (1, 0)}
    return hook


def test_a_refbox_restart_row_times_each_link_from_the_new_referee_box_listening() -> None:
    from match_runner.drills.link_rows import refbox_restart_row

    spec = DRILLS["refbox-restart"]
    refbox_log = [_at(10.0, event="refbox started"), _at(101.5, event="refbox started")]
    sim_log = [
        _at(10.5, event="referee box connected"),
        _at(100.1, event="referee box lost"),
        _at(102.0, event="referee box connected"),
    ]
    restored = [(DAY + 102.2, ["SetTeamName", "SetGameState", "SetGamePhase"])]
    faulted = {**_summary(30, 6, 0), "exit_codes": {"refbox": 0, "simulator": 0, "agent": 0}}
    row = refbox_restart_row(
        spec, _refbox_hook(), refbox_log, sim_log, [DAY + 11.0, DAY + 101.9], restored,
        {"C-BS": ("cyan", 1, 1), "C-DS": ("cyan", 1, 1)}, faulted, _summary(48, 6, 0),
    )  # fmt: skip
    assert row["detection"] == pytest.approx(0.1)
    assert row["links_back"] == pytest.approx(
        {"simulator": 0.5, "referee": 0.4, "robot beacons": 1.5}
    )
    assert row["recovery"] == pytest.approx(1.5)
    assert row["lost"] == {"points of the old game": 27}
    assert row["restored"] == ["SetTeamName", "SetGameState", "SetGamePhase"]
    assert all(row["checks"].values()), row["checks"]
    # robots not seen again, a child that did not exit cleanly, nothing scored in the new game
    late = refbox_restart_row(
        spec, _refbox_hook(robots=None), refbox_log, sim_log, [DAY + 101.9], [],
        {"C-BS": ("cyan", 1, 1), "C-DS": ("cyan", 0, 1)},  # C-DS's zone not made again
        {**_summary(0, 0, 0), "exit_codes": {"refbox": 0, "simulator": -9}},
        _summary(48, 6, 0),
    )  # fmt: skip
    failed = {k for k, ok in late["checks"].items() if not ok}
    assert failed == {
        "robot beacons link back in bound",
        "referee restored state and phase",
        "no other process crashed",
        "reports score in the new game",
        "the old game's reports made again",
    }
    assert late["not_reported_again"] == ["C-DS"]
    assert late["recovery"] is None


def _stask(robot: int, sent: float, finished: float | None, status: str) -> dict[str, Any]:
    return {"task": 1, "robot": robot, "sent_at": sent, "status": status, "finished_at": finished}


def test_a_slow_link_row_counts_the_robots_work_and_the_designed_timeouts() -> None:
    from match_runner.drills.link_rows import slow_link_row

    spec = DRILLS["slow-robot-link"]
    base = [
        _stask(1, 0.0, 60.0, "succeeded"),
        _stask(2, 0.0, 20.0, "failed"),
        _stask(2, 20.0, 150.0, "requeued"),  # its robot stopped at the end: not a length
    ]
    tasks = [
        _stask(1, 0.0, 30.0, "succeeded"),
        _stask(1, 30.0, 35.0, "requeued"),
        _stask(1, 40.0, 100.0, "failed"),
        _stask(2, 0.0, 120.0, "succeeded"),
    ]
    log = [
        {"event": "robot lost", "robot": 1, "game_time": 34.0},  # silent, its link up
        {"event": "robot lost", "robot": 2, "game_time": 50.0},
        {"event": "robot link down", "robot": 1, "game_time": 150.0},  # the agent stopped
        {"event": "robot lost", "robot": 1, "game_time": 150.1},
    ]
    decisions = [_decision(35.0, "requeue", 1), _decision(36.0, "stale", 1)]
    row = slow_link_row(spec, log, decisions, tasks, _summary(40, 6, 0), _summary(48, 6, 0),
                        base, connections=2)  # fmt: skip
    assert row["tasks"] == {
        "sent": 3, "succeeded": 1, "failed": 1, "requeued": 1, "baseline sent": 1,
    }  # fmt: skip
    assert (row["robot_lost"], row["requeues"], row["late_results_ignored"]) == (1, 1, 1)
    assert (row["longest_task"], row["hang_bound"]) == (60.0, 90.0)
    assert all(row["checks"].values()), row["checks"]
    # a task that ran far longer than any of the baseline's, work only at the start, no proxy
    hung = [_stask(1, 0.0, 100.0, "succeeded"), _stask(2, 90.0, 95.0, "succeeded")]
    bad = slow_link_row(spec, [], [], hung, _summary(0, 4, 0), _summary(48, 6, 0), base, 0)
    assert {k for k, ok in bad["checks"].items() if not ok} == {
        "the link went through the delay proxy",
        "no task of it hung",
        "it got work throughout",
        "exploration completed (six machines reported)",
    }


@pytest.mark.asyncio
async def test_the_slow_link_points_the_robots_agent_at_the_delay_proxy(tmp_path: Path) -> None:
    from match_runner.drills.faults import PROXY_OFFSET, SlowLinks
    from match_runner.match.match import Match
    from match_runner.match.settings import MatchSettings, TeamEntry
    from match_runner.processes.ports import Ports

    ports = Ports.offset(30000)
    settings = MatchSettings(
        run_dir=tmp_path, teams=(TeamEntry("Carologistics", "cyan", robots=2),), ports=ports
    )
    match = Match(settings)
    slow = SlowLinks(ports, DRILLS["slow-robot-link"].fault)  # type: ignore[arg-type]
    slow.apply(match)
    args = match.child("agent-cyan-1").args
    assert args[args.index("--teamserver") + 1] == f"127.0.0.1:{30000 + PROXY_OFFSET}"
    other = match.child("agent-cyan-2").args
    assert other[other.index("--teamserver") + 1] == f"127.0.0.1:{ports.teamservers[0]}"
    assert slow.proxy.target == ("127.0.0.1", ports.teamservers[0]) and slow.proxy.delay == 0.2


def test_a_link_cut_row_times_the_simulators_reconnect_from_the_link_being_possible() -> None:
    from match_runner.drills.faults import LinkCutHook, refbox_link_proxy
    from match_runner.drills.link_rows import link_cut_row
    from match_runner.processes.ports import Ports

    spec = DRILLS["refbox-link-loss"]
    hook = LinkCutHook(spec.fault, refbox_link_proxy(Ports.offset(30000)))  # type: ignore[arg-type]
    hook.crashed_at, hook.restarted_at, hook.last_game_time = 40.0, 52.0, 150.0
    hook.cut_wall, hook.resumed_wall = DAY + 100.0, DAY + 103.0
    sim_log = [
        _at(10.0, event="referee box connected"),
        _at(100.2, event="referee box lost"),
        _at(103.8, event="referee box connected"),
    ]
    faulted = {**_summary(48, 6, 0), "exit_codes": {"refbox": 0, "simulator": 0}}
    row = link_cut_row(spec, hook, sim_log, faulted, _summary(48, 6, 0))
    assert (row["detection"], row["recovery"]) == (pytest.approx(0.2), pytest.approx(0.8))
    assert (row["when"], row["lost"]) == (40.0, {})
    assert all(row["checks"].values()), row["checks"]
    # never back, the game stood still, exploration incomplete
    hook.last_game_time = 40.0
    bad = link_cut_row(spec, hook, sim_log[:2], _summary(30, 4, 0), _summary(48, 6, 0))
    assert {k for k, ok in bad["checks"].items() if not ok} == {
        "simulator link back in bound",
        "the game went on",
        "no process crashed",
        "exploration completed (six machines reported)",
    }
    assert hook.proxy.listen == ("127.0.0.1", 30000 + 37)


@pytest.mark.asyncio
async def test_the_refbox_hook_notes_the_old_games_points_and_the_robots_seen_again() -> None:
    from match_runner.drills.faults import RefboxCrashHook

    hook = RefboxCrashHook(DRILLS["refbox-restart"].fault, robots=2)  # type: ignore[arg-type]
    match = _Match()
    match.referee.connected = True  # type: ignore[attr-defined]
    match.referee.connects = []  # type: ignore[attr-defined]
    view = match.referee.view
    view.phase, view.state, view.game_time = "EXPLORATION", "RUNNING", 0.0
    view.points["cyan"] = 5
    await hook.poll(match)  # type: ignore[arg-type]
    view.game_time, view.points["cyan"] = 40.0, 27
    view.robots = {("cyan", 1): "ACTIVE", ("cyan", 2): "ACTIVE"}
    view.reports = {"C-BS": ("cyan", 1, 0), "M-BS": ("magenta", 1, 1), "C-DS": ("cyan", 0, 0)}
    await hook.poll(match)  # type: ignore[arg-type]  # killed
    assert hook.reports_at_crash == {"C-BS": (1, 0)}
    await hook.poll(match)  # type: ignore[arg-type]  # started again at once
    assert [a[:2] for a in match.acts] == [("crash", "refbox"), ("restart", "refbox")]
    assert hook.points_at_crash == 27
    await hook.poll(match)  # type: ignore[arg-type]
    assert hook.robots_back_wall is None  # the old referee box's list: no reconnect yet
    match.referee.connects = [time.time() + 1.0]  # type: ignore[attr-defined]
    await hook.poll(match)  # type: ignore[arg-type]
    assert hook.robots_back_wall is not None
    view.points["cyan"] = 0  # the new game: the old game's points are kept
    await hook.poll(match)  # type: ignore[arg-type]
    assert hook.points_at_crash == 27
