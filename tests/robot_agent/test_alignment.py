"""The three-stage alignment controller: each control law alone, then closed loop on the
simulator's robot and lidar."""

from __future__ import annotations

import math

import numpy as np
import pytest

from field_model import Pose2D, StationPoint, Team, approach_pose, point_world
from robot_agent.executive import SkillStatus
from robot_agent.skills.alignment import (
    AlignmentController,
    AlignmentGains,
    AlignmentTarget,
    FaceError,
    MachineAlignment,
    fine_distance,
    point_lateral,
)
from robot_agent.skills.scan import LaserScan
from robot_agent.vocabulary import AlignStage
from tests.support.synthetic_scans import machine_segments, scan_at

G = AlignmentGains()


def test_stage_one_is_a_p_law_on_x_only() -> None:
    ctl = AlignmentController(AlignStage.SAFE_DISTANCE, AlignmentTarget(G.safe_distance))
    cmd, done = ctl.update(FaceError(G.safe_distance + 0.1, 0.2, 0.3), 0.1)
    assert not done
    # eq. 6.1 in the face frame, turned into the robot frame by the heading error
    v = G.safe_p * 0.1
    assert (cmd.vx, cmd.vy, cmd.omega) == pytest.approx((v * math.cos(0.3), v * math.sin(0.3), 0))
    far, _ = ctl.update(FaceError(3.0, 0.0, 0.0), 0.1)
    assert far.vx == pytest.approx(G.safe_speed)  # limited
    for _ in range(G.settle_steps - 1):
        _, done = ctl.update(FaceError(G.safe_distance + 0.01, 0.0, 0.0), 0.1)
        assert not done
    cmd, done = ctl.update(FaceError(G.safe_distance + 0.01, 0.0, 0.0), 0.1)
    assert done and (cmd.vx, cmd.vy, cmd.omega) == (0.0, 0.0, 0.0)


def test_stage_two_integrates_a_constant_error_on_every_axis() -> None:
    ctl = AlignmentController(AlignStage.RAW_SAFE_DISTANCE, AlignmentTarget(0.5))
    first, _ = ctl.update(FaceError(0.52, 0.02, 0.0), 0.1)
    later = first
    for _ in range(20):
        later, _ = ctl.update(FaceError(0.52, 0.02, 0.0), 0.1)
    assert first.vx == pytest.approx(G.raw_p * 0.02 + G.raw_i * 0.02 * 0.1)
    assert later.vx == pytest.approx(G.raw_p * 0.02 + G.raw_i * 0.02 * 2.1)
    assert later.vy > first.vy > 0
    turn = AlignmentController(AlignStage.RAW_SAFE_DISTANCE, AlignmentTarget(0.5))
    first, _ = turn.update(FaceError(0.5, 0.0, 0.05), 0.1)
    for _ in range(20):
        later, _ = turn.update(FaceError(0.5, 0.0, 0.05), 0.1)
    assert later.omega > first.omega > 0


def _fine_overshoot(gains: AlignmentGains, seconds: float = 30.0) -> tuple[float, bool]:
    """A kinematic 1-D plant x' = v from the safe distance: overshoot past the target, settled?"""
    ctl = AlignmentController(AlignStage.FINE, AlignmentTarget(0.26), gains)
    x, dt, lowest, done = 0.55, 0.1, math.inf, False  # from the safe distance
    for _ in range(int(seconds / dt)):
        cmd, done = ctl.update(FaceError(x, 0.0, 0.0), dt)
        if done:
            break
        x -= cmd.vx * dt  # driving forward (+v_x) brings the robot closer to the face
        lowest = min(lowest, x)
    return max(0.26 - lowest, 0.0), done


def test_stage_three_saturates_and_anti_windup_limits_the_overshoot() -> None:
    ctl = AlignmentController(AlignStage.FINE, AlignmentTarget(0.26))
    cmd, _ = ctl.update(FaceError(0.8, 0.0, 0.0), 0.1)
    assert cmd.vx == pytest.approx(G.fine_speed)  # eq. 6.5: saturated at v_max
    with_aw, settled = _fine_overshoot(G)
    without_aw, _ = _fine_overshoot(AlignmentGains(fine_anti_windup=0.0))
    assert settled
    assert with_aw < 0.005 < without_aw


