"""Machines seen so far, from marker tags (the machine position publisher, section 6.3.6).

Each tag sighting (id and pose in the robot frame, as ``SimSensorFrame.tags`` gives it) is
first filtered: only tags near enough and seen face-on enough are trusted, since the accuracy
of a tag pose drops with distance and viewing angle (section 5.7). A trusted sighting becomes a
machine pose in the field frame (the tag sits at the centre of the input or output face, its
yaw the face's outward normal) and is fused into that machine's estimate by an exponential
decay filter: ``estimate += alpha * (observation - estimate)``, the angle on the circle.

Decisions (the thesis gives no numbers and no form of the filter):

* The decay is per sighting, not per second, so the estimate settles after the same number of
  sightings at any frame rate; ``alpha`` = 0.2 weighs the last ten sightings by about 90 %.
* The viewing cone is the angle between the tag's normal and the ray from the tag to the robot
  (at most 45 degrees), with the tag at most 2.5 m away; the camera's own field of view has
  already limited what it reports.
* The robot pose is the localisation of the sensor frame that carried the tags.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from field_model import Pose2D, Side, machine_of_tag, normalize_angle, tag_pose, zone_of

_TAG_OFFSET = tag_pose(Pose2D(0.0, 0.0, 0.0), side_output=False).x  # face centre to machine


@dataclass(frozen=True, slots=True)
class TagSighting:
    """A tag as the robot's camera reports it: id and pose in the robot frame."""

    tag_id: int
    x: float
    y: float
    yaw: float  # the tag's outward normal


@dataclass(frozen=True, slots=True)
class TagFilter:
    """Which sightings to trust."""

    max_distance: float = 2.5
    max_view_angle: float = math.radians(45.0)

    def accepts(self, tag: TagSighting) -> bool:
        distance = math.hypot(tag.x, tag.y)
        if distance > self.max_distance or distance < 1e-6:
            return False
        # Angle between the tag's normal and the ray from the tag back to the robot.
        to_robot = math.atan2(-tag.y, -tag.x)
        return abs(normalize_angle(to_robot - tag.yaw)) <= self.max_view_angle


@dataclass(frozen=True, slots=True)
class MachineEstimate:
    """A machine's fused pose (field frame, yaw = outward normal of the input face)."""

    name: str
    pose: Pose2D
    sightings: int
    last_seen: float
    last_side: Side


def machine_pose_from_tag(robot: Pose2D, tag: TagSighting, side: Side) -> Pose2D:
    """The machine pose a tag sighting implies, given the robot's pose."""
    c, s = math.cos(robot.yaw), math.sin(robot.yaw)
    tx = robot.x + c * tag.x - s * tag.y
    ty = robot.y + s * tag.x + c * tag.y
    normal = normalize_angle(robot.yaw + tag.yaw)
    x = tx - _TAG_OFFSET * math.cos(normal)
    y = ty - _TAG_OFFSET * math.sin(normal)
    yaw = normal if side is Side.INPUT else normalize_angle(normal - math.pi)
    return Pose2D(x, y, yaw)


class MachineMap:
    """The machines the robot has seen, fused from filtered tag sightings."""

    def __init__(self, alpha: float = 0.2, tag_filter: TagFilter | None = None) -> None:
        if not 0.0 < alpha <= 1.0:
            raise ValueError("alpha must be in (0, 1]")
        self.alpha = alpha
        self.filter = tag_filter or TagFilter()
        self._machines: dict[str, MachineEstimate] = {}
        self._zones: dict[str, int] = {}  # believed zones of machines without a pose

    def observe(self, robot: Pose2D, tags: Iterable[TagSighting], now: float) -> list[str]:
        """Fuse one frame's sightings; the names of the machines updated."""
        updated = []
        for tag in tags:
            known = machine_of_tag(tag.tag_id)
            if known is None or not self.filter.accepts(tag):
                continue
            name, side = known
            seen = machine_pose_from_tag(robot, tag, side)
            old = self._machines.get(name)
            if old is None or old.sightings == 0:  # first sighting (a belief is replaced)
                fused = seen
                count = 1
            else:
                a = self.alpha
                p = old.pose
                fused = Pose2D(
                    p.x + a * (seen.x - p.x),
                    p.y + a * (seen.y - p.y),
                    normalize_angle(p.yaw + a * normalize_angle(seen.yaw - p.yaw)),
                )
                count = old.sightings + 1
            self._machines[name] = MachineEstimate(name, fused, count, now, side)
            updated.append(name)
        return updated

    def believe(self, name: str, pose: Pose2D) -> bool:
        """Where the team believes a machine is (the teamserver's TeamFieldBelief), for a
        machine this robot has not seen itself: it gets way-points and is an obstacle, but
        counts as seen nowhere (no sightings, never in view). True if it was taken."""
        old = self._machines.get(name)
        if old is not None and old.sightings > 0:
            return False
        self._machines[name] = MachineEstimate(name, pose, 0, -math.inf, Side.INPUT)
        return True

    def believe_zone(self, name: str, zone: int) -> None:
        """The zone the team believes a machine in (TeamFieldBelief), where the robot can look
        for a machine whose pose nobody measured yet."""
        self._zones[name] = zone

    def believed_zone(self, name: str) -> int | None:
        """Where to look for a machine: the zone of its pose if known, else its believed zone."""
        return self.zone_of(name) if name in self._machines else self._zones.get(name)

    def get(self, name: str) -> MachineEstimate | None:
        return self._machines.get(name)

    def pose(self, name: str) -> Pose2D | None:
        est = self._machines.get(name)
        return None if est is None else est.pose

    @property
    def machines(self) -> dict[str, MachineEstimate]:
        return dict(self._machines)

    def zone_of(self, name: str) -> int | None:
        """The zone of a seen machine's centre (section 6.3.8)."""
        pose = self.pose(name)
        return None if pose is None else zone_of(pose.x, pose.y)

    def in_zone(self, zone: int) -> list[str]:
        """Seen machines whose centre lies in a zone, most sighted first (not mere beliefs)."""
        found = [
            e
            for e in self._machines.values()
            if e.sightings > 0 and zone_of(e.pose.x, e.pose.y) == zone
        ]
        return [e.name for e in sorted(found, key=lambda e: (-e.sightings, e.name))]

    def seen_since(self, name: str, since: float) -> bool:
        """True if a tag of the machine was trusted at or after ``since``."""
        est = self._machines.get(name)
        return est is not None and est.last_seen >= since
