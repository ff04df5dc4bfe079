"""A match on loopback: the referee-box emulator and the teamserver as processes, a referee over
TCP, and scripted robots that see what the fixture says is there.

The scripted robot plays perfect sensors: it reads the fixture (rules-2016.md section 8.0) to
know which machine stands in a zone and which light it shows. The teamserver never sees the
fixture; it learns the field only from these robots' observations and the referee box's team
messages.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from google.protobuf.message import Message

from tests.conftest import UNIT
from tests.support.netutil import free_tcp_port, free_udp_port
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2 as beacon_pb2
from wireformat.msgs.llsf_msgs import (
    GameInfo_pb2,
    GameState_pb2,
    MachineCommands_pb2,
    MachineInfo_pb2,
    OrderInfo_pb2,
    Team_pb2,
)
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.team_auth import TeamLinkSession
from wireformat.transport import Backoff, Received, StreamClient

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = ROOT / "refbox_emulator" / "fixtures" / "f16.yaml"
TEAM = "Carologistics"
KEY = "randomkey"
#: light code -> (red, yellow, green) of rules-2016.md section 4.1
_FAST_BACKOFF = Backoff(initial=0.05, maximum=0.5)
LIGHT_CODES = {
    1: (0, 0, 1),
    2: (0, 1, 0),
    3: (0, 1, 1),
    4: (1, 0, 0),
    5: (1, 0, 1),
    6: (1, 1, 0),
    7: (1, 1, 1),
}


@dataclass(frozen=True)
class FieldTruth:
    """What the fixture says is on the field (for the scripted robots only)."""

    zones: dict[int, str]  # zone -> machine
    lights: dict[str, tuple[int, int, int]]  # machine pair -> lamps

    @staticmethod
    def load(path: Path = FIXTURE) -> FieldTruth:
        data = yaml.safe_load(path.read_text())
        zones = {int(z[1:]): machine for machine, z in data["zones"].items()}
        lights = {pair: LIGHT_CODES[spec["light_code"]] for pair, spec in data["signals"].items()}
        return FieldTruth(zones, lights)


@dataclass
class Ports:
    tcp: int = field(default_factory=free_tcp_port)
    public: tuple[int, int] = field(default_factory=lambda: (free_udp_port(), free_udp_port()))
    cyan: tuple[int, int] = field(default_factory=lambda: (free_udp_port(), free_udp_port()))
    magenta: tuple[int, int] = field(default_factory=lambda: (free_udp_port(), free_udp_port()))
    robots: int = field(default_factory=free_tcp_port)


def _pair(p: tuple[int, int]) -> str:
    return f"{p[0]}/{p[1]}"


class Process:
    """A child process with its output in a file; stopped with SIGINT, then SIGKILL."""

    def __init__(self, name: str, args: list[str], log: Path) -> None:
        self.name, self.args, self.log = name, args, log
        self.proc: asyncio.subprocess.Process | None = None

    async def start(self) -> None:
        out = self.log.open("ab")
        self.proc = await asyncio.create_subprocess_exec(
            *self.args, stdout=out, stderr=asyncio.subprocess.STDOUT, env=dict(os.environ)
        )
        out.close()

    def kill(self) -> None:
        if self.proc is not None and self.proc.returncode is None:
            self.proc.send_signal(signal.SIGKILL)

    async def stop(self) -> None:
        if self.proc is None:
            return
        if self.proc.returncode is None:
            with contextlib.suppress(ProcessLookupError):
                self.proc.send_signal(signal.SIGINT)
            try:
                await asyncio.wait_for(self.proc.wait(), 10 * UNIT)
            except TimeoutError:
                self.kill()
                await self.proc.wait()

    def output(self) -> str:
        return self.log.read_text(errors="replace")[-4000:]


def refbox_process(ports: Ports, tmp: Path, speed: float, machines: str = "internal") -> Process:
    args = [
        sys.executable, "-m", "refbox_emulator", "--fixture", str(FIXTURE),
        "--tcp-port", str(ports.tcp), "--public", _pair(ports.public), "--cyan", _pair(ports.cyan),
        "--magenta", _pair(ports.magenta), "--team-key", f"{TEAM}={KEY}", "--speed", str(speed),
        "--machines", machines, "--report", str(tmp / "report.json"),
    ]  # fmt: skip
    return Process("refbox", args, tmp / "refbox.log")


def teamserver_process(ports: Ports, tmp: Path, speed: float, *extra: str) -> Process:
    args = [
        sys.executable, "-m", "teamserver", "--team-name", TEAM, "--color", "cyan", "--key", KEY,
        "--store-url", f"sqlite+aiosqlite:///{tmp / 'cyan.sqlite'}",
        "--public", f"{ports.public[1]}/{ports.public[0]}",  # the refbox's pair, mirrored
        "--team", f"{ports.cyan[1]}/{ports.cyan[0]}", "--robot-port", str(ports.robots),
        "--game-speed", str(speed), "--log-level", "info", *extra,
    ]  # fmt: skip
    return Process("teamserver", args, tmp / "teamserver.log")


class Referee:
    """The referee's TCP client: team names, start, phase; records every GameState."""

    def __init__(self, port: int) -> None:
        self.states: list[GameState_pb2.GameState] = []
        self.client = StreamClient("127.0.0.1", port, on_message=self._on)

    def _on(self, received: Received) -> None:
        if isinstance(received.message, GameState_pb2.GameState):
            self.states.append(received.message)

    async def start_exploration(self) -> None:
        await self.start(GameState_pb2.GameState.EXPLORATION)

    async def start(self, phase: int) -> None:
        await self.client.start()
        await self.client.wait_connected(20 * UNIT)
        self.client.send(GameInfo_pb2.SetTeamName(team_name=TEAM, team_color=Team_pb2.CYAN))
        self.client.send(GameState_pb2.SetGameState(state=GameState_pb2.GameState.RUNNING))
        self.client.send(GameState_pb2.SetGamePhase(phase=phase))  # type: ignore[arg-type]

    @property
    def points(self) -> int:
        return self.states[-1].points_cyan if self.states else 0

    @property
    def phase(self) -> int:
        return self.states[-1].phase if self.states else 0

    async def close(self) -> None:
        await self.client.close()


