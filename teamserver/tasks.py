"""What a robot is asked to do and what it answers, in the teamserver's own terms.

:class:`TaskSpec` is one sub-task of the team link's PrsTask (docs/team-link.md) without the
identity fields; :mod:`teamserver.team_link` converts both ways. Colours are the ``llsf_msgs``
enum values (``field_model.products``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from wireformat.prs_task import FailureReason as FailureReason  # one home for both sides


class TaskKind(enum.StrEnum):
    """The sub-task of a PrsTask."""

    EXPLORE = "explore"
    REPORT_ALL = "report_all"
    GET_WORKPIECE = "get_workpiece"
    PREPARE_CAP = "prepare_cap"
    DISPOSE = "dispose"
    DELIVER = "deliver"
    MOUNT_RING = "mount_ring"
    MOUNT_CAP = "mount_cap"
    FEED_SLIDE = "feed_slide"
    MOVE = "move"


class MachinePoint(enum.IntEnum):
    """Values equal ``rcll_team.MachinePoint``."""

    INPUT = 1
    OUTPUT = 2
    SLIDE = 3
    SHELF_LEFT = 4
    SHELF_MIDDLE = 5
    SHELF_RIGHT = 6
    SHELF_ANY = 7


@dataclass(frozen=True, slots=True)
class TaskSpec:
    """One sub-task. ``machine`` is the station (or the machine guess of an exploration),
    ``source`` a second station (feed a slide from it / dispose onto its slide)."""

    kind: TaskKind
    machine: str = ""
    zone: int | None = None
    side: str = ""
    point: MachinePoint | None = None
    color: int | None = None
    source: str = ""
    gate: int | None = None
    x: float | None = None
    y: float | None = None
    ori: float | None = None

    def describe(self) -> str:
        parts = [self.kind.value]
        if self.machine:
            parts.append(self.machine)
        if self.zone is not None:
            parts.append(f"Z{self.zone}")
        if self.source:
            parts.append(f"from {self.source}")
        if self.color is not None:
            parts.append(f"colour {self.color}")
        if self.gate is not None:
            parts.append(f"gate {self.gate}")
        return " ".join(parts)


@dataclass(frozen=True, slots=True)
class TaskResult:
    """A robot's answer to a task."""

    task_id: int
    robot: int
    success: bool
    reason: FailureReason = FailureReason.FAILURE_UNSPECIFIED
    text: str = ""
    holding: bool | None = None
