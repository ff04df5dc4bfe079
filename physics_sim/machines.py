"""The physical MPS: a static box of the real size, its station points and what lies on them,
its marker tags and its three-lamp signal tower, and what the referee box last said about it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import pymunk

from field_model import MachineType, Pose2D, Side, Team, machine_team, machine_type, tag_ids
from field_model.lights import Lamp as Lamp
from field_model.lights import LampState as LampState
from physics_sim.geometry import (
    SHELF_POINTS,
    StationPoint,
    machine_corners,
    point_world,
    tag_pose,
)
from physics_sim.workpieces import BaseColor, CapColor, RingColor, Workpiece

MACHINE_CATEGORY = 0b100


LampPattern = dict[Lamp, LampState]


def lamps_off() -> LampPattern:
    return {lamp: LampState.OFF for lamp in Lamp}


@dataclass(slots=True)
class Instructions:
    """The prepare parameters the referee box publishes in MachineInfo."""

    bs_side: Side | None = None
    bs_color: BaseColor | None = None
    rs_ring: RingColor | None = None
    cs_retrieve: bool | None = None  # True: RETRIEVE_CAP, False: MOUNT_CAP
    ds_gate: int | None = None


@dataclass(frozen=True, slots=True)
class Tag:
    tag_id: int
    machine: str
    side: Side
    pose: Pose2D


def station_points(kind: MachineType) -> tuple[StationPoint, ...]:
    """The points a gripper can use at a machine of this type."""
    points = [StationPoint.CONVEYOR_INPUT]
    if kind is not MachineType.DS:
        points.append(StationPoint.CONVEYOR_OUTPUT)
    if kind is MachineType.RS:
        points.append(StationPoint.RING_SLIDE)
    if kind is MachineType.CS:
        points.extend(SHELF_POINTS)
    return tuple(points)


@dataclass(slots=True)
class Machine:
    """One MPS in the world. ``contents`` maps each conveyor/shelf point to its workpiece."""

    name: str
    pose: Pose2D
    shape: pymunk.Poly
    team: Team = field(init=False)
    kind: MachineType = field(init=False)
    lamps: LampPattern = field(default_factory=lamps_off)
    refbox_state: str = ""
    instructions: Instructions = field(default_factory=Instructions)
    contents: dict[StationPoint, Workpiece | None] = field(default_factory=dict)
    slide_count: int = 0
    points: tuple[StationPoint, ...] = field(init=False)

    def __post_init__(self) -> None:
        self.team = machine_team(self.name)
        self.kind = machine_type(self.name)
        self.points = station_points(self.kind)
        for p in self.points:
            if p is not StationPoint.RING_SLIDE:
                self.contents.setdefault(p, None)

    def point_pose(self, point: StationPoint) -> tuple[float, float, float]:
        """Field-frame (x, y, face normal yaw) of a station point."""
        return point_world(self.pose, point)

    def tags(self) -> tuple[Tag, Tag]:
        inp, out = tag_ids(self.name)
        return (
            Tag(inp, self.name, Side.INPUT, tag_pose(self.pose, side_output=False)),
            Tag(out, self.name, Side.OUTPUT, tag_pose(self.pose, side_output=True)),
        )


def machine_shape(static_body: pymunk.Body, pose: Pose2D) -> pymunk.Poly:
    """The machine's collision box on the space's static body."""
    shape = pymunk.Poly(static_body, machine_corners(pose))
    shape.friction = 0.6
    shape.elasticity = 0.05
    shape.filter = pymunk.ShapeFilter(categories=MACHINE_CATEGORY)
    return shape


def shelf_workpiece_cap(machine: Machine, cs1: CapColor, cs2: CapColor) -> CapColor:
    """Cap colour of the shelf carriers of a cap station (CS1 and CS2 differ)."""
    return cs1 if machine.name.endswith("CS1") else cs2
