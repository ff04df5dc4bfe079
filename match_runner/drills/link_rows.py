"""The table rows of the link drills, read from the processes' JSON logs, the teamserver's store,
what the referee saw and both summaries: the referee box restarted (``refbox-restart``), the
simulator's link to it cut (``refbox-link-loss``) and one robot's slow teamserver link
(``slow-robot-link``). Pure: no processes, no sockets.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from match_runner.drills.cpu_wait import CpuWait
from match_runner.drills.faults import LinkCutHook, RefboxCrashHook
from match_runner.drills.rows import (
    after,
    common_row,
    cpu_waited,
    team_summary,
    wall_time,
    within_bound,
)
from match_runner.drills.specs import DrillSpec


def _first_wall(entries: Sequence[Mapping[str, Any]], event: str) -> float | None:
    """The wall time of the first entry of ``event``."""
    for e in entries:
        if e.get("event") == event and "timestamp" in e:
            return wall_time(e["timestamp"])
    return None


def _seconds(t: float | None, start: float | None) -> float | None:
    return None if t is None or start is None else round(max(0.0, t - start), 3)


def refbox_restart_row(
    spec: DrillSpec,
    hook: RefboxCrashHook,
    refbox_log: list[dict[str, Any]],
    sim_log: list[dict[str, Any]],
    referee_connects: Sequence[float],
    restores: Sequence[tuple[float, list[str]]],
    final_reports: Mapping[str, tuple[str, int, int]],
    faulted: Mapping[str, Any],
    baseline: Mapping[str, Any],
    cpu: CpuWait | None = None,
) -> dict[str, Any]:
    """The row of the referee box killed and restarted. Times are wall seconds: detection from
    the kill to the simulator's ``referee box lost``; each link's return from the restarted
    referee box's ``refbox started`` (it listens) to the simulator's ``referee box connected``,
    the referee's reconnect and the referee box listing all the team's robots again (their
    beacons); recovery the last of the three. The game restarts with the referee box: what
    the old one had scored (``points_at_crash``) is lost; every report the old one had must
    have the same verdict in the new game at its end (``final_reports``, the referee's view:
    name -> colour, zone state, type state). Each link's bound is judged less what the
    processes waited for a CPU meanwhile (``cpu``)."""
    ready = _first_wall(after(refbox_log, hook.restarted_wall), "refbox started")
    lost = _first_wall(after(sim_log, hook.crashed_wall), "referee box lost")
    sim_back = _first_wall(after(sim_log, ready), "referee box connected")
    referee_back = next((t for t in referee_connects if ready is not None and t >= ready), None)
    links = {
        "simulator": _seconds(sim_back, ready),
        "referee": _seconds(referee_back, ready),
        "robot beacons": _seconds(hook.robots_back_wall, ready),
    }
    back = [v for v in links.values() if v is not None]
    recovery = max(back) if len(back) == len(links) else None
    asked_again = [names for t, names in restores if ready is not None and t >= ready]
    not_again = sorted(
        name
        for name, (zone, kind) in hook.reports_at_crash.items()
        if (zone and final_reports.get(name, ("", 0, 0))[1] != zone)
        or (kind and final_reports.get(name, ("", 0, 0))[2] != kind)
    )
    row = common_row(spec, hook, faulted, baseline, spec.color)
    if hook.points_at_crash:
        row["lost"]["points of the old game"] = hook.points_at_crash
    exploration = team_summary(faulted, spec.color).get("exploration", {})
    codes = faulted.get("exit_codes", {})
    row.update(
        detection=_seconds(lost, hook.crashed_wall),
        recovery=recovery,
        links_back=links,
        restored=asked_again[0] if asked_again else None,
        points_at_crash=hook.points_at_crash,
        reports_at_crash=sorted(hook.reports_at_crash),
        not_reported_again=not_again,
        exit_codes=codes,
    )
    bound = spec.recovery_bound
    waits = {name: cpu_waited(cpu, ready, v) for name, v in links.items()}
    row["cpu_wait"] = waits
    row["checks"] = {
        "referee box restarted": ready is not None,
        "the simulator noticed the lost link": lost is not None,
        **{
            f"{name} link back in bound": within_bound(v, bound, waits[name])
            for name, v in links.items()
        },
        "referee restored state and phase": bool(asked_again) and "SetGamePhase" in asked_again[0],
        # the match stops when a child dies; every child (the new referee box too) exits 0
        "no other process crashed": bool(codes) and all(c == 0 for c in codes.values()),
        "reports score in the new game": exploration.get("Rz", 0) > 0,
        "the old game's reports made again": not not_again,
    }
    return row


def link_cut_row(
    spec: DrillSpec,
    hook: LinkCutHook,
    sim_log: list[dict[str, Any]],
    faulted: Mapping[str, Any],
    baseline: Mapping[str, Any],
    cpu: CpuWait | None = None,
) -> dict[str, Any]:
    """The row of the simulator's referee-box link cut (the referee box up). Wall seconds:
    detection from the cut to the simulator's ``referee box lost``, recovery from the link
    being possible again (the proxy listens) to its ``referee box connected``, judged less
    what the processes waited for a CPU meanwhile (``cpu``)."""
    lost = _first_wall(after(sim_log, hook.cut_wall), "referee box lost")
    back = _first_wall(after(sim_log, hook.resumed_wall), "referee box connected")
    recovery = _seconds(back, hook.resumed_wall)
    row = common_row(spec, None, faulted, baseline, spec.color)
    row.update(
        when=hook.crashed_at,
        restarted=hook.restarted_at,
        detection=_seconds(lost, hook.cut_wall),
        recovery=recovery,
        last_game_time=hook.last_game_time,
        cpu_wait=cpu_waited(cpu, hook.resumed_wall, recovery),
    )
    codes = faulted.get("exit_codes", {})
    exploration = team_summary(faulted, spec.color).get("exploration", {})
    went_on = (
        hook.last_game_time is not None
        and hook.crashed_at is not None
        and hook.last_game_time > hook.crashed_at
    )
    row["checks"] = {
        "the simulator noticed the cut": lost is not None,
        "simulator link back in bound": within_bound(
            recovery, spec.recovery_bound, row["cpu_wait"]
        ),
        "the game went on": went_on,
        "no process crashed": bool(codes) and all(c == 0 for c in codes.values()),
        "exploration completed (six machines reported)": exploration.get("Rz") == 6,
    }
    return row


#: game seconds a task of the slow robot may run beyond the longest task of the baseline match
#: before it counts as hanging
HANG_MARGIN = 30.0


def _longest(team_tasks: Sequence[Mapping[str, Any]]) -> float:
    """The longest task that ended with a result (a task re-queued at the match's end, its
    robot stopped, is no measure of a task's length)."""
    durations = [
        t["finished_at"] - t["sent_at"]
        for t in team_tasks
        if t["finished_at"] is not None and t["status"] in ("succeeded", "failed")
    ]
    return max(durations, default=0.0)


def _lost_by_silence(team_log: Sequence[Mapping[str, Any]], robot: int) -> int:
    """How often the teamserver lost ``robot`` with its link up (silent for the robot timeout);
    a ``robot lost`` after its ``robot link down`` is the agent gone (at the match's end)."""
    up, lost = True, 0
    for e in team_log:
        if e.get("robot") != robot:
            continue
        if e.get("event") == "robot link down":
            up = False
        elif e.get("event") == "robot link up":
            up = True
        elif e.get("event") == "robot lost" and up:
            lost += 1
    return lost


def slow_link_row(
    spec: DrillSpec,
    team_log: list[dict[str, Any]],
    team_decisions: list[dict[str, Any]],
    team_tasks: list[dict[str, Any]],
    faulted: Mapping[str, Any],
    baseline: Mapping[str, Any],
    baseline_tasks: list[dict[str, Any]] | None,
    connections: int,
) -> dict[str, Any]:
    """The row of one robot's slow teamserver link (game seconds of the teamserver's clock).
    The robot does not hang: it finishes tasks, none of its tasks runs longer than the longest
    task of the baseline match (any robot) plus ``HANG_MARGIN``, and it is still given work in
    the second half of the time tasks were given. Where the delay made the robot look silent for
    the robot timeout, the design's answer is counted: the robot lost, its task re-queued, its
    late result ignored (``robot_lost`` counts only losses with the link up)."""
    robot = int(spec.fault.target.rsplit("-", 1)[1])  # type: ignore[union-attr]
    own = [t for t in team_tasks if t["robot"] == robot]
    ended = [t for t in own if t["status"] in ("succeeded", "failed")]
    last_sent = max((t["sent_at"] for t in team_tasks), default=0.0)
    own_last = max((t["sent_at"] for t in own), default=None)
    longest = _longest(own)
    bound = None if baseline_tasks is None else _longest(baseline_tasks) + HANG_MARGIN
    mine = [d for d in team_decisions if d["robot"] == robot]
    lost = _lost_by_silence(team_log, robot)
    row = common_row(spec, None, faulted, baseline, spec.color)
    base_own = [t for t in baseline_tasks or [] if t["robot"] == robot]
    row.update(
        detection=None,
        recovery=None,
        tasks={
            "sent": len(own),
            "succeeded": sum(1 for t in own if t["status"] == "succeeded"),
            "failed": sum(1 for t in own if t["status"] == "failed"),
            "requeued": sum(1 for t in own if t["status"] == "requeued"),
            "baseline sent": len(base_own),
        },
        longest_task=round(longest, 3),
        hang_bound=None if bound is None else round(bound, 3),
        robot_lost=lost,
        requeues=sum(1 for d in mine if d["kind"] == "requeue"),
        late_results_ignored=sum(1 for d in mine if d["kind"] == "stale"),
        proxy_connections=connections,
    )
    exploration = team_summary(faulted, spec.color).get("exploration", {})
    row["checks"] = {
        "the link went through the delay proxy": connections > 0,
        "the slow robot finished tasks": bool(ended),
        "no task of it hung": bound is not None and longest <= bound,
        "it got work throughout": own_last is not None and own_last >= last_sent / 2,
        "exploration completed (six machines reported)": exploration.get("Rz") == 6,
    }
    return row
