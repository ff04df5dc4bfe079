"""Gripper actions with their outcome, and the low level's knowledge and skill binding."""

from __future__ import annotations

import math

from field_model import Pose2D, Side, StationPoint, Team, zone_center
from robot_agent.executive import (
    ROBOT_POSE,
    FactDatabase,
    SkillStatus,
    SkillTable,
    Var,
    fact,
)
from robot_agent.skills.gripper import GripCommand, GripOutcome, GripperAction, GripResult
from robot_agent.skills.low_level import LowLevel
from robot_agent.vocabulary import (
    FACING_MACHINE,
    HOLDING,
    MACHINE_IN_ZONE,
    WAYPOINT_EXISTS,
    ZONE_OF_WAYPOINT,
    AlignStage,
    GripAction,
)
from tests.support.machine_sightings import MACHINE, facing, sighting

PICK = GripCommand(7, GripAction.PICK, StationPoint.CONVEYOR_OUTPUT, "C-BS")


def test_a_gripper_action_sends_once_and_ends_with_the_result_of_its_seq() -> None:
    g = GripperAction(PICK, now=0.0)
    assert g.command_to_send() == PICK and g.command_to_send() is None
    assert g.update(0.5).status is SkillStatus.RUNNING
    g.on_result(GripResult(6, GripOutcome.SUCCEEDED))  # another command's
    assert g.update(1.0).status is SkillStatus.RUNNING
    g.on_result(GripResult(7, GripOutcome.SUCCEEDED, holding=42))
    state = g.update(1.5)
    assert state.status is SkillStatus.SUCCESS and state.result == 42


def test_gripper_failures_say_what_happened() -> None:
    cases = [
        (GripResult(7, GripOutcome.OUT_OF_TOLERANCE), "OUT_OF_TOLERANCE"),
        (GripResult(7, GripOutcome.NOTHING_THERE), "NOTHING_THERE"),
        (
            GripResult(7, GripOutcome.SUCCEEDED, workpiece_fell=True),
            "SUCCEEDED (the workpiece fell)",
        ),
    ]
    for result, reason in cases:
        g = GripperAction(PICK, now=0.0)
        g.on_result(result)
        state = g.update(1.0)
        assert state.status is SkillStatus.FAIL and state.reason == reason
    lost = GripperAction(PICK, now=0.0, timeout=5.0)
    assert lost.update(4.9).status is SkillStatus.RUNNING
    assert lost.update(5.0).reason == "no gripper result"


def test_seen_machines_become_way_points_and_knowledge() -> None:
    low = LowLevel(Team.CYAN)
    db = FactDatabase()
    low.define_knowledge(db)
    zone = Var[int]("ZONE")
    assert db.holds(fact(WAYPOINT_EXISTS, "C-RS1-input")) is None
    robot = facing(MACHINE, Side.INPUT, 1.0)
    low.perceive(3.0, robot, tags=[sighting(robot, "C-RS1", MACHINE, Side.INPUT)], holding=5)
    assert db.holds(fact(WAYPOINT_EXISTS, "C-RS1-input")) is not None
    assert db.holds(fact(FACING_MACHINE, "C-RS1")) is not None
    found = db.holds(fact(ZONE_OF_WAYPOINT, "C-RS1-output", zone))
    assert found is not None and found[zone] == 6
    machine = Var[str]("M")
    found = db.holds(fact(MACHINE_IN_ZONE, 6, machine))
    assert found is not None and found[machine] == "C-RS1"
    low.perceive(4.5, robot, holding=5)  # no sighting for 1.5 s: no longer in view
    assert db.holds(fact(FACING_MACHINE, "C-RS1")) is None
    low.update_facts(db)
    assert db.facts(ROBOT_POSE) == [fact(ROBOT_POSE, robot.x, robot.y, robot.yaw)]
    assert db.facts(HOLDING) == [fact(HOLDING, 5)]
    low.perceive(5.0, robot)
    low.update_facts(db)
    assert db.facts(HOLDING) == []


def test_bound_skills_refuse_bad_arguments_and_drive_the_robot() -> None:
    low = LowLevel(Team.CYAN)
    table = low.bind(SkillTable())
    call = table.start("move_to_waypoint", ("C-RS1-input",), 0.0)
    state = table.poll(call, 0.0)
    assert state.status is SkillStatus.FAIL and "unknown way-point C-RS1-input" in state.reason
    call = table.start("align", ("C-RS1", "shelf", AlignStage.FINE), 0.0)
    assert "not a station point" in table.poll(call, 0.0).reason
    # Look around: turn on the spot until a full circle is done.
    call = table.start("look_around", (), 0.0)
    yaw, t = 0.0, 0.0
    while True:
        low.perceive(t, Pose2D(4.5, -0.5, yaw))
        state = table.poll(call, t)
        if state.status is not SkillStatus.RUNNING:
            break
        assert low.drive.omega > 0
        yaw = math.remainder(yaw + low.drive.omega * 0.1, 2 * math.pi)
        t += 0.1
    assert state.status is SkillStatus.SUCCESS and low.drive.omega == 0.0
    assert 7.5 < t < 8.5  # 2 pi at 0.8 rad/s
    # A gripper action hands out its command for the shell.
    call = table.start("gripper", (GripAction.PICK, "C-BS", StationPoint.CONVEYOR_OUTPUT), 9.0)
    [command] = low.grip_commands()
    assert (command.action, command.machine) == (GripAction.PICK, "C-BS")
    assert low.grip_commands() == []
    low.perceive(
        10.0,
        Pose2D(4.5, -0.5, 0.0),
        grip_results=[GripResult(command.seq, GripOutcome.SUCCEEDED, holding=3)],
    )
    assert table.poll(call, 10.0).result == 3


def test_a_move_to_a_zone_ends_near_its_centre_once_its_machine_is_in_sight() -> None:
    """The zone's centre is where its machine stands: near it, with the machine seen, the robot
    is there (in a match a robot drove 60 s for a zone centre beside the machine it looked for)."""
    low = LowLevel(Team.CYAN)
    table = low.bind(SkillTable())
    cx, cy = zone_center(6)
    near = Pose2D(cx - 0.8, cy, 0.0)
    low.perceive(1.0, near)
    call = table.start("move_to_waypoint", ("Z6",), 1.0)
    assert table.poll(call, 1.0).status is SkillStatus.RUNNING  # no machine seen yet: drive on
    robot = facing(MACHINE, Side.INPUT, 1.0)
    low.perceive(2.0, robot, tags=[sighting(robot, "C-RS1", MACHINE, Side.INPUT)])
    assert low.machines.in_zone(6) == ["C-RS1"]
    low.perceive(3.0, Pose2D(cx - 1.2, cy, 0.0))
    assert table.poll(call, 3.0).status is SkillStatus.RUNNING  # seen, but not near enough
    low.perceive(4.0, near)
    assert table.poll(call, 4.0).status is SkillStatus.SUCCESS
    assert low.drive.vx == 0.0 and low.drive.vy == 0.0
