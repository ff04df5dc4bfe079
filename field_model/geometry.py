"""Planar poses and the field's mirror symmetry (reflection at the y-axis)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Pose2D:
    """A pose in the field frame: metres and radians (yaw counter-clockwise from +x)."""

    x: float
    y: float
    yaw: float = 0.0


def normalize_angle(angle: float) -> float:
    """The angle in (-pi, pi]."""
    a = math.fmod(angle + math.pi, 2 * math.pi)
    if a <= 0:
        a += 2 * math.pi
    return a - math.pi


def mirror_pose(pose: Pose2D) -> Pose2D:
    """The counterpart pose in the other half: x -> -x, yaw -> pi - yaw."""
    return Pose2D(-pose.x, pose.y, normalize_angle(math.pi - pose.yaw))
