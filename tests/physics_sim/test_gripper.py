"""Gripper: pick and place succeed within tolerance and fail outside it."""

from __future__ import annotations

import math

from field_model import Pose2D, Team
from physics_sim import (
    BaseColor,
    Grip,
    GripOutcome,
    GripperAction,
    GripResult,
    RobotId,
    StationPoint,
)
from physics_sim.geometry import MACHINE_DEPTH, MACHINE_WIDTH, to_local
from physics_sim.world import World
from tests.physics_sim.sim_harness import make_world, pose_in_front

INPUT = StationPoint.CONVEYOR_INPUT
OUTPUT = StationPoint.CONVEYOR_OUTPUT


def _grip(
    world: World,
    rid: RobotId,
    action: GripperAction,
    point: StationPoint,
    machine: str | None = None,
) -> GripResult:
    world.apply(rid, Grip(7, action, point, machine))
    world.run(world.config.gripper.action_time + 0.1)
    results = [o for o in world.drain_outputs() if isinstance(o, GripResult)]
    assert len(results) == 1
    return results[0]


def _setup(offset: float = 0.0, lateral: float = 0.0) -> tuple[World, RobotId]:
    world = make_world()
    wp = world.new_workpiece(BaseColor.RED)
    world.put_workpiece("C-BS", OUTPUT, wp)
    pose = pose_in_front(world, "C-BS", OUTPUT, back=offset)
    pose = Pose2D(
        pose.x - lateral * math.sin(pose.yaw), pose.y + lateral * math.cos(pose.yaw), pose.yaw
    )
    rid = world.add_robot(Team.CYAN, 1, pose=pose)
    return world, rid


def test_pick_within_tolerance_succeeds() -> None:
    world, rid = _setup(offset=0.01)
    result = _grip(world, rid, GripperAction.PICK, OUTPUT)
    assert result.outcome is GripOutcome.SUCCEEDED
    assert result.holding is not None and result.holding.base is BaseColor.RED
    assert world.machines["C-BS"].contents[OUTPUT] is None


def test_pick_outside_tolerance_fails_and_knocks_the_workpiece_off() -> None:
    world, rid = _setup(lateral=0.045)  # beyond 2.5 cm, within the 6 cm knock radius
    result = _grip(world, rid, GripperAction.PICK, OUTPUT, "C-BS")
    assert result.outcome is GripOutcome.OUT_OF_TOLERANCE
    assert result.workpiece_fell and result.holding is None
    assert world.machines["C-BS"].contents[OUTPUT] is None
    (fallen,) = world.floor
    lx, ly = to_local(world.machines["C-BS"].pose, fallen.x, fallen.y)
    assert abs(lx) > MACHINE_DEPTH / 2 or abs(ly) > MACHINE_WIDTH / 2  # on the floor outside


def test_far_miss_leaves_the_workpiece() -> None:
    world, rid = _setup(offset=0.15)
    result = _grip(world, rid, GripperAction.PICK, OUTPUT)
    assert result.outcome is GripOutcome.OUT_OF_TOLERANCE
    assert not result.workpiece_fell
    assert world.machines["C-BS"].contents[OUTPUT] is not None


def test_place_within_tolerance_and_outside() -> None:
    world, rid = _setup()
    assert _grip(world, rid, GripperAction.PICK, OUTPUT).outcome is GripOutcome.SUCCEEDED
    # Put it back exactly where it was: succeeds.
    assert _grip(world, rid, GripperAction.PLACE, OUTPUT).outcome is GripOutcome.SUCCEEDED
    assert world.machines["C-BS"].contents[OUTPUT] is not None
    assert _grip(world, rid, GripperAction.PICK, OUTPUT).outcome is GripOutcome.SUCCEEDED
    # Now move 5 cm sideways and place: the gripper opens over nothing, the workpiece falls.
    robot = world.robot(rid)
    robot.body.position = (robot.body.position.x, robot.body.position.y + 0.05)
    result = _grip(world, rid, GripperAction.PLACE, OUTPUT)
    assert result.outcome is GripOutcome.OUT_OF_TOLERANCE
    assert result.workpiece_fell and result.holding is None
    assert len(world.floor) == 1


def test_place_on_an_occupied_point_keeps_the_workpiece() -> None:
    world, rid = _setup()
    assert _grip(world, rid, GripperAction.PICK, OUTPUT).outcome is GripOutcome.SUCCEEDED
    world.put_workpiece("C-BS", OUTPUT, world.new_workpiece(BaseColor.BLACK))
    result = _grip(world, rid, GripperAction.PLACE, OUTPUT)
    assert result.outcome is GripOutcome.POINT_OCCUPIED
    assert result.holding is not None


def test_wrong_heading_is_out_of_tolerance() -> None:
    world, rid = _setup()
    robot = world.robot(rid)
    robot.body.angle += 0.2  # the gripper point moves too, but mainly the robot is askew
    result = _grip(world, rid, GripperAction.PICK, OUTPUT)
    assert result.outcome is GripOutcome.OUT_OF_TOLERANCE


def test_busy_and_bookkeeping_outcomes() -> None:
    world, rid = _setup()
    world.apply(rid, Grip(1, GripperAction.PICK, OUTPUT))
    world.step()
    world.apply(rid, Grip(2, GripperAction.PICK, OUTPUT))
    world.run(world.config.gripper.action_time + 0.1)
    results = {o.seq: o.outcome for o in world.drain_outputs() if isinstance(o, GripResult)}
    assert results == {1: GripOutcome.SUCCEEDED, 2: GripOutcome.BUSY}
    assert _grip(world, rid, GripperAction.PICK, OUTPUT).outcome is GripOutcome.ALREADY_HOLDING
    assert _grip(world, rid, GripperAction.PLACE, StationPoint.RING_SLIDE, "C-BS").outcome is (
        GripOutcome.NO_SUCH_POINT
    )
    release = _grip(world, rid, GripperAction.RELEASE, OUTPUT)
    assert release.outcome is GripOutcome.SUCCEEDED and release.workpiece_fell
    assert _grip(world, rid, GripperAction.PLACE, OUTPUT).outcome is GripOutcome.NOT_HOLDING
