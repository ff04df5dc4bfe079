"""Tag sensor: ids and relative poses of visible tags; field of view, line of sight, noise."""

from __future__ import annotations

import math

import numpy as np

from field_model import Pose2D, Team, tag_ids
from physics_sim import SimConfig, World
from physics_sim.frames import SensorFrame, TagDetection

MACHINE = Pose2D(0.0, 3.0, 0.0)  # input face at x = 0.175 facing +x


def _world() -> World:
    world = World(SimConfig())
    world.place_machine("C-CS1", MACHINE)
    return world


def _tags(world: World, steps: int = 1) -> list[tuple[TagDetection, ...]]:
    out = []
    for _ in range(steps):
        world.step()
        out += [
            o.tags
            for o in world.drain_outputs()
            if isinstance(o, SensorFrame) and o.tags is not None
        ]
    return out


def test_tag_in_front_is_reported_with_its_pose() -> None:
    world = _world()
    world.add_robot(Team.CYAN, 1, pose=Pose2D(1.2, 3.0, math.pi))
    (tags,) = _tags(world)
    (tag,) = tags
    assert tag.tag_id == tag_ids("C-CS1")[0]  # the input tag
    # The tag is about 1.02 m ahead, straight on, its normal facing the robot.
    assert abs(tag.x - (1.2 - 0.18)) < 0.1
    assert abs(tag.y) < 0.05
    assert abs(abs(tag.yaw) - math.pi) < 0.1


def test_no_tag_outside_the_field_of_view_or_from_behind() -> None:
    world = _world()
    world.add_robot(Team.CYAN, 1, pose=Pose2D(1.2, 3.0, 0.0))  # looking away
    world.add_robot(Team.CYAN, 2, pose=Pose2D(0.0, 4.3, -math.pi / 2))  # beside: faces edge-on
    assert all(t == () for t in _tags(world))


def test_line_of_sight_is_blocked_by_a_robot_in_between() -> None:
    world = _world()
    world.add_robot(Team.CYAN, 1, pose=Pose2D(2.0, 3.0, math.pi))
    world.add_robot(Team.CYAN, 2, pose=Pose2D(1.0, 3.0, 0.0))
    seen = {t.tag_id for frame in _tags(world) for t in frame}
    # Robot 2 stands between robot 1 and the input tag; robot 2 faces away from it.
    assert tag_ids("C-CS1")[0] not in seen


def test_line_of_sight_is_blocked_by_another_machine() -> None:
    world = _world()
    world.place_machine("C-BS", Pose2D(1.0, 3.0, 0.0))
    world.add_robot(Team.CYAN, 1, pose=Pose2D(2.0, 3.0, math.pi))
    seen = {t.tag_id for frame in _tags(world) for t in frame}
    assert seen == {tag_ids("C-BS")[0]}


def test_noise_grows_with_distance() -> None:
    spreads = []
    for dist in (0.5, 2.5):
        world = _world()
        world.add_robot(Team.CYAN, 1, pose=Pose2D(0.175 + dist + 0.18, 3.0, math.pi))
        xs = [f[0].x for f in _tags(world, steps=120) if f]
        assert len(xs) > 10
        spreads.append(float(np.std(xs)))
    assert spreads[1] > 2 * spreads[0]
