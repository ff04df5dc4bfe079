"""Local obstacle avoidance on the lidar: turn the wanted velocity into a safe one.

The law, applied to every scan:

1. Repulsion: each reflection ahead of the wanted motion (positive component along it) and
   nearer than ``influence`` pushes away from itself, stronger the nearer it is.
2. Swerve: the reflections also push sideways, perpendicular to the wanted motion, away from
   them when they lie clearly to one side and to the right otherwise, so that two robots
   meeting head-on both swerve to their right and pass each other (a traffic rule that makes
   the law symmetric between robots of either team).
3. Personal space: a reflection closer than ``personal`` to the robot's surface pushes away
   from whichever side it is, so that swerving does not slide the robot into what it passes.
4. Brake: along the resulting direction, the speed falls linearly from full at ``slow`` to
   zero at ``stop`` metres of free corridor (as wide as the robot plus a clearance), so that
   whatever the field looks like the robot does not drive into what its lidar sees.

Everything is in the robot frame (x forward, y left); the heading is controlled separately.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot_agent.skills.navigation.grid import ROBOT_RADIUS
from robot_agent.skills.scan import LaserScan


@dataclass(frozen=True, slots=True)
class AvoidanceParams:
    robot_radius: float = ROBOT_RADIUS
    corridor_margin: float = 0.02  # the braking corridor: the robot's width plus this
    influence: float = 1.2  # m from the robot centre: nearer reflections repel
    repulsion: float = 1.2  # weight of the push away at the robot's surface
    keep_right: float = 1.0  # weight of the sideways push, relative to the repulsion
    right_bias: float = 0.15  # pass on the left only if the push leans this far left
    personal: float = 0.12  # m beyond the robot's surface that nothing may come, from any side
    detour_speed: float = 0.3  # fraction of the speed left when moving against the wanted way
    stop: float = 0.04  # m of free corridor at which the robot stands
    slow: float = 1.2  # m of free corridor from which it drives at full speed


def free_corridor(points: np.ndarray, direction: tuple[float, float], half_width: float) -> float:
    """How far a disc of radius ``half_width`` at the origin can travel along a unit direction
    before it touches a reflection: +inf if nothing is in its way."""
    ux, uy = direction
    along = points[:, 0] * ux + points[:, 1] * uy
    across = -points[:, 0] * uy + points[:, 1] * ux
    inside = (along > 0) & (np.abs(across) < half_width)
    if not inside.any():
        return math.inf
    a = across[inside]
    return float(np.min(along[inside] - np.sqrt(np.maximum(half_width**2 - a * a, 0.0))))


def avoid(
    wanted: tuple[float, float], scan: LaserScan | None, params: AvoidanceParams | None = None
) -> tuple[float, float]:
    """A safe translation velocity (robot frame) near the wanted one."""
    p = params or AvoidanceParams()
    vx, vy = wanted
    speed = math.hypot(vx, vy)
    if speed < 1e-9 or scan is None:
        return (0.0, 0.0) if speed < 1e-9 else wanted
    ux, uy = vx / speed, vy / speed
    pts = scan.points()
    if pts.shape[0] == 0:
        return wanted
    d = np.hypot(pts[:, 0], pts[:, 1])
    ahead = (pts[:, 0] * ux + pts[:, 1] * uy) > 0
    near = ahead & (d < p.influence) & (d > 1e-6)
    dx, dy = ux, uy
    if near.any():
        body = p.robot_radius
        closeness = np.clip((p.influence - d[near]) / (p.influence - body), 0.0, 1.0)
        w = closeness**2
        # The mean direction away from the near reflections (weighted by closeness), as
        # strong as the nearest one: a wall of many reflections pushes no harder than a post
        # of one, and walls on both sides of a passage cancel out.
        mx = float(np.sum(w * -(pts[near, 0] / d[near])) / np.sum(w))
        my = float(np.sum(w * -(pts[near, 1] / d[near])) / np.sum(w))
        strength = float(w.max())
        dx += p.repulsion * strength * mx
        dy += p.repulsion * strength * my
        # The swerve, perpendicular to the wanted motion and as strong as the obstacles stand
        # against it: away from them when they lie clearly to one side, else to the right
        # (the tie-breaking traffic rule).
        opposing = max(0.0, -(mx * ux + my * uy))
        lateral = -mx * uy + my * ux
        side = 1.0 if lateral > p.right_bias * math.hypot(mx, my) else -1.0  # +1: left
        dx += p.keep_right * strength * opposing * side * -uy
        dy += p.keep_right * strength * opposing * side * ux
    # Personal space: whatever comes closer than ``personal`` to the robot's surface pushes
    # away from any side, so that no swerve slides the robot into what it passes.
    close = d < p.robot_radius + p.personal
    if close.any():
        k = (p.robot_radius + p.personal - d[close]) / p.personal
        dx -= float(np.sum(k * pts[close, 0] / d[close]))
        dy -= float(np.sum(k * pts[close, 1] / d[close]))
    norm = math.hypot(dx, dy)
    if norm < 1e-9:
        return 0.0, 0.0
    dx, dy = dx / norm, dy / norm
    free = free_corridor(pts, (dx, dy), p.robot_radius + p.corridor_margin)
    scale = min(max((free - p.stop) / (p.slow - p.stop), 0.0), 1.0)
    # Slower the further the motion turns from the wanted one (a swerve is no sprint).
    scale *= max(dx * ux + dy * uy, p.detour_speed)
    return dx * speed * scale, dy * speed * scale
