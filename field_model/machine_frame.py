"""Geometry of one MPS in its own frame, shared by the simulator and the robots.

Machine frame (the convention of ``Machine.pose``): origin at the footprint centre, local +x is
the outward normal of the INPUT face and the direction of the pose's yaw; the conveyor runs
along local x through the 0.35 m depth, the OUTPUT face points to local -x; local +y runs along
the 0.70 m faces. With this convention the referee box's mirror rule (x -> -x, yaw -> pi - yaw)
maps a machine's input face onto its counterpart's input face. Station points (conveyor ends,
ring slide, cap shelf) follow the 2016 Gazebo model's offsets.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from field_model.geometry import Pose2D, normalize_angle

MACHINE_DEPTH = 0.35  # along local x (input <-> output)
MACHINE_WIDTH = 0.70  # along local y (the faces robots stand at)
MACHINE_HEIGHT = 0.92  # conveyor top
BELT_LATERAL = 0.025  # the belt's centre is shifted along the face
PUCK_RADIUS = 0.02
CONVEYOR_END = MACHINE_DEPTH / 2 - PUCK_RADIUS  # local x of a workpiece at the belt's end
SLIDE_LATERAL = -0.225
SHELF_LATERALS = (-0.075, -0.175, -0.275)  # left, middle, right as seen from the input side


class StationPoint(enum.IntEnum):
    """Where a gripper acts at a machine; values equal ``rcll_sim.SimStationPoint``."""

    CONVEYOR_INPUT = 1
    CONVEYOR_OUTPUT = 2
    RING_SLIDE = 3
    SHELF_LEFT = 4
    SHELF_MIDDLE = 5
    SHELF_RIGHT = 6


SHELF_POINTS = (StationPoint.SHELF_LEFT, StationPoint.SHELF_MIDDLE, StationPoint.SHELF_RIGHT)


@dataclass(frozen=True, slots=True)
class PointSpec:
    """A station point in the machine frame and the face normal the robot must stand along."""

    x: float
    y: float
    face_yaw: float  # outward normal of the face, machine frame


_INPUT_FACE = 0.0
_OUTPUT_FACE = math.pi
POINT_SPECS: dict[StationPoint, PointSpec] = {
    StationPoint.CONVEYOR_INPUT: PointSpec(CONVEYOR_END, BELT_LATERAL, _INPUT_FACE),
    StationPoint.CONVEYOR_OUTPUT: PointSpec(-CONVEYOR_END, BELT_LATERAL, _OUTPUT_FACE),
    StationPoint.RING_SLIDE: PointSpec(CONVEYOR_END, SLIDE_LATERAL, _INPUT_FACE),
    StationPoint.SHELF_LEFT: PointSpec(CONVEYOR_END, SHELF_LATERALS[0], _INPUT_FACE),
    StationPoint.SHELF_MIDDLE: PointSpec(CONVEYOR_END, SHELF_LATERALS[1], _INPUT_FACE),
    StationPoint.SHELF_RIGHT: PointSpec(CONVEYOR_END, SHELF_LATERALS[2], _INPUT_FACE),
}


def to_world(pose: Pose2D, x: float, y: float) -> tuple[float, float]:
    """A point of a body frame in the field frame."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return pose.x + c * x - s * y, pose.y + s * x + c * y


def to_local(pose: Pose2D, x: float, y: float) -> tuple[float, float]:
    """A field-frame point in a body frame."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    dx, dy = x - pose.x, y - pose.y
    return c * dx + s * dy, -s * dx + c * dy


def point_world(pose: Pose2D, point: StationPoint) -> tuple[float, float, float]:
    """A station point's field-frame position and the field-frame yaw of its face normal."""
    spec = POINT_SPECS[point]
    x, y = to_world(pose, spec.x, spec.y)
    return x, y, normalize_angle(pose.yaw + spec.face_yaw)


def approach_pose(machine: Pose2D, point: StationPoint, reach: float, back: float = 0.0) -> Pose2D:
    """The robot pose that puts a gripper ``reach`` metres ahead of the robot centre exactly on
    a station point, facing the machine (``back`` metres further off)."""
    px, py, face = point_world(machine, point)
    d = reach + back
    return Pose2D(px + d * math.cos(face), py + d * math.sin(face), normalize_angle(face + math.pi))


def tag_pose(machine: Pose2D, side_output: bool) -> Pose2D:
    """Pose of the marker on the input (or output) face: face centre, yaw = outward normal."""
    sign = -1.0 if side_output else 1.0
    x, y = to_world(machine, sign * (MACHINE_DEPTH / 2 + 0.005), 0.0)
    return Pose2D(x, y, normalize_angle(machine.yaw + (math.pi if side_output else 0.0)))
