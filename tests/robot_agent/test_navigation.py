"""Way-point navigation: the known map, the global planner, the local avoidance law, and the
navigation skill closed loop on the simulator (machines of both teams, robots passing)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from field_model import Pose2D, Team, insertion_area, zone_center
from robot_agent.executive import SkillStatus
from robot_agent.skills.navigation.avoidance import avoid, free_corridor
from robot_agent.skills.navigation.grid import (
    CLEARANCE,
    ROBOT_RADIUS,
    known_map,
    with_obstacles,
)
from robot_agent.skills.navigation.navigator import NavigationParams, WaypointNavigation
from robot_agent.skills.navigation.planner import NoPath, plan_path
from robot_agent.skills.scan import LaserScan
from robot_agent.skills.waypoints import NavigationGoal
from tests.support.synthetic_scans import F16, scan_at

INFLATION = ROBOT_RADIUS + CLEARANCE


def f16(seed: int) -> dict[str, Pose2D]:
    rng = np.random.default_rng(seed)
    return {
        n: Pose2D(*zone_center(z), float(rng.uniform(-math.pi, math.pi))) for n, z in F16.items()
    }


# --- the known map and the planner --------------------------------------------------------------


def test_the_map_blocks_machines_the_border_and_the_other_team_s_insertion_area() -> None:
    machine = Pose2D(3.0, 2.25, 0.0)
    grid = known_map(Team.CYAN, [machine])
    assert not grid.free(3.0, 2.25)
    assert not grid.free(3.0 + 0.175 + INFLATION - 0.02, 2.25)  # inside the inflation
    assert grid.free(3.0 + 0.175 + INFLATION + 0.06, 2.25)
    assert grid.free(4.5, -0.5)  # own insertion area
    assert not grid.free(-4.5, -0.5)  # the other team's
    assert not grid.free(0.0, 0.1)  # too close to the walled near edge
    assert not grid.free(6.5, 3.0)  # outside the field
    assert known_map(Team.MAGENTA).free(-4.5, -0.5)


def test_a_plan_goes_around_machines_in_free_straight_legs() -> None:
    poses = f16(1)
    grid = known_map(Team.CYAN, poses.values())
    path = plan_path(grid, (4.5, -0.5), (-5.0, 3.0))
    assert path[0] == (4.5, -0.5)
    assert math.dist(path[-1], (-5.0, 3.0)) < 0.05
    for a, b in itertools.pairwise(path):
        assert grid.segment_free(a, b)
    assert len(path) <= 8  # shortcuts leave a few corners, not a staircase


def test_goals_and_starts_inside_obstacles_snap_to_free_space() -> None:
    poses = f16(1)
    grid = known_map(Team.CYAN, poses.values())
    under_machine = zone_center(F16["C-RS1"])  # the zone's centre is under C-RS1
    path = plan_path(grid, (4.5, -0.5), under_machine)
    assert grid.free(*path[-1]) and math.dist(path[-1], under_machine) < 1.0
    # A robot aligned at a machine stands inside the inflation: it starts from the nearest
    # free cell.
    at_machine = (poses["C-RS1"].x + 0.45 * math.cos(poses["C-RS1"].yaw),
                  poses["C-RS1"].y + 0.45 * math.sin(poses["C-RS1"].yaw))  # fmt: skip
    path = plan_path(grid, at_machine, (4.5, -0.5))
    assert path[0] == at_machine and grid.free(*path[1])


def test_what_the_lidar_sees_can_block_the_map_too() -> None:
    grid = known_map(Team.CYAN)
    wall = np.array([[1.0, y] for y in np.arange(1.0, 5.0, 0.02)])
    blocked = with_obstacles(grid, wall, ROBOT_RADIUS)
    assert grid.free(1.0, 3.0) and not blocked.free(1.0, 3.0)
    assert not blocked.free(1.0 + ROBOT_RADIUS - 0.02, 3.0) and blocked.free(1.4, 3.0)
    path = plan_path(blocked, (0.0, 3.0), (2.0, 3.0))
    assert all(blocked.segment_free(a, b) for a, b in itertools.pairwise(path))
    assert min(abs(p[1] - 3.0) for p in path[1:-1]) > 1.9  # round one end of the wall


def test_no_path_into_the_other_team_s_insertion_area() -> None:
    grid = known_map(Team.CYAN)
    x0, x1, y0, y1 = insertion_area(Team.MAGENTA)
    with pytest.raises(NoPath, match="not reachable"):
        plan_path(grid, (4.5, -0.5), ((x0 + x1) / 2, (y0 + y1) / 2 - 0.2))


# --- the local avoidance law --------------------------------------------------------------------


def test_nothing_around_leaves_the_wanted_velocity_alone() -> None:
    assert avoid((0.5, 0.1), scan_at(Pose2D(0.0, 3.0, 0.0))) == (0.5, 0.1)
    assert avoid((0.0, 0.0), None) == (0.0, 0.0)


def test_an_obstacle_straight_ahead_slows_and_swerves_to_the_right() -> None:
    scan = scan_at(Pose2D(0.0, 3.0, 0.0), circles=[(0.8, 3.0, 0.23)])
    vx, vy = avoid((0.8, 0.0), scan)
    assert 0.0 < vx < 0.8 and vy < 0.0  # right is -y


def test_an_obstacle_clearly_on_the_right_is_passed_on_the_left() -> None:
    scan = scan_at(Pose2D(0.0, 3.0, 0.0), circles=[(0.8, 2.75, 0.23)])
    _, vy = avoid((0.8, 0.0), scan)
    assert vy > 0.0


def test_the_robot_brakes_before_a_wall_across_its_way() -> None:
    wall = [((0.3, 0.0), (0.3, 6.0))]
    far = avoid((0.8, 0.0), scan_at(Pose2D(-0.9, 3.0, 0.0), wall))
    nearer = avoid((0.8, 0.0), scan_at(Pose2D(-0.4, 3.0, 0.0), wall))
    touching = avoid((0.8, 0.0), scan_at(Pose2D(0.3 - ROBOT_RADIUS - 0.03, 3.0, 0.0), wall))
    assert far[0] > nearer[0] > 0.0
    assert touching[0] <= 0.0  # standing, or backing off: never on into the wall
    pts = scan_at(Pose2D(0.0, 3.0, 0.0), wall).points()
    assert free_corridor(pts, (1.0, 0.0), ROBOT_RADIUS) == pytest.approx(
        0.3 - ROBOT_RADIUS, abs=0.01
    )


def test_personal_space_pushes_away_from_a_side_obstacle() -> None:
    scan = scan_at(Pose2D(0.0, 3.0, 0.0), circles=[(0.0, 3.0 + 0.23 + 0.27, 0.23)])  # 4 cm gap
    _, vy = avoid((0.5, 0.0), scan)
    assert vy < 0.0


# --- the navigation skill -----------------------------------------------------------------------


def test_an_unreachable_goal_fails_at_once() -> None:
    nav = WaypointNavigation(NavigationGoal(-4.5, -0.7), lambda: known_map(Team.CYAN))
    _, state = nav.step(Pose2D(4.5, -0.5, 1.57), None, 0.0)
    assert state.status is SkillStatus.FAIL and "not reachable" in state.reason


def test_a_robot_that_makes_no_progress_fails_as_blocked() -> None:
    """An obstacle the map does not know stands in the way; the robot never gets past."""
    params = NavigationParams(stuck_time=2.0, give_up_after=3)
    nav = WaypointNavigation(NavigationGoal(3.0, 3.0), lambda: known_map(Team.CYAN), params)
    pose = Pose2D(0.0, 3.0, 0.0)
    scan = scan_at(pose, [((0.35, 1.0), (0.35, 5.0))])
    states = []
    for k in range(80):
        cmd, state = nav.step(pose, scan, k * 0.1)
        states.append(state.status)
        assert cmd.vx < 0.1  # it does not push into the wall
        if state.status is not SkillStatus.RUNNING:
            break
    assert states[-1] is SkillStatus.FAIL and len(states) == 61  # 3 x 2 s without progress
    assert state.reason.startswith("blocked")


def _drive(world: object, navs: dict[object, WaypointNavigation], seconds: float) -> tuple[
    dict[object, SkillStatus], bool
]:  # fmt: skip
    """Run the navigation skills of the given robots in a physics_sim world."""
    from physics_sim import World
    from physics_sim.commands import Drive
    from physics_sim.frames import SensorFrame

    assert isinstance(world, World)
    lid = world.config.lidar
    status = dict.fromkeys(navs, SkillStatus.RUNNING)
    scans: dict[object, LaserScan] = {}
    touched = False
    for _ in range(int(seconds * 60)):
        world.step()
        for out in world.drain_outputs():
            if not isinstance(out, SensorFrame) or out.robot not in navs:
                continue
            touched |= out.in_contact
            if out.ranges is not None:
                scans[out.robot] = LaserScan(
                    out.ranges.astype(np.float64), lid.angle_min, lid.angle_increment
                )
            if status[out.robot] is SkillStatus.RUNNING:
                cmd, state = navs[out.robot].step(
                    out.localisation, scans.get(out.robot), out.time_ns / 1e9
                )
                status[out.robot] = state.status
                world.apply(out.robot, Drive(cmd.vx, cmd.vy, cmd.omega))
            else:
                world.apply(out.robot, Drive(0.0, 0.0, 0.0))
        if all(s is not SkillStatus.RUNNING for s in status.values()):
            break
    return status, touched


def test_navigation_among_the_machines_of_both_teams_reaches_seeded_goals() -> None:
    from physics_sim import SimConfig, World

    poses = f16(2)
    world = World(SimConfig(seed=2))
    for name, pose in poses.items():
        world.place_machine(name, pose)
    grid = known_map(Team.CYAN, poses.values())
    rng = np.random.default_rng(7)
    rid = world.add_robot(Team.CYAN, 1)
    reached = 0
    for _ in range(6):
        while True:
            x, y = rng.uniform(-5.5, 5.5), rng.uniform(0.4, 5.6)
            if grid.free(x, y):
                break
        goal = NavigationGoal(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        status, touched = _drive(world, {rid: WaypointNavigation(goal, lambda: grid)}, 60.0)
        robot = world.robot(rid)
        assert not touched
        if status[rid] is SkillStatus.SUCCESS:
            assert math.hypot(robot.body.position.x - x, robot.body.position.y - y) < 0.15
            reached += 1
    assert reached == 6


@pytest.mark.parametrize("offset", [0.0, -0.1, 0.25])
def test_robots_of_both_teams_pass_each_other_head_on(offset: float) -> None:
    from physics_sim import SimConfig, World

    world = World(SimConfig(seed=3))
    cyan = world.add_robot(Team.CYAN, 1, pose=Pose2D(-3.0, 3.0, 0.0))
    magenta = world.add_robot(Team.MAGENTA, 1, pose=Pose2D(3.0, 3.0 + offset, math.pi))
    navs = {
        cyan: WaypointNavigation(NavigationGoal(3.0, 3.0, 0.0), lambda: known_map(Team.CYAN)),
        magenta: WaypointNavigation(
            NavigationGoal(-3.0, 3.0 + offset, math.pi), lambda: known_map(Team.MAGENTA)
        ),
    }
    status, touched = _drive(world, navs, 40.0)  # type: ignore[arg-type]
    assert status == {cyan: SkillStatus.SUCCESS, magenta: SkillStatus.SUCCESS}
    assert not touched


@settings(max_examples=100, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    hit_rate=st.floats(0.0, 1.0),
    nearest=st.floats(0.0, 2.0),
    wanted=st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)),
)
def test_the_avoidance_law_is_finite_and_never_faster_than_wanted(
    seed: int, hit_rate: float, nearest: float, wanted: tuple[float, float]
) -> None:
    rng = np.random.default_rng(seed)
    ranges = nearest + rng.exponential(1.0, 360)
    ranges[rng.random(360) > hit_rate] = math.inf
    ranges[rng.random(360) < 0.02] = math.nan
    scan = LaserScan(ranges, -math.pi, 2 * math.pi / 360)
    vx, vy = avoid(wanted, scan)
    assert math.isfinite(vx) and math.isfinite(vy)
    assert math.hypot(vx, vy) <= math.hypot(*wanted) + 1e-9
