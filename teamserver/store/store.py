"""The store's face to the service: open (migrate), pick the match, record rows, load a match.

Every ``record_*`` call only queues rows (:class:`~teamserver.store.writer.StoreWriter`); the
decision path never waits for the database. :meth:`Store.load` reads what a restarted
teamserver needs to resume: the observations in intake order, the reports and tasks sent.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import structlog
from sqlalchemy import func, insert, select
from sqlalchemy.ext.asyncio import AsyncEngine

from teamserver.dispatch import TaskRecord
from teamserver.knowledge import LightSighting, MachineSighting, Sighting
from teamserver.lights import LampPattern
from teamserver.machines import Prepare
from teamserver.referee_view import MachineView, Order
from teamserver.schedulers.base import ReportEntry
from teamserver.store import models as m
from teamserver.store.engine import make_engine
from teamserver.store.resume import Snapshot, load_snapshot
from teamserver.store.schema import upgrade
from teamserver.store.writer import StoreWriter, Write, WriteKind
from teamserver.tasks import TaskSpec

Clock = Callable[[], float]
log = structlog.get_logger("teamserver.store")
BUSY_WAIT = 0.25  # wall seconds one SQLite statement waits for a file another program holds


@dataclass(frozen=True, slots=True)
class MatchInfo:
    id: int
    name: str
    resumed: bool


def spec_row(spec: TaskSpec) -> dict[str, Any]:
    row: dict[str, Any] = {"kind": spec.kind.value}
    for name in ("machine", "zone", "side", "point", "color", "source", "gate", "x", "y", "ori"):
        value = getattr(spec, name)
        if value not in (None, ""):
            row[name] = int(value) if name == "point" else value
    return row


def prepare_row(p: Prepare) -> dict[str, Any]:
    return {k: getattr(p, k) for k in Prepare.__slots__ if getattr(p, k) is not None}


class Store:
    """One store (SQLite file or PostgreSQL database) holding many matches."""

    def __init__(
        self, url: str, wall_clock: Clock = time.time, max_batch: int = 5000, give_up: float = 30.0
    ) -> None:
        self.url = url
        # a locked SQLite file is retried by the writer (for up to give_up); each single wait is
        # short, since a shutdown has to wait for the one under way (SIGINT: exit within 2 s)
        self.engine: AsyncEngine = make_engine(url, busy_timeout=min(BUSY_WAIT, give_up))
        self.writer = StoreWriter(self.engine, max_batch=max_batch, give_up=give_up)
        self.wall_clock = wall_clock
        self.match_id = 0

    async def open(self) -> None:
        """Migrate the schema to the latest version and start the writer."""
        await upgrade(self.engine)
        self.writer.start()

    async def close(self, timeout: float = 1.0) -> None:
        """Commit what is queued and close the database, each waiting at most ``timeout``
        seconds (a shutdown must not hang on a database that does not answer)."""
        await self.writer.close(timeout)
        try:
            await asyncio.wait_for(self.engine.dispose(), timeout)
        except TimeoutError:
            log.error("store not closed: the database does not answer")

    async def flush(self) -> None:
        await self.writer.flush()

    # -- matches ---------------------------------------------------------------------------
    async def begin_match(
        self,
        name: str,
        team_color: int,
        team_name: str,
        scheduler: str,
        parameters: Mapping[str, Any],
        resume: bool = True,
        resume_window: float = 900.0,
    ) -> MatchInfo:
        """Resume the latest unfinished match of this name and team that was active within
        ``resume_window`` wall seconds, or start a new one."""
        now = self.wall_clock()
        async with self.engine.begin() as conn:
            if resume:
                row = (
                    await conn.execute(
                        select(m.Match.id, m.Match.started_at)
                        .where(
                            m.Match.name == name,
                            m.Match.team_color == team_color,
                            m.Match.finished.is_(False),
                        )
                        .order_by(m.Match.id.desc())
                        .limit(1)
                    )
                ).first()
                if row is not None:
                    last = (
                        await conn.execute(
                            select(func.max(m.GameState.recorded_at)).where(
                                m.GameState.match_id == row.id
                            )
                        )
                    ).scalar()
                    if now - max(last or 0.0, row.started_at) <= resume_window:
                        self.match_id = row.id
                        return MatchInfo(row.id, name, True)
            result = await conn.execute(
                insert(m.Match).values(
                    name=name,
                    team_color=team_color,
                    team_name=team_name,
                    scheduler=scheduler,
                    parameters=dict(parameters),
                    started_at=now,
                    finished=False,
                    last_phase=0,
                )
            )
            key = result.inserted_primary_key
            assert key is not None
            self.match_id = int(key[0])
        return MatchInfo(self.match_id, name, False)

    def _put(
        self,
        model: type[m.Base],
        values: dict[str, Any],
        kind: WriteKind = WriteKind.INSERT,
        keys: tuple[str, ...] = (),
        on_commit: Callable[[], None] | None = None,
        on_refuse: Callable[[str], None] | None = None,
    ) -> None:
        values["match_id"] = self.match_id
        table = model.__table__
        self.writer.put(Write(table, values, kind, keys, on_commit, on_refuse))  # type: ignore[arg-type]

    def record_phase(self, phase: int, finished: bool) -> None:
        values = {"id": self.match_id, "last_phase": phase, "finished": finished}
        self.writer.put(Write(m.Match.__table__, values, WriteKind.UPDATE, ("id",)))  # type: ignore[arg-type]

    # -- referee box -----------------------------------------------------------------------
    def record_game_state(
        self,
        names: tuple[str, str],
        points: tuple[int, int],
        game_time: float,
        phase: int,
        state: int,
    ) -> None:
        self._put(
            m.GameState,
            {
                "team_cyan": names[0],
                "team_magenta": names[1],
                "points_cyan": points[0],
                "points_magenta": points[1],
                "game_time_nano_seconds": round(game_time * 1e9),
                "phase": phase,
                "state": state,
                "recorded_at": self.wall_clock(),
            },
        )

    def record_refbox_beacon(self, seq: int, time_ns: int, name: str, team_name: str) -> None:
        self._put(
            m.BeaconSignal,
            {
                "source": "refbox",
                "seq": seq,
                "team_color": None,
                "time_nano_seconds": time_ns,
                "ref_box_name": name,
                "ref_box_team_name": team_name,
                "recorded_at": self.wall_clock(),
            },
        )

    def record_robot_beacon(
        self,
        robot: int,
        seq: int,
        time_ns: int,
        team_color: int | None,
        name: str,
        team_name: str,
        pose: tuple[float, float, float] | None,
    ) -> None:
        x, y, theta = pose if pose is not None else (None, None, None)
        self._put(
            m.BeaconSignal,
            {
                "source": "robot",
                "seq": seq,
                "team_color": team_color,
                "time_nano_seconds": time_ns,
                "robot_id": robot,
                "robot_name": name,
                "team_name": team_name,
                "pose_x": x,
                "pose_y": y,
                "pose_theta": theta,
                "recorded_at": self.wall_clock(),
            },
        )

    def record_signals(self, signals: Mapping[str, LampPattern]) -> None:
        for code, pattern in sorted(signals.items()):
            self._put(
                m.LightSignal,
                {"code": code, "pattern": pattern.short(), "recorded_at": self.wall_clock()},
            )

    def record_rings(self, costs: Mapping[int, int]) -> None:
        for color, raw in sorted(costs.items()):
            self._put(
                m.Ring,
                {"ring_color": color, "raw_material": raw},
                WriteKind.UPSERT,
                ("match_id", "ring_color"),
            )

    def record_machines(self, machines: Iterable[MachineView], team_color: int) -> None:
        for view in machines:
            rings = [*view.rings, None, None]
            self._put(
                m.MachineInfoRefBox,
                {
                    "zone_id": view.zone,
                    "name": view.name,
                    "type": view.type,
                    "state": "" if view.state is None else view.state.value,
                    "team_color": team_color,
                    "correctly_reported": None,
                    "exploration_type_state": None,
                    "exploration_zone_state": None,
                    "ring1": rings[0],
                    "ring2": rings[1],
                    "game_time": view.seen_at,
                },
            )

    def record_orders(self, orders: Iterable[Order], team_color: int) -> None:
        for o in orders:
            rings = [*o.rings, None, None, None]
            self._put(
                m.ProductOrder,
                {
                    "id": o.id,
                    "complexity": o.complexity,
                    "delivery_period_begin": int(o.start),
                    "delivery_period_end": int(o.end),
                    "base_color": o.base,
                    "cap_color": o.cap,
                    "ring1": rings[0],
                    "ring2": rings[1],
                    "ring3": rings[2],
                    "quantity_requested": o.requested,
                    "quantity_delivered_cyan": o.delivered if team_color == 0 else 0,
                    "quantity_delivered_magenta": o.delivered if team_color == 1 else 0,
                    "delivery_gate": o.gate,
                },
                WriteKind.UPSERT,
                ("match_id", "id"),
            )

    # -- robots ----------------------------------------------------------------------------
    def record_sighting(
        self,
        arrival: int,
        robot_observation_id: int,
        sighting: Sighting,
        extra: Mapping[str, Any] | None = None,
        on_commit: Callable[[], None] | None = None,
        on_refuse: Callable[[str], None] | None = None,
    ) -> None:
        """One observation; ``on_commit`` runs once it is committed (then it may be acked),
        ``on_refuse`` if the store refused it."""
        common: dict[str, Any] = {
            "robot_id": sighting.robot,
            "robot_observation_id": robot_observation_id,
            "arrival": arrival,
            "observation_time_game": sighting.game_time,
            "observation_time_absolut": None,
        }
        common.update(extra or {})
        if isinstance(sighting, MachineSighting):
            model: type[m.Base] = m.RobotObservation
            common.update(
                machine_name=sighting.machine,
                machine_zone=sighting.zone,
                machine_zone_confidence=sighting.confidence,
            )
        elif isinstance(sighting, LightSighting):
            model = m.LightObservation
            common.update(
                machine_name=sighting.machine,
                machine_zone=sighting.zone,
                light_pattern=sighting.pattern.short(),
                red=int(sighting.pattern.red),
                yellow=int(sighting.pattern.yellow),
                green=int(sighting.pattern.green),
                confidence=sighting.confidence,
            )
        else:
            model = m.ZoneObservation
            common.update(zone=sighting.zone, empty=True)
        self._put(model, common, WriteKind.INSERT_NEW, on_commit=on_commit, on_refuse=on_refuse)

    def record_task(
        self, task: TaskRecord, scheduler: str, on_commit: Callable[[], None] | None = None
    ) -> None:
        d = task.decision
        self._put(
            m.Task,
            {
                "task_id": task.task_id,
                "robot_id": task.robot,
                "scheduler": scheduler,
                "kind": d.spec.kind.value,
                "spec": spec_row(d.spec),
                "decision_key": d.key,
                "reason": d.reason[:500],
                "pinned_robot": d.robot,
                "prepares": {"prepares": [prepare_row(p) for p in d.prepares]},
                "sent_at_game": task.sent_at,
                "status": task.status.value,
                "success": None,
                "failure_reason": None,
                "failure_text": None,
                "finished_at_game": None,
            },
            WriteKind.UPSERT,
            ("match_id", "task_id"),
            on_commit,
        )

    def record_task_status(
        self,
        task: TaskRecord,
        now: float,
        on_commit: Callable[[], None] | None = None,
        on_refuse: Callable[[str], None] | None = None,
    ) -> None:
        r = task.result
        self._put(
            m.Task,
            {
                "task_id": task.task_id,
                "status": task.status.value,
                "success": None if r is None else r.success,
                "failure_reason": None if r is None else int(r.reason),
                "failure_text": None if r is None else r.text[:500],
                "finished_at_game": now,
            },
            WriteKind.UPDATE,
            ("match_id", "task_id"),
            on_commit,
            on_refuse,
        )

    # -- referee-box answers ---------------------------------------------------------------
    def record_report(self, entry: ReportEntry, now: float) -> None:
        self._put(
            m.MachineReportSent,
            {
                "machine": entry.machine,
                "zone": entry.zone,
                "type": entry.type,
                "reason": entry.reason[:500],
                "sent_at_game": now,
                "acknowledged_at_game": None,
            },
        )

    def record_report_ack(self, machine: str, now: float) -> None:
        self._put(
            m.MachineReportSent,
            {"machine": machine, "acknowledged_at_game": now},
            WriteKind.UPDATE,
            ("match_id", "machine"),
        )

    def record_prepare(self, prepare: Prepare, task_id: int | None, now: float) -> None:
        self._put(
            m.PrepareSent,
            {
                "task_id": task_id,
                "machine": prepare.machine,
                "instruction": prepare_row(prepare),
                "first_sent_at_game": now,
                "sends": 1,
                "took_state": None,
                "took_at_game": None,
            },
        )

    def record_prepare_outcome(
        self, prepare: Prepare, first_sent: float, sends: int, state: str | None, now: float | None
    ) -> None:
        self._put(
            m.PrepareSent,
            {
                "machine": prepare.machine,
                "first_sent_at_game": first_sent,
                "sends": sends,
                "took_state": state,
                "took_at_game": now,
            },
            WriteKind.UPDATE,
            ("match_id", "machine", "first_sent_at_game"),
        )

    def record_decision(
        self,
        now: float,
        scheduler: str,
        kind: str,
        reason: str,
        robot: int | None = None,
        task_id: int | None = None,
        detail: Mapping[str, Any] | None = None,
    ) -> None:
        self._put(
            m.SchedulerDecision,
            {
                "game_time": now,
                "scheduler": scheduler,
                "kind": kind,
                "robot_id": robot,
                "task_id": task_id,
                "reason": reason[:500],
                "detail": dict(detail or {}),
            },
        )

    async def load(self, match_id: int | None = None) -> Snapshot:
        """Everything a restarted teamserver needs of a match (committed rows only)."""
        return await load_snapshot(self.engine, self.match_id if match_id is None else match_id)
