"""The SQL store on SQLite and PostgreSQL: migrations, batched writes, acks on commit, resume."""

from __future__ import annotations

import functools

import pytest
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import func, select

from field_model import MachineState
from teamserver import events as ev
from teamserver.dispatch import TaskStatus
from teamserver.knowledge import EmptyZoneSighting, LightSighting, MachineSighting
from teamserver.lights import LampPattern, LampState
from teamserver.machines import Prepare
from teamserver.referee_view import MachineView, Order
from teamserver.schedulers.base import Decision, ReportEntry
from teamserver.store import models as m
from teamserver.store.store import Store
from teamserver.tasks import TaskKind, TaskResult, TaskSpec
from tests.conftest import UNIT

pytestmark = pytest.mark.timeout(60 * UNIT)
ON, OFF = LampState.ON, LampState.OFF


async def opened(url: str, clock: list[float] | None = None) -> Store:
    wall = clock or [1000.0]
    store = Store(url, wall_clock=lambda: wall[0])
    await store.open()
    return store


async def test_migrations_create_exactly_the_models_tables(store_url: str) -> None:
    store = await opened(store_url)
    try:
        async with store.engine.connect() as conn:
            diff = await conn.run_sync(
                lambda c: compare_metadata(MigrationContext.configure(c), m.Base.metadata)
            )
        assert diff == []
        await store.open()  # upgrading an up-to-date store is a no-op
    finally:
        await store.close()


async def test_an_observation_is_acknowledged_only_once_committed(store_url: str) -> None:
    store = await opened(store_url)
    try:
        match = await store.begin_match("t", 0, "Carologistics", "exploration", {"k": 0.5})
        for oid in (1, 2, 1):  # the third is a robot's re-send of the first
            store.record(ev.ObservationAccepted(oid, oid, MachineSighting(1, 3, "C-RS1")))
        store.record(ev.DecisionMade(1.0, "exploration", "task", "why"))  # not acknowledged
        assert store.settled() == []  # nothing is durable before the commit
        await store.flush()
        settled = store.settled()
        assert [(s.event.observation_id, s.refused) for s in settled] == [  # type: ignore[union-attr]
            (1, None), (2, None), (1, None),
        ]  # fmt: skip
        assert store.settled() == []  # each comes back once
        other = Store(store_url)
        async with other.engine.connect() as conn:
            rows = (
                await conn.execute(
                    select(func.count())
                    .select_from(m.RobotObservation)
                    .where(m.RobotObservation.match_id == match.id)
                )
            ).scalar()
        await other.engine.dispose()
        assert rows == 2
    finally:
        await store.close()


