"""A machine on the field and the robot poses and camera sightings of its tags that the robot
agent's skill tests feed the machine map (exact, or with seeded noise)."""

from __future__ import annotations

import math

import numpy as np

from field_model import Pose2D, Side, normalize_angle, tag_ids, tag_pose, to_local
from robot_agent.skills.machine_map import TagSighting

MACHINE = Pose2D(3.0, 2.25, 0.6)  # in Z6


def sighting(robot: Pose2D, machine: str, pose: Pose2D, side: Side, noise: float = 0.0,
             rng: np.random.Generator | None = None) -> TagSighting:  # fmt: skip
    """The tag of a machine side as the robot's camera reports it."""
    tag = tag_pose(pose, side_output=side is Side.OUTPUT)
    x, y = to_local(robot, tag.x, tag.y)
    yaw = normalize_angle(tag.yaw - robot.yaw)
    if noise and rng is not None:
        x, y, yaw = x + rng.normal(0, noise), y + rng.normal(0, noise), yaw + rng.normal(0, noise)
    tag_id = tag_ids(machine)[0 if side is Side.INPUT else 1]
    return TagSighting(tag_id, x, y, yaw)


def facing(pose: Pose2D, side: Side, distance: float, bearing: float = 0.0) -> Pose2D:
    """A robot ``distance`` in front of a side, off the normal by ``bearing``, looking at it."""
    tag = tag_pose(pose, side_output=side is Side.OUTPUT)
    a = tag.yaw + bearing
    x, y = tag.x + distance * math.cos(a), tag.y + distance * math.sin(a)
    return Pose2D(x, y, math.atan2(tag.y - y, tag.x - x))