class ScriptedRobot:
    """A robot of the team link with perfect sensors: it explores a zone by reading the fixture.

    Keeps what the teamserver has not acknowledged and sends it again after a reconnect."""

    def __init__(
        self, number: int, port: int, truth: FieldTruth, sightings: int = 30, work: float = 0.3
    ) -> None:
        self.number, self.truth = number, truth
        self.sightings, self.work = sightings, work
        self.client = StreamClient(
            "127.0.0.1", port, on_message=self._on, on_connect=self._connected,
            backoff=_FAST_BACKOFF,
            session_factory=lambda: TeamLinkSession.robot(KEY, Team_pb2.CYAN, number),
        )  # fmt: skip
        self.unacked: dict[int, Message] = {}  # observation id -> message
        self.unacked_results: dict[int, prs.PrsTask] = {}
        self.acked: set[int] = set()
        self.tasks: list[prs.PrsTask] = []
        self.cancelled: set[int] = set()
        self._next_id = number * 1_000_000
        self._seq = 0
        self._jobs: set[asyncio.Task[None]] = set()
        self._beacons: asyncio.Task[None] | None = None
        self.silent = False  # stop beaconing (a robot that hangs)

    async def start(self) -> None:
        await self.client.start()
        self._beacons = asyncio.get_running_loop().create_task(self._beacon_loop())

    async def close(self) -> None:
        for job in [*self._jobs, *([self._beacons] if self._beacons else [])]:
            job.cancel()
        await self.client.close()

    def _send(self, message: Message) -> None:
        if self.client.connected:
            self.client.send(message)

    def _beacon(self) -> None:
        self._seq += 1
        b = beacon_pb2.BeaconSignal(
            seq=self._seq, team_name=TEAM, peer_name=f"R-{self.number}", number=self.number,
            team_color=Team_pb2.CYAN,
        )  # fmt: skip
        b.time.sec, b.time.nsec = 0, 0
        self._send(b)

    async def _beacon_loop(self) -> None:
        while True:
            if not self.silent:
                self._beacon()
            await asyncio.sleep(0.05)

    def _connected(self) -> None:
        self._beacon()
        for message in [*self.unacked.values(), *self.unacked_results.values()]:
            self._send(message)

    def _on(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, obs.TeamLinkAck):
            for oid in msg.observationIds:
                self.unacked.pop(oid, None)
                self.acked.add(oid)
            for tid in msg.resultTaskIds:
                self.unacked_results.pop(tid, None)
        elif isinstance(msg, prs.PrsTask):
            if msg.cancel:
                self.cancelled.add(msg.taskId)
            elif msg.HasField("exploreTask"):
                self.tasks.append(msg)
                job = asyncio.get_running_loop().create_task(self._explore(msg))
                self._jobs.add(job)
                job.add_done_callback(self._jobs.discard)

    def _observe(self, message: Message) -> None:
        self.unacked[message.observationId] = message  # type: ignore[attr-defined]
        self._send(message)

    def _oid(self) -> int:
        self._next_id += 1
        return self._next_id

    async def _explore(self, task: prs.PrsTask) -> None:
        await asyncio.sleep(self.work)
        zone = int(task.exploreTask.zoneId[1:])
        machine = self.truth.zones.get(zone)
        common = {"teamColor": Team_pb2.CYAN, "robotId": self.number}
        if machine is None:
            self._observe(
                obs.ZoneObservation(observationId=self._oid(), zone=zone, empty=True, **common)
            )
            result = prs.PrsTask(
                teamColor=Team_pb2.CYAN, taskId=task.taskId, robotId=self.number,
                executionResult=prs.PrsTask.FAIL, failureReason=prs.MACHINE_NOT_FOUND,
            )  # fmt: skip
        else:
            for _ in range(self.sightings):
                self._observe(
                    obs.MachineObservation(
                        observationId=self._oid(),
                        machineName=machine,
                        machineZone=zone,
                        machineZoneConfidence=0.95,
                        **common,
                    )
                )
            red, yellow, green = self.truth.lights[machine[2:]]
            self._observe(
                obs.LightObservation(
                    observationId=self._oid(),
                    machineName=machine,
                    machineZone=zone,
                    red=red,
                    yellow=yellow,
                    green=green,
                    confidence=0.99,
                    **common,
                )
            )
            result = prs.PrsTask(
                teamColor=Team_pb2.CYAN, taskId=task.taskId, robotId=self.number,
                executionResult=prs.PrsTask.SUCCESS,
            )  # fmt: skip
        if task.taskId in self.cancelled:
            return
        self.unacked_results[task.taskId] = result
        self._send(result)


