"""The agent's service object against a real simulator service (lockstep, loopback) and a stub
teamserver: tasks end in results, exploration observes the right machine and light, results are
re-sent after a reconnect, and beacons go out on the team link and the team channel."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable

import pytest
from google.protobuf.message import Message

from field_model import zone_center
from tests.conftest import UNIT
from tests.support.netutil import eventually
from tests.support.shell_harness import (
    MACHINE,
    ZONE,
    agent_world,
    explore_task,
    move_task,
)
from wireformat.codec import CryptoSettings
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, GameState_pb2
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.transport import BroadcastPeer, Received

pytestmark = [pytest.mark.timeout(400), pytest.mark.asyncio(loop_factories=["asyncio"])]

RESULT_WAIT = 180 * UNIT  # liveness only: a lockstep task's minute of sim time takes seconds


async def test_a_move_task_ends_in_success_at_the_zone() -> None:
    async with agent_world() as (agent, _sim, stub):
        await eventually(lambda: bool(stub.beacons), 10 * UNIT)
        stub.send(move_task(7, 6))
        await eventually(lambda: bool(stub.results), RESULT_WAIT)
        (result,) = stub.results
        assert (result.taskId, result.robotId, result.teamColor) == (7, 1, 0)
        assert result.executionResult == prs.PrsTask.SUCCESS, result.failureText
        assert result.holding is False
        pose = agent.core.low.senses.pose
        assert pose is not None
        x, y = zone_center(6)
        assert math.hypot(pose.x - x, pose.y - y) < 0.3
        beacon = stub.beacons[-1]
        assert (beacon.number, beacon.team_name, beacon.peer_name) == (1, "Carologistics", "R-1")


async def test_exploring_a_zone_finds_its_machine_and_reads_its_light() -> None:
    async with agent_world() as (_agent, _sim, stub):
        await eventually(lambda: bool(stub.beacons), 10 * UNIT)
        stub.send(explore_task(3, ZONE))
        await eventually(lambda: bool(stub.results), RESULT_WAIT)
        (result,) = stub.results
        assert result.executionResult == prs.PrsTask.SUCCESS, result.failureText
        seen = stub.of_type(obs.MachineObservation)
        assert len(seen) >= 10  # one per trusted tag sighting: the scheduler counts them
        assert {(m.machineName, m.machineZone) for m in seen} == {(MACHINE, ZONE)}  # type: ignore[attr-defined]
        (light,) = stub.of_type(obs.LightObservation)
        assert (light.machineName, light.machineZone, light.machineType) == (MACHINE, ZONE, "RS")  # type: ignore[attr-defined]
        assert (light.red, light.yellow, light.green) == (0, 1, 2)  # type: ignore[attr-defined]
        ids = [m.observationId for m in stub.observations]  # type: ignore[attr-defined]
        assert len(set(ids)) == len(ids)


def _replay(messages: list[Message]) -> list[tuple[object, ...]]:
    """What a run's observations and results say, without the wall-clock stamps."""
    out: list[tuple[object, ...]] = []
    for m in messages:
        copy = type(m)()
        copy.CopyFrom(m)
        if copy.DESCRIPTOR.fields_by_name.get("observationTimeAbsolut") is not None:
            copy.ClearField("observationTimeAbsolut")
        out.append((type(m).__name__, copy.SerializeToString(deterministic=True)))
    return out


async def test_a_lockstep_exploration_plays_the_same_twice() -> None:
    runs = []
    for _ in range(2):
        async with agent_world(seed=3, first_task=explore_task(5, ZONE)) as (_agent, _sim, stub):
            await eventually(lambda: bool(stub.results), RESULT_WAIT)
            end = next(i for i, m in enumerate(stub.received) if isinstance(m, prs.PrsTask))
            runs.append(_replay(stub.received[: end + 1]))  # up to and with the result
    first, second = runs
    assert len(first) > 10 and first == second  # poses and game times to the bit


async def test_exploring_an_empty_zone_fails_and_says_the_zone_is_empty() -> None:
    async with agent_world() as (_agent, _sim, stub):
        stub.send(explore_task(4, 6))
        await eventually(lambda: bool(stub.results), RESULT_WAIT)
        (result,) = stub.results
        assert result.executionResult == prs.PrsTask.FAIL
        assert result.failureReason == prs.MACHINE_NOT_FOUND
        (zone,) = stub.of_type(obs.ZoneObservation)
        assert (zone.zone, zone.empty) == (6, True)  # type: ignore[attr-defined]


async def test_an_unacknowledged_result_is_sent_again_after_a_reconnect() -> None:
    async with agent_world(ack=False) as (agent, _sim, stub):
        stub.send(move_task(9, 2))
        await eventually(lambda: bool(stub.results), RESULT_WAIT)
        assert agent.core.reports.pending_results == [9]
        for conn in list(stub.server.connections):
            conn.close()  # the teamserver's side of the link goes down
        await eventually(lambda: stub.connections >= 2, 10 * UNIT)
        await eventually(lambda: len(stub.results) >= 2, 10 * UNIT)
        assert [r.taskId for r in stub.results[:2]] == [9, 9]
        assert stub.results[1].executionResult == stub.results[0].executionResult
        # once acknowledged, nothing is sent again
        for conn in list(stub.server.connections):
            conn.send(obs.TeamLinkAck(robotId=1, resultTaskIds=[9]))
        await eventually(lambda: agent.core.reports.pending_results == [], 10 * UNIT)


async def test_beacons_on_the_team_channel_are_encrypted_once_the_team_is_named() -> None:
    async with agent_world() as (agent, _sim, _stub):
        send_port, _recv = agent.settings.team_ports
        plain: list[BeaconSignal_pb2.BeaconSignal] = []
        secret: list[BeaconSignal_pb2.BeaconSignal] = []

        def keep(into: list[BeaconSignal_pb2.BeaconSignal]) -> Callable[[Received], None]:
            def on(received: Received) -> None:
                if isinstance(received.message, BeaconSignal_pb2.BeaconSignal):
                    into.append(received.message)

            return on

        refbox = BroadcastPeer(
            "127.0.0.1", agent.settings.team_ports[1], send_port, on_message=keep(plain),
            on_error=lambda e, a: None,
        )  # fmt: skip
        public = BroadcastPeer("127.0.0.1", agent.settings.public[1], 0, on_message=lambda r: None)
        await refbox.start()
        await public.start()
        try:
            await eventually(lambda: len(plain) >= 2, 10 * UNIT)
            b = plain[-1]
            assert (b.team_name, b.number, b.peer_name, b.team_color) == (
                "Carologistics", 1, "R-1", 0,
            )  # fmt: skip
            assert b.HasField("pose") and -6 <= b.pose.x <= 6
            # the public GameState names the team: from now on only the key reads the beacons
            state = GameState_pb2.GameState(
                state=GameState_pb2.GameState.RUNNING, phase=GameState_pb2.GameState.EXPLORATION,
                team_cyan="Carologistics",
            )  # fmt: skip
            state.game_time.sec = 1
            state.game_time.nsec = 0
            refbox.on_message = keep(secret)
            refbox.set_crypto(CryptoSettings("randomkey"))
            for _ in range(20):
                public.send(state)
                await asyncio.sleep(0.05)
                if agent.team_channel.crypto.enabled:
                    break
            assert agent.team_channel.crypto.enabled
            await eventually(lambda: len(secret) >= 2, 10 * UNIT)
            assert secret[-1].number == 1
        finally:
            refbox.close()
            public.close()
