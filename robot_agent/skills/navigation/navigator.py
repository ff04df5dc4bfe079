"""Way-point navigation as a skill: follow a global plan with local obstacle avoidance.

Fed the robot's pose (localisation, field frame) and its latest scan, ``WaypointNavigation``
plans a path on the known map, pursues a carrot point ``lookahead`` metres ahead on it, lets
``avoid`` make that motion safe, turns the robot towards where it goes (so that its camera sees
the machines on the way) and, near the goal, to the goal's heading. It re-plans periodically
(the map grows as machines are seen) and when it makes no progress, then with what the lidar
sees as obstacles too (a machine whose tags it never saw, robots in its way); it fails when
there is no path or when it stays stuck, and it succeeds within the goal tolerances.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from field_model import Pose2D, normalize_angle
from robot_agent.executive import SkillState
from robot_agent.skills.motion import Velocity
from robot_agent.skills.navigation.avoidance import AvoidanceParams, avoid
from robot_agent.skills.navigation.grid import OccupancyGrid, with_obstacles
from robot_agent.skills.navigation.planner import NoPath, Point, plan_path
from robot_agent.skills.scan import LaserScan
from robot_agent.skills.waypoints import NavigationGoal


@dataclass(frozen=True, slots=True)
class NavigationParams:
    max_speed: float = 0.8  # m/s
    max_omega: float = 1.5  # rad/s
    heading_gain: float = 2.0  # 1/s
    approach_gain: float = 1.2  # 1/s: speed per metre left near the goal
    lookahead: float = 0.6  # m
    goal_tolerance: float = 0.05  # m
    yaw_tolerance: float = math.radians(3.0)
    face_goal_within: float = 0.8  # m: turn to the goal's heading this close to it
    replan_period: float = 3.0  # s
    stuck_time: float = 5.0  # s without ``stuck_progress`` m of progress: re-plan...
    stuck_progress: float = 0.1
    give_up_after: int = 3  # ...and after this many stuck re-plans in a row, fail
    seen_obstacle_range: float = 2.0  # m: what the lidar sees this near blocks a stuck re-plan


class WaypointNavigation:
    """One way-point movement."""

    def __init__(
        self,
        goal: NavigationGoal,
        known_map: Callable[[], OccupancyGrid],
        params: NavigationParams | None = None,
        avoidance: AvoidanceParams | None = None,
    ) -> None:
        self.goal = goal
        self._map = known_map
        self.params = params or NavigationParams()
        self.avoidance = avoidance or AvoidanceParams()
        self.path: list[Point] = []
        self._planned_at = -math.inf
        self._progress_at = 0.0
        self._best = math.inf
        self._stuck = 0

    def _plan(self, pose: Pose2D, now: float, scan: LaserScan | None = None) -> str | None:
        """Plan on the known map; with a scan, what the lidar sees now blocks too (the way
        out when stuck behind an obstacle the map does not know, or in traffic)."""
        grid = self._map()
        if scan is not None:
            pts = scan.points()
            pts = pts[np.hypot(pts[:, 0], pts[:, 1]) < self.params.seen_obstacle_range]
            c, s = math.cos(pose.yaw), math.sin(pose.yaw)
            world = np.stack(
                [pose.x + c * pts[:, 0] - s * pts[:, 1], pose.y + s * pts[:, 0] + c * pts[:, 1]],
                axis=1,
            )
            grid = with_obstacles(grid, world, self.avoidance.robot_radius + 0.05)
        try:
            self.path = plan_path(grid, (pose.x, pose.y), (self.goal.x, self.goal.y))
        except NoPath as exc:
            if scan is not None:  # what blocks now may move away: keep the old path
                return None
            return str(exc)
        self._planned_at = now
        return None

    def step(self, pose: Pose2D, scan: LaserScan | None, now: float) -> tuple[Velocity, SkillState]:
        p = self.params
        if not self.path or now - self._planned_at >= p.replan_period:
            failed = self._plan(pose, now)
            if failed is not None:
                return Velocity.zero(), SkillState.fail(failed)
            if self._best == math.inf:
                self._progress_at = now
            self._best = math.inf if self._best == math.inf else self._project(pose)[2]
        end = self.path[-1]
        left = math.hypot(end[0] - pose.x, end[1] - pose.y)
        yaw_error = 0.0 if self.goal.yaw is None else normalize_angle(self.goal.yaw - pose.yaw)
        if left <= p.goal_tolerance and abs(yaw_error) <= p.yaw_tolerance:
            return Velocity.zero(), SkillState.success()
        i, t, along = self._project(pose)
        # Progress watch: the path left must shrink now and then (a re-plan starts afresh).
        if along < self._best - p.stuck_progress:
            self._best, self._progress_at, self._stuck = along, now, 0
        elif now - self._progress_at >= p.stuck_time:
            self._stuck += 1
            if self._stuck >= p.give_up_after:
                return Velocity.zero(), SkillState.fail(f"blocked {left:.2f} m before the goal")
            self._progress_at = now
            failed = self._plan(pose, now, scan)
            if failed is not None:
                return Velocity.zero(), SkillState.fail(failed)
            i, t, along = self._project(pose)
            self._best = along
        carrot = self._carrot(pose, i, t)
        # Wanted translation in the field frame, then in the robot frame.
        gx, gy = carrot[0] - pose.x, carrot[1] - pose.y
        dist = math.hypot(gx, gy)
        speed = min(p.max_speed, p.approach_gain * left)
        fx, fy = (gx / dist * speed, gy / dist * speed) if dist > 1e-9 else (0.0, 0.0)
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        vx, vy = avoid((c * fx + s * fy, -s * fx + c * fy), scan, self.avoidance)
        if left < p.face_goal_within and self.goal.yaw is not None:
            heading = self.goal.yaw
        elif dist > 0.2:
            heading = math.atan2(gy, gx)
        else:
            heading = pose.yaw
        turn = normalize_angle(heading - pose.yaw)
        omega = max(-p.max_omega, min(p.max_omega, p.heading_gain * turn))
        return Velocity(vx, vy, omega), SkillState.running()

    def _project(self, pose: Pose2D) -> tuple[int, float, float]:
        """The path segment nearest to the robot, the parameter of its projection on it, and
        the length of path left from there."""
        path = self.path
        best_i, best_t, best_d = 0, 0.0, math.inf
        for i in range(len(path) - 1):
            ax, ay = path[i]
            bx, by = path[i + 1]
            ex, ey = bx - ax, by - ay
            length2 = ex * ex + ey * ey
            t = 0.0 if length2 < 1e-12 else ((pose.x - ax) * ex + (pose.y - ay) * ey) / length2
            t = min(max(t, 0.0), 1.0)
            d = math.hypot(ax + t * ex - pose.x, ay + t * ey - pose.y)
            if d < best_d:
                best_i, best_t, best_d = i, t, d
        if len(path) < 2:
            return 0, 1.0, math.hypot(path[-1][0] - pose.x, path[-1][1] - pose.y)
        left = (1.0 - best_t) * math.dist(path[best_i], path[best_i + 1])
        left += sum(math.dist(path[j], path[j + 1]) for j in range(best_i + 1, len(path) - 1))
        return best_i, best_t, left + best_d

    def _carrot(self, pose: Pose2D, i: int, t: float) -> Point:
        """The point ``lookahead`` ahead along the path from the robot's projection on it."""
        path = self.path
        if len(path) < 2:
            return path[-1]
        remaining = self.params.lookahead
        ax, ay = path[i]
        bx, by = path[i + 1]
        x, y = ax + t * (bx - ax), ay + t * (by - ay)
        for j in range(i + 1, len(path)):
            nx, ny = path[j]
            seg = math.hypot(nx - x, ny - y)
            if seg >= remaining:
                return x + (nx - x) * remaining / seg, y + (ny - y) * remaining / seg
            remaining -= seg
            x, y = nx, ny
        return path[-1]
