"""Named way-points: from the field model (zones, the team's start spots) and from the
machines seen so far (a way-point in front of each side, at the safe distance).

A robot moves between abstract way-points (section 6.4.1); a machine's way-points become
valid as soon as it was seen, as the thesis's machine position publisher makes its derived
transformations valid (section 6.3.6). Names: ``Z10``; ``C-CS1-input`` / ``C-CS1-output``;
``C-START1`` .. ``C-START3`` (``M-`` for magenta).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from field_model import Pose2D, Side, Team, normalize_angle, start_positions, tag_pose
from field_model import zone_center as field_zone_center
from robot_agent.skills.machine_map import MachineMap
from robot_agent.skills.zones import zone_of_point
from robot_agent.vocabulary import parse_machine_waypoint, parse_zone_waypoint

SAFE_DISTANCE = 0.55  # face to robot centre; equals AlignmentGains.safe_distance
ZONE_REACH = 0.9
"""m: a move to a zone's way-point (its centre) ends this near it once a machine was seen in
the zone: the centre is where that machine stands (a robot drove 60 s for a zone centre next
to the machine it was sent to find)."""


@dataclass(frozen=True, slots=True)
class NavigationGoal:
    """Where a way-point is: a position and, if it matters, the heading to arrive with."""

    x: float
    y: float
    yaw: float | None = None


class WaypointTable:
    """Resolves way-point names against the field model and the machine map."""

    def __init__(
        self, team: Team, machines: MachineMap, safe_distance: float = SAFE_DISTANCE
    ) -> None:
        self.team = team
        self.machines = machines
        self.safe_distance = safe_distance
        self._defined: dict[str, NavigationGoal] = {}

    def define(self, name: str, goal: NavigationGoal) -> None:
        """Add a way-point of one's own (a parking spot, a goal of a test or benchmark)."""
        self._defined[name] = goal

    def resolve(self, name: str) -> NavigationGoal | None:
        """The goal of a way-point, or None if it does not exist (yet)."""
        if name in self._defined:
            return self._defined[name]
        zone = parse_zone_waypoint(name)
        if zone is not None:
            x, y = field_zone_center(zone)
            return NavigationGoal(x, y)
        parsed = parse_machine_waypoint(name)
        if parsed is not None:
            machine, side = parsed
            pose = self.machines.pose(machine)
            if pose is None:
                return None
            face = tag_pose(pose, side_output=side is Side.OUTPUT)
            d = self.safe_distance
            return NavigationGoal(
                face.x + d * math.cos(face.yaw),
                face.y + d * math.sin(face.yaw),
                normalize_angle(face.yaw + math.pi),  # facing the machine
            )
        prefix = f"{self.team.prefix}-START"
        if name.startswith(prefix) and name[len(prefix) :] in ("1", "2", "3"):
            spot = start_positions(self.team)[int(name[len(prefix) :]) - 1]
            return NavigationGoal(spot.x, spot.y, spot.yaw)
        return None

    def exists(self, name: str) -> bool:
        """Section 6.3.7: is the way-point known?"""
        return self.resolve(name) is not None

    def zone_of(self, name: str) -> int | None:
        """Section 6.3.8: the zone of a way-point. For a machine's way-point it is the zone
        of the machine itself (what gets reported), not of the spot in front of it."""
        parsed = parse_machine_waypoint(name)
        if parsed is not None:
            return self.machines.zone_of(parsed[0])
        goal = self.resolve(name)
        return None if goal is None else zone_of_point(goal.x, goal.y)

    def pose_of(self, name: str) -> Pose2D | None:
        goal = self.resolve(name)
        return None if goal is None else Pose2D(goal.x, goal.y, goal.yaw or 0.0)