async def test_a_match_is_resumed_with_its_observations_reports_and_tasks(store_url: str) -> None:
    clock = [1000.0]
    store = await opened(store_url, clock)
    match = await store.begin_match("final", 1, "Solidus", "exploration", {"o_min": 25})
    assert not match.resumed
    pattern = LampPattern(ON, OFF, ON)
    store.record(ev.ObservationAccepted(
        1, 10, MachineSighting(2, 24, "M-CS1", 0.9, 12.5), robot_wall_time=1_700_000_000.5
    ))  # fmt: skip
    store.record(ev.ObservationAccepted(2, 11, EmptyZoneSighting(2, 17, 13.0)))
    store.record(ev.ObservationAccepted(3, 12, LightSighting(2, 24, "M-CS1", pattern, 0.8, 14.0)))
    # exploration ran to 240 s, production to 15 s: the clock stood at 255 s
    names = ("Carologistics", "Solidus")
    store.record(ev.GameStateHeard(names, (0, 0), 239.0, 20, 1))
    store.record(ev.GameStateHeard(names, (0, 0), 240.0, 20, 1))
    store.record(ev.GameStateHeard(names, (0, 8), 2.0, 30, 1))
    store.record(ev.GameStateHeard(names, (0, 8), 15.0, 30, 2))
    store.record(ev.ReportSent(ReportEntry("M-CS1", 24, None, "count"), 15.0))
    store.record(ev.ReportListed("M-CS1", 16.0))
    spec = TaskSpec(TaskKind.EXPLORE, machine="M-CS1", zone=24)
    decision = Decision(spec, "swapped zone", key="Z24")
    store.record(ev.TaskAssigned(7, 2, "exploration", decision, 11.0, TaskStatus.RUNNING))
    decision = Decision(TaskSpec(TaskKind.EXPLORE, zone=17), "random", key="Z17")
    store.record(ev.TaskAssigned(8, 3, "exploration", decision, 11.0, TaskStatus.RUNNING))
    store.record(ev.ResultAccepted(3, 8, TaskStatus.SUCCEEDED, TaskResult(8, 3, True), 13.0))
    store.record(ev.OrdersChanged((Order(1, 0, 2, (), 2, 1, 0, 0.0, 900.0, 2),), 1))
    store.record(ev.OrdersChanged((Order(1, 0, 2, (), 2, 1, 1, 0.0, 900.0, 2),), 1))  # in place
    store.record(ev.RingCostsChanged({1: 2, 2: 1}))
    store.record(ev.DecisionMade(11.0, "exploration", "task", "swapped zone", robot=2, task_id=7))
    store.record(ev.PhaseEntered(20, finished=False))
    await store.close()

    clock[0] = 1100.0
    again = await opened(store_url, clock)
    try:
        resumed = await again.begin_match("final", 1, "Solidus", "exploration", {})
        assert resumed.resumed and resumed.id == match.id
        snap = await again.load()
        assert [s for _r, _o, s in snap.sightings] == [
            MachineSighting(2, 24, "M-CS1", 0.9, 12.5),
            EmptyZoneSighting(2, 17, 13.0),
            LightSighting(2, 24, "M-CS1", pattern, 0.8, 14.0),
        ]
        assert [(r, o) for r, o, _s in snap.sightings] == [(2, 10), (2, 11), (2, 12)]
        assert snap.max_arrival == 3 and snap.reports == [("M-CS1", 24, None)]
        assert snap.unlisted_reports == []  # MachineReportInfo listed it
        assert [(t.task_id, t.status, t.spec) for t in snap.tasks] == [
            (7, "running", TaskSpec(TaskKind.EXPLORE, machine="M-CS1", zone=24)),
            (8, "succeeded", TaskSpec(TaskKind.EXPLORE, zone=17)),
        ]
        assert snap.max_task_id == 8 and snap.last_phase == 20
        assert snap.clock == (30, pytest.approx(15.0), pytest.approx(255.0))
        async with again.engine.connect() as conn:
            delivered = (
                (await conn.execute(select(m.ProductOrder.quantity_delivered_magenta)))
                .scalars()
                .all()
            )
            robot_time = await conn.execute(select(m.RobotObservation.observation_time_absolut))
        assert delivered == [1] and robot_time.scalars().all() == [1_700_000_000.5]
        other = await again.begin_match("other", 1, "Solidus", "random", {})
        assert not other.resumed and other.id != match.id
    finally:
        await again.close()


async def test_a_stale_or_finished_match_is_not_resumed(store_url: str) -> None:
    clock = [1000.0]
    store = await opened(store_url, clock)
    try:
        first = await store.begin_match("m", 0, "A", "exploration", {})
        clock[0] = 5000.0  # long silent: a new match
        second = await store.begin_match("m", 0, "A", "exploration", {}, resume_window=900.0)
        assert not second.resumed and second.id != first.id
        store.record(ev.PhaseEntered(40, finished=True))
        await store.flush()
        third = await store.begin_match("m", 0, "A", "exploration", {})
        assert not third.resumed
    finally:
        await store.close()


