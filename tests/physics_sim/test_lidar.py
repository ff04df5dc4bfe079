"""Lidar ranges against known geometry, and against pymunk's own ray queries."""

from __future__ import annotations

import math

import numpy as np
import pymunk

from field_model import Pose2D, Team
from physics_sim import SimConfig, World
from physics_sim.config import LidarConfig
from physics_sim.frames import SensorFrame
from physics_sim.geometry import MACHINE_DEPTH
from tests.support.sim_harness import make_world

NOISELESS = LidarConfig(noise_sigma=0.0, range_max=12.0)


def _scan(world: World, robot_index: int = 0) -> np.ndarray:
    world.step()
    frames = [o for o in world.drain_outputs() if isinstance(o, SensorFrame)]
    ranges = frames[robot_index].ranges
    assert ranges is not None
    return ranges


def _beam(lidar: LidarConfig, angle: float) -> int:
    return round((angle - lidar.angle_min) / lidar.angle_increment) % lidar.beams


def test_range_to_a_machine_face_and_a_wall() -> None:
    world = make_world(SimConfig(lidar=NOISELESS))
    m = world.machines["C-RS1"]  # Z3 centre (1, 3.75), yaw 0: input face at x = 1.175
    world.add_robot(Team.CYAN, 1, pose=Pose2D(2.5, m.pose.y, 0.0))
    ranges = _scan(world)
    lid = world.config.lidar
    behind = ranges[_beam(lid, math.pi)]  # beam pointing at the machine (-x)
    assert math.isclose(behind, 2.5 - (m.pose.x + MACHINE_DEPTH / 2), abs_tol=1e-4)
    # Straight ahead (+x): the east field wall at x = 6 or, through its opening, the hall's.
    ahead = ranges[_beam(lid, 0.0)]
    assert math.isfinite(ahead)
    assert ahead >= 6.0 - 2.5 - 1e-4


def test_another_robot_is_seen_as_a_circle() -> None:
    world = World(SimConfig(lidar=NOISELESS))
    world.add_robot(Team.CYAN, 1, pose=Pose2D(0.0, 3.0, 0.0))
    world.add_robot(Team.CYAN, 2, pose=Pose2D(1.5, 3.0, 0.0))
    ranges = _scan(world)
    r = world.config.body.radius
    assert math.isclose(ranges[_beam(world.config.lidar, 0.0)], 1.5 - r, abs_tol=1e-4)


def test_scan_matches_pymunk_segment_queries() -> None:
    world = make_world(SimConfig(lidar=NOISELESS))
    rng = np.random.default_rng(5)
    poses = []
    while len(poses) < 4:
        x, y = rng.uniform(-5.5, 5.5), rng.uniform(0.3, 5.7)
        if world.space.point_query_nearest((x, y), 0.3, pymunk.ShapeFilter()) is None:
            poses.append(Pose2D(float(x), float(y), float(rng.uniform(-math.pi, math.pi))))
    for i, p in enumerate(poses):
        world.add_robot(Team.CYAN, i + 1, pose=p)
    world.step()
    frames = [o for o in world.drain_outputs() if isinstance(o, SensorFrame)]
    lid = world.config.lidar
    for frame in frames:
        robot = world.robot(frame.robot)
        own = pymunk.ShapeFilter()
        pos, yaw = robot.body.position, robot.body.angle
        assert frame.ranges is not None
        for k in range(0, lid.beams, 7):
            a = yaw + lid.angle_min + k * lid.angle_increment
            end = (pos.x + lid.range_max * math.cos(a), pos.y + lid.range_max * math.sin(a))
            hits = [
                h
                for h in world.space.segment_query(pos, end, 0.0, own)
                if h.shape is not robot.shape and h.alpha > 0
            ]
            expected = min((h.alpha * lid.range_max for h in hits), default=math.inf)
            got = float(frame.ranges[k])
            if math.isinf(expected):
                assert math.isinf(got)
            else:
                assert abs(got - expected) < 1e-5, (k, got, expected)


def test_noise_and_range_limits() -> None:
    lid = LidarConfig(noise_sigma=0.02, range_max=3.0)
    world = World(SimConfig(lidar=lid))
    world.add_robot(Team.CYAN, 1, pose=Pose2D(0.0, 3.0, 0.0))
    world.add_robot(Team.CYAN, 2, pose=Pose2D(1.0, 3.0, 0.0))
    ranges = _scan(world)
    finite = ranges[np.isfinite(ranges)]
    assert finite.max() <= 3.0
    # Towards the other robot: true 0.77, noise sigma 2 cm.
    assert abs(ranges[_beam(lid, 0.0)] - 0.77) < 0.1
    assert np.isinf(ranges[_beam(lid, math.pi / 2)])  # the far wall is beyond 3 m
