"""What a robot may send over the team link, checked once where it enters. No I/O.

The referee box's messages are checked where they enter (``wireformat.registry``: required
fields, UTF-8); the team link's messages get the checks of their meaning here, before anything
of them reaches the knowledge base, the dispatcher or the store (docs/team-link.md, "Validation
and refusals"): poses finite and on the field (plus :data:`FIELD_MARGIN`), confidences finite
in [0, 1], ids and times inside the store's signed 64-bit columns, machine names and zones of
the rules, our own team colour, the link's own robot number, strings bounded.

:func:`check_message` raises :class:`Refused` (a :class:`~teamserver.team_link.TeamLinkError`)
with a ``RefusalReason``; the core answers an observation or a result with a ``Refusal`` in the
next ``TeamLinkAck`` so that the robot drops it.
"""

from __future__ import annotations

import math

from google.protobuf.message import Message

from field_model import MACHINE_NAMES, ZONES, Team, in_field
from teamserver.team_link import TeamLinkError
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, Pose2D_pb2, Time_pb2
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs

R = obs.RefusalReason

FIELD_MARGIN = 1.5
"""Metres around the field where a pose still counts (the insertion areas lie 1 m below it)."""
MAX_ID = 2**63 - 1  # observation ids, internId, beacon seq: the store's signed 64-bit columns
MAX_TIME_SEC = 4_000_000_000  # a Time's seconds (in nanoseconds it must fit 64 signed bits)
MAX_NAME = 64  # team, peer and machine names, machine types
MAX_TEXT = 1000  # a result's failureText
MAX_TAG_ID = 2**31 - 1
ROBOT_NUMBERS = range(1, 100)
MACHINE_TYPES = ("", "BS", "DS", "RS", "CS")
REFUSAL_TEXT = 200  # a Refusal's text is cut to this many characters


class Refused(TeamLinkError):
    """A message the teamserver does not take, and why."""

    def __init__(
        self,
        reason: int,
        text: str,
        observation_id: int | None = None,
        task_id: int | None = None,
    ) -> None:
        super().__init__(text)
        self.reason = reason
        self.text = text
        self.observation_id = observation_id
        self.task_id = task_id

    @property
    def reason_name(self) -> str:
        return R.Name(self.reason)  # type: ignore[arg-type]

    def refusal(self) -> obs.Refusal:
        """The ``Refusal`` that answers it (None of the ids: nothing to answer)."""
        msg = obs.Refusal(reason=self.reason, text=self.text[:REFUSAL_TEXT])  # type: ignore[arg-type]
        if self.observation_id is not None:
            msg.observationId = self.observation_id
        if self.task_id is not None:
            msg.resultTaskId = self.task_id
        return msg

    @property
    def answerable(self) -> bool:
        return self.observation_id is not None or self.task_id is not None


class _Check:
    """The checks of one message, raising :class:`Refused` with its ids."""

    def __init__(self, observation_id: int | None = None, task_id: int | None = None) -> None:
        self.observation_id = observation_id
        self.task_id = task_id

    def fail(self, reason: int, text: str) -> Refused:
        return Refused(reason, text, self.observation_id, self.task_id)

    def team(self, color: int, team: Team) -> None:
        if color != int(team):
            raise self.fail(R.WRONG_TEAM, f"teamColor {color} is not our team {int(team)}")

    def robot(self, number: int, link_robot: int) -> None:
        if number != link_robot:
            raise self.fail(R.WRONG_ROBOT, f"robotId {number} on robot {link_robot}'s link")

    def text(self, name: str, value: str, limit: int = MAX_NAME) -> None:
        if len(value) > limit:
            raise self.fail(R.TOO_LONG, f"{name} has {len(value)} characters (at most {limit})")

    def machine(self, name: str) -> None:
        self.text("machineName", name)
        if name not in MACHINE_NAMES:
            raise self.fail(R.UNKNOWN_MACHINE, f"no machine {name!r}")

    def zone(self, name: str, zone: int) -> None:
        if zone not in ZONES:
            raise self.fail(R.OUT_OF_RANGE, f"{name} {zone} is no zone (1..24)")

    def confidence(self, name: str, value: float) -> None:
        if not math.isfinite(value):
            raise self.fail(R.NOT_FINITE, f"{name} is {value}")
        if not 0.0 <= value <= 1.0:
            raise self.fail(R.OUT_OF_RANGE, f"{name} {value} is outside [0, 1]")

    def pose(self, name: str, pose: Pose2D_pb2.Pose2D) -> None:
        if not all(math.isfinite(v) for v in (pose.x, pose.y, pose.ori)):
            raise self.fail(R.NOT_FINITE, f"{name} ({pose.x}, {pose.y}, {pose.ori}) not finite")
        if not in_field(pose.x, pose.y, FIELD_MARGIN):
            raise self.fail(R.OUT_OF_FIELD, f"{name} ({pose.x}, {pose.y}) is off the field")
        self.time(f"{name}.timestamp", pose.timestamp)

    def time(self, name: str, t: Time_pb2.Time) -> None:
        if not (0 <= t.sec <= MAX_TIME_SEC and 0 <= t.nsec < 1_000_000_000):
            raise self.fail(R.OUT_OF_RANGE, f"{name} ({t.sec} s, {t.nsec} ns) out of range")

    def observation_times(self, msg: Message) -> None:
        for name in ("observationTimeGame", "observationTimeAbsolut"):
            if msg.HasField(name):
                self.time(name, getattr(msg, name))

    def id(self, name: str, value: int) -> None:
        if value > MAX_ID:
            raise self.fail(R.OUT_OF_RANGE, f"{name} {value} is above 2^63 - 1")


