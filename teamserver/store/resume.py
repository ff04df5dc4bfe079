"""What a restarted teamserver reads back: a match's committed observations (in intake order),
the reports and tasks it sent, and the phase it was in."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import Row, func, select
from sqlalchemy.ext.asyncio import AsyncConnection, AsyncEngine

from teamserver.clock import RESETTING_PHASES
from teamserver.dispatch import TaskStatus
from teamserver.knowledge import EmptyZoneSighting, LightSighting, MachineSighting, Sighting
from teamserver.lights import LampPattern
from teamserver.store import models as m
from teamserver.store.rows import spec_of
from teamserver.tasks import TaskSpec


@dataclass(frozen=True, slots=True)
class StoredTask:
    task_id: int
    robot: int
    scheduler: str
    spec: TaskSpec
    key: str
    reason: str
    pinned_robot: int | None
    prepares: list[dict[str, Any]]
    sent_at: float
    status: TaskStatus


@dataclass
class Snapshot:
    """What a match left in the store."""

    sightings: list[tuple[int, int, Sighting]] = field(default_factory=list)
    max_arrival: int = 0
    reports: list[tuple[str, int | None, str | None]] = field(default_factory=list)
    unlisted_reports: list[tuple[str, int | None, str | None]] = field(default_factory=list)
    """Reports sent before MachineReportInfo listed their machine (maybe lost on the way)."""
    tasks: list[StoredTask] = field(default_factory=list)
    max_task_id: int = 0
    last_phase: int = 0
    clock: tuple[int, float, float] | None = None
    """The match clock at the last stored GameState: (phase, the referee box's time in that
    phase, the teamserver's continuous time), for ``MatchClock.resume``; None: none stored."""


async def load_snapshot(engine: AsyncEngine, match_id: int) -> Snapshot:
    """Everything a restarted teamserver needs of a match (committed rows only)."""
    snap = Snapshot()
    rows: list[tuple[int, int, int, Sighting]] = []
    async with engine.connect() as conn:
        for r in await _rows(conn, m.RobotObservation, match_id):
            pose = None if r.pose_x is None else (r.pose_x, r.pose_y, r.pose_theta)
            s: Sighting = MachineSighting(
                r.robot_id, r.machine_zone, r.machine_name, r.machine_zone_confidence,
                r.observation_time_game, pose,
            )  # fmt: skip
            rows.append((r.arrival, r.robot_id, r.robot_observation_id, s))
        for r in await _rows(conn, m.LightObservation, match_id):
            pattern = LampPattern.of(r.red, r.yellow, r.green)
            s = LightSighting(
                r.robot_id, r.machine_zone, r.machine_name, pattern, r.confidence,
                r.observation_time_game,
            )  # fmt: skip
            rows.append((r.arrival, r.robot_id, r.robot_observation_id, s))
        for r in await _rows(conn, m.ZoneObservation, match_id):
            s = EmptyZoneSighting(r.robot_id, r.zone, r.observation_time_game)
            rows.append((r.arrival, r.robot_id, r.robot_observation_id, s))
        rows.sort(key=lambda row: row[0])
        snap.sightings = [(robot, oid, s) for _a, robot, oid, s in rows]
        snap.max_arrival = rows[-1][0] if rows else 0
        for r in await _rows(conn, m.MachineReportSent, match_id, "id"):
            snap.reports.append((r.machine, r.zone, r.type))
            if r.acknowledged_at_game is None:
                snap.unlisted_reports.append((r.machine, r.zone, r.type))
        t = m.Task
        for r in await conn.execute(select(t).where(t.match_id == match_id).order_by(t.task_id)):
            snap.tasks.append(
                StoredTask(
                    r.task_id,
                    r.robot_id,
                    r.scheduler,
                    spec_of(r.spec),
                    r.decision_key,
                    r.reason,
                    r.pinned_robot,
                    list(r.prepares.get("prepares", [])),
                    r.sent_at_game,
                    TaskStatus(r.status),
                )
            )
        snap.max_task_id = max((task.task_id for task in snap.tasks), default=0)
        phase = (
            await conn.execute(select(m.Match.last_phase).where(m.Match.id == match_id))
        ).scalar()
        snap.last_phase = int(phase or 0)
        snap.clock = await _clock(conn, match_id)
    return snap


async def _clock(conn: AsyncConnection, match_id: int) -> tuple[int, float, float] | None:
    """The continuous time at the last stored GameState, made as ``MatchClock`` makes it: the
    referee box's time restarts with EXPLORATION and PRODUCTION, every other phase goes on, so
    the time is the sum of the longest time stored in each of those two phases (the other
    phases' times continue one of them)."""
    gs = m.GameState.__table__
    last = (
        await conn.execute(
            select(gs.c.phase, gs.c.game_time_nano_seconds)
            .where(gs.c.match_id == match_id)
            .order_by(gs.c.id.desc())
            .limit(1)
        )
    ).first()
    if last is None:
        return None
    longest = await conn.execute(
        select(gs.c.phase, func.max(gs.c.game_time_nano_seconds))
        .where(gs.c.match_id == match_id, gs.c.phase.in_(RESETTING_PHASES))
        .group_by(gs.c.phase)
    )
    base = sum(int(ns) for _, ns in longest) * 1e-9
    return int(last[0]), int(last[1]) * 1e-9, base


async def _rows(
    conn: AsyncConnection, model: type[m.Base], match_id: int, order: str | None = None
) -> list[Row[Any]]:
    table = model.__table__
    query = select(table).where(table.c.match_id == match_id)
    if order is not None:
        query = query.order_by(table.c[order])
    return list(await conn.execute(query))