async def wait_for(condition: Callable[[], bool], timeout: float, what: str) -> None:
    deadline = asyncio.get_running_loop().time() + timeout
    while not condition():
        if asyncio.get_running_loop().time() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        await asyncio.sleep(0.05)


class MachineHall:
    """The simulator's part for production without a simulator: it tells the referee box over TCP
    what robots do at machines (SetMachineState, MachineAddBase, SetOrderDeliveredByColor, as the
    2016 Gazebo plugins did) and watches the machine states the referee box reports there."""

    def __init__(self, port: int) -> None:
        self.states: dict[str, str] = {}
        self.client = StreamClient("127.0.0.1", port, on_message=self._on)

    def _on(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, MachineInfo_pb2.MachineInfo):
            for m in msg.machines:
                self.states[m.name] = m.state

    async def start(self) -> None:
        await self.client.start()
        await self.client.wait_connected(20 * UNIT)

    async def close(self) -> None:
        await self.client.close()

    async def wait_state(self, machine: str, *states: str) -> bool:
        deadline = asyncio.get_running_loop().time() + 20 * UNIT
        while self.states.get(machine) not in states:
            if asyncio.get_running_loop().time() > deadline:
                return False
            await asyncio.sleep(0.02)
        return True

    def event(self, machine: str, state: int) -> None:
        self.client.send(MachineCommands_pb2.SetMachineState(machine_name=machine, state=state))  # type: ignore[arg-type]

    def add_base(self, ring_station: str) -> None:
        self.client.send(MachineCommands_pb2.MachineAddBase(machine_name=ring_station))

    def delivered(self, base: int, rings: list[int], cap: int) -> None:
        self.client.send(
            OrderInfo_pb2.SetOrderDeliveredByColor(
                team_color=Team_pb2.CYAN,
                base_color=base,
                ring_colors=rings,
                cap_color=cap,  # type: ignore[arg-type]
            )
        )


AVAILABLE, PROCESSED_EV, DELIVERED, RETRIEVED = 2, 3, 4, 5


