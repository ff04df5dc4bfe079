"""The robot's map for global planning: an occupancy grid of what it knows.

What the robot knows without sensing: the hall it may drive in (the 12 m x 6 m field and its
own team's insertion area; the other team's insertion area is off limits by the rules, and
the field's border is walled or open to the outside, where a robot must not go either). What
it learned: the machines seen so far (``MachineMap``). Every obstacle is inflated by the
robot's radius plus a margin, so the planner treats the robot as a point on the grid.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable
from dataclasses import dataclass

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
)
from robot_agent.skills.navigation.reach import BoolGrid, Labels, components

ROBOT_RADIUS = 0.23  # the simulator's Robotino
CLEARANCE = 0.1  # kept free around the robot's body by the global plan


@dataclass(frozen=True, slots=True)
class GridSpec:
    """Extent and resolution of the grid (field frame, metres)."""

    x_min: float = FIELD_X[0] - 0.2
    y_min: float = -1.2
    x_max: float = FIELD_X[1] + 0.2
    y_max: float = FIELD_Y[1] + 0.2
    resolution: float = 0.05

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns): rows along y, columns along x."""
        r = self.resolution
        return (
            math.ceil((self.y_max - self.y_min) / r),
            math.ceil((self.x_max - self.x_min) / r),
        )


