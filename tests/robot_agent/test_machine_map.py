"""Tag filter, exponential-decay pose fusion, zone of a point and named way-points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from field_model import (
    Pose2D,
    Side,
    Team,
    normalize_angle,
    tag_pose,
    zone_center,
)
from robot_agent.skills.machine_map import MachineMap, TagFilter, TagSighting
from robot_agent.skills.waypoints import NavigationGoal, WaypointTable
from robot_agent.skills.zones import zone_name, zone_of_point
from tests.support.machine_sightings import MACHINE, facing, sighting


def test_one_sighting_of_either_side_gives_the_machine_pose() -> None:
    for side in Side:
        robot = facing(MACHINE, side, 1.0, bearing=0.3)
        m = MachineMap()
        assert m.observe(robot, [sighting(robot, "C-RS1", MACHINE, side)], 0.0) == ["C-RS1"]
        pose = m.pose("C-RS1")
        assert pose is not None
        assert (pose.x, pose.y) == pytest.approx((MACHINE.x, MACHINE.y), abs=1e-9)
        assert normalize_angle(pose.yaw - MACHINE.yaw) == pytest.approx(0.0, abs=1e-9)


def test_far_and_oblique_tags_are_not_trusted() -> None:
    f = TagFilter()
    m = MachineMap(tag_filter=f)
    far = facing(MACHINE, Side.INPUT, 3.0)
    oblique = facing(MACHINE, Side.INPUT, 1.0, bearing=math.radians(60))
    unknown = TagSighting(999, 1.0, 0.0, math.pi)
    sightings = [sighting(far, "C-RS1", MACHINE, Side.INPUT)]
    assert m.observe(far, sightings, 0.0) == []
    assert m.observe(oblique, [sighting(oblique, "C-RS1", MACHINE, Side.INPUT)], 0.0) == []
    assert m.observe(far, [unknown], 0.0) == []
    assert m.machines == {}
    assert f.accepts(sighting(facing(MACHINE, Side.INPUT, 2.4, 0.7), "C-RS1", MACHINE, Side.INPUT))


def test_exponential_decay_smooths_noisy_sightings_and_follows_a_moved_machine() -> None:
    rng = np.random.default_rng(4)
    m = MachineMap(alpha=0.2)
    robot = facing(MACHINE, Side.INPUT, 1.2)
    errors = []
    for k in range(60):
        m.observe(robot, [sighting(robot, "C-RS1", MACHINE, Side.INPUT, 0.03, rng)], float(k))
        pose = m.pose("C-RS1")
        assert pose is not None
        errors.append(math.hypot(pose.x - MACHINE.x, pose.y - MACHINE.y))
    # Single sightings are 3 cm off in x and y each; the fused pose about a third of that.
    assert float(np.mean(errors[30:])) < 0.02 and max(errors[30:]) < 0.04
    assert m.get("C-RS1") is not None and m.get("C-RS1").sightings == 60  # type: ignore[union-attr]
    # The estimate decays towards a new position: (1 - 0.2)^k of the jump remains.
    moved = Pose2D(MACHINE.x + 0.5, MACHINE.y, MACHINE.yaw)
    robot = facing(moved, Side.INPUT, 1.2)
    for k in range(10):
        m.observe(robot, [sighting(robot, "C-RS1", moved, Side.INPUT)], 100.0 + k)
    pose = m.pose("C-RS1")
    assert pose is not None
    assert moved.x - pose.x == pytest.approx(0.5 * 0.8**10, abs=0.03)


def test_fused_yaw_stays_on_the_circle() -> None:
    m = MachineMap(alpha=0.5)
    near_pi = Pose2D(3.0, 2.25, math.pi - 0.01)
    other = Pose2D(3.0, 2.25, -math.pi + 0.01)
    for pose in (near_pi, other):
        robot = facing(pose, Side.INPUT, 1.0)
        m.observe(robot, [sighting(robot, "C-RS1", pose, Side.INPUT)], 0.0)
    fused = m.pose("C-RS1")
    assert fused is not None and abs(fused.yaw) == pytest.approx(math.pi, abs=1e-6)


def test_sightings_from_the_simulator_s_tag_sensor() -> None:
    from physics_sim import SimConfig, World
    from physics_sim.frames import SensorFrame

    world = World(SimConfig(seed=2))
    world.place_machine("C-CS1", MACHINE)
    world.add_robot(Team.CYAN, 1, pose=facing(MACHINE, Side.OUTPUT, 1.0, bearing=0.2))
    m = MachineMap()
    for _ in range(120):
        world.step()
        for out in world.drain_outputs():
            if isinstance(out, SensorFrame) and out.tags:
                seen = [TagSighting(t.tag_id, t.x, t.y, t.yaw) for t in out.tags]
                m.observe(out.localisation, seen, out.time_ns / 1e9)
    est = m.get("C-CS1")
    assert est is not None and est.sightings >= 10 and est.last_side is Side.OUTPUT
    assert math.hypot(est.pose.x - MACHINE.x, est.pose.y - MACHINE.y) < 0.06
    assert abs(normalize_angle(est.pose.yaw - MACHINE.yaw)) < math.radians(4)
    assert m.zone_of("C-CS1") == 6 and m.in_zone(6) == ["C-CS1"]


# --- zone of a point and way-points -------------------------------------------------------------


def test_zone_of_a_point() -> None:
    assert zone_of_point(1.0, 0.75) == 1
    assert zone_of_point(-5.0, 5.25) == 24
    assert zone_of_point(4.5, -0.5) is None  # insertion area
    assert zone_name(zone_of_point(3.0, 2.25)) == "Z6"
    assert zone_name(None) == ""


def test_waypoints_of_zones_starts_and_seen_machines() -> None:
    machines = MachineMap()
    table = WaypointTable(Team.CYAN, machines)
    assert table.resolve("Z6") is not None
    assert (table.resolve("Z6").x, table.resolve("Z6").y) == zone_center(6)  # type: ignore[union-attr]
    assert table.exists("C-START2") and not table.exists("M-START2")
    assert not table.exists("C-RS1-input")
    assert table.zone_of("C-RS1-input") is None
    robot = facing(MACHINE, Side.INPUT, 1.0)
    machines.observe(robot, [sighting(robot, "C-RS1", MACHINE, Side.INPUT)], 0.0)
    goal = table.resolve("C-RS1-output")
    assert goal is not None and goal.yaw is not None
    out_tag = tag_pose(MACHINE, side_output=True)
    assert math.hypot(goal.x - out_tag.x, goal.y - out_tag.y) == pytest.approx(table.safe_distance)
    assert normalize_angle(goal.yaw - (out_tag.yaw + math.pi)) == pytest.approx(0.0, abs=1e-9)
    assert table.zone_of("C-RS1-output") == 6  # the machine's zone, not the spot's
    assert table.zone_of("Z13") == 13
    assert not table.exists("nowhere") and table.zone_of("nowhere") is None
    table.define("parking", NavigationGoal(3.0, 0.6))
    assert table.resolve("parking") == NavigationGoal(3.0, 0.6) and table.zone_of("parking") == 5
