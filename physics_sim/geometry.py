"""Fixed geometry of the hall and of an MPS, in the field frame of rules-2016.md section 1.

Machine frame (the simulator's convention for ``Machine.pose``): origin at the footprint centre,
local +x is the outward normal of the INPUT face and is the direction of the pose's yaw; the
conveyor runs along local x through the 0.35 m depth of the machine, the OUTPUT face points to
local -x. Local +y runs along the 0.70 m faces. With this convention the referee box's mirror
rule (x -> -x, yaw -> pi - yaw) maps a machine's input face onto its counterpart's input face.
Station points (conveyor ends, ring slide, cap shelf) follow the 2016 Gazebo model's offsets.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from field_model import FIELD_X, FIELD_Y, Pose2D, Team, insertion_area

MACHINE_DEPTH = 0.35  # along local x (input <-> output)
MACHINE_WIDTH = 0.70  # along local y (the faces robots stand at)
MACHINE_HEIGHT = 0.92  # conveyor top
BELT_LATERAL = 0.025  # the belt's centre is shifted along the face
PUCK_RADIUS = 0.02
CONVEYOR_END = MACHINE_DEPTH / 2 - PUCK_RADIUS  # local x of a workpiece at the belt's end
SLIDE_LATERAL = -0.225
SHELF_LATERALS = (-0.075, -0.175, -0.275)  # left, middle, right as seen from the input side
TAG_SIZE = 0.13

# The three-lamp signal tower on the machine top, lamps stacked green (bottom), yellow, red.
TOWER_LATERAL = 0.25
TOWER_DEPTH = 0.0
TOWER_RADIUS = 0.035
LAMP_HEIGHT = 0.09
TOWER_BASE = 0.98  # bottom of the green lamp; a short pole joins it to the machine top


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


def wrap_angle(angle: float) -> float:
    """The angle in [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def machine_corners(pose: Pose2D) -> list[tuple[float, float]]:
    """Footprint corners, counter-clockwise (so edge normals (dy, -dx) point outwards)."""
    hx, hy = MACHINE_DEPTH / 2, MACHINE_WIDTH / 2
    return [to_world(pose, x, y) for x, y in ((hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy))]


def point_world(pose: Pose2D, point: StationPoint) -> tuple[float, float, float]:
    """A station point's field-frame position and the field-frame yaw of its face normal."""
    spec = POINT_SPECS[point]
    x, y = to_world(pose, spec.x, spec.y)
    return x, y, wrap_angle(pose.yaw + spec.face_yaw)


def tag_pose(pose: Pose2D, side_output: bool) -> Pose2D:
    """Pose of the marker on the input (or output) face: face centre, yaw = outward normal."""
    sign = -1.0 if side_output else 1.0
    x, y = to_world(pose, sign * (MACHINE_DEPTH / 2 + 0.005), 0.0)
    return Pose2D(x, y, wrap_angle(pose.yaw + (math.pi if side_output else 0.0)))


def tower_position(pose: Pose2D) -> tuple[float, float]:
    return to_world(pose, TOWER_DEPTH, TOWER_LATERAL)


Segment = tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True, slots=True)
class HallLayout:
    """Walls of the hall. The field's walls have openings (the rulebook wants 50-70 % of the
    perimeter walled); an outer hall boundary keeps robots that leave through one nearby."""

    field_walls: tuple[Segment, ...]
    hall_bounds: tuple[float, float, float, float]  # x_min, x_max, y_min, y_max

    @property
    def segments(self) -> tuple[Segment, ...]:
        x0, x1, y0, y1 = self.hall_bounds
        outer: tuple[Segment, ...] = (
            ((x0, y0), (x1, y0)),
            ((x1, y0), (x1, y1)),
            ((x1, y1), (x0, y1)),
            ((x0, y1), (x0, y0)),
        )
        return self.field_walls + outer


def _with_openings(
    a: tuple[float, float], b: tuple[float, float], openings: list[tuple[float, float]]
) -> list[Segment]:
    """Split the wall a-b, leaving out the parameter intervals (t0, t1) of ``openings``."""
    out: list[Segment] = []
    t = 0.0
    for t0, t1 in [*sorted(openings), (1.0, 1.0)]:
        if t0 > t:
            p = (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t)
            q = (a[0] + (b[0] - a[0]) * t0, a[1] + (b[1] - a[1]) * t0)
            out.append((p, q))
        t = max(t, t1)
    return out


def default_hall() -> HallLayout:
    """The 2016 field: 12 m x 6 m plus the insertion areas below y = 0, walled with openings.

    Walls run along the far long edge and the short edges, with 1 m openings in each short
    edge and two in the far edge; the insertion areas are walled at their outer sides and open
    towards the field; between them the near edge (y = 0) is walled. About 75 % is walled.
    """
    (fx0, fx1), (fy0, fy1) = FIELD_X, FIELD_Y
    cyan = insertion_area(Team.CYAN)
    magenta = insertion_area(Team.MAGENTA)
    walls: list[Segment] = []
    walls += _with_openings((fx0, fy1), (fx1, fy1), [(0.2, 0.2 + 1 / 12), (0.8 - 1 / 12, 0.8)])
    walls += _with_openings((fx1, cyan[2]), (fx1, fy1), [(4 / 7, 5 / 7)])
    walls += _with_openings((fx0, magenta[2]), (fx0, fy1), [(4 / 7, 5 / 7)])
    walls.append(((cyan[0], cyan[2]), (cyan[1], cyan[2])))  # insertion area bottoms
    walls.append(((magenta[0], magenta[2]), (magenta[1], magenta[2])))
    walls.append(((cyan[0], cyan[2]), (cyan[0], cyan[3])))  # insertion area inner sides
    walls.append(((magenta[1], magenta[2]), (magenta[1], magenta[3])))
    walls.append(((magenta[1], fy0), (cyan[0], fy0)))  # near edge between the areas
    margin = 1.0
    bounds = (fx0 - margin, fx1 + margin, cyan[2] - margin, fy1 + margin)
    return HallLayout(tuple(walls), bounds)
