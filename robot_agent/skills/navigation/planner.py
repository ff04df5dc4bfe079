"""Global path planning: A* over the occupancy grid, then the path pulled straight.

8-connected A* with the octile distance as heuristic finds the shortest grid path between the
free cells of start and goal; line-of-sight shortcuts (``segment_free``) then drop every
way-point a straight drive can skip, so the robot gets a few corners instead of a staircase.

A start inside the inflated obstacles (a robot just aligned at a machine stands closer to it
than the inflation) starts from the nearest free cell; a goal inside them (a zone's centre
under a machine) ends at the nearest free cell within ``goal_snap``.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from robot_agent.skills.navigation.grid import OccupancyGrid
from robot_agent.skills.navigation.reach import reachable

START_SNAP = 0.6  # m
GOAL_SNAP = 1.0  # m
_SQRT2 = math.sqrt(2.0)
_MOVES = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0)] + [
    (di, dj, _SQRT2) for di in (-1, 1) for dj in (-1, 1)
]

Point = tuple[float, float]


class NoPath(Exception):
    """No path between start and goal on the known map (the reason is the message)."""


def _astar(grid: OccupancyGrid, start: tuple[int, int], goal: tuple[int, int]) -> list[int]:
    """Flat cell indices from start to goal, or [] if the goal cannot be reached.

    Plain Python lists on a grid padded with one blocked cell all round (no bounds checks, no
    numpy scalars in the inner loop): a padded index orders cells as the flat index does, so
    the heap pops them, ties included, in the same order and the path is the same."""
    rows, cols = grid.blocked.shape
    width = cols + 2
    padded = np.zeros((rows + 2, width), dtype=np.bool_)
    padded[1:-1, 1:-1] = ~grid.blocked
    free: list[bool] = padded.ravel().tolist()
    s = (start[0] + 1) * width + start[1] + 1
    g = (goal[0] + 1) * width + goal[1] + 1
    gr, gc = goal[0] + 1, goal[1] + 1
    size = (rows + 2) * width
    cost = [math.inf] * size
    parent = [-1] * size
    closed = bytearray(size)
    # (index step, row step, column step, cost, and for a diagonal the two cells beside it)
    moves = [
        (di * width + dj, di, dj, step, dj if di and dj else 0, di * width)
        for di, dj, step in _MOVES
    ]
    cost[s] = 0.0
    heap: list[tuple[float, float, int]] = [(0.0, 0.0, s)]
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        _, c, u = pop(heap)
        if closed[u]:
            continue
        if u == g:
            break
        closed[u] = 1
        ur, uc = divmod(u, width)
        for dv, di, dj, step, beside, above in moves:
            v = u + dv
            if not free[v] or closed[v]:
                continue
            if beside and not (free[u + beside] and free[u + above]):
                continue  # no cutting a blocked corner
            nc = c + step
            if nc < cost[v]:
                cost[v] = nc
                parent[v] = u
                dr, dc = abs(ur + di - gr), abs(uc + dj - gc)
                h = (dr + dc) + (_SQRT2 - 2.0) * min(dr, dc)
                push(heap, (nc + h, nc, v))
    if not math.isfinite(cost[g]):
        return []
    path = [g]
    while path[-1] != s:
        path.append(parent[path[-1]])
    path.reverse()
    return [(v // width - 1) * cols + v % width - 1 for v in path]


def _shortcut(grid: OccupancyGrid, points: list[Point]) -> list[Point]:
    """Drop every way-point that a straight, free segment can skip."""
    out = [points[0]]
    i = 0
    while i < len(points) - 1:
        j = len(points) - 1
        while j > i + 1 and not grid.segment_free(points[i], points[j]):
            j -= 1
        out.append(points[j])
        i = j
    return out


def plan_path(
    grid: OccupancyGrid,
    start: Point,
    goal: Point,
    start_snap: float = START_SNAP,
    goal_snap: float = GOAL_SNAP,
) -> list[Point]:
    """Way-points from ``start`` to (near) ``goal`` through free space; raises ``NoPath``."""
    begin = grid.nearest_free(start[0], start[1], start_snap)
    if begin is None:
        raise NoPath(f"the robot at ({start[0]:.2f}, {start[1]:.2f}) is boxed in")
    end = grid.nearest_free(goal[0], goal[1], goal_snap)
    if end is None:
        raise NoPath(f"the goal ({goal[0]:.2f}, {goal[1]:.2f}) is not reachable (blocked)")
    first, last = grid.cell(*begin), grid.cell(*end)
    # what A* would find after searching every cell it can reach, in a millisecond
    cells = _astar(grid, first, last) if reachable(grid.labels, first, last) else []
    if not cells:
        raise NoPath(f"no way to ({goal[0]:.2f}, {goal[1]:.2f}) on the known map")
    cols = grid.blocked.shape[1]
    points = [begin] + [grid.center(*divmod(c, cols)) for c in cells[1:-1]] + [end]
    path = _shortcut(grid, points)
    if begin != start:
        path.insert(0, start)
    return path