def check_message(msg: Message, team: Team, robot: int) -> None:
    """Raise :class:`Refused` unless robot ``robot`` (the number its link's beacon gave) may
    send ``msg`` to the teamserver of ``team``. Types the teamserver ignores pass."""
    if isinstance(msg, obs.MachineObservation):
        c = _Check(observation_id=msg.observationId)
        _observation(c, msg, team, robot)
        c.machine(msg.machineName)
        c.zone("machineZone", msg.machineZone)
        c.confidence("machineZoneConfidence", msg.machineZoneConfidence)
        if msg.HasField("pose"):
            c.pose("pose", msg.pose)
        if msg.HasField("tagId") and msg.tagId > MAX_TAG_ID:
            raise c.fail(R.OUT_OF_RANGE, f"tagId {msg.tagId} out of range")
    elif isinstance(msg, obs.LightObservation):
        c = _Check(observation_id=msg.observationId)
        _observation(c, msg, team, robot)
        c.machine(msg.machineName)
        c.text("machineType", msg.machineType)
        if msg.machineType not in MACHINE_TYPES:
            raise c.fail(R.MALFORMED, f"no machine type {msg.machineType!r}")
        c.zone("machineZone", msg.machineZone)
        c.confidence("confidence", msg.confidence)
        if msg.HasField("pose"):
            c.pose("pose", msg.pose)
        if msg.HasField("internId"):
            c.id("internId", msg.internId)
    elif isinstance(msg, obs.ZoneObservation):
        c = _Check(observation_id=msg.observationId)
        _observation(c, msg, team, robot)
        c.zone("zone", msg.zone)
        if not msg.empty:
            raise c.fail(R.MALFORMED, "a ZoneObservation with empty = false carries nothing")
    elif isinstance(msg, prs.PrsTask):
        c = _Check(task_id=msg.taskId)
        c.team(msg.teamColor, team)
        c.robot(msg.robotId, robot)
        if not msg.HasField("executionResult"):
            raise c.fail(R.MALFORMED, "a PrsTask from a robot needs executionResult")
        c.text("failureText", msg.failureText, MAX_TEXT)
    elif isinstance(msg, BeaconSignal_pb2.BeaconSignal):
        c = _Check()
        if msg.HasField("team_color"):
            c.team(msg.team_color, team)
        c.robot(msg.number, robot)
        c.text("team_name", msg.team_name)
        c.text("peer_name", msg.peer_name)
        c.id("seq", msg.seq)
        c.time("time", msg.time)
        if msg.HasField("pose"):
            c.pose("pose", msg.pose)
    elif isinstance(msg, prs.RobotCapabilities):
        c = _Check()
        c.team(msg.teamColor, team)
        c.robot(msg.robotId, robot)
        if len(msg.kinds) > 2 * len(prs.TaskKind.values()):
            raise c.fail(R.TOO_LONG, f"{len(msg.kinds)} kinds")


def _observation(c: _Check, msg: Message, team: Team, robot: int) -> None:
    m: obs.MachineObservation = msg  # type: ignore[assignment]  # the common fields
    c.id("observationId", m.observationId)
    c.team(m.teamColor, team)
    c.robot(m.robotId, robot)
    c.observation_times(msg)
