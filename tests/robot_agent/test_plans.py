"""The plan library against fake skills: every sub-task ends in SUCCESS or FAIL with a reason,
with the thesis's ten way-point retries and the plans' timeouts on an injected clock."""

from __future__ import annotations

import pytest

from field_model import MachineType, Side, StationPoint
from field_model.products import BaseColor, RingColor
from robot_agent.executive import PLAN_FAILED, SKILL_FAILED, Intention, SkillState, Status, fact
from robot_agent.plans import RobotTask, TaskError, TaskKind, plan_library
from robot_agent.plans.timing import READY_TIMEOUT, WAYPOINT_RETRIES
from robot_agent.vocabulary import HOLDING, MACHINE_STATE, RUNNING, AlignStage, GripAction
from tests.support.fake_robot import READY, FakeRobot

MACHINES = {"C-CS1": 10, "M-RS2": 10, "C-BS": 9, "C-RS1": 3, "C-DS": 4}  # machine -> zone


def reason(intention: Intention) -> str:
    assert intention.outcome is not None
    return intention.outcome.reason


def test_every_task_kind_has_a_plan_and_every_plan_is_documented() -> None:
    library = plan_library()
    kinds = {p.invocation.args[0] for p in library if p.invocation.name == "perform"}
    assert kinds == set(TaskKind)
    for p in library:
        assert p.documentation, p.name


def test_a_plan_describes_itself_like_an_op_figure() -> None:
    text = plan_library().get("alignment").describe()
    assert text.splitlines()[:3] == [
        "alignment",
        "INVOCATION: (! (align $MACHINE $SIDE $POINT $RETRIES))",
        "CONTEXT: (running)",
    ]
    assert text.splitlines()[3].startswith("DOCUMENTATION: Figure 6.7")


# --- move -------------------------------------------------------------------------------------


def test_move_retries_a_blocked_way_ten_times() -> None:
    robot = FakeRobot(move_failures=WAYPOINT_RETRIES - 1)
    done = robot.run(RobotTask(1, TaskKind.MOVE, waypoint="Z5"))
    assert done.status is Status.SUCCESS
    assert robot.calls("move_to_waypoint") == [("Z5",)] * WAYPOINT_RETRIES


def test_move_gives_up_after_ten_tries_and_says_why() -> None:
    robot = FakeRobot(move_failures=100)
    done = robot.run(RobotTask(1, TaskKind.MOVE, waypoint="Z5"))
    assert done.status is Status.FAILURE
    assert reason(done) == ("could not reach Z5 in 10 tries: move_to_waypoint failed: path blocked")
    db = robot.executive.database
    assert db.facts("moveToWayPoint") == [fact("moveToWayPoint", "failed", "Z5")]
    failures = db.facts(SKILL_FAILED)
    assert len(failures) == 10
    assert failures[0].args[3] == "move/fail_safe_waypoint"  # where
    assert [f.args[0] for f in db.facts(PLAN_FAILED)] == ["fail_safe_waypoint", "move"]


def test_a_move_whose_attempts_run_out_of_time_gives_up_after_two() -> None:
    robot = FakeRobot()
    robot.skills.script("move_to_waypoint", lambda args, attempt: (10**6, SkillState.success()))
    done = robot.run(RobotTask(1, TaskKind.MOVE, waypoint="Z5"), limit=10_000.0)
    assert done.status is Status.FAILURE
    assert reason(done).startswith("could not reach Z5 in 2 tries: ")
    assert reason(done).endswith("timed out after 60 s")


def test_a_move_to_an_unknown_waypoint_fails() -> None:
    robot = FakeRobot()
    done = robot.run(RobotTask(1, TaskKind.MOVE, waypoint="C-CS1-input", retries=2))
    assert reason(done).endswith("unknown way-point C-CS1-input")


# --- explore ----------------------------------------------------------------------------------


