"""A test stand-in for the robot agent with the agent's command line: perfect sensors that read
the fixture named by ``RCLL_SCRIPTED_FIXTURE`` (as tests/support/netmatch.py's scripted robots
do), so that the match runner's supervision, referee, progress and summary are tested through a
real match before the real agents exist. It is a robot of the simulator (hello, and every
lockstep tick acknowledged), so the world's clock waits for it as for a real agent; it takes
``WORK`` simulated seconds per exploration task and answers production tasks with FAIL.
It is never used outside tests.

    python -m tests.support.scripted_agent --team-name T --color cyan --number 1 ...
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import os
import signal
from pathlib import Path

from google.protobuf.message import Message

from tests.support.netmatch import FieldTruth
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, Team_pb2
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as link
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as sensors
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.team_auth import TeamLinkSession
from wireformat.transport import Received, StreamClient

WORK = 4.0  # simulated seconds per exploration task
SIGHTINGS = 30


def _address(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    return host, int(port)


class ScriptedAgent:
    """One scripted robot: simulator link for the clock, team link for tasks."""

    def __init__(self, args: argparse.Namespace, truth: FieldTruth) -> None:
        self.number, self.name, self.truth = args.number, args.team_name, truth
        self.color = Team_pb2.CYAN if args.color == "cyan" else Team_pb2.MAGENTA
        self.sim_time = 0.0
        self.sim = StreamClient(*_address(args.sim), on_message=self._on_sim)
        color, number, key = self.color, self.number, args.key
        self.team = StreamClient(
            *_address(args.teamserver), on_message=self._on_team,
            session_factory=(lambda: TeamLinkSession.robot(key, color, number)) if key else None,
        )  # fmt: skip
        self._seq = self._oid = 0
        self._oid = self.number * 1_000_000
        self._jobs: set[asyncio.Task[None]] = set()

    async def run(self, stop: asyncio.Event) -> None:
        await self.sim.start()
        await self.sim.wait_connected(30)
        self.sim.send(
            link.SimRobotHello(
                team_color=self.color, robot_number=self.number, team_name=self.name,
                robot_name=f"R-{self.number}",
            )
        )  # fmt: skip
        await self.team.start()
        while not stop.is_set():
            self._beacon()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), 0.1)
        for job in self._jobs:
            job.cancel()
        await self.team.close()
        await self.sim.close()

    def _on_sim(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, link.SimTick):
            self.sim_time = msg.sim_time.sec + msg.sim_time.nsec * 1e-9
            self.sim.send(link.SimTickAck(tick=msg.tick))
        elif isinstance(msg, sensors.SimSensorFrame):
            self.sim_time = max(self.sim_time, msg.sim_time.sec + msg.sim_time.nsec * 1e-9)

    def _send(self, message: Message) -> None:
        if self.team.connected:
            self.team.send(message)

    def _beacon(self) -> None:
        self._seq += 1
        b = BeaconSignal_pb2.BeaconSignal(
            seq=self._seq, team_name=self.name, peer_name=f"R-{self.number}",
            number=self.number, team_color=self.color,
        )  # fmt: skip
        b.time.sec, b.time.nsec = int(self.sim_time), 0
        self._send(b)

    def _on_team(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, prs.PrsTask) and not msg.cancel:
            job = asyncio.get_running_loop().create_task(self._do(msg))
            self._jobs.add(job)
            job.add_done_callback(self._jobs.discard)

    async def _do(self, task: prs.PrsTask) -> None:
        done = self.sim_time + WORK
        while self.sim_time < done:
            await asyncio.sleep(0.02)
        common = {"teamColor": self.color, "robotId": self.number}
        result = prs.PrsTask(
            teamColor=self.color, taskId=task.taskId, robotId=self.number,
            executionResult=prs.PrsTask.SUCCESS,
        )  # fmt: skip
        if not task.HasField("exploreTask"):
            result.executionResult = prs.PrsTask.FAIL
            self._send(result)
            return
        zone = int(task.exploreTask.zoneId[1:])
        machine = self.truth.zones.get(zone)
        if machine is None:
            self._oid += 1
            self._send(
                obs.ZoneObservation(observationId=self._oid, zone=zone, empty=True, **common)
            )
            result.executionResult, result.failureReason = prs.PrsTask.FAIL, prs.MACHINE_NOT_FOUND
            self._send(result)
            return
        for _ in range(SIGHTINGS):
            self._oid += 1
            self._send(
                obs.MachineObservation(
                    observationId=self._oid, machineName=machine, machineZone=zone,
                    machineZoneConfidence=0.95, **common,
                )
            )  # fmt: skip
        red, yellow, green = self.truth.lights[machine[2:]]
        self._oid += 1
        self._send(
            obs.LightObservation(
                observationId=self._oid, machineName=machine, machineZone=zone, red=red,
                yellow=yellow, green=green, confidence=0.99, **common,
            )
        )  # fmt: skip
        self._send(result)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    for option in ("--team-name", "--color", "--key", "--sim", "--teamserver", "--refbox-host"):
        parser.add_argument(option, required=option in ("--team-name", "--color", "--sim"))
    parser.add_argument("--number", type=int, required=True)
    for option in ("--public", "--team", "--log-level", "--log-file"):
        parser.add_argument(option)
    args = parser.parse_args()
    truth = FieldTruth.load(Path(os.environ["RCLL_SCRIPTED_FIXTURE"]))

    async def run() -> None:
        stop = asyncio.Event()
        for sig in (signal.SIGINT, signal.SIGTERM):
            asyncio.get_running_loop().add_signal_handler(sig, stop.set)
        await ScriptedAgent(args, truth).run(stop)

    asyncio.run(run())


if __name__ == "__main__":
    main()
