"""Can a robot serve every machine of a layout? The check a referee makes before a game.

The emulator places machines itself (rules-2016.md 1.3 leaves poses to the referee), so it
also checks, as a referee would by eye, that a robot can drive from any start spot to every
other one and to the spot in front of every face of every machine (``SERVE_DISTANCE`` from
the face). On a 5 cm grid of the field and both insertion areas, a robot centre needs
``EDGE_ROOM`` to the field's edge (the robots' own planner keeps 0.23 m of body, 0.1 m of
clearance and half a cell) and ``MACHINE_ROOM`` to every machine footprint (4 cm more: a robot
knows a machine's pose only as well as it measured it). Two machines in neighbouring zones,
each turned 45 degrees, can leave a pocket whose way in is narrower than that: seed 3 put a
base station's output there, and no robot of either team delivered a product.

Pure computation (numpy, OpenCV's connected components): no I/O.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from field_model import (
    FIELD_X,
    FIELD_Y,
    MACHINE_DEPTH,
    MACHINE_WIDTH,
    Pose2D,
    Team,
    insertion_area,
    start_positions,
)

RESOLUTION = 0.05  # m per cell
EDGE_ROOM = 0.36  # m from a robot's centre to the field's edge it may drive along
MACHINE_ROOM = 0.40  # m from a robot's centre to a machine it may drive past
SERVE_DISTANCE = 0.55  # m from a face to the robot centre serving it
FACE_TO_ROBOT = MACHINE_DEPTH / 2 + SERVE_DISTANCE  # m from a machine's centre to that robot

Mask = npt.NDArray[np.bool_]


def serving_spots(pose: Pose2D) -> tuple[tuple[float, float], tuple[float, float]]:
    """Where a robot's centre stands to serve the input face (local +x) and the output face."""
    c, s = FACE_TO_ROBOT * math.cos(pose.yaw), FACE_TO_ROBOT * math.sin(pose.yaw)
    return (pose.x + c, pose.y + s), (pose.x - c, pose.y - s)


@functools.cache
def _hall() -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], Mask]:
    """Cell centres covering the field and the insertion areas below it (and a border), and
    the cells within
    ``EDGE_ROOM`` of the drivable area's edge (or outside it): the same for every field."""
    y_low = min(insertion_area(team)[2] for team in Team)
    pad = EDGE_ROOM + 2 * RESOLUTION  # cells beyond the edges, for the edges' room
    x, y = np.meshgrid(
        np.arange(FIELD_X[0] - pad + RESOLUTION / 2, FIELD_X[1] + pad, RESOLUTION),
        np.arange(y_low - pad + RESOLUTION / 2, FIELD_Y[1] + pad, RESOLUTION),
    )
    drivable = _inside(x, y, (FIELD_X[0], FIELD_X[1], FIELD_Y[0], FIELD_Y[1]))
    for team in Team:
        drivable |= _inside(x, y, insertion_area(team))
    outside = ~drivable
    edge = outside.copy()
    reach = math.ceil(EDGE_ROOM / RESOLUTION)
    rows, cols = outside.shape
    for di in range(-reach, reach + 1):
        for dj in range(-reach, reach + 1):
            if (di * di + dj * dj) * RESOLUTION**2 >= EDGE_ROOM**2:
                continue
            src = outside[max(di, 0) : rows + min(di, 0), max(dj, 0) : cols + min(dj, 0)]
            edge[max(-di, 0) : rows + min(-di, 0), max(-dj, 0) : cols + min(-dj, 0)] |= src
    for array in (x, y, edge):
        array.flags.writeable = False
    return x, y, edge


def _inside(x: npt.NDArray[np.float64], y: npt.NDArray[np.float64], box: Iterable[float]) -> Mask:
    x0, x1, y0, y1 = box
    return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)


def _free(
    machines: Iterable[Pose2D],
) -> tuple[Mask, npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Cells where a robot centre keeps its room from every footprint and every edge."""
    x, y, edge = _hall()
    blocked = edge.copy()
    hx, hy = MACHINE_DEPTH / 2, MACHINE_WIDTH / 2
    span = math.ceil((math.hypot(hx, hy) + MACHINE_ROOM) / RESOLUTION) + 1
    x0, y0 = x[0, 0], y[0, 0]
    for pose in machines:  # the footprint grown by the room: distance to the rectangle
        i, j = round((pose.y - y0) / RESOLUTION), round((pose.x - x0) / RESOLUTION)
        rows = slice(max(i - span, 0), i + span + 1)
        cols = slice(max(j - span, 0), j + span + 1)
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        dx, dy = x[rows, cols] - pose.x, y[rows, cols] - pose.y
        lx = np.maximum(np.abs(c * dx + s * dy) - hx, 0.0)
        ly = np.maximum(np.abs(-s * dx + c * dy) - hy, 0.0)
        blocked[rows, cols] |= np.hypot(lx, ly) < MACHINE_ROOM
    return ~blocked, x, y


def _flood(free: Mask, seeds: Mask) -> Mask:
    """The free cells 4-connected to a seed cell (OpenCV's connected components)."""
    import cv2  # a project dependency (the robots' camera); loaded when a field is drawn

    _, labels = cv2.connectedComponents(free.astype(np.uint8), connectivity=4)
    wanted = np.unique(labels[free & seeds])
    return np.isin(labels, wanted) & free


def unreachable_faces(poses: dict[str, Pose2D]) -> list[str]:
    """The faces (``C-BS output``) and robot start spots (``C-START2``) not connected, for a
    robot, with the first cyan start spot; [] if every one is."""
    free, x, y = _free(poses.values())
    x0, y0 = x[0, 0], y[0, 0]

    def cell(px: float, py: float) -> tuple[int, int]:
        return round((py - y0) / RESOLUTION), round((px - x0) / RESOLUTION)

    wanted: list[tuple[str, tuple[int, int]]] = []
    for team in Team:
        for k, spot in enumerate(start_positions(team), start=1):
            wanted.append((f"{team.prefix}-START{k}", cell(spot.x, spot.y)))
    for name, pose in sorted(poses.items()):
        for face, (sx, sy) in zip(("input", "output"), serving_spots(pose), strict=True):
            wanted.append((f"{name} {face}", cell(sx, sy)))
    seeds = np.zeros_like(free)
    seeds[wanted[0][1]] = True
    reached = _flood(free, seeds)
    return [name for name, (i, j) in wanted if not reached[i, j]]
