"""Gripper: pick and place succeed within tolerance and fail outside it."""

from __future__ import annotations

import itertools
import math

import pytest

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
from physics_sim.geometry import MACHINE_DEPTH, MACHINE_WIDTH, to_local, to_world
from physics_sim.world import World
from tests.support.sim_harness import f16_poses, make_world, pose_in_front

INPUT = StationPoint.CONVEYOR_INPUT
_SEQ = itertools.count(7)  # every command its own seq, so an echo of the wrong one fails
OUTPUT = StationPoint.CONVEYOR_OUTPUT


def _grip(
    world: World,
    rid: RobotId,
    action: GripperAction,
    point: StationPoint,
    machine: str | None = None,
) -> GripResult:
    start_ns, seq = world.time_ns, next(_SEQ)
    world.apply(rid, Grip(seq, action, point, machine))
    world.run(world.config.gripper.action_time + 0.1)
    results = [o for o in world.drain_outputs() if isinstance(o, GripResult)]
    assert len(results) == 1
    result = results[0]
    # The result names the robot, echoes the command's seq and is stamped when the action ends.
    assert (result.robot, result.seq) == (rid, seq)
    took = (result.time_ns - start_ns) / 1e9
    assert world.config.gripper.action_time <= took <= world.config.gripper.action_time + 0.05
    return result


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
    assert result.outcome is GripOutcome.SUCCEEDED and result.workpiece_fell is False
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
    placed = _grip(world, rid, GripperAction.PLACE, OUTPUT)
    assert (placed.outcome, placed.workpiece_fell, placed.holding) == (
        GripOutcome.SUCCEEDED,
        False,
        None,
    )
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
    assert result.outcome is GripOutcome.POINT_OCCUPIED and result.workpiece_fell is False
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
    held = world.robot(rid).holding
    for action, point, machine, outcome in (
        (GripperAction.PICK, OUTPUT, None, GripOutcome.ALREADY_HOLDING),
        (GripperAction.PLACE, StationPoint.RING_SLIDE, "C-BS", GripOutcome.NO_SUCH_POINT),
        (GripperAction.PLACE, OUTPUT, "C-XX", GripOutcome.NO_SUCH_POINT),
    ):
        result = _grip(world, rid, action, point, machine)
        assert (result.outcome, result.workpiece_fell) == (outcome, False)
        assert result.holding is not None and result.holding.id == held.id  # type: ignore[union-attr]
    gx, gy = world.robot(rid).gripper_point()
    release = _grip(world, rid, GripperAction.RELEASE, OUTPUT)
    assert release.outcome is GripOutcome.SUCCEEDED and release.workpiece_fell
    assert release.holding is None and world.robot(rid).holding is None
    (fallen,) = world.floor  # straight down from the open gripper
    assert fallen.workpiece.id == held.id and (fallen.x, fallen.y) == pytest.approx((gx, gy))  # type: ignore[union-attr]
    result = _grip(world, rid, GripperAction.PLACE, OUTPUT)
    assert (result.outcome, result.workpiece_fell) == (GripOutcome.NOT_HOLDING, False)


def test_pick_at_an_empty_point_within_tolerance_finds_nothing() -> None:
    world, rid = _setup()
    world.machines["C-BS"].contents[OUTPUT] = None
    result = _grip(world, rid, GripperAction.PICK, OUTPUT)
    assert (result.outcome, result.workpiece_fell, result.holding) == (
        GripOutcome.NOTHING_THERE,
        False,
        None,
    )


@pytest.mark.parametrize(("lateral", "falls"), [(0.055, True), (0.065, False)])
def test_a_miss_within_6_cm_knocks_the_workpiece_off(lateral: float, falls: bool) -> None:
    world, rid = _setup(lateral=lateral)
    wp = world.machines["C-BS"].contents[OUTPUT]
    result = _grip(world, rid, GripperAction.PICK, OUTPUT, "C-BS")
    assert (result.outcome, result.workpiece_fell) == (GripOutcome.OUT_OF_TOLERANCE, falls)
    assert (world.machines["C-BS"].contents[OUTPUT] is None) is falls
    assert [f.workpiece.id for f in world.floor] == ([wp.id] if falls else [])  # type: ignore[union-attr]


# docs/robot-link.md: "The gripper acts on a point only when it is within 2.5 cm and 6 degrees of
# it". Stated here, not read from the product's config, so a changed tolerance fails these tests.
TOLERANCE_M = 0.025
TOLERANCE_DEG = 6.0


def _robot_at(
    offset: tuple[float, float], yaw_error_deg: float, machine_yaw: float = 0.0
) -> tuple[World, RobotId]:
    """A robot whose gripper point is ``offset`` (metres, field frame) from C-BS's output point
    and whose heading is ``yaw_error_deg`` off facing the machine."""
    poses = f16_poses()
    poses["C-BS"] = Pose2D(poses["C-BS"].x, poses["C-BS"].y, machine_yaw)
    world = make_world(poses=poses)
    world.put_workpiece("C-BS", OUTPUT, world.new_workpiece(BaseColor.RED))
    px, py, face = world.machines["C-BS"].point_pose(OUTPUT)
    yaw = face + math.pi + math.radians(yaw_error_deg)
    reach = world.config.gripper.reach
    gx, gy = px + offset[0], py + offset[1]
    rid = world.add_robot(
        Team.CYAN, 1, pose=Pose2D(gx - reach * math.cos(yaw), gy - reach * math.sin(yaw), yaw)
    )
    return world, rid


