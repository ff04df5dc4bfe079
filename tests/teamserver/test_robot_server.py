"""The robot server through real sockets, game time driven exactly by a stand-in referee box.

The teamserver's clock only moves with GameState here (clock_extrapolation 0), so every time
the verdicts read is exact; wall time only bounds how long the test waits.
"""

from __future__ import annotations

import asyncio
import sqlite3
from collections.abc import Callable
from pathlib import Path

import pytest
from google.protobuf.message import Message

from teamserver.service import TeamserverService
from teamserver.settings import load_settings
from tests.conftest import UNIT
from tests.support.netutil import eventually, free_tcp_port, free_udp_port
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, ExplorationInfo_pb2, GameState_pb2, Team_pb2
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.transport import BroadcastPeer, Received, StreamClient

pytestmark = [pytest.mark.network, pytest.mark.timeout(60 * UNIT)]
CYAN_ZONES = [1, 2, 3, 4, 5, 6, 7, 8, 9, 22, 11, 24]


class FakeRefbox:
    """Sends GameState and ExplorationInfo on the public channel, with the game time we say."""

    def __init__(self, send: int, recv: int, host: str = "127.0.0.1") -> None:
        self.peer = BroadcastPeer(host, send, recv, on_message=lambda r: None)
        self.time = 0.0

    def state(self, t: float) -> None:
        self.time = t
        gs = GameState_pb2.GameState(
            state=GameState_pb2.GameState.RUNNING, phase=GameState_pb2.GameState.EXPLORATION,
            team_cyan="Carologistics",
        )  # fmt: skip
        gs.game_time.sec, gs.game_time.nsec = int(t), round((t % 1) * 1e9)
        self.peer.send(gs)

    def exploration_info(self) -> None:
        info = ExplorationInfo_pb2.ExplorationInfo()
        for z in CYAN_ZONES:
            info.zones.add(zone=z, team_color=Team_pb2.CYAN)  # type: ignore[arg-type]
        self.peer.send(info)


class Robot:
    """A team-link client that beacons when told and records what it gets."""

    def __init__(self, number: int, port: int) -> None:
        self.number = number
        self.inbox: list[Message] = []
        self.client = StreamClient("127.0.0.1", port, on_message=self._on)
        self.seq = 0
        self.auto_answer = False
        self.answered: set[int] = set()

    def _on(self, received: Received) -> None:
        self.inbox.append(received.message)
        msg = received.message
        if self.auto_answer and isinstance(msg, prs.PrsTask) and not msg.cancel:
            self.answer(msg.taskId, found=False)

    def tasks(self) -> list[prs.PrsTask]:
        return [m for m in self.inbox if isinstance(m, prs.PrsTask) and not m.cancel]

    def cancels(self) -> list[int]:
        return [m.taskId for m in self.inbox if isinstance(m, prs.PrsTask) and m.cancel]

    def acked_results(self) -> set[int]:
        return {t for m in self.inbox if isinstance(m, obs.TeamLinkAck) for t in m.resultTaskIds}

    def beacon(self) -> None:
        self.seq += 1
        b = BeaconSignal_pb2.BeaconSignal(
            seq=self.seq, team_name="Carologistics", peer_name=f"R-{self.number}",
            number=self.number, team_color=Team_pb2.CYAN,
        )  # fmt: skip
        b.time.sec, b.time.nsec = 0, 0
        self.client.send(b)

    def answer(self, task_id: int, found: bool) -> None:
        task = next(t for t in self.tasks() if t.taskId == task_id)
        zone = int(task.exploreTask.zoneId[1:])
        self.answered.add(task_id)
        if not found:
            self.client.send(
                obs.ZoneObservation(
                    teamColor=Team_pb2.CYAN,
                    observationId=task_id,
                    robotId=self.number,
                    zone=zone,
                    empty=True,  # type: ignore[arg-type]
                )
            )
        self.client.send(
            prs.PrsTask(
                teamColor=Team_pb2.CYAN,
                taskId=task_id,
                robotId=self.number,
                executionResult=prs.PrsTask.SUCCESS if found else prs.PrsTask.FAIL,
                failureReason=prs.MACHINE_NOT_FOUND,
            )
        )


async def started(tmp_path: Path) -> tuple[TeamserverService, FakeRefbox]:
    public_refbox = (free_udp_port(), free_udp_port())  # the refbox's (send, recv)
    settings = load_settings(
        team_name="Carologistics", color="cyan", key=None,
        store_url=f"sqlite+aiosqlite:///{tmp_path / 'store.sqlite'}",
        public_send=public_refbox[1], public_recv=public_refbox[0],
        team_send=free_udp_port(), team_recv=free_udp_port(), robot_host="127.0.0.1",
        robot_port=free_tcp_port(), robot_timeout=2.0, clock_extrapolation=0.0, tick_period=0.02,
    )  # fmt: skip
    service = TeamserverService(settings)
    await service.start()
    refbox = FakeRefbox(*public_refbox)
    await refbox.peer.start()
    refbox.state(0.0)  # the teamserver's clock starts at the first GameState: game time 0 here
    await until(lambda: service.core.view.phase == GameState_pb2.GameState.EXPLORATION)
    return service, refbox


async def until(condition: Callable[[], bool]) -> None:
    await eventually(condition, 10 * UNIT)


async def step_to(refbox: FakeRefbox, service: TeamserverService, t: float) -> None:
    """Send GameState t and wait until the teamserver's clock shows it."""
    refbox.state(t)
    await until(lambda: service.clock.now() >= t - 1e-9)
    await asyncio.sleep(0.1)  # a few ticks at this time


