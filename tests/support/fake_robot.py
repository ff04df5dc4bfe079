"""A fake robot for the plan library's tests: scripted skills plus the facts and evaluable
predicates the agent's shell keeps in the database. No I/O, an explicit clock."""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass, field

from field_model import MachineState, StationPoint
from robot_agent.executive import Executive, Intention, SkillState, Var, fact
from robot_agent.plans import RobotTask, plan_library, task_goal
from robot_agent.vocabulary import (
    BELIEVED_ZONE,
    FACING_MACHINE,
    HOLDING,
    MACHINE_IN_ZONE,
    MACHINE_STATE,
    RUNNING,
    WAYPOINT_EXISTS,
    ZONE_OF_WAYPOINT,
    GripAction,
    parse_machine_waypoint,
    parse_zone_waypoint,
)
from tests.support.fake_skills import FakeSkills

Result = tuple[int, SkillState]
_ANY = Var[Hashable]("ANY")
READY = MachineState.READY_AT_OUTPUT.value


@dataclass
class FakeRobot:
    """``machines``: machine -> zone, all machines of the hall; ``seen``: the ones whose
    way-points the robot knows; ``hidden``: the ones a look-around reveals; ``believed``: the
    ones whose zone the team's belief gives."""

    machines: dict[str, int] = field(default_factory=dict)
    seen: set[str] = field(default_factory=set)
    hidden: set[str] = field(default_factory=set)
    believed: set[str] = field(default_factory=set)
    believed_from: float = 0.0  # the belief arrives at this time
    move_failures: int = 0  # every way-point move fails this many times first
    unreachable: set[str] = field(default_factory=set)  # way-points every move to fails
    facing_away: set[str] = field(default_factory=set)  # way-points reached facing no machine
    grip_failures: list[str] = field(default_factory=list)  # reasons of the first grips
    empty_shelf_points: set[Hashable] = field(default_factory=set)
    ready_after_prepare: bool = True
    holding: bool = False
    light: Hashable = ("GREEN", "ON")
    skills: FakeSkills = field(default_factory=FakeSkills)

    def __post_init__(self) -> None:
        self.executive = Executive(plan_library(), self.skills)
        db = self.executive.database
        db.add(fact(RUNNING))
        if self.holding:
            db.add(fact(HOLDING, "wp-1"))
        db.define_predicate(WAYPOINT_EXISTS, self._waypoint_exists)
        db.define_predicate(
            FACING_MACHINE, lambda m: m in self.seen and self._last_move not in self.facing_away
        )
        db.define_function(ZONE_OF_WAYPOINT, self._zone_of_waypoint)
        db.define_function(MACHINE_IN_ZONE, self._machine_in_zone)
        db.define_function(BELIEVED_ZONE, self._believed_zone)
        self._moves = 0
        self._last_move = ""
        self.prepared: set[str] = set()
        self._grips = 0
        for name, behaviour in {
            "move_to_waypoint": self._move,
            "look_around": self._look_around,
            "align": lambda args, attempt: (1, SkillState.success()),
            "gripper": self._gripper,
            "prepare_machine": self._prepare,
            "classify_light": lambda args, attempt: (2, SkillState.success(self.light)),
            "report_observation": lambda args, attempt: (0, SkillState.success()),
        }.items():
            self.skills.script(name, behaviour)

    # evaluable predicates and functions
    def _waypoint_exists(self, waypoint: str) -> bool:
        if parse_zone_waypoint(waypoint) is not None:
            return True
        parsed = parse_machine_waypoint(waypoint)
        return parsed is not None and parsed[0] in self.seen

    def _zone_of_waypoint(self, waypoint: str) -> int | None:
        parsed = parse_machine_waypoint(waypoint)
        if parsed is None or parsed[0] not in self.seen:
            return None
        return self.machines.get(parsed[0])

    def _believed_zone(self, machine: str) -> int | None:
        believed = machine in self.believed and self.executive.now >= self.believed_from
        known = machine in self.seen or believed
        return self.machines.get(machine) if known else None

    def _machine_in_zone(self, zone: int) -> str | None:
        return next((m for m in sorted(self.seen) if self.machines.get(m) == zone), None)

    # skills
    def _move(self, args: tuple[Hashable, ...], attempt: int) -> Result:
        self._moves += 1
        self._last_move = str(args[0])
        if not self._waypoint_exists(str(args[0])):
            return 0, SkillState.fail(f"unknown way-point {args[0]}")
        if self._moves <= self.move_failures or args[0] in self.unreachable:
            return 1, SkillState.fail("path blocked")
        return 3, SkillState.success()

    def _look_around(self, args: tuple[Hashable, ...], attempt: int) -> Result:
        self.seen |= self.hidden
        return 4, SkillState.success()

    def _gripper(self, args: tuple[Hashable, ...], attempt: int) -> Result:
        action, machine, point = args
        db = self.executive.database
        if action is GripAction.PICK and point in self.empty_shelf_points:
            return 1, SkillState.fail("NOTHING_THERE")
        self._grips += 1
        if self._grips <= len(self.grip_failures):
            return 1, SkillState.fail(self.grip_failures[self._grips - 1])
        if action is GripAction.PICK:
            db.add(fact(HOLDING, f"wp-from-{machine}"))
            if point is StationPoint.CONVEYOR_OUTPUT:
                db.remove(fact(MACHINE_STATE, machine, _ANY))
            return 2, SkillState.success(f"wp-from-{machine}")
        db.remove(fact(HOLDING, _ANY))
        if point is StationPoint.CONVEYOR_INPUT and machine in self.prepared:
            self.prepared.discard(str(machine))
            if self.ready_after_prepare and not str(machine).endswith("DS"):
                db.add(fact(MACHINE_STATE, machine, READY))
        return 2, SkillState.success(None)

    def _prepare(self, args: tuple[Hashable, ...], attempt: int) -> Result:
        machine = str(args[0])
        self.prepared.add(machine)
        if machine.endswith("BS") and self.ready_after_prepare:
            self.executive.database.add(fact(MACHINE_STATE, machine, READY))
        return 1, SkillState.success()

    # running a task
    def run(self, task: RobotTask, dt: float = 0.5, limit: float = 2000.0) -> Intention:
        """Post the task and tick every ``dt`` simulated seconds until it ends."""
        ex = self.executive
        intention = ex.post(task_goal(task), f"task-{task.task_id}")
        t = ex.now
        while ex.intentions and t < ex.now + limit:
            t += dt
            ex.tick(t)
        return intention

    def calls(self, skill: str) -> list[tuple[Hashable, ...]]:
        return self.skills.log.starts(skill)

    def sequence(self) -> list[str]:
        """Skill names started, in order."""
        return [n for e, n, _, _ in self.skills.log.events if e == "start"]