def _pick_outcome(
    offset: tuple[float, float], yaw_error_deg: float, machine_yaw: float = 0.0
) -> GripOutcome:
    world, rid = _robot_at(offset, yaw_error_deg, machine_yaw)
    px, py, _ = world.machines["C-BS"].point_pose(OUTPUT)
    outcome = _grip(world, rid, GripperAction.PICK, OUTPUT, "C-BS").outcome
    gx, gy = world.robot(rid).gripper_point()
    # The robot stood still: the verdict is about the distance the test set up.
    assert math.isclose(math.hypot(gx - px, gy - py), math.hypot(*offset), abs_tol=2e-4)
    return outcome


@pytest.mark.parametrize("direction", [0.0, 90.0, 180.0, 270.0])
def test_distance_tolerance_is_2_5_cm(direction: float) -> None:
    a = math.radians(direction)
    for distance, expected in [
        (TOLERANCE_M - 0.0008, GripOutcome.SUCCEEDED),
        (TOLERANCE_M + 0.0008, GripOutcome.OUT_OF_TOLERANCE),
    ]:
        offset = (distance * math.cos(a), distance * math.sin(a))
        assert _pick_outcome(offset, 0.0) is expected, (distance, direction)


@pytest.mark.parametrize("machine_yaw", [0.0, 0.5, -2.0])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_heading_tolerance_is_6_degrees_with_the_gripper_on_the_point(
    sign: float, machine_yaw: float
) -> None:
    # The gripper point stays exactly on the station point: only the heading decides.
    inside = _pick_outcome((0.0, 0.0), sign * (TOLERANCE_DEG - 0.3), machine_yaw)
    outside = _pick_outcome((0.0, 0.0), sign * (TOLERANCE_DEG + 0.3), machine_yaw)
    assert (inside, outside) == (GripOutcome.SUCCEEDED, GripOutcome.OUT_OF_TOLERANCE)


HX, HY = MACHINE_DEPTH / 2, MACHINE_WIDTH / 2


def _drop_at(lx: float, ly: float) -> tuple[float, float]:
    """A PLACE that misses with the gripper at (lx, ly) in C-BS's frame (input face at +x);
    where the workpiece lands, in the same frame."""
    world = make_world()
    m = world.machines["C-BS"].pose
    face = 1.0 if lx > 0 else -1.0
    reach = world.config.gripper.reach
    x, y = to_world(m, lx + face * reach, ly)  # the robot stands outside, facing the machine
    yaw = m.yaw + (math.pi if face > 0 else 0.0)
    rid = world.add_robot(Team.CYAN, 1, pose=Pose2D(x, y, yaw))
    world.robot(rid).holding = world.new_workpiece(BaseColor.SILVER)
    held = world.robot(rid).holding
    point = StationPoint.CONVEYOR_INPUT if face > 0 else OUTPUT
    result = _grip(world, rid, GripperAction.PLACE, point, "C-BS")
    assert result.outcome is GripOutcome.OUT_OF_TOLERANCE and result.workpiece_fell
    (fallen,) = world.floor
    assert fallen.workpiece is held
    return to_local(m, fallen.x, fallen.y)


def test_a_workpiece_dropped_over_the_machine_lands_beside_the_face_it_fell_from() -> None:
    # Over the conveyor end (within 3 cm of the face, inside the width): 4 cm off the face.
    assert _drop_at(-(HX + 0.02), 0.2) == pytest.approx((-(HX + 0.04), 0.2), abs=2e-3)
    assert _drop_at(HX + 0.02, -0.25) == pytest.approx((HX + 0.04, -0.25), abs=2e-3)
    assert _drop_at(-(HX + 0.02), HY - 0.01) == pytest.approx((-(HX + 0.04), HY - 0.01), abs=2e-3)
    assert _drop_at(-(HX + 0.02), 0.3) == pytest.approx((-(HX + 0.04), 0.3), abs=2e-3)


def test_a_workpiece_dropped_beside_the_machine_lands_where_the_gripper_is() -> None:
    # More than 3 cm in front of the face, or beyond the machine's width: straight down.
    assert _drop_at(-(HX + 0.05), 0.2) == pytest.approx((-(HX + 0.05), 0.2), abs=2e-3)
    assert _drop_at(-(HX + 0.02), HY + 0.02) == pytest.approx((-(HX + 0.02), HY + 0.02), abs=2e-3)
    assert _drop_at(HX + 0.02, -(HY + 0.02)) == pytest.approx((HX + 0.02, -(HY + 0.02)), abs=2e-3)


def test_place_on_the_ring_slide_feeds_the_station() -> None:
    world = make_world()
    pose = pose_in_front(world, "C-RS1", StationPoint.RING_SLIDE)
    rid = world.add_robot(Team.CYAN, 1, pose=pose)
    world.robot(rid).holding = world.new_workpiece(BaseColor.RED)
    result = _grip(world, rid, GripperAction.PLACE, StationPoint.RING_SLIDE, "C-RS1")
    assert (result.outcome, result.workpiece_fell, result.holding) == (
        GripOutcome.SUCCEEDED,
        False,
        None,
    )
    assert world.robot(rid).holding is None and world.floor == []