def test_the_literal_pure_integral_law_never_settles() -> None:
    """Why the fine stage keeps a P term: I alone on a velocity-commanded base oscillates."""
    overshoot, settled = _fine_overshoot(AlignmentGains(fine_p=0.0), seconds=60.0)
    assert not settled and overshoot > 0.05


def test_station_point_targets() -> None:
    assert fine_distance(StationPoint.CONVEYOR_INPUT, 0.28) == pytest.approx(0.26)
    assert point_lateral(StationPoint.CONVEYOR_INPUT) == pytest.approx(-0.025)
    assert point_lateral(StationPoint.CONVEYOR_OUTPUT) == pytest.approx(0.025)
    assert point_lateral(StationPoint.SHELF_RIGHT) == pytest.approx(0.275)


def test_the_alignment_skill_fails_when_the_machine_stays_out_of_sight() -> None:
    skill = MachineAlignment(AlignStage.SAFE_DISTANCE, None, lost_limit=1.0)
    empty = scan_at(Pose2D(0.0, 3.0, 0.0))
    states = [skill.step(empty, True, t)[1].status for t in (0.0, 0.5, 0.9, 1.0)]
    assert states == [SkillStatus.RUNNING] * 3 + [SkillStatus.FAIL]
    seen = scan_at(Pose2D(1.775, 3.75, math.pi), machine_segments(Pose2D(1.0, 3.75, 0.0)))
    skill = MachineAlignment(AlignStage.SAFE_DISTANCE, None)
    cmd, state = skill.step(seen, True, 0.0)
    assert state.status is SkillStatus.RUNNING and cmd.vx > 0  # 0.6 m away: closer to 0.55


POINTS = [
    StationPoint.CONVEYOR_INPUT,
    StationPoint.CONVEYOR_OUTPUT,
    StationPoint.SHELF_LEFT,
    StationPoint.SHELF_RIGHT,
    StationPoint.RING_SLIDE,
]


@pytest.mark.parametrize("trial", range(8))
def test_closed_loop_on_the_simulator_ends_within_1_cm_and_1_degree(trial: int) -> None:
    from physics_sim import SimConfig, World
    from physics_sim.commands import Drive
    from physics_sim.frames import SensorFrame

    rng = np.random.default_rng(100 + trial)
    world = World(SimConfig(seed=trial))
    machine = Pose2D(1.0, 3.75, float(rng.uniform(-math.pi, math.pi)))
    world.place_machine("C-RS1", machine)
    point = POINTS[trial % len(POINTS)]
    # The way-point in front of the machine side, at the safe distance, give or take.
    side_point = (
        StationPoint.CONVEYOR_OUTPUT
        if point is StationPoint.CONVEYOR_OUTPUT
        else StationPoint.CONVEYOR_INPUT
    )
    near = approach_pose(machine, side_point, 0.28, back=0.3)
    start = Pose2D(
        near.x + rng.uniform(-0.1, 0.1),
        near.y + rng.uniform(-0.1, 0.1),
        near.yaw + rng.uniform(-0.2, 0.2),
    )
    rid = world.add_robot(Team.CYAN, 1, pose=start)
    lid = world.config.lidar
    for stage in (AlignStage.SAFE_DISTANCE, AlignStage.RAW_SAFE_DISTANCE, AlignStage.FINE):
        skill = MachineAlignment(stage, point, reach=world.config.gripper.reach)
        status = SkillStatus.RUNNING
        for _ in range(60 * 20):  # at most 20 s per stage, the plans' timeout
            world.step()
            for out in world.drain_outputs():
                if isinstance(out, SensorFrame) and out.ranges is not None:
                    scan = LaserScan(
                        out.ranges.astype(np.float64), lid.angle_min, lid.angle_increment
                    )
                    cmd, state = skill.step(scan, True, out.time_ns / 1e9)
                    world.apply(rid, Drive(cmd.vx, cmd.vy, cmd.omega))
                    status = state.status
            if status is not SkillStatus.RUNNING:
                break
        assert status is SkillStatus.SUCCESS, stage
    world.run(0.5)
    robot = world.robot(rid)
    gx, gy = robot.gripper_point()
    px, py, face = point_world(machine, point)
    assert math.hypot(gx - px, gy - py) < 0.01
    assert abs(math.remainder(robot.body.angle - face - math.pi, 2 * math.pi)) < math.radians(1)
