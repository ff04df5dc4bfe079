"""The content of one task from the teamserver, as a plain typed value.

The team link's PrsTask (COMP_ID 5006, MSG_TYPE 701, Listing 6.28 plus optional extensions)
carries one sub-task message per task; ``RobotTask`` holds what any of them says, so that
binding the protobuf later is a thin mapping and the plans never see the wire. ``machine`` is
the station the sub-task names (ExploreMachineTask.machine, GetWorkPieceTask.providing_station,
PrepareCapTask.cap_station, DisposeWorkPieceTask.station, DeliverWorkPieceTask.delivered_station);
``ring_station`` is the slide a disposed workpiece goes to (DisposeWorkPieceTask.feed_ring_station).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from field_model import MACHINE_NAMES, MachineType, Side
from field_model import machine_type as type_of_machine
from field_model.products import BaseColor, CapColor, RingColor
from robot_agent.plans.timing import WAYPOINT_RETRIES


class TaskKind(enum.StrEnum):
    """The sub-tasks a robot performs."""

    EXPLORE_MACHINE = "explore_machine"  # at a machine's way-point, or in a zone
    GET_WORKPIECE = "get_workpiece"
    PREPARE_CAP = "prepare_cap"
    MOUNT_RING = "mount_ring"
    MOUNT_CAP = "mount_cap"
    FEED_SLIDE = "feed_slide"
    DISPOSE_WORKPIECE = "dispose_workpiece"
    DELIVER_WORKPIECE = "deliver_workpiece"
    MOVE = "move"


class TaskError(ValueError):
    """A task's content does not make sense (the sender misbehaved); answer it with FAIL."""


_NEEDS_MACHINE = {
    TaskKind.GET_WORKPIECE: None,
    TaskKind.PREPARE_CAP: MachineType.CS,
    TaskKind.MOUNT_RING: MachineType.RS,
    TaskKind.MOUNT_CAP: MachineType.CS,
    TaskKind.FEED_SLIDE: MachineType.RS,
    TaskKind.DISPOSE_WORKPIECE: None,  # the station whose output is cleared; plans.production
    TaskKind.DELIVER_WORKPIECE: MachineType.DS,
}


@dataclass(frozen=True, slots=True)
class RobotTask:
    """One task: what to do, where, with which colours."""

    task_id: int
    kind: TaskKind
    machine: str | None = None
    side: Side | None = None
    zone: int | None = None
    waypoint: str | None = None
    base_color: BaseColor | None = None
    ring_color: RingColor | None = None
    cap_color: CapColor | None = None
    gate: int | None = None  # delivery station gate 1..3; None: any
    ring_station: str | None = None  # dispose: the slide to put the workpiece on
    retries: int = WAYPOINT_RETRIES

    def __post_init__(self) -> None:
        if self.machine is not None and self.machine not in MACHINE_NAMES:
            raise TaskError(f"task {self.task_id}: unknown machine {self.machine!r}")
        if self.zone is not None and not 1 <= self.zone <= 24:
            raise TaskError(f"task {self.task_id}: no zone Z{self.zone}")
        if self.retries < 1:
            raise TaskError(f"task {self.task_id}: retries must be at least 1")
        if self.kind is TaskKind.EXPLORE_MACHINE and self.zone is None and self.machine is None:
            raise TaskError(f"task {self.task_id}: exploring needs a zone or a machine")
        if self.kind is TaskKind.MOVE and not self.waypoint:
            raise TaskError(f"task {self.task_id}: a move needs a way-point")
        if self.kind is TaskKind.MOUNT_RING and self.ring_color is None:
            raise TaskError(f"task {self.task_id}: mounting a ring needs its colour")
        if self.gate is not None and self.gate not in (1, 2, 3):
            raise TaskError(f"task {self.task_id}: no delivery gate {self.gate}")
        if self.ring_station is not None and (
            self.ring_station not in MACHINE_NAMES
            or type_of_machine(self.ring_station) is not MachineType.RS
        ):
            raise TaskError(f"task {self.task_id}: {self.ring_station!r} is no ring station")
        if self.kind in _NEEDS_MACHINE:
            if self.machine is None:
                raise TaskError(f"task {self.task_id}: {self.kind} needs a machine")
            wanted = _NEEDS_MACHINE[self.kind]
            if wanted is not None and type_of_machine(self.machine) is not wanted:
                raise TaskError(f"task {self.task_id}: {self.kind} needs a {wanted}")

    @property
    def station(self) -> str:
        """The machine of a task that must name one."""
        if self.machine is None:
            raise TaskError(f"task {self.task_id}: {self.kind} names no machine")
        return self.machine
