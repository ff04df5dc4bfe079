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
    """Flat cell indices from start to goal, or [] if the goal cannot be reached."""
    blocked = grid.blocked
    rows, cols = blocked.shape
    free = ~blocked.ravel()
    s = start[0] * cols + start[1]
    g = goal[0] * cols + goal[1]
    gr, gc = goal
    cost = np.full(rows * cols, np.inf)
    parent = np.full(rows * cols, -1, dtype=np.int64)
    closed = np.zeros(rows * cols, dtype=np.bool_)
    cost[s] = 0.0
    heap: list[tuple[float, float, int]] = [(0.0, 0.0, s)]
    while heap:
        _, c, u = heapq.heappop(heap)
        if closed[u]:
            continue
        if u == g:
            break
        closed[u] = True
        ur, uc = divmod(u, cols)
        for di, dj, step in _MOVES:
            vr, vc = ur + di, uc + dj
            if not (0 <= vr < rows and 0 <= vc < cols):
                continue
            v = vr * cols + vc
            if not free[v] or closed[v]:
                continue
            if di and dj and not (free[ur * cols + vc] and free[vr * cols + uc]):
                continue  # no cutting a blocked corner
            nc = c + step
            if nc < cost[v]:
                cost[v] = nc
                parent[v] = u
                dr, dc = abs(vr - gr), abs(vc - gc)
                h = (dr + dc) + (_SQRT2 - 2.0) * min(dr, dc)
                heapq.heappush(heap, (nc + h, nc, v))
    if not math.isfinite(cost[g]):
        return []
    path = [g]
    while path[-1] != s:
        path.append(int(parent[path[-1]]))
    path.reverse()
    return path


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
    cells = _astar(grid, grid.cell(*begin), grid.cell(*end))
    if not cells:
        raise NoPath(f"no way to ({goal[0]:.2f}, {goal[1]:.2f}) on the known map")
    cols = grid.blocked.shape[1]
    points = [begin] + [grid.center(*divmod(c, cols)) for c in cells[1:-1]] + [end]
    path = _shortcut(grid, points)
    if begin != start:
        path.insert(0, start)
    return path
