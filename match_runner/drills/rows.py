"""What a drill's match showed, read from the teamserver's JSON log and store and from both
summaries: the row of the drill table (fault, when, detection and recovery time in game seconds,
points with and without the fault, what was lost, the drill's checks), and the table.
"""

from __future__ import annotations

import datetime
import json
import sqlite3
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from match_runner.drills.cpu_wait import CpuWait
from match_runner.drills.faults import CrashHook
from match_runner.drills.relay import RelayStats
from match_runner.drills.specs import DrillSpec


def log_entries(path: Path) -> list[dict[str, Any]]:
    """A process's JSON log (lines that are not JSON are skipped: a crash may cut the last)."""
    entries = []
    for line in path.read_text(errors="replace").splitlines() if path.exists() else []:
        try:
            entries.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return entries


def _select(store: Path, query: str, keys: tuple[str, ...]) -> list[dict[str, Any]]:
    """The rows of ``query`` on the teamserver's store, each as ``{key: column}``."""
    with sqlite3.connect(store) as db:
        rows = db.execute(query).fetchall()
    return [dict(zip(keys, row, strict=True)) for row in rows]


def decisions(store: Path) -> list[dict[str, Any]]:
    """The teamserver's decisions (kind, robot, task, game time), in order."""
    return _select(
        store,
        "SELECT game_time, kind, robot_id, task_id, reason FROM decisions ORDER BY id",
        ("game_time", "kind", "robot", "task", "reason"),
    )


def tasks(store: Path) -> list[dict[str, Any]]:
    """The tasks the teamserver sent: robot, when sent, status, when finished."""
    return _select(
        store,
        "SELECT task_id, robot_id, sent_at_game, status, finished_at_game FROM tasks",
        ("task", "robot", "sent_at", "status", "finished_at"),
    )


def after(entries: Iterable[Mapping[str, Any]], wall: float | None) -> list[Mapping[str, Any]]:
    """The log entries written at or after the wall time ``wall`` (None: none)."""
    if wall is None:
        return []
    return [e for e in entries if "timestamp" in e and wall_time(e["timestamp"]) >= wall]


def wall_time(stamp: str) -> float:
    return datetime.datetime.fromisoformat(stamp).timestamp()


def _first(entries: Iterable[Mapping[str, Any]], **match: object) -> float | None:
    """The game time of the first entry with these fields (in log order)."""
    for e in entries:
        if all(e.get(k) == v for k, v in match.items()) and e.get("game_time") is not None:
            return float(e["game_time"])
    return None


def _clock_at(entries: list[Mapping[str, Any]]) -> float | None:
    """The teamserver's game time at the first of ``entries`` that has one: its clock at a
    fault, when ``entries`` start at the fault (a crash it notices at once, by the link)."""
    return _first(entries)


def _since(t: float | None, start: float | None) -> float | None:
    return None if t is None or start is None else round(t - start, 3)


def team_summary(summary: Mapping[str, Any], color: str) -> Mapping[str, Any]:
    return summary.get("teams", {}).get(color, {})  # type: ignore[no-any-return]


def within_bound(value: float | None, bound: float | None, waited: float | None = None) -> bool:
    """``value`` came (not None) and is within ``bound``: a wall time less ``waited``, what the
    match's processes waited for a CPU meanwhile (match_runner/drills/cpu_wait.py)."""
    return value is not None and (bound is None or value - (waited or 0.0) <= bound)


def cpu_waited(cpu: CpuWait | None, start: float | None, seconds: float | None) -> float | None:
    """What the processes waited for a CPU in the ``seconds`` after ``start`` (wall)."""
    if cpu is None or start is None or seconds is None:
        return None
    waited = cpu.waited(start, start + seconds)
    return None if waited is None else round(waited, 3)


def robot_crash_row(
    spec: DrillSpec,
    hook: CrashHook,
    team_log: list[dict[str, Any]],
    team_decisions: list[dict[str, Any]],
    team_tasks: list[dict[str, Any]],
    faulted: Mapping[str, Any],
    baseline: Mapping[str, Any],
) -> dict[str, Any]:
    """The table row of a robot crash (``agent-<colour>-<n>``). Times are game seconds of the
    teamserver's clock, from its clock at the crash (its first log entry after the kill's wall
    time; the killed robot's link closes at once, so that entry is the link going down)."""
    _, color, number = hook.fault.target.split("-")
    robot = int(number)
    since_crash = after(team_log, hook.crashed_wall)
    t0 = _clock_at(since_crash)
    detections = [
        t
        for t in (
            _first(since_crash, event="robot link down", robot=robot),
            _first(since_crash, event="robot lost", robot=robot),
        )
        if t is not None
    ]
    detected = min(detections, default=None)
    start = t0 if t0 is not None else float("inf")
    requeued = next(
        (d["game_time"] for d in team_decisions
         if d["kind"] == "requeue" and d["robot"] == robot and d["game_time"] >= start),
        None,
    )  # fmt: skip
    held = t0 is not None and _held_task(team_tasks, robot, t0)
    since_restart = after(team_log, hook.restarted_wall)
    t_restart = _clock_at(since_restart)
    attached = _first(since_restart, event="robot attached", robot=robot)
    rejoined = [e for e in since_restart if e.get("game_time") is not None
                and attached is not None and e["game_time"] >= attached]  # fmt: skip
    work = _first(rejoined, event="task", robot=robot)
    # a robot that re-joins when the team has nothing left to do (exploration done) gets none
    work_left = _first(rejoined, event="task") is not None
    row = common_row(spec, hook, faulted, baseline, color)
    recovery = _since(requeued, t0) if held else None
    row.update(
        detection=_since(detected, t0),
        recovery=recovery,
        task_held=held,
        rejoined=_since(attached, t_restart),
        work_after_rejoin=_since(work, t_restart),
        work_left=work_left,
    )
    checks = {
        "detected": detected is not None,
        "re-queued in bound": not held or within_bound(recovery, spec.recovery_bound),
        "re-joined and got work": hook.restarted_at is None
        or (attached is not None and (work is not None or not work_left)),
    }
    if hook.fault.phase == "exploration":
        checks["all six machines reported"] = (
            team_summary(faulted, color).get("exploration", {}).get("Rz") == 6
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


def common_row(
    spec: DrillSpec,
    hook: CrashHook | None,
    faulted: Mapping[str, Any],
    baseline: Mapping[str, Any],
    color: str,
) -> dict[str, Any]:
    with_fault, without = team_summary(faulted, color), team_summary(baseline, color)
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
        "when": None if hook is None else hook.crashed_at,
        "restarted": None if hook is None else hook.restarted_at,
        "points_with_fault": with_fault.get("points"),
        "points_without": without.get("points"),
        "lost": {k: v for k, v in lost.items() if v},
    }


