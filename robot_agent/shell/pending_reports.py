"""What the agent owes the teamserver: observations and task results until acknowledged. No I/O.

Every observation gets a new ``observationId`` (per robot, counting up from a start the caller
chooses so that a restarted agent does not reuse ids). Observations and results stay here until
a ``TeamLinkAck`` names them, and :meth:`PendingReports.unacknowledged` gives everything to send
again after a reconnect (the teamserver drops duplicates by (robotId, observationId) and taskId).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from field_model import Pose2D, Team, machine_type
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.timestamps import set_time

Observation = obs.MachineObservation | obs.LightObservation | obs.ZoneObservation
Outgoing = Observation | prs.PrsTask


@dataclass(frozen=True, slots=True)
class LightReading:
    """A classified lamp pattern: ``llsf_msgs.LightState`` per lamp, and how sure."""

    red: int
    yellow: int
    green: int
    confidence: float


class PendingReports:
    """Observations and results of one robot, kept until the teamserver acknowledges them."""

    def __init__(self, team: Team, robot: int, first_id: int = 1) -> None:
        self.team = team
        self.robot = robot
        self._next_id = first_id
        self._observations: dict[int, Observation] = {}
        self._results: dict[int, prs.PrsTask] = {}

    def _common(self, msg: Observation, game_time: float, wall_time: float) -> int:
        oid = self._next_id
        self._next_id += 1
        msg.teamColor = int(self.team)  # type: ignore[assignment]
        msg.observationId = oid
        msg.robotId = self.robot
        set_time(msg.observationTimeGame, game_time)
        set_time(msg.observationTimeAbsolut, wall_time)
        self._observations[oid] = msg
        return oid

    def machine_seen(
        self, machine: str, zone: int, confidence: float, pose: Pose2D,
        game_time: float, wall_time: float,
    ) -> obs.MachineObservation:  # fmt: skip
        """Table 6.10: a machine seen (from its tag) in a zone, with the fused pose."""
        msg = obs.MachineObservation(machineName=machine, machineZone=zone)  # type: ignore[arg-type]
        msg.machineZoneConfidence = confidence
        msg.pose.x, msg.pose.y, msg.pose.ori = pose.x, pose.y, pose.yaw
        set_time(msg.pose.timestamp, game_time)
        self._common(msg, game_time, wall_time)
        return msg

    def light_seen(
        self, machine: str, zone: int, light: LightReading, game_time: float, wall_time: float
    ) -> obs.LightObservation:
        """Table 6.11: a machine's lamp pattern."""
        msg = obs.LightObservation(
            machineName=machine, machineType=machine_type(machine).value, machineZone=zone,  # type: ignore[arg-type]
            red=light.red, yellow=light.yellow, green=light.green,  # type: ignore[arg-type]
            confidence=light.confidence,
        )  # fmt: skip
        self._common(msg, game_time, wall_time)
        return msg

    def zone_empty(self, zone: int, game_time: float, wall_time: float) -> obs.ZoneObservation:
        """A zone searched in full that held no machine."""
        msg = obs.ZoneObservation(zone=zone, empty=True)  # type: ignore[arg-type]
        self._common(msg, game_time, wall_time)
        return msg

    def result(self, msg: prs.PrsTask) -> prs.PrsTask:
        """Keep a task result until it is acknowledged."""
        self._results[msg.taskId] = msg
        return msg

    def acknowledged(self, ack: obs.TeamLinkAck) -> list[obs.Refusal]:
        """Forget what a ``TeamLinkAck`` names, committed or refused (the teamserver never
        takes a refused one: sending it again would not help); the refusals, for the log.
        Acks for another robot are ignored."""
        if ack.robotId != self.robot:
            return []
        for oid in ack.observationIds:
            self._observations.pop(oid, None)
        for tid in ack.resultTaskIds:
            self._results.pop(tid, None)
        for refusal in ack.refused:
            if refusal.HasField("observationId"):
                self._observations.pop(refusal.observationId, None)
            if refusal.HasField("resultTaskId"):
                self._results.pop(refusal.resultTaskId, None)
        return list(ack.refused)

    def unacknowledged(self) -> Iterable[Outgoing]:
        """Everything not acknowledged yet, observations first, oldest first."""
        return [*self._observations.values(), *self._results.values()]

    @property
    def pending_results(self) -> list[int]:
        return list(self._results)

    @property
    def pending_observations(self) -> int:
        return len(self._observations)