class ProductionRobot(ScriptedRobot):
    """A scripted robot that does production tasks: it acts on machines through the hall, waits
    for the states a real robot would see at the machine, and keeps track of what it holds."""

    def __init__(self, number: int, port: int, hall: MachineHall) -> None:
        super().__init__(number, port, FieldTruth({}, {}), work=0.1)
        self.hall = hall
        self.holding: tuple[int, list[int], int | None] | None = None  # base, rings, cap
        self.done: list[str] = []

    def _on(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, prs.PrsTask) and not msg.cancel and not msg.HasField("exploreTask"):
            self.tasks.append(msg)
            job = asyncio.get_running_loop().create_task(self._produce(msg))
            self._jobs.add(job)
            job.add_done_callback(self._jobs.discard)
            return
        super()._on(received)

    async def _take_output(self, machine: str) -> bool:
        self.hall.event(machine, DELIVERED)  # the machine put the workpiece at its output
        if not await self.hall.wait_state(machine, "READY-AT-OUTPUT"):
            return False
        self.hall.event(machine, RETRIEVED)
        return True

    async def _run_machine(self, machine: str) -> bool:
        """Put the held workpiece into a prepared machine and take the result."""
        if not await self.hall.wait_state(machine, "PREPARED"):
            return False
        self.hall.event(machine, AVAILABLE)
        if not await self.hall.wait_state(machine, "PROCESSED", "READY-AT-OUTPUT"):
            return False
        return await self._take_output(machine)

    async def _produce(self, task: prs.PrsTask) -> None:
        await asyncio.sleep(self.work)
        h = self.hall
        ok = False
        if task.HasField("prepareCapTask"):
            cs = task.prepareCapTask.cap_station
            ok = await h.wait_state(cs, "PREPARED")
            if ok:
                h.event(cs, AVAILABLE)  # the capped carrier from the shelf goes in
                ok = await h.wait_state(cs, "PROCESSED", "READY-AT-OUTPUT")
                if ok:
                    h.event(cs, DELIVERED)
                    ok = await h.wait_state(cs, "READY-AT-OUTPUT")
        elif task.HasField("disposeWorkPieceTask"):
            d = task.disposeWorkPieceTask
            ok = await h.wait_state(d.station, "READY-AT-OUTPUT")
            if ok:
                h.event(d.station, RETRIEVED)
                if d.feed_ring_station:
                    h.add_base(d.feed_ring_station)
        elif task.HasField("getWorkPieceTask"):
            g = task.getWorkPieceTask
            ok = await h.wait_state(g.providing_station, "PROCESSING", "PROCESSED")
            ok = ok and await self._take_output(g.providing_station)
            if ok:
                self.holding = (g.base_color, [], None)
        elif task.HasField("feedSlideTask"):
            f = task.feedSlideTask
            ok = await h.wait_state(f.source_station, "PROCESSING", "PROCESSED")
            ok = ok and await self._take_output(f.source_station)
            if ok:
                h.add_base(f.ring_station)
        elif task.HasField("mountRingTask") and self.holding is not None:
            ok = await self._run_machine(task.mountRingTask.ring_station)
            if ok:
                self.holding[1].append(task.mountRingTask.ring_color)
        elif task.HasField("mountCapTask") and self.holding is not None:
            ok = await self._run_machine(task.mountCapTask.cap_station)
            if ok:
                self.holding = (self.holding[0], self.holding[1], task.mountCapTask.cap_color)
        elif task.HasField("deliverWorkPieceTask") and self.holding is not None:
            ds = task.deliverWorkPieceTask.delivered_station
            ok = await h.wait_state(ds, "PREPARED")
            if ok:
                h.event(ds, AVAILABLE)
                base, rings, cap = self.holding
                assert cap is not None
                h.delivered(base, rings, cap)
                self.holding = None
        self.done.append(f"{task.taskId}:{'ok' if ok else 'fail'}")
        result = prs.PrsTask(
            teamColor=Team_pb2.CYAN, taskId=task.taskId, robotId=self.number,
            executionResult=prs.PrsTask.SUCCESS if ok else prs.PrsTask.FAIL,
        )  # fmt: skip
        if not ok:
            result.failureReason = prs.MACHINE_NOT_READY
        self.unacked_results[task.taskId] = result
        self._send(result)
