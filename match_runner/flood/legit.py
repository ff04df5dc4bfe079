"""The legitimate client of each flooded socket: one round trip after another, counted.

A round is one request the service must answer: a referee's SetTeamName seen in the next
GameState (refbox TCP), a robot's BeaconSignal seen in the next RobotInfo (refbox UDP
channels), a ZoneObservation acknowledged by TeamLinkAck (teamserver robot port), a world
snapshot requested and received (simulator robot port). ``sent`` counts every message the
client sent to the flooded socket: the service must count each of them as received.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from google.protobuf.message import Message

from wireformat import timestamps
from wireformat.codec import CryptoSettings
from wireformat.crypto import Cipher
from wireformat.msgs.llsf_msgs import (
    BeaconSignal_pb2,
    GameInfo_pb2,
    GameState_pb2,
    RobotInfo_pb2,
    Team_pb2,
    Zone_pb2,
)
from wireformat.msgs.rcll_sim import SimRobotLink_pb2, SimSensorData_pb2
from wireformat.msgs.rcll_team import TeamObservations_pb2
from wireformat.transport import BroadcastPeer, NotConnected, Received, StreamClient

TEAM = "Carologistics"


@dataclass
class Rounds:
    """Round trips by phase of the flood: ``before``, ``during``, ``after``."""

    ok: dict[str, int] = field(default_factory=lambda: {"before": 0, "during": 0, "after": 0})
    #: rounds not answered within the client's timeout (a liveness bound, not a speed limit)
    failed: int = 0
    phase: str = "before"
    #: the slowest answered round trip (wall seconds), printed: it depends on the machine's load
    slowest: float = 0.0


class Legit:
    """A client that runs :meth:`round` again and again until stopped."""

    name = "legit"

    def __init__(self, timeout: float, period: float = 0.2) -> None:
        self.timeout = timeout
        self.period = period
        self.sent = 0
        self.rounds = Rounds()
        self._task: asyncio.Task[None] | None = None
        self._changed = asyncio.Event()

    async def start(self) -> None:
        self._task = asyncio.get_running_loop().create_task(self._loop())

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
        await self.close()

    async def close(self) -> None:
        """Close the client's own sockets."""

    async def round(self) -> bool:
        raise NotImplementedError

    async def _loop(self) -> None:
        while True:
            started = time.monotonic()
            try:
                ok = await self.round()
            except (NotConnected, OSError):
                ok = False
            if ok:
                self.rounds.ok[self.rounds.phase] += 1
                self.rounds.slowest = max(self.rounds.slowest, time.monotonic() - started)
            else:
                self.rounds.failed += 1
            await asyncio.sleep(self.period)

    async def wait_for(self, condition: Callable[[], bool]) -> bool:
        """True once ``condition()`` holds (checked whenever a message arrived), False after
        ``timeout`` seconds."""
        deadline = time.monotonic() + self.timeout
        while not condition():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            self._changed.clear()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._changed.wait(), left)
        return True

    def notify(self) -> None:
        self._changed.set()


class Referee(Legit):
    """A referee on the refbox's TCP port: names cyan (that keys the cyan channel), then
    renames magenta each round and waits for the name in a GameState."""

    name = "referee (SetTeamName -> GameState)"

    def __init__(self, host: str, port: int, timeout: float) -> None:
        super().__init__(timeout)
        self.cyan = self.magenta = ""
        self._k = 0
        self.client = StreamClient(host, port, on_message=self._on, on_connect=self._named)

    async def start(self) -> None:
        await self.client.start()
        await self.client.wait_connected(self.timeout)
        if not await self.wait_for(lambda: self.cyan == TEAM):
            raise TimeoutError("the referee box never showed the cyan team name")
        await super().start()

    def _named(self) -> None:
        self.client.send(GameInfo_pb2.SetTeamName(team_name=TEAM, team_color=Team_pb2.CYAN))
        self.sent += 1

    def _on(self, received: Received) -> None:
        if isinstance(received.message, GameState_pb2.GameState):
            self.cyan, self.magenta = received.message.team_cyan, received.message.team_magenta
            self.notify()

    async def round(self) -> bool:
        self._k += 1
        name = f"Flood{self._k}"
        self.client.send(GameInfo_pb2.SetTeamName(team_name=name, team_color=Team_pb2.MAGENTA))
        self.sent += 1
        return await self.wait_for(lambda: self.magenta == name)

    async def close(self) -> None:
        await self.client.close()


class RobotInfoWatch:
    """Listens where the refbox sends the public channel: when it last saw each robot."""

    def __init__(self, host: str, refbox_send: int, refbox_recv: int) -> None:
        self.seen: dict[tuple[int, int], tuple[int, int]] = {}
        self.listeners: list[Callable[[], None]] = []
        self.peer = BroadcastPeer(
            host, refbox_recv, refbox_send, on_message=self._on, bind_host=host
        )

    def _on(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, RobotInfo_pb2.RobotInfo):
            for r in msg.robots:
                self.seen[(r.team_color, r.number)] = (r.last_seen.sec, r.last_seen.nsec)
            for listener in self.listeners:
                listener()


