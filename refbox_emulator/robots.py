"""Robots (rules-2016.md section 6): beacons, lost/removed timeouts and maintenance.

Identity is (jersey number, team name); there is no limit of robots per team. Last-seen times
use the clock (``now``); maintenance is timed on the continuous game time, which is frozen
while the game is paused.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from field_model import Pose2D, RulesProfile, Team
from refbox_emulator import constants as c


class RobotState(enum.IntEnum):
    """Values equal ``llsf_msgs.RobotState``."""

    ACTIVE = 1
    MAINTENANCE = 2
    DISQUALIFIED = 3


@dataclass(frozen=True, slots=True)
class Beacon:
    """The fields of a robot's BeaconSignal the refbox uses."""

    number: int
    team_name: str
    peer_name: str
    team: Team | None
    time: float
    pose: Pose2D | None = None
    host: str = ""


@dataclass(slots=True)
class Robot:
    """One robot as the refbox knows it."""

    number: int
    team_name: str
    name: str
    team: Team | None
    host: str
    last_seen: float
    pose: Pose2D | None = None
    state: RobotState = RobotState.ACTIVE
    maintenance_cycles: int = 0
    maintenance_start: float | None = None
    """Continuous game time of the latest maintenance start."""
    lost: bool = False
    warned_maintenance: bool = False

    def maintenance_remaining(self, continuous_time: float) -> float:
        """Seconds of the allowed maintenance time left (0 when not in maintenance)."""
        if self.state is not RobotState.MAINTENANCE or self.maintenance_start is None:
            return 0.0
        return max(0.0, c.MAINTENANCE_TIME - (continuous_time - self.maintenance_start))


@dataclass(slots=True)
class RobotNotices:
    """What the robot rules want announced: attention texts (team or None) and whether a
    robot was seen for the first time (which starts a VersionInfo burst)."""

    attentions: list[tuple[Team | None, str]] = field(default_factory=list)
    new_robot: bool = False


class RobotRegistry:
    """All robots seen by their beacons."""

    def __init__(self, rules: RulesProfile) -> None:
        self._rules = rules
        self.robots: dict[tuple[int, str], Robot] = {}

    def listed(self) -> list[Robot]:
        """Robots that appear in RobotInfo (those without a team colour do not)."""
        return [r for r in self.robots.values() if r.team is not None]

    def beacon(self, b: Beacon, now: float, out: RobotNotices) -> None:
        """A robot's beacon: add the robot if new, refresh its last-seen time and pose."""
        if b.number == 0:
            out.attentions.append((b.team, f"Robot {b.peer_name} of {b.team_name} uses number 0"))
        if b.team is None:
            out.attentions.append(
                (None, f"Robot {b.peer_name} of {b.team_name} sends no team colour")
            )
        if abs(b.time - now) > c.BEACON_CLOCK_OFFSET_WARNING:
            out.attentions.append(
                (b.team, f"Robot {b.peer_name} of {b.team_name} clock offset {b.time - now:.1f} s")
            )
        key = (b.number, b.team_name)
        robot = self.robots.get(key)
        if robot is None:
            robot = self.robots[key] = Robot(
                b.number, b.team_name, b.peer_name, b.team, b.host, now
            )
            out.new_robot = True
        robot.last_seen, robot.lost = now, False
        robot.name, robot.team, robot.pose = b.peer_name, b.team, b.pose
        if b.host:
            robot.host = b.host

    def find(self, team: Team, number: int) -> Robot | None:
        """The robot with this jersey number in a team colour."""
        for robot in self.robots.values():
            if robot.team is team and robot.number == number:
                return robot
        return None

    def set_maintenance(
        self, team: Team, number: int, maintenance: bool, continuous_time: float, out: RobotNotices
    ) -> None:
        """The referee's SetRobotMaintenance."""
        robot = self.find(team, number)
        if robot is None:
            out.attentions.append((team, f"Maintenance for unknown robot {number}"))
            return
        if maintenance:
            if robot.state is not RobotState.ACTIVE:
                return
            robot.maintenance_cycles += 1
            robot.maintenance_start = continuous_time
            robot.warned_maintenance = False
            if robot.maintenance_cycles > c.MAINTENANCE_ALLOWED_CYCLES:
                robot.state = RobotState.DISQUALIFIED
                out.attentions.append((team, f"Robot {number} disqualified: second maintenance"))
            else:
                robot.state = RobotState.MAINTENANCE
                out.attentions.append((team, f"Robot {number} in maintenance"))
            return
        # Ending maintenance in time brings a robot back, even one disqualified for its
        # second cycle (the referee's way to revive it).
        start = robot.maintenance_start
        in_time = (
            start is not None
            and continuous_time - start <= c.MAINTENANCE_TIME + c.MAINTENANCE_GRACE
        )
        if robot.state is RobotState.ACTIVE:
            return
        if in_time:
            robot.state = RobotState.ACTIVE
            out.attentions.append((team, f"Robot {number} back from maintenance"))
        else:
            out.attentions.append((team, f"Robot {number} maintenance too long, return refused"))

    def tick(self, now: float, continuous_time: float, out: RobotNotices) -> None:
        """Lost and removed timeouts on the clock; maintenance timeouts on continuous time."""
        for key, robot in list(self.robots.items()):
            silent = now - robot.last_seen
            if silent > self._rules.robot_removed_timeout:
                del self.robots[key]
                out.attentions.append((robot.team, f"Robot {robot.name} removed"))
                continue
            if silent > self._rules.robot_lost_timeout and not robot.lost:
                robot.lost = True
                out.attentions.append((robot.team, f"Robot {robot.name} lost"))
            if robot.state is RobotState.MAINTENANCE and robot.maintenance_start is not None:
                spent = continuous_time - robot.maintenance_start
                if spent > c.MAINTENANCE_TIME + c.MAINTENANCE_GRACE:
                    robot.state = RobotState.DISQUALIFIED
                    out.attentions.append(
                        (robot.team, f"Robot {robot.number} disqualified: maintenance too long")
                    )
                elif spent >= c.MAINTENANCE_WARNING and not robot.warned_maintenance:
                    robot.warned_maintenance = True
                    out.attentions.append(
                        (robot.team, f"Robot {robot.number}: maintenance ends soon")
                    )
