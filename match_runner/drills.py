"""Robustness drills: a seeded match with one fault injected, and the same match without it.

A drill is a ``Fault`` (what goes wrong, to which process, when in game time) and the checks of
its recovery. ``FaultHook`` injects the fault into a running ``Match`` (it is one of the match's
hooks); ``drill_row`` reads what happened from the teamserver's JSON log and store and from both
summaries, and gives the row of the drill table: fault, when, detection time, recovery time,
points with and without the fault, what was lost. The reading is free of I/O but for the files it
is given; ``run_drill`` is the thin shell that plays both matches.
"""

from __future__ import annotations

import dataclasses
import json
import sqlite3
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from match_runner.match import Match
from match_runner.match_settings import MatchSettings, Phase


@dataclass(frozen=True)
class Fault:
    """Kill ``target`` (a child's name) with SIGKILL once ``phase`` has run ``at`` game seconds;
    start it again ``restart_after`` game seconds later (None: never)."""

    target: str
    phase: Phase
    at: float
    restart_after: float | None = None

    def describe(self) -> str:
        again = "" if self.restart_after is None else f", restarted {self.restart_after:g} s later"
        return f"SIGKILL {self.target} at {self.phase} +{self.at:g} s{again}"


@dataclass(frozen=True)
class DrillSpec:
    name: str
    what: str
    fault: Fault
    #: the bound on its recovery (game seconds), as the drill's acceptance states it
    recovery_bound: float


DRILLS: dict[str, DrillSpec] = {
    "robot-crash": DrillSpec(
        "robot-crash",
        "a robot agent killed mid-exploration: its task is re-queued, the team still reports "
        "all six machines, the restarted agent re-joins and gets work",
        Fault("agent-cyan-1", "exploration", at=40.0, restart_after=30.0),
        recovery_bound=3.0,
    ),
    "robot-crash-production": DrillSpec(
        "robot-crash-production",
        "a robot agent killed mid-production: its task is re-queued, the restarted agent "
        "re-joins and gets work",
        Fault("agent-cyan-1", "production", at=60.0, restart_after=30.0),
        recovery_bound=3.0,
    ),
    "teamserver-crash": DrillSpec(
        "teamserver-crash",
        "the teamserver killed mid-exploration and restarted on its store: it resumes, no "
        "machine is reported twice, no product prepared twice, robots re-attach",
        Fault("teamserver-cyan", "exploration", at=60.0, restart_after=0.0),
        recovery_bound=5.0,
    ),
}


@dataclass
class FaultHook:
    """Injects one ``Fault`` into a running match; records the game times it acted at."""

    fault: Fault
    phase_started: float | None = None
    crashed_at: float | None = None
    restarted_at: float | None = None

    async def poll(self, match: Match) -> None:
        view, f = match.referee.view, self.fault
        if view.phase != f.phase.upper() or view.state != "RUNNING":
            return
        if self.phase_started is None:
            self.phase_started = view.game_time
        since = view.game_time - self.phase_started
        if self.crashed_at is None and since >= f.at:
            await match.crash(f.target)
            self.crashed_at = view.game_time
        elif (
            self.crashed_at is not None
            and self.restarted_at is None
            and f.restart_after is not None
            and view.game_time >= self.crashed_at + f.restart_after
        ):
            await match.restart(f.target)
            self.restarted_at = view.game_time


# -- reading what happened ----------------------------------------------------------------
def log_entries(path: Path) -> list[dict[str, Any]]:
    """A process's JSON log (lines that are not JSON are skipped: a crash may cut the last)."""
    entries = []
    for line in path.read_text(errors="replace").splitlines() if path.exists() else []:
        try:
            entries.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return entries


def decisions(store: Path) -> list[dict[str, Any]]:
    """The teamserver's decisions (kind, robot, task, game time), in order."""
    with sqlite3.connect(store) as db:
        rows = db.execute(
            "SELECT game_time, kind, robot_id, task_id, reason FROM decisions ORDER BY id"
        ).fetchall()
    keys = ("game_time", "kind", "robot", "task", "reason")
    return [dict(zip(keys, row, strict=True)) for row in rows]


