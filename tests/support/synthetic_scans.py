"""Synthetic sensor data in the robot link's formats: lidar scans of segments and circles,
tag detections of machines, for the low-level skills' tests."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from field_model import MACHINE_DEPTH, MACHINE_WIDTH, Pose2D, to_local, to_world
from robot_agent.skills.scan import LaserScan

Segment = tuple[tuple[float, float], tuple[float, float]]
#: the machines' zones of the f16 field (refbox_emulator/fixtures/f16.yaml)
F16 = {
    "C-BS": 9, "C-DS": 4, "C-RS1": 3, "C-RS2": 22, "C-CS1": 24, "C-CS2": 2,
    "M-BS": 21, "M-DS": 16, "M-RS1": 15, "M-RS2": 10, "M-CS1": 12, "M-CS2": 14,
}  # fmt: skip
BEAMS = 360
ANGLE_MIN = -math.pi
INCREMENT = 2 * math.pi / BEAMS


def machine_segments(pose: Pose2D) -> list[Segment]:
    """The four sides of a machine's footprint in the field frame."""
    hx, hy = MACHINE_DEPTH / 2, MACHINE_WIDTH / 2
    c = [to_world(pose, x, y) for x, y in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))]
    return [(c[i], c[(i + 1) % 4]) for i in range(4)]


def scan_at(
    robot: Pose2D,
    segments: Sequence[Segment] = (),
    circles: Sequence[tuple[float, float, float]] = (),
    noise: float = 0.0,
    seed: int = 0,
    range_max: float = 5.6,
) -> LaserScan:
    """The scan a 360-beam lidar at the robot centre sees (ranges along each beam)."""
    angles = robot.yaw + ANGLE_MIN + INCREMENT * np.arange(BEAMS)
    dx, dy = np.cos(angles), np.sin(angles)
    best = np.full(BEAMS, np.inf)
    for (ax, ay), (bx, by) in segments:
        ex, ey = bx - ax, by - ay
        denom = dx * (-ey) - dy * (-ex)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((ax - robot.x) * (-ey) - (ay - robot.y) * (-ex)) / denom
            u = (dx * (ay - robot.y) - dy * (ax - robot.x)) / denom
        hit = (np.abs(denom) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
        best = np.where(hit & (t < best), t, best)
    for cx, cy, r in circles:
        fx, fy = robot.x - cx, robot.y - cy
        b = fx * dx + fy * dy
        disc = b * b - (fx * fx + fy * fy - r * r)
        with np.errstate(invalid="ignore"):
            t = -b - np.sqrt(disc)
        hit = (disc >= 0) & (t > 0)
        best = np.where(hit & (t < best), t, best)
    if noise:
        best = best + np.random.default_rng(seed).normal(0.0, noise, BEAMS)
    best[best > range_max] = np.inf
    return LaserScan(best, ANGLE_MIN, INCREMENT, 0.05, range_max)


def in_robot_frame(robot: Pose2D, x: float, y: float) -> tuple[float, float]:
    return to_local(robot, x, y)
