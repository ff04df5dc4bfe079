"""The planner made fast keeps its answers: the list-based A* against the plain one it replaced
(same cells, ties included), the reachability check against a search that finds no path, and
the known map (machines stamped in windows, inflation by one dilation) against the plain
full-grid construction."""

from __future__ import annotations

import heapq
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from field_model import FIELD_X, FIELD_Y, MACHINE_DEPTH, MACHINE_WIDTH, Pose2D, Team, insertion_area
from robot_agent.skills.navigation.grid import (
    GridSpec,
    OccupancyGrid,
    inflate,
    known_map,
    occupied_cells,
)
from robot_agent.skills.navigation.planner import _MOVES, NoPath, _astar, plan_path
from robot_agent.skills.navigation.reach import reachable

SMALL = GridSpec(x_min=0.0, y_min=0.0, x_max=1.2, y_max=0.9, resolution=0.05)  # 18 x 24


def reference_astar(
    blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
) -> list[int]:
    """The planner's A* as first written (numpy arrays, bounds checks): the behaviour to keep."""
    rows, cols = blocked.shape
    free = ~blocked.ravel()
    s, g = start[0] * cols + start[1], goal[0] * cols + goal[1]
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
                continue
            nc = c + step
            if nc < cost[v]:
                cost[v] = nc
                parent[v] = u
                dr, dc = abs(vr - goal[0]), abs(vc - goal[1])
                h = (dr + dc) + (math.sqrt(2.0) - 2.0) * min(dr, dc)
                heapq.heappush(heap, (nc + h, nc, v))
    if not math.isfinite(cost[g]):
        return []
    path = [g]
    while path[-1] != s:
        path.append(int(parent[path[-1]]))
    return path[::-1]


cells = st.tuples(st.integers(0, SMALL.shape[0] - 1), st.integers(0, SMALL.shape[1] - 1))


@settings(max_examples=300, deadline=None)
@given(
    st.integers(0, 2**32 - 1), st.floats(0.0, 0.6), cells, cells,
)  # fmt: skip
def test_search_and_reachability_match_the_plain_search(
    seed: int, density: float, start: tuple[int, int], goal: tuple[int, int]
) -> None:
    blocked = np.random.default_rng(seed).random(SMALL.shape) < density  # border cells too
    grid = OccupancyGrid(SMALL, blocked)
    expected = reference_astar(blocked, start, goal)
    assert _astar(grid, start, goal) == expected
    if not blocked[start]:
        assert reachable(grid.labels, start, goal) == bool(expected)


def test_on_the_field_the_paths_are_those_of_the_plain_search() -> None:
    rng = np.random.default_rng(7)
    for k in range(4):
        machines = [
            Pose2D(rng.uniform(-6, 6), rng.uniform(0.5, 7.5), rng.uniform(-3, 3)) for _ in range(8)
        ]
        grid = known_map(Team(k % 2), machines)
        free = np.argwhere(~grid.blocked)
        for _ in range(5):
            a, b = (tuple(int(x) for x in free[rng.integers(len(free))]) for _ in range(2))
            assert _astar(grid, a, b) == reference_astar(grid.blocked, a, b)


def test_a_goal_walled_off_fails_as_an_exhausted_search_does() -> None:
    blocked = np.zeros(SMALL.shape, dtype=np.bool_)
    blocked[:, 12] = True  # a wall from top to bottom
    grid = OccupancyGrid(SMALL, blocked)
    assert not reachable(grid.labels, (5, 2), (5, 20))
    try:
        plan_path(grid, (0.1, 0.3), (1.1, 0.3))
    except NoPath as exc:
        assert "no way to (1.10, 0.30) on the known map" in str(exc)
    else:
        raise AssertionError("a path through a wall")


def reference_occupied(spec: GridSpec, team: Team, machines: list[Pose2D]) -> np.ndarray:
    """Every cell against every machine, as first written."""
    rows, cols = spec.shape
    r = spec.resolution
    xs, ys = np.meshgrid(
        spec.x_min + (np.arange(cols) + 0.5) * r, spec.y_min + (np.arange(rows) + 0.5) * r
    )

    def box(b: tuple[float, ...]) -> np.ndarray:
        return (xs >= b[0]) & (xs <= b[1]) & (ys >= b[2]) & (ys <= b[3])

    occupied = ~(box((FIELD_X[0], FIELD_X[1], FIELD_Y[0], FIELD_Y[1])) | box(insertion_area(team)))
    for p in machines:
        c, s = math.cos(p.yaw), math.sin(p.yaw)
        dx, dy = xs - p.x, ys - p.y
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        occupied |= (np.abs(lx) <= MACHINE_DEPTH / 2) & (np.abs(ly) <= MACHINE_WIDTH / 2)
    return occupied


def reference_inflate(occupied: np.ndarray, radius: float, resolution: float) -> np.ndarray:
    """One shifted OR per offset of the disc, as first written."""
    reach = math.floor(radius / resolution)
    out = occupied.copy()
    rows, cols = occupied.shape
    for di in range(-reach, reach + 1):
        for dj in range(-reach, reach + 1):
            if di * di + dj * dj > (radius / resolution) ** 2:
                continue
            src = occupied[max(-di, 0) : rows - max(di, 0), max(-dj, 0) : cols - max(dj, 0)]
            out[max(di, 0) : rows - max(-di, 0), max(dj, 0) : cols - max(-dj, 0)] |= src
    return out


poses = st.builds(Pose2D, st.floats(-8.0, 8.0), st.floats(-2.0, 9.0), st.floats(-math.pi, math.pi))


@settings(max_examples=100, deadline=None)
@given(st.lists(poses, max_size=14), st.sampled_from([Team.CYAN, Team.MAGENTA]))
def test_the_known_map_is_the_plain_construction(machines: list[Pose2D], team: Team) -> None:
    spec = GridSpec()
    occupied = occupied_cells(spec, team, machines)
    assert (occupied == reference_occupied(spec, team, machines)).all()
    for radius in (0.05, 0.2, 0.355, 0.41):
        assert (inflate(occupied, radius, 0.05) == reference_inflate(occupied, radius, 0.05)).all()
