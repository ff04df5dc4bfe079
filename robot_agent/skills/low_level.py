"""The robot's low level as the executive sees it: sensor-driven skills behind a ``SkillTable``.

``LowLevel`` holds what the robot perceives (``perceive``: localisation, the latest scan,
tag sightings, gripper state and results, all in the robot link's terms) and what it learned
(the ``MachineMap``, the named way-points, the known map for planning). It binds the skills of
``robot_agent.vocabulary`` that run on these senses (``move_to_waypoint``, ``look_around``,
``align``, ``gripper``) and the database's evaluable predicates and functions, and collects
what the robot must do (``drive``, ``grip_commands``) for the shell to send. The skills that
talk to the referee box, the teamserver or the camera are bound by the shell.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field

from field_model import Pose2D, StationPoint, Team, normalize_angle
from robot_agent.executive import (
    ROBOT_POSE,
    FactDatabase,
    SkillState,
    SkillStatus,
    SkillTable,
    Var,
    fact,
)
from robot_agent.skills.alignment import AlignmentGains, MachineAlignment
from robot_agent.skills.gripper import GripCommand, GripperAction, GripResult
from robot_agent.skills.machine_map import MachineMap, TagSighting
from robot_agent.skills.motion import Velocity
from robot_agent.skills.navigation.grid import OccupancyGrid, known_map
from robot_agent.skills.navigation.navigator import WaypointNavigation
from robot_agent.skills.scan import LaserScan
from robot_agent.skills.waypoints import ZONE_REACH, WaypointTable
from robot_agent.vocabulary import (
    ALIGN,
    BELIEVED_ZONE,
    FACING_MACHINE,
    GRIPPER,
    HOLDING,
    LOOK_AROUND,
    MACHINE_IN_ZONE,
    MOVE_TO_WAYPOINT,
    WAYPOINT_EXISTS,
    ZONE_OF_WAYPOINT,
    AlignStage,
    GripAction,
    parse_zone_waypoint,
)

_Law = Callable[[Pose2D, "LaserScan | None", float], tuple[Velocity, SkillState]]

TAG_FRESH = 1.0  # s: a machine counts as in view this long after a trusted sighting
# s: while aligning, the face in front still counts as the machine's this long after its tag
# was last trusted. Close to a face the tag camera (70 degrees wide, mounted 0.18 m ahead)
# loses a tag that is off to the side: at the fine stage in front of a cap station's shelf
# (7.5-27.5 cm beside the tag) it is outside the view, and so when backing off from there.
ALIGN_TAG_MEMORY = 15.0
LOOK_AROUND_OMEGA = 0.8  # rad/s


@dataclass
class Senses:
    """The latest of each sensor, as the shell last fed it."""

    time: float = 0.0
    pose: Pose2D | None = None
    scan: LaserScan | None = None
    scan_time: float = -math.inf
    holding: Hashable = None
    grip_results: list[GripResult] = field(default_factory=list)


class LowLevel:
    """Skills on the robot's senses, and the knowledge they build up."""

    def __init__(
        self, team: Team, reach: float = 0.28, gains: AlignmentGains | None = None
    ) -> None:
        self.team = team
        self.reach = reach
        self.gains = gains or AlignmentGains()
        self.machines = MachineMap()
        self.waypoints = WaypointTable(team, self.machines, self.gains.safe_distance)
        self.senses = Senses()
        self.drive = Velocity.zero()
        self._grips: list[GripCommand] = []
        self._grippers: list[GripperAction] = []
        self._next_seq = 1
        self._map: tuple[tuple[tuple[float, float, float], ...], OccupancyGrid] | None = None

    # -- input ------------------------------------------------------------------------------
    def perceive(
        self,
        now: float,
        pose: Pose2D,
        scan: LaserScan | None = None,
        tags: Iterable[TagSighting] | None = None,
        holding: Hashable = None,
        grip_results: Iterable[GripResult] = (),
    ) -> None:
        """One sensor frame: localisation, and whatever else fired in it."""
        s = self.senses
        s.time, s.pose, s.holding = now, pose, holding
        if scan is not None:
            s.scan, s.scan_time = scan, now
        if tags:
            self.machines.observe(pose, tags, now)
        for result in grip_results:
            for g in self._grippers:
                g.on_result(result)

    # -- output -----------------------------------------------------------------------------
    def grip_commands(self) -> list[GripCommand]:
        """Gripper commands to send now (each once)."""
        out, self._grips = self._grips, []
        return out

    # -- knowledge ----------------------------------------------------------------------------
    def known_map(self) -> OccupancyGrid:
        """The planning map over the machines seen so far (rebuilt when they moved)."""
        key = tuple(
            (round(e.pose.x, 2), round(e.pose.y, 2), round(e.pose.yaw, 1))
            for e in sorted(self.machines.machines.values(), key=lambda e: e.name)
        )
        if self._map is None or self._map[0] != key:
            poses = [e.pose for e in self.machines.machines.values()]
            self._map = (key, known_map(self.team, poses))
        return self._map[1]

    def in_view(self, machine: str) -> bool:
        return self.machines.seen_since(machine, self.senses.time - TAG_FRESH)

    def define_knowledge(self, database: FactDatabase) -> None:
        """The evaluable predicates and functions the plans read (see ``vocabulary``)."""
        database.define_predicate(WAYPOINT_EXISTS, self.waypoints.exists)
        database.define_predicate(FACING_MACHINE, self.in_view)
        database.define_function(ZONE_OF_WAYPOINT, self.waypoints.zone_of)
        database.define_function(
            MACHINE_IN_ZONE, lambda zone: next(iter(self.machines.in_zone(zone)), None)
        )
        database.define_function(BELIEVED_ZONE, self.machines.believed_zone)

    def update_facts(self, database: FactDatabase) -> None:
        """Keep ``(robot_pose x y yaw)`` and ``(holding workpiece)`` current."""
        any_ = Var[Hashable]("_any")
        pose = self.senses.pose
        database.remove(fact(ROBOT_POSE, any_, Var("_y"), Var("_yaw")))
        if pose is not None:
            database.add(fact(ROBOT_POSE, pose.x, pose.y, pose.yaw))
        database.remove(fact(HOLDING, any_))
        if self.senses.holding is not None:
            database.add(fact(HOLDING, self.senses.holding))

    # -- skills -----------------------------------------------------------------------------
    def bind(self, table: SkillTable) -> SkillTable:
        """Bind this low level's skills into a skill table."""
        table.bind(MOVE_TO_WAYPOINT, self._move)
        table.bind(LOOK_AROUND, self._look_around)
        table.bind(ALIGN, self._align)
        table.bind(GRIPPER, self._gripper)
        return table

    def _move(self, args: tuple[Hashable, ...], now: float) -> _Driving:
        (name,) = args
        goal = self.waypoints.resolve(str(name))
        if goal is None:
            raise ValueError(f"unknown way-point {name}")
        nav = WaypointNavigation(goal, self.known_map)
        zone = parse_zone_waypoint(str(name))

        def drive(pose: Pose2D, scan: LaserScan | None, t: float) -> tuple[Velocity, SkillState]:
            near = math.hypot(goal.x - pose.x, goal.y - pose.y) <= ZONE_REACH
            if zone is not None and near and self.machines.in_zone(zone):
                return Velocity.zero(), SkillState.success()  # there: its machine is in sight
            return nav.step(pose, scan, t)

        return _Driving(self, drive)

    def _look_around(self, args: tuple[Hashable, ...], now: float) -> _Driving:
        turned = [0.0, math.nan]  # angle turned so far, last yaw

        def turn(pose: Pose2D, scan: LaserScan | None, t: float) -> tuple[Velocity, SkillState]:
            if not math.isnan(turned[1]):
                turned[0] += abs(normalize_angle(pose.yaw - turned[1]))
            turned[1] = pose.yaw
            if turned[0] >= 2 * math.pi:
                return Velocity.zero(), SkillState.success()
            return Velocity(0.0, 0.0, LOOK_AROUND_OMEGA), SkillState.running()

        return _Driving(self, turn)

    def _align(self, args: tuple[Hashable, ...], now: float) -> _Driving:
        machine, point, stage = args
        if point is not None and not isinstance(point, StationPoint):
            raise ValueError(f"not a station point: {point!r}")
        if not isinstance(stage, int):
            raise ValueError(f"not an alignment stage: {stage!r}")
        alignment = MachineAlignment(AlignStage(stage), point, self.reach, self.gains)
        last_scan = [-math.inf]

        def align(pose: Pose2D, scan: LaserScan | None, t: float) -> tuple[Velocity, SkillState]:
            if scan is None or self.senses.scan_time == last_scan[0]:
                return self.drive, SkillState.running()  # no new scan: keep the command
            last_scan[0] = self.senses.scan_time
            since = self.senses.time - ALIGN_TAG_MEMORY
            verified = self.machines.seen_since(str(machine), since)
            return alignment.step(scan, verified, self.senses.scan_time)

        return _Driving(self, align)

    def _gripper(self, args: tuple[Hashable, ...], now: float) -> _Gripping:
        action, machine, point = args
        if not isinstance(point, StationPoint):
            raise ValueError(f"not a station point: {point!r}")
        if not isinstance(action, str):
            raise ValueError(f"not a gripper action: {action!r}")
        command = GripCommand(self._next_seq, GripAction(action), point, str(machine))
        self._next_seq += 1
        gripper = GripperAction(command, now)
        self._grips.append(command)
        gripper.command_to_send()
        self._grippers.append(gripper)
        return _Gripping(self, gripper)


class _Driving:
    """A skill that drives: steps a control law on the senses, owns the drive command."""

    def __init__(self, low: LowLevel, law: _Law) -> None:
        self._low = low
        self._law = law

    def update(self, now: float) -> SkillState:
        s = self._low.senses
        if s.pose is None:
            return SkillState.running()
        command, state = self._law(s.pose, s.scan, now)
        self._low.drive = command if state.status is SkillStatus.RUNNING else Velocity.zero()
        return state

    def cancel(self, now: float) -> None:
        self._low.drive = Velocity.zero()


class _Gripping:
    def __init__(self, low: LowLevel, gripper: GripperAction) -> None:
        self._low = low
        self._gripper = gripper

    def update(self, now: float) -> SkillState:
        state = self._gripper.update(now)
        if state.status is not SkillStatus.RUNNING:
            self._low._grippers.remove(self._gripper)
        return state

    def cancel(self, now: float) -> None:
        if self._gripper in self._low._grippers:
            self._low._grippers.remove(self._gripper)