def tasks(store: Path) -> list[dict[str, Any]]:
    """The tasks the teamserver sent: robot, when sent, status, when finished."""
    with sqlite3.connect(store) as db:
        rows = db.execute(
            "SELECT task_id, robot_id, sent_at_game, status, finished_at_game FROM tasks"
        ).fetchall()
    keys = ("task", "robot", "sent_at", "status", "finished_at")
    return [dict(zip(keys, row, strict=True)) for row in rows]


def _first(entries: Iterable[Mapping[str, Any]], after: float, **match: object) -> float | None:
    times = [
        float(e["game_time"])
        for e in entries
        if all(e.get(k) == v for k, v in match.items())
        and e.get("game_time") is not None
        and float(e["game_time"]) >= after
    ]
    return min(times) if times else None


def _since(t: float | None, start: float | None) -> float | None:
    return None if t is None or start is None else round(t - start, 3)


def _team(summary: Mapping[str, Any], color: str) -> Mapping[str, Any]:
    return summary.get("teams", {}).get(color, {})  # type: ignore[no-any-return]


def robot_crash_row(
    spec: DrillSpec,
    hook: FaultHook,
    team_log: list[dict[str, Any]],
    team_decisions: list[dict[str, Any]],
    team_tasks: list[dict[str, Any]],
    faulted: Mapping[str, Any],
    baseline: Mapping[str, Any],
) -> dict[str, Any]:
    """The table row of a robot crash (``agent-<colour>-<n>``)."""
    _, color, number = spec.fault.target.split("-")
    robot = int(number)
    t0 = hook.crashed_at
    after = t0 if t0 is not None else float("inf")
    detected = min(
        (
            t
            for t in (
                _first(team_log, after, event="robot link down", robot=robot),
                _first(team_log, after, event="robot lost", robot=robot),
            )
            if t is not None
        ),
        default=None,
    )
    requeued = _first(team_decisions, after, kind="requeue", robot=robot)
    held = _held_task(team_tasks, robot, after)
    rejoin_after = hook.restarted_at if hook.restarted_at is not None else float("inf")
    attached = _first(team_log, rejoin_after, event="robot attached", robot=robot)
    work = _first(team_log, attached if attached is not None else float("inf"), event="task",
                  robot=robot)  # fmt: skip
    row = _common_row(spec, hook, faulted, baseline, color)
    recovery = _since(requeued, t0) if held else None
    row.update(
        detection=_since(detected, t0),
        recovery=recovery,
        task_held=held,
        rejoined=_since(attached, hook.restarted_at),
        work_after_rejoin=_since(work, hook.restarted_at),
    )
    checks = {
        "detected": detected is not None,
        "re-queued in bound": not held
        or (recovery is not None and recovery <= spec.recovery_bound),
        "re-joined and got work": hook.restarted_at is None or work is not None,
    }
    if spec.fault.phase == "exploration":
        checks["all six machines reported"] = (
            _team(faulted, color).get("exploration", {}).get("Rz") == 6
        )
    row["checks"] = checks
    return row


def _held_task(team_tasks: list[dict[str, Any]], robot: int, at: float) -> bool:
    """Whether ``robot`` was doing a task when it crashed at ``at``: one sent to it before and
    not finished before (a re-queue finishes it after)."""
    return any(
        t["robot"] == robot
        and t["sent_at"] <= at
        and (t["finished_at"] is None or t["finished_at"] >= at)
        for t in team_tasks
    )


def _common_row(
    spec: DrillSpec,
    hook: FaultHook,
    faulted: Mapping[str, Any],
    baseline: Mapping[str, Any],
    color: str,
) -> dict[str, Any]:
    with_fault, without = _team(faulted, color), _team(baseline, color)
    lost = {
        key: without.get("exploration", {}).get(key, 0)
        - with_fault.get("exploration", {}).get(key, 0)
        for key in ("Rz", "Rl", "Zr", "Lr")
    }
    lost["delivered"] = without.get("products_delivered", 0) - with_fault.get(
        "products_delivered", 0
    )
    return {
        "drill": spec.name,
        "fault": spec.fault.describe(),
        "when": hook.crashed_at,
        "restarted": hook.restarted_at,
        "points_with_fault": with_fault.get("points"),
        "points_without": without.get("points"),
        "lost": {k: v for k, v in lost.items() if v},
    }


