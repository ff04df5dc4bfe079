"""Omni-drive: velocities are reached within the limits, and machines are solid."""

from __future__ import annotations

import math

from field_model import Pose2D, Team
from physics_sim import Drive, SimConfig, World
from physics_sim.geometry import MACHINE_DEPTH
from tests.support.sim_harness import make_world


def _empty_world() -> World:
    return World(SimConfig())


def test_commanded_velocity_is_reached_with_limited_acceleration() -> None:
    world = _empty_world()
    rid = world.add_robot(Team.CYAN, 1, pose=Pose2D(0.0, 3.0, 0.0))
    cfg = world.config.drive
    world.apply(rid, Drive(0.8, 0.0, 0.0))
    world.run(0.2)
    vx, vy, _ = world.robot(rid).velocity
    # After 0.2 s the acceleration limit allows at most max_accel * 0.2.
    assert vx <= cfg.max_accel * 0.2 + 0.02
    assert vx > 0.5 * cfg.max_accel * 0.2
    world.apply(rid, Drive(0.8, 0.0, 0.0))
    world.run(0.7)
    vx, vy, _ = world.robot(rid).velocity
    assert math.isclose(vx, 0.8, abs_tol=0.01)
    assert abs(vy) < 0.01


def test_velocity_is_in_the_robot_frame_and_clamped() -> None:
    world = _empty_world()
    rid = world.add_robot(Team.CYAN, 1, pose=Pose2D(0.0, 3.0, math.pi / 2))
    for _ in range(20):
        world.apply(rid, Drive(0.0, 5.0, 0.0))  # sideways left, far above max speed
        world.run(0.1)
    vx, vy, _ = world.robot(rid).velocity
    # Facing +y, "left" is -x in the field frame; speed is capped.
    assert math.isclose(vx, -world.config.drive.max_speed, abs_tol=0.02)
    assert abs(vy) < 0.02


def test_rotation_reaches_omega() -> None:
    world = _empty_world()
    rid = world.add_robot(Team.CYAN, 1, pose=Pose2D(0.0, 3.0, 0.0))
    for _ in range(10):
        world.apply(rid, Drive(0.0, 0.0, 1.5))
        world.run(0.1)
    assert math.isclose(world.robot(rid).velocity[2], 1.5, abs_tol=0.02)


def test_command_timeout_stops_the_robot() -> None:
    world = _empty_world()
    rid = world.add_robot(Team.CYAN, 1, pose=Pose2D(0.0, 3.0, 0.0))
    world.apply(rid, Drive(0.5, 0.0, 0.0))
    world.run(3.0)
    assert abs(world.robot(rid).velocity[0]) < 0.01
    assert world.robot(rid).pose.x < 0.5 * 3.0  # it did not keep driving


def test_robot_cannot_drive_through_a_machine() -> None:
    world = make_world()
    m = world.machines["C-RS1"]  # zone Z3, centre (1, 3.75), input facing +x
    start = Pose2D(m.pose.x + 1.2, m.pose.y, math.pi)
    rid = world.add_robot(Team.CYAN, 1, pose=start)
    for _ in range(40):
        world.apply(rid, Drive(1.0, 0.0, 0.0))
        world.run(0.1)
    p = world.robot(rid).pose
    radius = world.config.body.radius
    # Pressed against the input face: centre one radius in front of it, not beyond.
    assert p.x >= m.pose.x + MACHINE_DEPTH / 2 + radius - 0.02
    assert p.x < m.pose.x + MACHINE_DEPTH / 2 + radius + 0.05
    assert abs(world.robot(rid).velocity[0]) < 0.05


def test_robots_collide_and_push() -> None:
    world = _empty_world()
    a = world.add_robot(Team.CYAN, 1, pose=Pose2D(0.0, 3.0, 0.0))
    b = world.add_robot(Team.MAGENTA, 1, pose=Pose2D(1.0, 3.0, math.pi))
    for _ in range(30):
        world.apply(a, Drive(0.6, 0.0, 0.0))
        world.apply(b, Drive(0.0, 0.0, 0.0))
        world.run(0.1)
    pa, pb = world.robot(a).pose, world.robot(b).pose
    gap = math.hypot(pb.x - pa.x, pb.y - pa.y)
    assert gap >= 2 * world.config.body.radius - 0.02  # no interpenetration
    # The braking robot is pushed, but its wheels resist: far less than a free drive.
    assert 1.05 < pb.x < 1.0 + 0.6 * 3.0 * 0.5


def test_wheel_odometry_counts_slip_when_blocked() -> None:
    world = make_world()
    m = world.machines["C-RS1"]
    rid = world.add_robot(Team.CYAN, 1, pose=Pose2D(m.pose.x + 0.7, m.pose.y, math.pi))
    for _ in range(30):
        world.apply(rid, Drive(0.5, 0.0, 0.0))
        world.run(0.1)
    true_travel = m.pose.x + 0.7 - world.robot(rid).pose.x
    odo = world.robot(rid).read_odometry().pose
    odo_travel = m.pose.x + 0.7 - odo.x
    assert true_travel < 0.35
    assert odo_travel > 1.0  # the wheels kept turning against the machine