class OccupancyGrid:
    """Cells where the robot's centre must not be (``blocked``), row = y, column = x. A grid
    is not changed once made (a new obstacle makes a new grid): ``labels`` is kept."""

    def __init__(self, spec: GridSpec, blocked: BoolGrid) -> None:
        if blocked.shape != spec.shape:
            raise ValueError(f"grid of shape {blocked.shape}, spec says {spec.shape}")
        self.spec = spec
        self.blocked = blocked
        self._labels: Labels | None = None

    @property
    def labels(self) -> Labels:
        """The free cells' 4-connected components (``reach.components``), made once."""
        if self._labels is None:
            self._labels = components(self.blocked)
        return self._labels

    def cell(self, x: float, y: float) -> tuple[int, int]:
        r = self.spec.resolution
        return int((y - self.spec.y_min) // r), int((x - self.spec.x_min) // r)

    def center(self, row: int, col: int) -> tuple[float, float]:
        r = self.spec.resolution
        return self.spec.x_min + (col + 0.5) * r, self.spec.y_min + (row + 0.5) * r

    def inside(self, row: int, col: int) -> bool:
        rows, cols = self.blocked.shape
        return bool(0 <= row < rows and 0 <= col < cols)

    def free(self, x: float, y: float) -> bool:
        row, col = self.cell(x, y)
        return self.inside(row, col) and not bool(self.blocked[row, col])

    def segment_free(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """True if every point of the straight segment a-b lies in a free cell."""
        length = math.hypot(b[0] - a[0], b[1] - a[1])
        n = max(int(length / (self.spec.resolution / 2)), 1)
        t = np.linspace(0.0, 1.0, n + 1)
        xs = a[0] + t * (b[0] - a[0])
        ys = a[1] + t * (b[1] - a[1])
        r = self.spec.resolution
        rows = ((ys - self.spec.y_min) // r).astype(np.int64)
        cols = ((xs - self.spec.x_min) // r).astype(np.int64)
        n_rows, n_cols = self.blocked.shape
        if rows.min() < 0 or cols.min() < 0 or rows.max() >= n_rows or cols.max() >= n_cols:
            return False
        return not bool(self.blocked[rows, cols].any())

    def nearest_free(self, x: float, y: float, max_distance: float) -> tuple[float, float] | None:
        """The centre of the free cell nearest to a point, within ``max_distance``."""
        if self.free(x, y):
            return x, y
        row, col = self.cell(x, y)
        reach = math.ceil(max_distance / self.spec.resolution)
        rows, cols = self.blocked.shape
        r0, r1 = max(row - reach, 0), min(row + reach + 1, rows)
        c0, c1 = max(col - reach, 0), min(col + reach + 1, cols)
        window = ~self.blocked[r0:r1, c0:c1]
        if not window.any():
            return None
        rr, cc = np.nonzero(window)
        cx, cy = self.center(0, 0)
        r = self.spec.resolution
        xs = cx + (cc + c0) * r
        ys = cy + (rr + r0) * r
        d = np.hypot(xs - x, ys - y)
        k = int(np.argmin(d))
        if d[k] > max_distance:
            return None
        return float(xs[k]), float(ys[k])


def with_obstacles(
    grid: OccupancyGrid, points: npt.NDArray[np.float64], radius: float
) -> OccupancyGrid:
    """The grid with field-frame points (e.g. what the lidar sees now) as obstacles too,
    inflated by ``radius``."""
    spec = grid.spec
    r = spec.resolution
    rows = ((points[:, 1] - spec.y_min) // r).astype(np.int64)
    cols = ((points[:, 0] - spec.x_min) // r).astype(np.int64)
    n_rows, n_cols = grid.blocked.shape
    inside = (rows >= 0) & (rows < n_rows) & (cols >= 0) & (cols < n_cols)
    seen = np.zeros_like(grid.blocked)
    seen[rows[inside], cols[inside]] = True
    return OccupancyGrid(spec, grid.blocked | inflate(seen, radius + r / 2, r))


def _centres(spec: GridSpec) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    rows, cols = spec.shape
    r = spec.resolution
    xs = spec.x_min + (np.arange(cols) + 0.5) * r
    ys = spec.y_min + (np.arange(rows) + 0.5) * r
    gx, gy = np.meshgrid(xs, ys)
    return gx, gy


def _in_box(
    xs: npt.NDArray[np.float64], ys: npt.NDArray[np.float64], box: tuple[float, ...]
) -> BoolGrid:
    x0, x1, y0, y1 = box
    return (xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)


@functools.cache
def _hall(
    spec: GridSpec, team: Team
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], BoolGrid]:
    """The cell centres and the cells outside the drivable hall: the same for every map of a
    team, made once (read only)."""
    xs, ys = _centres(spec)
    hall = _in_box(xs, ys, (FIELD_X[0], FIELD_X[1], FIELD_Y[0], FIELD_Y[1]))
    hall |= _in_box(xs, ys, insertion_area(team))
    outside = ~hall
    for array in (xs, ys, outside):
        array.flags.writeable = False
    return xs, ys, outside


def occupied_cells(spec: GridSpec, team: Team, machines: Iterable[Pose2D]) -> BoolGrid:
    """Cells covered by an obstacle: outside the drivable hall, or under a machine."""
    xs, ys, outside = _hall(spec, team)
    occupied = outside.copy()
    hx, hy = MACHINE_DEPTH / 2, MACHINE_WIDTH / 2
    reach = math.hypot(hx, hy)
    for pose in machines:
        # only the cells around the machine can be under it (a cell more on every side)
        (r0, r1), (c0, c1) = (_span(v - reach, v + reach, low, spec.resolution, n)
                              for v, low, n in ((pose.y, spec.y_min, xs.shape[0]),
                                                (pose.x, spec.x_min, xs.shape[1])))  # fmt: skip
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        dx, dy = xs[r0:r1, c0:c1] - pose.x, ys[r0:r1, c0:c1] - pose.y
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        occupied[r0:r1, c0:c1] |= (np.abs(lx) <= hx) & (np.abs(ly) <= hy)
    return occupied


def _span(lo: float, hi: float, origin: float, resolution: float, n: int) -> tuple[int, int]:
    """The cells (first, past the last) whose centres may lie in [lo, hi], one more each side."""
    first = math.floor((lo - origin) / resolution) - 1
    last = math.ceil((hi - origin) / resolution) + 1
    return min(max(first, 0), n), min(max(last, 0), n)


def inflate(occupied: BoolGrid, radius: float, resolution: float) -> BoolGrid:
    """Every cell whose centre lies within ``radius`` of an occupied cell's centre (one OpenCV
    dilation with that disc; the robot loads OpenCV for its camera anyway)."""
    import cv2

    reach = math.floor(radius / resolution)
    offsets = np.arange(-reach, reach + 1)
    disc = offsets[:, None] ** 2 + offsets[None, :] ** 2 <= (radius / resolution) ** 2
    grown = cv2.dilate(occupied.astype(np.uint8), disc.astype(np.uint8))
    return grown.astype(np.bool_)


def known_map(
    team: Team,
    machines: Iterable[Pose2D] = (),
    robot_radius: float = ROBOT_RADIUS,
    clearance: float = CLEARANCE,
    spec: GridSpec | None = None,
) -> OccupancyGrid:
    """The grid of what a robot of ``team`` knows, inflated by its radius and a clearance."""
    spec = spec or GridSpec()
    occupied = occupied_cells(spec, team, machines)
    # Half a cell more: an obstacle's edge may lie anywhere within its outermost cell.
    radius = robot_radius + clearance + spec.resolution / 2
    return OccupancyGrid(spec, inflate(occupied, radius, spec.resolution))
