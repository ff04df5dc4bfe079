"""Property: whatever robots send over the team link, the running teamserver stays up, keeps
acknowledging a well-formed robot's observations, and has stored every observation it
acknowledged; nothing non-finite reaches the robots' TeamFieldBelief.

Each example starts a real :class:`~teamserver.service.TeamserverService` (robot server on
loopback, SQLite store) and three robots over TCP: robots 1 and 2 send arbitrary team-link
messages (NaN and infinite numbers, ids beyond 2^63, unknown and endless names, the other
team's colour, other robots' numbers, results for tasks that do not exist, any registered
message type; tests/support/team_link_strategies.py), robot 3 sends well-formed observations
in between, the game runs (exploration). Each hostile robot ends with a well-formed observation,
so that once it is acknowledged everything before it on that link was handled. Bounded: 12
examples of at most 40 messages, each wait at most 10 s (about 1.5 s an example).
"""

from __future__ import annotations

import asyncio
import sqlite3
import tempfile
from pathlib import Path

import pytest
from google.protobuf.message import Message
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from teamserver.service import TeamserverService
from teamserver.settings import load_settings
from tests.conftest import UNIT
from tests.support.netutil import eventually, free_tcp_port, free_udp_port
from tests.support.team_core import GS, exploration_info, game_state
from tests.support.team_link_strategies import (
    FOCUS_MACHINE,
    FOCUS_ZONE,
    hostile,
    is_finite_belief,
)
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.transport import Received, StreamClient

pytestmark = [pytest.mark.network, pytest.mark.timeout(240 * UNIT)]

HOSTILE, GOOD = (1, 2), 3
LAST = 2**63 - 1  # the well-formed observation a hostile robot ends with


def good_observation(oid: int, robot: int = GOOD) -> Message:
    m = obs.MachineObservation(observationId=oid, robotId=robot, machineName=FOCUS_MACHINE)
    m.teamColor, m.machineZone, m.machineZoneConfidence = 0, FOCUS_ZONE, 0.9  # type: ignore[assignment]
    m.pose.x, m.pose.y, m.pose.ori = 3.0, 5.2, 1.0
    m.pose.timestamp.sec, m.pose.timestamp.nsec = 0, 0
    return m


class Robot:
    def __init__(self, number: int, port: int) -> None:
        self.number = number
        self.inbox: list[Message] = []
        self.client = StreamClient("127.0.0.1", port, on_message=self._on)

    def _on(self, received: Received) -> None:
        self.inbox.append(received.message)

    def acked(self) -> set[int]:
        return {
            o
            for m in self.inbox
            if isinstance(m, obs.TeamLinkAck) and m.robotId == self.number
            for o in m.observationIds
        }

    def beliefs(self) -> list[obs.TeamFieldBelief]:
        return [m for m in self.inbox if isinstance(m, obs.TeamFieldBelief)]

    def beacon(self) -> None:
        b = BeaconSignal_pb2.BeaconSignal(
            seq=1,
            team_name="Carologistics",
            peer_name=f"R-{self.number}",
            number=self.number,
            team_color=0,  # type: ignore[arg-type]
        )
        b.time.sec, b.time.nsec = 0, 0
        self.client.send(b)


async def play(folder: Path, sent: list[tuple[int, Message]]) -> None:
    db = folder / "store.sqlite"
    service = TeamserverService(
        load_settings(
            team_name="Carologistics",
            color="cyan",
            key=None,
            store_url=f"sqlite+aiosqlite:///{db}",
            public_send=free_udp_port(),
            public_recv=free_udp_port(),
            team_send=free_udp_port(),
            team_recv=free_udp_port(),
            robot_host="127.0.0.1",
            robot_port=free_tcp_port(),
            tick_period=0.02,
        )
    )
    await service.start()
    robots = {n: Robot(n, service.robots.port) for n in (*HOSTILE, GOOD)}
    try:
        for r in robots.values():
            await r.client.start()
            await r.client.wait_connected(5 * UNIT)
            r.beacon()
        await eventually(lambda: len(service.robots.by_robot) == 3, 5 * UNIT)
        # the game runs (its clock, tasks, beliefs), as if the referee box had said so
        service._from_refbox(game_state(GS.EXPLORATION, 10.0))
        service._from_refbox(exploration_info())
        good_ids = []
        for i, (number, message) in enumerate(sent):
            robots[number].client.send(message)
            if i % 3 == 0:
                good_ids.append(1000 + i)
                robots[GOOD].client.send(good_observation(1000 + i))
        good_ids.append(99_999)
        robots[GOOD].client.send(good_observation(99_999))
        for n in HOSTILE:  # after everything else on its link: all of it was handled
            robots[n].client.send(good_observation(LAST, n))
        good = robots[GOOD]
        await eventually(lambda: set(good_ids) <= good.acked(), 10 * UNIT)
        await eventually(lambda: all(LAST in robots[n].acked() for n in HOSTILE), 10 * UNIT)
        # a belief sent after all of the above, with the well-formed robots' machine; a fresh
        # GameState first: the clock runs on only max_extrapolation past the last one, and on a
        # loaded machine the waits above can take longer than that
        service._from_refbox(game_state(GS.EXPLORATION, 20.0))
        seen = len(good.beliefs())
        await eventually(lambda: len(good.beliefs()) > seen, 5 * UNIT)
        assert any(b.name == FOCUS_MACHINE for b in good.beliefs()[-1].machines)
        assert service._task is not None and not service._task.done()
        assert service.store.writer.broken is None and not service.failed.is_set()
        await service.store.flush()
        with sqlite3.connect(db) as conn:
            stored = set()
            for table in ("robot_observations", "light_observations", "zone_observations"):
                stored |= set(conn.execute(f"select robot_id, robot_observation_id from {table}"))
        for r in robots.values():
            assert {(r.number, o) for o in r.acked()} <= stored  # every acked one is stored
            assert all(is_finite_belief(belief) for belief in r.beliefs())
    finally:
        for r in robots.values():
            await r.client.close()
        await service.close()


@settings(
    max_examples=12,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(
    st.lists(
        st.sampled_from(HOSTILE).flatmap(lambda n: st.tuples(st.just(n), hostile(n))),
        min_size=1,
        max_size=40,
    )
)
def test_the_teamserver_stays_up_and_stores_what_it_acknowledges(
    sent: list[tuple[int, Message]],
) -> None:
    with tempfile.TemporaryDirectory() as folder:
        asyncio.run(play(Path(folder), sent))