async def test_a_refused_row_is_dropped_without_its_ack_and_blocks_nothing(store_url: str) -> None:
    from teamserver.store.writer import Write, WriteKind

    store = await opened(store_url)
    try:
        await store.begin_match("t", 0, "A", "exploration", {})
        acked: list[str] = []
        table = m.RobotObservation.__table__
        good = {
            "match_id": store.match_id, "robot_id": 1, "machine_name": "C-BS", "machine_zone": 9,
            "machine_zone_confidence": 1.0, "observation_time_game": 0.0, "arrival": 1,
        }  # fmt: skip
        bad = {k: v for k, v in good.items() if k != "machine_name"}
        for oid, values, name in ((1, good, "a"), (2, bad, "bad"), (3, good, "c")):
            row = {**values, "robot_observation_id": oid}
            ack = functools.partial(acked.append, name)
            store.writer.put(Write(table, row, WriteKind.INSERT_NEW, on_commit=ack))  # type: ignore[arg-type]
        await store.flush()
        assert acked == ["a", "c"]
        store.record(ev.ObservationAccepted(4, 4, MachineSighting(1, 9, "C-BS")))
        await store.flush()
        assert acked == ["a", "c"] and [s.refused for s in store.settled()] == [None]
    finally:
        await store.close()


async def test_every_kind_of_event_is_kept_in_its_table(store_url: str) -> None:
    """One event of each kind the core emits: each gives rows its table takes (no column the
    table lacks, none refused), and only the acknowledged kinds come back from settled()."""
    store = await opened(store_url)
    try:
        await store.begin_match("kinds", 0, "A", "exploration", {})
        prepare = Prepare("C-CS1", cs_operation=1)
        decision = Decision(TaskSpec(TaskKind.EXPLORE, zone=3), "why", key="Z3")
        light = LightSighting(1, 3, "C-RS1", LampPattern(ON, OFF, ON), 0.9, 2.0)
        events: list[ev.MatchEvent] = [
            ev.GameStateHeard(("A", "B"), (0, 0), 1.0, 20, 1),
            ev.PhaseEntered(20, finished=False),
            ev.SignalsLearned({"R1type01": LampPattern(ON, OFF, ON)}),
            ev.MachinesChanged((MachineView("C-CS1", "CS", MachineState.IDLE, 24, ()),), 0),
            ev.RingCostsChanged({1: 2}),
            ev.OrdersChanged((Order(1, 0, 2, (1,), 2, 1, 0, 0.0, 900.0, 2),), 0),
            ev.RefboxBeaconHeard(1, 5, "RefBox", "LLSF"),
            ev.RobotBeaconHeard(1, 1, 5, 0, "R-1", "A", (1.0, 2.0, 0.5)),
            ev.RobotBeaconHeard(2, 1, 5, None, "R-2", "A", None),
            ev.ObservationAccepted(1, 1, MachineSighting(1, 3, "C-RS1"), (1.0, 2.0, 0.5)),
            ev.ObservationAccepted(2, 2, light, (1.0, 2.0, 0.5), "RS", 7, 1_700_000_000.0),
            ev.ObservationAccepted(3, 3, EmptyZoneSighting(1, 4, 2.5)),
            ev.TaskAssigned(1, 1, "exploration", decision, 1.0, TaskStatus.RUNNING),
            ev.TaskStatusChanged(1, TaskStatus.REQUEUED, None, 2.0),
            ev.ResultAccepted(1, 1, TaskStatus.SUCCEEDED, TaskResult(1, 1, True), 3.0),
            ev.ReportSent(ReportEntry("C-RS1", 3, None, "count"), 3.0),
            ev.ReportListed("C-RS1", 4.0),
            ev.PrepareSent(prepare, 1, 3.0),
            ev.PrepareSettled(prepare, 3.0, 2, "PREPARED", 5.0),
            ev.DecisionMade(3.0, "exploration", "task", "why", 1, 1, {"task": "explore Z3"}),
        ]
        for event in events:
            store.record(event)
        await store.flush()
        assert store.writer.stats.refused == 0 and store.writer.broken is None
        settled = store.settled()
        assert [type(s.event).__name__ for s in settled] == [
            *["ObservationAccepted"] * 3, "ResultAccepted",
        ]  # fmt: skip
        assert all(s.refused is None for s in settled)
    finally:
        await store.close()