def teamserver_crash_row(
    spec: DrillSpec,
    hook: CrashHook,
    team_log: list[dict[str, Any]],
    store: Path,
    faulted: Mapping[str, Any],
    baseline: Mapping[str, Any],
    robots: int,
    cpu: CpuWait | None = None,
) -> dict[str, Any]:
    """The table row of a teamserver crash: resumed on its store, robots re-attached, no
    machine reported twice and no product prepared twice (from the store). The re-attach bound
    is judged less what the processes waited for a CPU meanwhile (``cpu``)."""
    color = spec.color
    since_restart = after(team_log, hook.restarted_wall)
    resumed = [
        e for e in since_restart if e.get("event") == "teamserver ready" and e.get("resumed")
    ]
    ready = wall_time(resumed[0]["timestamp"]) if resumed else None
    # wall seconds from the restarted teamserver being ready to each robot's link (a robot's
    # beacon on its link attaches it; a resumed robot is not logged as attached again)
    links = [
        next((wall_time(e["timestamp"]) for e in after(since_restart, ready)
              if e.get("event") == "robot link up" and e.get("robot") == n), None)
        for n in range(1, robots + 1)
    ]  # fmt: skip
    before = [e["game_time"] for e in team_log[: len(team_log) - len(since_restart)]
              if e.get("game_time") is not None]  # fmt: skip
    went_on = _clock_at(since_restart)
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
        if ready is None or any(t is None for t in links)
        else round(max(t - ready for t in links if t is not None), 3)
    )
    row = common_row(spec, hook, faulted, baseline, color)
    waited = cpu_waited(cpu, ready, reattach)
    row.update(detection=None, recovery=reattach, resumed=bool(resumed), cpu_wait=waited)
    row["checks"] = {
        "resumed its match": bool(resumed),
        "its clock went on": went_on is not None and bool(before) and went_on >= max(before),
        "robots re-attached in bound": within_bound(reattach, spec.recovery_bound, waited),
        "no machine reported twice": twice_reported == 0,
        "no product prepared twice": twice_prepared == 0,
    }
    return row


#: game seconds before the end in which a prepare cannot be judged (a MachineInfo that shows it
#: took comes within a second or two, and each one may be lost: three in a row at 20 %)
PREPARE_GRACE = 5.0


def lossy_row(
    spec: DrillSpec,
    store: Path,
    faulted: Mapping[str, Any],
    baseline: Mapping[str, Any],
    relays: Mapping[str, RelayStats],
) -> dict[str, Any]:
    """The table row of a lossy channel: exploration completed (all six machines reported)
    and every prepare took effect (the store's prepares, each with the machine state that
    showed it took). A prepare sent in the game's last ``PREPARE_GRACE`` seconds had no time
    to show it took before the game ended; it is counted apart, not judged."""
    with sqlite3.connect(store) as db:
        # the game's end on the teamserver's clock: exploration's and production's times
        # (the referee box restarts its time with each; phases 20 and 30)
        end = sum(
            ns for (ns,) in db.execute(
                "SELECT max(game_time_nano_seconds) FROM game_states WHERE phase IN (20, 30) "
                "GROUP BY phase"
            )
        ) * 1e-9  # fmt: skip
        sent = [(t, state) for t, state in db.execute(
            "SELECT first_sent_at_game, took_state FROM prepares"
        )]  # fmt: skip
    judged = [state for t, state in sent if t < end - PREPARE_GRACE]
    prepares, took = len(judged), sum(1 for state in judged if state is not None)
    row = common_row(spec, None, faulted, baseline, spec.color)
    exploration = team_summary(faulted, spec.color).get("exploration", {})
    row.update(
        detection=None,
        recovery=None,
        prepares=prepares,
        prepares_took=took,
        prepares_at_the_end=len(sent) - len(judged),
        relays={name: vars(stats) for name, stats in relays.items()},
    )
    row["checks"] = {
        "datagrams dropped each way": all(r.dropped > 0 for r in relays.values() if r.received),
        "exploration completed (six machines reported)": exploration.get("Rz") == 6,
        "every prepare took effect": took == prepares,
        "some product step prepared": prepares > 0,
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
        wait = r.get("cpu_wait")
        if isinstance(wait, dict):
            wait = max((w for w in wait.values() if w is not None), default=None)
        if wait:  # the wall-time bounds were judged less this
            verdict += f" (processes waited {wait:.2f} s for a CPU meanwhile)"
        lines.append(
            f"{r['drill']:24} {r['fault']:58} {_num(r['when']):>7} {_num(r['detection']):>7} "
            f"{_num(r['recovery']):>7} {pts:>9}  {r['lost'] or 'nothing'}; {verdict}"
        )
    return "\n".join(lines)


def _num(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"
