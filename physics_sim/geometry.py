"""Fixed geometry of the hall and of an MPS, in the field frame of rules-2016.md section 1.

The machine frame itself (origin at the footprint centre, +x the INPUT face's outward normal,
station points and tags) is :mod:`field_model.machine_frame`, shared with the robots; this module
adds what only the simulator needs: the signal tower, footprint corners and the hall's walls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from field_model import FIELD_X, FIELD_Y, Pose2D, Team, insertion_area

# The machine frame (module size, station points, tag poses) is shared with the robots;
# re-exported here (see __all__) for the simulator's modules.
from field_model.machine_frame import (
    BELT_LATERAL,
    CONVEYOR_END,
    MACHINE_DEPTH,
    MACHINE_HEIGHT,
    MACHINE_WIDTH,
    POINT_SPECS,
    PUCK_RADIUS,
    SHELF_LATERALS,
    SHELF_POINTS,
    SLIDE_LATERAL,
    PointSpec,
    StationPoint,
    point_world,
    tag_pose,
    to_local,
    to_world,
)

__all__ = [
    "BELT_LATERAL",
    "CONVEYOR_END",
    "LAMP_HEIGHT",
    "MACHINE_DEPTH",
    "MACHINE_HEIGHT",
    "MACHINE_WIDTH",
    "POINT_SPECS",
    "PUCK_RADIUS",
    "SHELF_LATERALS",
    "SHELF_POINTS",
    "SLIDE_LATERAL",
    "TAG_SIZE",
    "TOWER_BASE",
    "TOWER_DEPTH",
    "TOWER_LATERAL",
    "TOWER_RADIUS",
    "HallLayout",
    "PointSpec",
    "Segment",
    "StationPoint",
    "default_hall",
    "machine_corners",
    "point_world",
    "tag_pose",
    "to_local",
    "to_world",
    "tower_position",
    "wrap_angle",
]

# The machine frame (module size, station points, tag poses) is shared with the robots.

TAG_SIZE = 0.13

# The three-lamp signal tower on the machine top, lamps stacked green (bottom), yellow, red.
TOWER_LATERAL = 0.25
TOWER_DEPTH = 0.0
TOWER_RADIUS = 0.035
LAMP_HEIGHT = 0.09
TOWER_BASE = 0.98  # bottom of the green lamp; a short pole joins it to the machine top


def wrap_angle(angle: float) -> float:
    """The angle in [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def machine_corners(pose: Pose2D) -> list[tuple[float, float]]:
    """Footprint corners, counter-clockwise (so edge normals (dy, -dx) point outwards)."""
    hx, hy = MACHINE_DEPTH / 2, MACHINE_WIDTH / 2
    return [to_world(pose, x, y) for x, y in ((hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy))]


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
