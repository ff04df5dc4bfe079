"""What the team core tells its record: domain events, and the record's contract.

:class:`~teamserver.core.TeamCore` says what happened in the match (an observation was taken
in, a task assigned, a report sent, a decision made and why) as the frozen events below and
hands each to a :class:`MatchRecord`; it knows no table or column. The SQL store
(:class:`teamserver.store.store.Store`) turns events into rows; :class:`teamserver.store.memory.
MemoryRecord` keeps them in a list, for the core's tests.

Acknowledgements: an observation or a task result is acknowledged to its robot only once the
record holds it durably. The record says so through :meth:`MatchRecord.settled`: every
:data:`Acknowledged` event it was given comes back exactly once, kept or refused, and the core
turns that into the robot's TeamLinkAck.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

from teamserver.dispatch import TaskStatus
from teamserver.knowledge import Sighting
from teamserver.lights import LampPattern
from teamserver.machines import Prepare
from teamserver.referee_view import MachineView, Order
from teamserver.schedulers.base import Decision, ReportEntry
from teamserver.tasks import TaskResult

Pose = tuple[float, float, float]


# -- the referee box ---------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class GameStateHeard:
    """A GameState: both teams' names and points, its game time, phase and state."""

    names: tuple[str, str]
    points: tuple[int, int]
    game_time: float
    phase: int
    state: int


@dataclass(frozen=True, slots=True)
class PhaseEntered:
    """The match entered ``phase``; ``finished`` once it is over (POST_GAME)."""

    phase: int
    finished: bool


@dataclass(frozen=True, slots=True)
class SignalsLearned:
    """ExplorationInfo told the type strings' lamp patterns (all of them, again on a change)."""

    signals: Mapping[str, LampPattern]


@dataclass(frozen=True, slots=True)
class ReportListed:
    """MachineReportInfo listed ``machine`` as reported (the first time) at game time ``at``."""

    machine: str
    at: float


@dataclass(frozen=True, slots=True)
class MachinesChanged:
    """The team MachineInfo changed these machines (copies as they are now)."""

    machines: tuple[MachineView, ...]
    team_color: int


@dataclass(frozen=True, slots=True)
class RingCostsChanged:
    """RingInfo: raw material cost per ring colour."""

    costs: Mapping[int, int]


@dataclass(frozen=True, slots=True)
class OrdersChanged:
    """OrderInfo changed these orders (``delivered`` counts our team's deliveries)."""

    orders: tuple[Order, ...]
    team_color: int


@dataclass(frozen=True, slots=True)
class RefboxBeaconHeard:
    """The referee box's own beacon (its time in nanoseconds)."""

    seq: int
    time_ns: int
    name: str
    team_name: str


# -- the robots --------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class RobotBeaconHeard:
    """A robot's beacon on its team link."""

    robot: int
    seq: int
    time_ns: int
    team_color: int | None
    name: str
    team_name: str
    pose: Pose | None


@dataclass(frozen=True, slots=True)
class ObservationAccepted:
    """The core took in robot ``sighting.robot``'s observation ``observation_id`` as the
    ``arrival``-th of the match. ``pose``: the measured pose the message carried;
    ``machine_type`` and ``intern_id``: what a LightObservation adds; ``robot_wall_time``: the
    robot's wall clock (Unix seconds) when it made the observation, if it said."""

    arrival: int
    observation_id: int
    sighting: Sighting
    pose: Pose | None = None
    machine_type: str | None = None
    intern_id: int | None = None
    robot_wall_time: float | None = None

    @property
    def robot(self) -> int:
        return self.sighting.robot


@dataclass(frozen=True, slots=True)
class TaskAssigned:
    """Task ``task_id`` went to ``robot``: the scheduler's decision (with its reason)."""

    task_id: int
    robot: int
    scheduler: str
    decision: Decision
    sent_at: float
    status: TaskStatus


@dataclass(frozen=True, slots=True)
class TaskStatusChanged:
    """A task changed status at game time ``at`` (re-queued, cancelled, ...), with the result
    that ended it if any."""

    task_id: int
    status: TaskStatus
    result: TaskResult | None
    at: float


@dataclass(frozen=True, slots=True)
class ResultAccepted:
    """Robot ``robot``'s result ended task ``task_id``: to be acknowledged once durable."""

    robot: int
    task_id: int
    status: TaskStatus
    result: TaskResult | None
    at: float


# -- what the core sends and decides -----------------------------------------------------------
@dataclass(frozen=True, slots=True)
class ReportSent:
    """A MachineReport entry was proposed and went out at game time ``at``."""

    entry: ReportEntry
    at: float


@dataclass(frozen=True, slots=True)
class PrepareSent:
    """A PrepareMachine went out for task ``task_id`` at game time ``at``."""

    prepare: Prepare
    task_id: int | None
    at: float


@dataclass(frozen=True, slots=True)
class PrepareSettled:
    """A PrepareMachine first sent at ``first_sent`` went out ``sends`` times; the machine
    showed ``took_state`` at ``at`` (None, None: it never did)."""

    prepare: Prepare
    first_sent: float
    sends: int
    took_state: str | None
    at: float | None


@dataclass(frozen=True, slots=True)
class DecisionMade:
    """A decision of the scheduler ``scheduler`` or the dispatcher, with its reason. ``kind``:
    task, requeue, cancel, report, resend, deadline, lost, stale, phase."""

    at: float
    scheduler: str
    kind: str
    reason: str
    robot: int | None = None
    task_id: int | None = None
    detail: Mapping[str, Any] = field(default_factory=dict)


MatchEvent = (
    GameStateHeard
    | PhaseEntered
    | SignalsLearned
    | ReportListed
    | MachinesChanged
    | RingCostsChanged
    | OrdersChanged
    | RefboxBeaconHeard
    | RobotBeaconHeard
    | ObservationAccepted
    | TaskAssigned
    | TaskStatusChanged
    | ResultAccepted
    | ReportSent
    | PrepareSent
    | PrepareSettled
    | DecisionMade
)
Acknowledged = ObservationAccepted | ResultAccepted
"""The events a robot waits an acknowledgement for."""


@dataclass(frozen=True, slots=True)
class Settled:
    """An :data:`Acknowledged` event is durable (``refused`` None) or was refused (why)."""

    event: Acknowledged
    refused: str | None = None


class MatchRecord(Protocol):
    """Where the core's events go (one match)."""

    def record(self, event: MatchEvent) -> None:
        """Keep ``event``; returns at once (it may become durable later)."""
        ...

    def settled(self) -> list[Settled]:
        """The :data:`Acknowledged` events that became durable or were refused since the last
        call, in that order; each comes back exactly once."""
        ...