async def test_a_silent_robots_task_goes_to_another_within_3_s_and_its_stale_result_is_ignored(
    tmp_path: Path,
) -> None:
    service, refbox = await started(tmp_path)
    r1, r2 = Robot(1, service.robots.port), Robot(2, service.robots.port)
    try:
        for r in (r1, r2):
            await r.client.start()
            await r.client.wait_connected(5 * UNIT)
        refbox.exploration_info()
        await step_to(refbox, service, 10.0)
        r1.beacon()
        r2.beacon()
        await until(lambda: bool(r1.tasks()) and bool(r2.tasks()))
        lost_task = r1.tasks()[0]
        r2.auto_answer = True
        r2.answer(r2.tasks()[0].taskId, found=False)
        # robot 1 falls silent at game time 10 (its last beacon); robot 2 keeps beaconing
        t = 10.0
        while t < 14.0:
            t += 0.5
            r2.beacon()
            await asyncio.sleep(0.05)
            await step_to(refbox, service, t)
        await until(
            lambda: any(x.exploreTask.zoneId == lost_task.exploreTask.zoneId for x in r2.tasks())
        )
        taken_over = next(
            x for x in r2.tasks() if x.exploreTask.zoneId == lost_task.exploreTask.zoneId
        )
        await service.store.flush()
        with sqlite3.connect(tmp_path / "store.sqlite") as db:
            [(sent_at,)] = db.execute(
                "select sent_at_game from tasks where task_id = ?", (taken_over.taskId,)
            )
            [(status,)] = db.execute(
                "select status from tasks where task_id = ?", (lost_task.taskId,)
            )
        assert sent_at <= 10.0 + 3.0  # re-queued and given to robot 2 within 3 s of game time
        assert status == "requeued"

        # robot 1 comes back: re-attached under its number, told to cancel, stale result ignored
        r1.beacon()
        await until(lambda: lost_task.taskId in r1.cancels())
        r1.answer(lost_task.taskId, found=True)
        await until(lambda: lost_task.taskId in r1.acked_results())
        await step_to(refbox, service, t + 0.5)
        r1.beacon()
        await until(lambda: len(r1.tasks()) >= 2)  # working again
        await service.store.flush()
        with sqlite3.connect(tmp_path / "store.sqlite") as db:
            [(status,)] = db.execute(
                "select status from tasks where task_id = ?", (lost_task.taskId,)
            )
            stale = list(db.execute("select task_id from decisions where kind = 'stale'"))
        assert status == "requeued" and stale == [(lost_task.taskId,)]
    finally:
        for r in (r1, r2):
            await r.client.close()
        refbox.peer.close()
        await service.close()


async def test_a_robot_that_reconnects_is_attached_again_and_garbage_costs_nothing(
    tmp_path: Path,
) -> None:
    service, refbox = await started(tmp_path)
    r1 = Robot(1, service.robots.port)
    try:
        await r1.client.start()
        await r1.client.wait_connected(5 * UNIT)
        r1.client.send(prs.PrsTask(teamColor=0, taskId=1, robotId=1))  # type: ignore[arg-type]
        r1.beacon()
        r1.client.send(prs.PrsTask(teamColor=0, taskId=99, robotId=7))  # type: ignore[arg-type]
        refbox.exploration_info()
        await step_to(refbox, service, 1.0)
        await until(lambda: bool(r1.tasks()))
        first = r1.tasks()[0]
        await r1.client.close()
        await until(lambda: 1 not in service.robots.by_robot)
        again = Robot(1, service.robots.port)
        await again.client.start()
        await again.client.wait_connected(5 * UNIT)
        again.beacon()
        await until(lambda: 1 in service.robots.by_robot)
        again.inbox.append(first)
        again.answer(first.taskId, found=True)
        await until(lambda: first.taskId in again.acked_results())
        await step_to(refbox, service, 1.5)
        await until(lambda: len(again.tasks()) >= 2)
        assert service.robots.errors >= 2  # the message before the beacon, the foreign result
        await again.client.close()
    finally:
        await r1.client.close()
        refbox.peer.close()
        await service.close()


async def test_the_teamserver_and_a_robot_on_one_host_both_hear_the_referee_box(
    tmp_path: Path,
) -> None:
    send, recv = free_udp_port(), free_udp_port()  # the refbox's public pair
    settings = load_settings(
        key=None, store_url=f"sqlite+aiosqlite:///{tmp_path / 'store.sqlite'}",
        refbox_host="127.255.255.255", public_send=recv, public_recv=send,
        team_send=free_udp_port(), team_recv=free_udp_port(), robot_host="127.0.0.1",
        robot_port=free_tcp_port(),
    )  # fmt: skip
    service = TeamserverService(settings)
    await service.start()
    heard: list[Message] = []
    robot_peer = BroadcastPeer(
        "127.255.255.255", recv, send, on_message=lambda r: heard.append(r.message)
    )
    refbox = FakeRefbox(send, recv, host="127.255.255.255")
    try:
        await robot_peer.start()
        await refbox.peer.start()
        refbox.state(3.0)
        await until(lambda: service.core.view.phase == GameState_pb2.GameState.EXPLORATION)
        await until(lambda: any(isinstance(m, GameState_pb2.GameState) for m in heard))
    finally:
        robot_peer.close()
        refbox.peer.close()
        await service.close()