def teamserver_crash_row(
    spec: DrillSpec,
    hook: FaultHook,
    team_log: list[dict[str, Any]],
    store: Path,
    faulted: Mapping[str, Any],
    baseline: Mapping[str, Any],
    robots: int,
) -> dict[str, Any]:
    """The table row of a teamserver crash: resumed on its store, robots re-attached, no
    machine reported twice and no product prepared twice (from the store)."""
    color = spec.fault.target.split("-")[1]
    restart = hook.restarted_at if hook.restarted_at is not None else float("inf")
    attached = [
        _first(team_log, restart, event="robot attached", robot=n) for n in range(1, robots + 1)
    ]
    resumed = [e for e in team_log if e.get("event") == "teamserver ready" and e.get("resumed")]
    with sqlite3.connect(store) as db:
        twice_reported = db.execute(
            # a field of a machine decided twice (re-sends of one entry are one row)
            "SELECT count(*) FROM (SELECT 1 FROM machine_reports GROUP BY match_id, machine "
            "HAVING count(zone) > 1 OR count(type) > 1)"
        ).fetchone()[0]
        twice_prepared = db.execute(
            "SELECT count(*) FROM (SELECT 1 FROM prepares WHERE task_id IS NOT NULL "
            "GROUP BY match_id, task_id, machine HAVING count(*) > 1)"
        ).fetchone()[0]
    reattach = (
        None
        if any(t is None for t in attached)
        else max(_since(t, restart) or 0.0 for t in attached)
    )
    row = _common_row(spec, hook, faulted, baseline, color)
    row.update(detection=None, recovery=reattach, resumed=bool(resumed))
    row["checks"] = {
        "resumed its match": bool(resumed),
        "robots re-attached in bound": reattach is not None and reattach <= spec.recovery_bound,
        "no machine reported twice": twice_reported == 0,
        "no product prepared twice": twice_prepared == 0,
    }
    return row


def table(rows: list[dict[str, Any]]) -> str:
    """The drill table as text."""
    head = (
        f"{'drill':24} {'fault':58} {'when':>7} {'detect':>7} {'recover':>7} {'pts':>9}"
        "  lost / checks"
    )
    lines = [head]
    for r in rows:
        pts = f"{r['points_with_fault']}/{r['points_without']}"
        failed = [k for k, ok in r["checks"].items() if not ok]
        verdict = "all checks hold" if not failed else "FAILED: " + ", ".join(failed)
        lines.append(
            f"{r['drill']:24} {r['fault']:58} {_num(r['when']):>7} {_num(r['detection']):>7} "
            f"{_num(r['recovery']):>7} {pts:>9}  {r['lost'] or 'nothing'}; {verdict}"
        )
    return "\n".join(lines)


def _num(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


async def run_drill(spec: DrillSpec, settings: MatchSettings) -> dict[str, Any]:
    """Play the match without and with the fault (same seed, folders ``baseline`` and
    ``fault`` in ``settings.run_dir``); the drill's table row."""
    base_settings = dataclasses.replace(settings, run_dir=settings.run_dir / "baseline")
    fault_settings = dataclasses.replace(settings, run_dir=settings.run_dir / "fault")
    baseline = await Match(base_settings).play()
    hook = FaultHook(spec.fault)
    faulted = await Match(fault_settings, hooks=[hook]).play()
    run = fault_settings.run_dir
    color = spec.fault.target.split("-")[1]
    team_log = log_entries(run / f"teamserver-{color}.log.jsonl")
    store = run / f"teamserver-{color}.sqlite"
    if spec.fault.target.startswith("agent-"):
        row = robot_crash_row(
            spec, hook, team_log, decisions(store), tasks(store), faulted, baseline
        )
    else:
        team = settings.team(color)  # type: ignore[arg-type]
        robots = team.robots if team is not None else 0
        row = teamserver_crash_row(spec, hook, team_log, store, faulted, baseline, robots)
    (settings.run_dir / "drill.json").write_text(json.dumps(row, indent=2))
    return row