def test_explore_a_machine_whose_waypoint_is_known() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-CS1"})
    done = robot.run(RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-CS1", zone=10))
    assert done.status is Status.SUCCESS
    assert done.outcome is not None and done.outcome.result == ("C-CS1", 10, ("GREEN", "ON"))
    assert robot.sequence() == [
        "move_to_waypoint",
        "align",
        "classify_light",
        "report_observation",
    ]
    assert robot.calls("move_to_waypoint") == [("C-CS1-input",)]
    assert robot.calls("align") == [("C-CS1", None, AlignStage.SAFE_DISTANCE)]
    assert robot.calls("report_observation") == [("C-CS1", 10, ("GREEN", "ON"))]
    assert robot.executive.database.facts("explored") == [
        fact("explored", "C-CS1", 10, ("GREEN", "ON"))
    ]


def test_explore_goes_to_the_zone_first_when_the_machine_was_not_seen() -> None:
    robot = FakeRobot(machines=MACHINES, hidden={"C-CS1"})
    done = robot.run(RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-CS1", zone=10))
    assert done.status is Status.SUCCESS
    assert robot.calls("move_to_waypoint") == [("Z10",), ("C-CS1-input",)]
    assert robot.sequence()[:3] == ["move_to_waypoint", "look_around", "move_to_waypoint"]


def test_the_machine_is_only_a_guess_whichever_machine_is_in_the_zone_is_explored() -> None:
    robot = FakeRobot(machines=MACHINES, hidden={"M-RS2"})
    done = robot.run(RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-CS1", zone=10))
    assert done.status is Status.SUCCESS
    assert done.outcome is not None and done.outcome.result == ("M-RS2", 10, ("GREEN", "ON"))


def test_explore_a_zone_without_a_guess_and_the_other_side() -> None:
    robot = FakeRobot(machines=MACHINES, hidden={"C-RS1"})
    task = RobotTask(1, TaskKind.EXPLORE_MACHINE, zone=3, side=Side.OUTPUT)
    done = robot.run(task)
    assert done.status is Status.SUCCESS
    assert robot.calls("move_to_waypoint") == [("Z3",), ("C-RS1-output",)]


def test_a_machine_side_out_of_reach_is_explored_from_the_other_side() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-CS1"}, unreachable={"C-CS1-input"})
    task = RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-CS1", zone=10, retries=2)
    done = robot.run(task)
    assert done.status is Status.SUCCESS
    assert robot.calls("move_to_waypoint") == [("C-CS1-input",)] * 2 + [("C-CS1-output",)]
    assert robot.calls("align") == [("C-CS1", None, AlignStage.SAFE_DISTANCE)]


def test_a_side_where_the_robot_arrives_facing_no_machine_is_explored_from_the_other() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-CS1"}, facing_away={"C-CS1-input"})
    done = robot.run(RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-CS1", zone=10))
    assert done.status is Status.SUCCESS
    assert robot.calls("move_to_waypoint") == [("C-CS1-input",)] * 2 + [("C-CS1-output",)]
    assert robot.sequence()[:3] == ["move_to_waypoint", "look_around", "move_to_waypoint"]


def test_a_machine_out_of_reach_from_both_sides_fails_the_exploration() -> None:
    unreachable = {"C-CS1-input", "C-CS1-output"}
    robot = FakeRobot(machines=MACHINES, seen={"C-CS1"}, unreachable=unreachable)
    task = RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-CS1", zone=10, retries=2)
    done = robot.run(task)
    assert done.status is Status.FAILURE
    assert reason(done).startswith("could not reach C-CS1-output in 2 tries")


def test_explore_an_empty_zone_fails() -> None:
    robot = FakeRobot(machines=MACHINES)
    done = robot.run(RobotTask(1, TaskKind.EXPLORE_MACHINE, zone=7))
    assert done.status is Status.FAILURE
    assert reason(done) == "no machine found in Z7"


def test_explore_fails_when_the_light_cannot_be_classified() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-CS1"})
    robot.skills.script("classify_light", lambda args, attempt: (10**6, SkillState.success()))
    done = robot.run(RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-CS1", zone=10))
    assert done.status is Status.FAILURE
    assert reason(done) == "classify_light failed: timed out after 10 s"


def test_alignment_needs_the_game_running() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-CS1"})
    robot.executive.database.remove(fact(RUNNING))
    done = robot.run(RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-CS1", zone=10))
    assert "no applicable plan for (align C-CS1" in reason(done)
    assert "its context does not hold" in reason(done)


# --- production -------------------------------------------------------------------------------


def test_get_a_base_from_the_base_station() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-BS"})
    task = RobotTask(1, TaskKind.GET_WORKPIECE, machine="C-BS", base_color=BaseColor.RED)
    done = robot.run(task)
    assert done.status is Status.SUCCESS
    assert done.outcome is not None and done.outcome.result == "wp-from-C-BS"
    assert robot.sequence() == [
        "move_to_waypoint",
        "align",  # safe distance
        "prepare_machine",
        "align",  # raw
        "align",  # fine
        "gripper",
        "align",  # back to the safe distance
    ]
    assert robot.calls("prepare_machine") == [("C-BS", ("BS", Side.OUTPUT, BaseColor.RED))]
    assert robot.calls("gripper") == [(GripAction.PICK, "C-BS", StationPoint.CONVEYOR_OUTPUT)]
    assert [a[2] for a in robot.calls("align")] == [
        AlignStage.SAFE_DISTANCE,
        AlignStage.RAW_SAFE_DISTANCE,
        AlignStage.FINE,
        AlignStage.SAFE_DISTANCE,
    ]
    assert robot.executive.database.facts(HOLDING) == [fact(HOLDING, "wp-from-C-BS")]


def test_get_workpiece_times_out_when_the_machine_never_delivers() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-BS"}, ready_after_prepare=False)
    task = RobotTask(1, TaskKind.GET_WORKPIECE, machine="C-BS", base_color=BaseColor.RED)
    done = robot.run(task)
    assert done.status is Status.FAILURE
    timeout = READY_TIMEOUT[MachineType.BS]
    assert reason(done) == (
        f"timed out after {timeout:g} s waiting for (machine_state C-BS READY-AT-OUTPUT)"
    )
    assert "gripper" not in robot.sequence()


def test_a_grip_out_of_tolerance_is_realigned_and_retried_once() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-BS"}, grip_failures=["OUT_OF_TOLERANCE"])
    task = RobotTask(1, TaskKind.GET_WORKPIECE, machine="C-BS", base_color=BaseColor.BLACK)
    done = robot.run(task)
    assert done.status is Status.SUCCESS
    assert robot.sequence().count("gripper") == 2
    failed = robot.executive.database.facts(SKILL_FAILED)
    assert [(f.args[0], f.args[2]) for f in failed] == [("gripper", "OUT_OF_TOLERANCE")]


def test_two_failed_grips_fail_the_task_with_the_gripper_s_reason() -> None:
    robot = FakeRobot(
        machines=MACHINES, seen={"C-BS"}, grip_failures=["OUT_OF_TOLERANCE", "OUT_OF_TOLERANCE"]
    )
    task = RobotTask(1, TaskKind.GET_WORKPIECE, machine="C-BS", base_color=BaseColor.BLACK)
    done = robot.run(task)
    assert reason(done) == ("pick at C-BS CONVEYOR_OUTPUT failed: gripper failed: OUT_OF_TOLERANCE")
    assert robot.sequence()[-1] == "align"  # it still backed off to the safe distance


def test_get_workpiece_while_holding_one_fails() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-BS"}, holding=True)
    task = RobotTask(1, TaskKind.GET_WORKPIECE, machine="C-BS", base_color=BaseColor.RED)
    assert reason(robot.run(task)) == "already holding a workpiece"


def test_prepare_cap_takes_a_carrier_from_the_first_shelf_place_that_holds_one() -> None:
    robot = FakeRobot(
        machines=MACHINES, seen={"C-CS1"}, empty_shelf_points={StationPoint.SHELF_LEFT}
    )
    done = robot.run(RobotTask(1, TaskKind.PREPARE_CAP, machine="C-CS1"))
    assert done.status is Status.SUCCESS
    grips = robot.calls("gripper")
    assert grips[0] == (GripAction.PICK, "C-CS1", StationPoint.SHELF_LEFT)
    assert grips[-2] == (GripAction.PICK, "C-CS1", StationPoint.SHELF_MIDDLE)
    assert grips[-1] == (GripAction.PLACE, "C-CS1", StationPoint.CONVEYOR_INPUT)
    assert robot.calls("prepare_machine") == [("C-CS1", ("CS", "RETRIEVE_CAP"))]
    assert robot.executive.database.facts(HOLDING) == []


def test_a_pick_that_found_the_place_empty_is_not_tried_again() -> None:
    robot = FakeRobot(
        machines=MACHINES, seen={"C-CS1"}, empty_shelf_points={StationPoint.SHELF_LEFT}
    )
    robot.run(RobotTask(1, TaskKind.PREPARE_CAP, machine="C-CS1"))
    picks = [g[2] for g in robot.calls("gripper") if g[0] is GripAction.PICK]
    assert picks == [StationPoint.SHELF_LEFT, StationPoint.SHELF_MIDDLE]


def test_prepare_cap_skips_the_places_it_emptied_until_the_shelf_is_refilled() -> None:
    robot = FakeRobot(
        machines=MACHINES, seen={"C-CS1"}, empty_shelf_points={StationPoint.SHELF_LEFT}
    )
    for task_id in (1, 2, 3):
        done = robot.run(RobotTask(task_id, TaskKind.PREPARE_CAP, machine="C-CS1"))
        assert done.status is Status.SUCCESS
    picks = [g[2] for g in robot.calls("gripper") if g[0] is GripAction.PICK]
    left, middle, right = (
        StationPoint.SHELF_LEFT,
        StationPoint.SHELF_MIDDLE,
        StationPoint.SHELF_RIGHT,
    )
    # 1: left is empty, middle taken; 2: right, the only place not known empty; 3: all three
    # known empty, so the station has refilled: from the left again
    assert picks == [left, middle, right, left, middle]


def test_mount_a_ring_on_the_held_workpiece() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-RS1"}, holding=True)
    done = robot.run(RobotTask(1, TaskKind.MOUNT_RING, machine="C-RS1", ring_color=RingColor.BLUE))
    assert done.status is Status.SUCCESS
    assert robot.calls("prepare_machine") == [("C-RS1", ("RS", RingColor.BLUE))]
    assert robot.calls("move_to_waypoint") == [("C-RS1-input",), ("C-RS1-output",)]
    assert [g[0] for g in robot.calls("gripper")] == [GripAction.PLACE, GripAction.PICK]
    assert done.outcome is not None and done.outcome.result == "wp-from-C-RS1"


def test_mount_ring_without_a_workpiece_fails() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-RS1"})
    task = RobotTask(1, TaskKind.MOUNT_RING, machine="C-RS1", ring_color=RingColor.BLUE)
    assert reason(robot.run(task)) == "not holding a workpiece"


def test_mount_a_cap() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-CS1"}, holding=True)
    done = robot.run(RobotTask(1, TaskKind.MOUNT_CAP, machine="C-CS1"))
    assert done.status is Status.SUCCESS
    assert robot.calls("prepare_machine") == [("C-CS1", ("CS", "MOUNT_CAP"))]


def test_feed_a_slide_fetches_a_base_first_when_empty_handed() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-BS", "C-RS1"})
    done = robot.run(RobotTask(1, TaskKind.FEED_SLIDE, machine="C-RS1"))
    assert done.status is Status.SUCCESS
    assert robot.calls("prepare_machine") == [("C-BS", ("BS", Side.OUTPUT, BaseColor.RED))]
    assert robot.calls("gripper")[-1] == (GripAction.PLACE, "C-RS1", StationPoint.RING_SLIDE)


def test_dispose_puts_the_held_workpiece_on_a_slide() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-RS1"}, holding=True)
    done = robot.run(RobotTask(1, TaskKind.DISPOSE_WORKPIECE, machine="C-RS1"))
    assert done.status is Status.SUCCESS
    assert robot.calls("gripper") == [(GripAction.PLACE, "C-RS1", StationPoint.RING_SLIDE)]
    assert robot.calls("prepare_machine") == []


def test_dispose_clears_a_cap_stations_output_onto_the_named_slide() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-CS1", "C-RS2"})
    robot.executive.database.add(fact(MACHINE_STATE, "C-CS1", READY))
    task = RobotTask(1, TaskKind.DISPOSE_WORKPIECE, machine="C-CS1", ring_station="C-RS2")
    done = robot.run(task)
    assert done.status is Status.SUCCESS, done.outcome
    assert robot.calls("gripper") == [
        (GripAction.PICK, "C-CS1", StationPoint.CONVEYOR_OUTPUT),
        (GripAction.PLACE, "C-RS2", StationPoint.RING_SLIDE),
    ]


def test_deliver_prepares_the_gate_and_puts_the_product_in() -> None:
    robot = FakeRobot(machines=MACHINES, seen={"C-DS"}, holding=True)
    done = robot.run(RobotTask(1, TaskKind.DELIVER_WORKPIECE, machine="C-DS", gate=2))
    assert done.status is Status.SUCCESS
    assert robot.calls("prepare_machine") == [("C-DS", ("DS", 2))]
    assert robot.calls("gripper") == [(GripAction.PLACE, "C-DS", StationPoint.CONVEYOR_INPUT)]


def test_deliver_to_a_machine_never_seen_fails_after_the_retries() -> None:
    robot = FakeRobot(machines=MACHINES, holding=True)
    done = robot.run(RobotTask(1, TaskKind.DELIVER_WORKPIECE, machine="C-DS", retries=3))
    assert done.status is Status.FAILURE
    assert reason(done).startswith("could not reach C-DS-input in 3 tries")


def test_a_machine_known_only_by_its_believed_zone_is_looked_for_there_first() -> None:
    robot = FakeRobot(machines=MACHINES, believed={"C-DS"}, hidden={"C-DS"}, holding=True)
    done = robot.run(RobotTask(1, TaskKind.DELIVER_WORKPIECE, machine="C-DS", gate=2))
    assert done.status is Status.SUCCESS
    assert robot.calls("move_to_waypoint")[:2] == [(f"Z{MACHINES['C-DS']}",), ("C-DS-input",)]
    assert robot.sequence()[:3] == ["move_to_waypoint", "look_around", "move_to_waypoint"]


def test_a_belief_a_moment_after_the_task_still_sends_the_robot_to_the_zone() -> None:
    robot = FakeRobot(
        machines=MACHINES, believed={"C-DS"}, believed_from=1.5, hidden={"C-DS"}, holding=True
    )
    done = robot.run(RobotTask(1, TaskKind.DELIVER_WORKPIECE, machine="C-DS", gate=2))
    assert done.status is Status.SUCCESS
    assert robot.calls("move_to_waypoint")[:2] == [(f"Z{MACHINES['C-DS']}",), ("C-DS-input",)]


def test_a_machine_not_found_in_its_believed_zone_fails_the_move() -> None:
    robot = FakeRobot(machines=MACHINES, believed={"C-DS"}, holding=True)
    done = robot.run(RobotTask(1, TaskKind.DELIVER_WORKPIECE, machine="C-DS", retries=2))
    assert done.status is Status.FAILURE
    assert robot.sequence()[:2] == ["move_to_waypoint", "look_around"]
    assert reason(done).startswith("could not reach C-DS-input in 2 tries")


# --- task content ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kind": TaskKind.MOVE}, "needs a way-point"),
        ({"kind": TaskKind.EXPLORE_MACHINE}, "needs a zone or a machine"),
        ({"kind": TaskKind.MOUNT_RING, "machine": "C-RS1"}, "needs its colour"),
        ({"kind": TaskKind.DELIVER_WORKPIECE, "machine": "C-BS"}, "needs a DS"),
        ({"kind": TaskKind.GET_WORKPIECE}, "needs a machine"),
        ({"kind": TaskKind.DISPOSE_WORKPIECE}, "needs a machine"),
        (
            {"kind": TaskKind.DISPOSE_WORKPIECE, "machine": "C-CS1", "ring_station": "C-CS2"},
            "no ring station",
        ),
        ({"kind": TaskKind.MOVE, "waypoint": "Z1", "retries": 0}, "at least 1"),
        ({"kind": TaskKind.EXPLORE_MACHINE, "zone": 25}, "no zone Z25"),
        ({"kind": TaskKind.GET_WORKPIECE, "machine": "X-BS"}, "unknown machine"),
    ],
)
def test_task_content_that_makes_no_sense_is_refused(
    kwargs: dict[str, object], message: str
) -> None:
    with pytest.raises(TaskError, match=message):
        RobotTask(7, **kwargs)  # type: ignore[arg-type]