class Robot(Legit):
    """A robot on one refbox UDP channel (encrypted with ``key`` if given): its beacon must
    show up as a newer last_seen in the refbox's RobotInfo."""

    def __init__(
        self,
        watch: RobotInfoWatch,
        peer: BroadcastPeer,
        team: int,
        number: int,
        timeout: float,
        key: str | None = None,
    ) -> None:
        super().__init__(timeout)
        self.name = f"robot {number} (BeaconSignal -> RobotInfo{', AES' if key else ''})"
        self.watch, self.peer, self.team, self.number = watch, peer, team, number
        if key:
            peer.set_crypto(CryptoSettings(key, Cipher.AES_128_CBC))
        watch.listeners.append(self.notify)
        self._seq = 0

    async def round(self) -> bool:
        before = self.watch.seen.get((self.team, self.number))
        self._seq += 1
        now = time.time()
        beacon = BeaconSignal_pb2.BeaconSignal(
            seq=self._seq, team_name=TEAM, peer_name=f"flood-{self.number}", number=self.number
        )
        beacon.team_color = self.team  # type: ignore[assignment]
        beacon.time.sec, beacon.time.nsec = int(now), int(now % 1 * 1e9)
        self.peer.send(beacon)
        self.sent += 1
        return await self.wait_for(
            lambda: self.watch.seen.get((self.team, self.number), before) != before
        )


class TeamRobot(Legit):
    """A robot on the teamserver's robot port: beacon first, then each round a ZoneObservation
    that the teamserver acknowledges (TeamLinkAck) once it is in its store."""

    name = "robot 1 (ZoneObservation -> TeamLinkAck)"

    def __init__(self, host: str, port: int, timeout: float) -> None:
        super().__init__(timeout)
        self.acked: set[int] = set()
        self.server_time = -1.0  # game time in the teamserver's last beacon on the link
        self.listeners: list[Callable[[], None]] = []
        self._k = 0
        self.client = StreamClient(host, port, on_message=self._on, on_connect=self._beacon)

    async def start(self) -> None:
        await self.client.start()
        await self.client.wait_connected(self.timeout)
        await super().start()

    def _send(self, message: Message) -> None:
        self.client.send(message)
        self.sent += 1

    def _beacon(self) -> None:
        beacon = BeaconSignal_pb2.BeaconSignal(
            seq=1, team_name=TEAM, peer_name="flood-1", number=1, team_color=Team_pb2.CYAN
        )
        beacon.time.sec, beacon.time.nsec = int(time.time()), 0
        self._send(beacon)

    def _on(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, TeamObservations_pb2.TeamLinkAck):
            self.acked.update(msg.observationIds)
            self.notify()
        elif isinstance(msg, BeaconSignal_pb2.BeaconSignal) and msg.number == 0:
            self.server_time = timestamps.seconds(msg.time)
            for listener in self.listeners:
                listener()

    async def round(self) -> bool:
        self._k += 1
        k = self._k
        self._send(
            TeamObservations_pb2.ZoneObservation(
                teamColor=Team_pb2.CYAN, observationId=k, robotId=1, zone=Zone_pb2.Z5, empty=True
            )
        )
        return await self.wait_for(lambda: k in self.acked)

    async def close(self) -> None:
        await self.client.close()


class TeamserverReferee(Legit):
    """The referee box towards a teamserver's public channel: each round a GameState whose
    game time is 10 s on (paused, so the clock does not run by itself), until the
    teamserver's next beacon on ``robot``'s link shows its clock moved on by as much."""

    name = "referee box (GameState -> the teamserver's clock in its beacon)"

    def __init__(self, peer: BroadcastPeer, robot: TeamRobot, timeout: float) -> None:
        super().__init__(timeout)
        self.peer, self.robot = peer, robot
        robot.listeners.append(self.notify)
        self._k = 0

    async def round(self) -> bool:
        self._k += 1
        state = GameState_pb2.GameState(
            state=GameState_pb2.GameState.PAUSED,
            phase=GameState_pb2.GameState.PRE_GAME,
            team_cyan=TEAM,
            points_cyan=0,
            points_magenta=0,
        )
        state.game_time.sec, state.game_time.nsec = 10 * self._k, 0
        self.peer.send(state)
        self.sent += 1
        want = 10.0 * (self._k - 1)  # the first GameState sets the clock, the next move it
        return await self.wait_for(lambda: self.robot.server_time >= want)


class SimRobot(Legit):
    """A robot on the simulator's robot port: hello, then a world snapshot each round."""

    name = "robot 1 (snapshot request -> SimWorldSnapshot)"

    def __init__(self, host: str, port: int, timeout: float) -> None:
        super().__init__(timeout)
        self.welcomed = False
        self.snapshots = 0
        self.sensor_frames = 0
        self.client = StreamClient(host, port, on_message=self._on, on_connect=self._hello)

    async def start(self) -> None:
        await self.client.start()
        if not await self.wait_for(lambda: self.welcomed):
            raise TimeoutError("the simulator never welcomed the robot")
        await super().start()

    def _hello(self) -> None:
        self.client.send(
            SimRobotLink_pb2.SimRobotHello(
                team_color=Team_pb2.CYAN, robot_number=1, team_name=TEAM, robot_name="flood"
            )
        )
        self.sent += 1

    def _on(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, SimRobotLink_pb2.SimRobotWelcome):
            self.welcomed = msg.accepted
        elif isinstance(msg, SimSensorData_pb2.SimWorldSnapshot):
            self.snapshots += 1
        elif isinstance(msg, SimSensorData_pb2.SimSensorFrame):
            self.sensor_frames += 1
        self.notify()

    async def round(self) -> bool:
        before = self.snapshots
        self.client.send(SimRobotLink_pb2.SimWorldSnapshotRequest())
        self.sent += 1
        return await self.wait_for(lambda: self.snapshots > before)

    async def close(self) -> None:
        await self.client.close()
