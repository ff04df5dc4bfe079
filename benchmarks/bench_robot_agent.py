"""Low-level skills of the robot agent on the simulator, in lockstep, without sockets.

    python benchmarks/bench_robot_agent.py [--seed 0] [--trials 40] [--goals 20]

Printed (issue 10, point 4):

* fine alignment: seeded trials (random machine yaw, station point, start pose around the
  way-point at the safe distance) through the three stages; how many end within 1 cm and
  1 degree of the station point (truth from the world), and the time they take;
* grip at a conveyor: seeded trials (random machine yaw, start pose around the way-point as for
  the alignment), alternately at the conveyor output and input with a workpiece standing on
  it; the agent's own ``align`` skills (three stages on the lidar, the machine verified by its
  tags) and then its ``gripper`` skill PICK, one attempt, no retry (the plan ``grip_here``
  would retry once); a success is the simulator's result SUCCEEDED with that workpiece in the
  gripper. The same again as PLACE of a held workpiece onto the empty conveyor input
  (SUCCEEDED with the workpiece on the conveyor), printed beside it. A start from which the
  machine's tag is outside the tag camera's view fails at the first stage (never verified);
  it counts as a failed grip (the plans would test ``facing_machine`` first);
* navigation: seeded random reachable goals for one robot on the 2016 field with the 12
  machines of F16 (random yaws) while five other robots of both teams drive to random goals of
  their own; how many goals are reached without a collision;
* CPU: the agent side (perceive, skills, control laws) per simulated second while driving
  and scanning, against the budget of 30 ms.

Targets: alignment >= 95 % within 1 cm / 1 degree; grip >= 95 %; navigation >= 19 of 20;
CPU <= 30 ms/s.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from field_model import Pose2D, StationPoint, Team, approach_pose, point_world, zone_center
from physics_sim import RobotId, SimConfig, World
from physics_sim.commands import Drive, Grip, GripperAction
from physics_sim.frames import GripOutcome as SimGripOutcome
from physics_sim.frames import GripResult as SimGripResult
from physics_sim.frames import SensorFrame
from physics_sim.workpieces import BaseColor
from robot_agent.executive import SkillStatus, SkillTable
from robot_agent.plans.timing import ALIGN_TIMEOUT, GRIP_TIMEOUT
from robot_agent.skills.alignment import MachineAlignment
from robot_agent.skills.gripper import GripOutcome, GripResult
from robot_agent.skills.low_level import LowLevel
from robot_agent.skills.machine_map import TagSighting
from robot_agent.skills.navigation.grid import OccupancyGrid, known_map
from robot_agent.skills.navigation.navigator import WaypointNavigation
from robot_agent.skills.scan import LaserScan
from robot_agent.skills.waypoints import NavigationGoal
from robot_agent.vocabulary import AlignStage, GripAction

F16 = {
    "C-BS": 9, "C-DS": 4, "C-RS1": 3, "C-RS2": 22, "C-CS1": 24, "C-CS2": 2,
    "M-BS": 21, "M-DS": 16, "M-RS1": 15, "M-RS2": 10, "M-CS1": 12, "M-CS2": 14,
}  # fmt: skip
POINTS = [
    StationPoint.CONVEYOR_INPUT,
    StationPoint.CONVEYOR_OUTPUT,
    StationPoint.SHELF_LEFT,
    StationPoint.SHELF_MIDDLE,
    StationPoint.SHELF_RIGHT,
    StationPoint.RING_SLIDE,
]


def _scan(world: World, ranges: np.ndarray) -> LaserScan:
    lid = world.config.lidar
    return LaserScan(ranges.astype(np.float64), lid.angle_min, lid.angle_increment)


def alignment(trials: int, seed: int) -> tuple[int, list[float], float, float]:
    """(within 1 cm and 1 degree, durations, CPU of the agent side, simulated seconds)."""
    good, durations, cpu, simulated = 0, [], 0.0, 0.0
    for trial in range(trials):
        rng = np.random.default_rng(seed * 1000 + trial)
        world = World(SimConfig(seed=seed * 1000 + trial))
        machine = Pose2D(1.0, 3.75, float(rng.uniform(-math.pi, math.pi)))
        world.place_machine("C-RS1", machine)
        point = POINTS[trial % len(POINTS)]
        side = point if point is StationPoint.CONVEYOR_OUTPUT else StationPoint.CONVEYOR_INPUT
        near = approach_pose(machine, side, world.config.gripper.reach, back=0.3)
        start = Pose2D(
            near.x + rng.uniform(-0.1, 0.1),
            near.y + rng.uniform(-0.1, 0.1),
            near.yaw + rng.uniform(-0.2, 0.2),
        )
        rid = world.add_robot(Team.CYAN, 1, pose=start)
        t0 = world.time
        ok = True
        for stage in (AlignStage.SAFE_DISTANCE, AlignStage.RAW_SAFE_DISTANCE, AlignStage.FINE):
            skill = MachineAlignment(stage, point, reach=world.config.gripper.reach)
            status = SkillStatus.RUNNING
            for _ in range(60 * 20):
                world.step()
                for out in world.drain_outputs():
                    if isinstance(out, SensorFrame) and out.ranges is not None:
                        c = time.process_time()
                        cmd, state = skill.step(_scan(world, out.ranges), True, out.time_ns / 1e9)
                        cpu += time.process_time() - c
                        world.apply(rid, Drive(cmd.vx, cmd.vy, cmd.omega))
                        status = state.status
                if status is not SkillStatus.RUNNING:
                    break
            if status is not SkillStatus.SUCCESS:
                ok = False
                break
        durations.append(world.time - t0)
        simulated += world.time - t0
        world.run(0.5)
        robot = world.robot(rid)
        gx, gy = robot.gripper_point()
        px, py, face = point_world(machine, point)
        yaw_error = abs(math.remainder(robot.body.angle - face - math.pi, 2 * math.pi))
        if ok and math.hypot(gx - px, gy - py) < 0.01 and yaw_error < math.radians(1.0):
            good += 1
    return good, durations, cpu, simulated


def grip_trial(
    seed: int, point: StationPoint, action: GripAction = GripAction.PICK
) -> tuple[bool, str, float, float, float]:
    """One grip at a conveyor by the agent's own skills: (succeeded, outcome, seconds, and the
    gripper point's distance and the heading error in degrees when the gripper acted).

    PICK: a workpiece stands on ``point`` of C-RS1 (random yaw); PLACE: the robot holds one
    and ``point`` is empty. The robot starts around the way-point in front of that side. The
    ``align`` skill runs its three stages, then the ``gripper`` skill acts once. Success: the
    simulator says SUCCEEDED and the robot holds that workpiece (PICK), or the conveyor does
    and the robot holds nothing (PLACE)."""
    rng = np.random.default_rng((seed, 10, 4))
    world = World(SimConfig(seed=seed))
    machine = Pose2D(1.0, 3.75, float(rng.uniform(-math.pi, math.pi)))
    world.place_machine("C-RS1", machine)
    wp = world.new_workpiece(BaseColor.RED)
    if action is GripAction.PICK:
        world.put_workpiece("C-RS1", point, wp)
    near = approach_pose(machine, point, world.config.gripper.reach, back=0.3)
    start = Pose2D(
        near.x + rng.uniform(-0.1, 0.1),
        near.y + rng.uniform(-0.1, 0.1),
        near.yaw + rng.uniform(-0.2, 0.2),
    )
    rid = world.add_robot(Team.CYAN, 1, pose=start)
    if action is GripAction.PLACE:
        world.robot(rid).holding = wp  # scenario set-up: it fetched one before
    low = LowLevel(Team.CYAN, reach=world.config.gripper.reach)
    table = low.bind(SkillTable())
    # (what, skill, arguments, timeout as in the plans)
    steps: list[tuple[str, str, tuple[object, ...], float]] = [
        (stage.name, "align", ("C-RS1", point, int(stage)), ALIGN_TIMEOUT)
        for stage in (AlignStage.SAFE_DISTANCE, AlignStage.RAW_SAFE_DISTANCE, AlignStage.FINE)
    ]
    steps.append((action.name, "gripper", (action.value, "C-RS1", point), GRIP_TIMEOUT))
    t0 = world.time
    sim_result: SimGripResult | None = None
    miss, failed = (math.nan, math.nan), ""
    for what, skill, args, timeout in steps:
        call = table.start(skill, args, world.time)
        status, deadline = SkillStatus.RUNNING, world.time + timeout
        reason = "timed out"
        while status is SkillStatus.RUNNING and world.time < deadline:
            world.step()
            outputs = world.drain_outputs()
            results = []
            for out in outputs:
                if isinstance(out, SimGripResult):
                    sim_result = out
                    miss = _miss(world, rid, machine, point)
                    held_id = None if out.holding is None else out.holding.id
                    results.append(
                        GripResult(
                            out.seq, GripOutcome(int(out.outcome)), out.workpiece_fell, held_id
                        )
                    )
            for out in outputs:
                if not isinstance(out, SensorFrame):
                    continue
                now = out.time_ns / 1e9
                scan = None if out.ranges is None else _scan(world, out.ranges)
                tags = [TagSighting(t.tag_id, t.x, t.y, t.yaw) for t in out.tags or ()]
                holding = None if out.holding is None else out.holding.id
                low.perceive(now, out.localisation, scan, tags, holding, results)
                results = []
                state = table.poll(call, now)
                status, reason = state.status, state.reason or reason
                d = low.drive
                world.apply(rid, Drive(d.vx, d.vy, d.omega))
                for g in low.grip_commands():
                    to_sim = (
                        GripperAction.PICK if g.action is GripAction.PICK else GripperAction.PLACE
                    )
                    world.apply(rid, Grip(g.seq, to_sim, g.point, g.machine))
        if status is not SkillStatus.SUCCESS:
            table.cancel(call, world.time)
            failed = f"{what} {status.name}: {reason}"
            break
    held = world.robot(rid).holding
    on_conveyor = world.machines["C-RS1"].contents[point]
    if action is GripAction.PLACE:
        held, on_conveyor = on_conveyor, held
    ok = (
        sim_result is not None
        and sim_result.outcome is SimGripOutcome.SUCCEEDED
        and held is not None
        and held.id == wp.id
        and on_conveyor is None
    )
    outcome = failed if sim_result is None else sim_result.outcome.name
    return ok, outcome, world.time - t0, *miss


def _miss(world: World, rid: RobotId, machine: Pose2D, point: StationPoint) -> tuple[float, float]:
    """Truth: the gripper point's distance from the station point, and the heading error in
    degrees (the simulator's gripper accepts 2.5 cm and 6 degrees)."""
    robot = world.robot(rid)
    gx, gy = robot.gripper_point()
    px, py, face = point_world(machine, point)
    yaw_error = abs(math.remainder(robot.body.angle - face - math.pi, 2 * math.pi))
    return math.hypot(gx - px, gy - py), math.degrees(yaw_error)


def grip(
    trials: int, seed: int, action: GripAction = GripAction.PICK
) -> tuple[int, list[float], dict[str, int], float, float]:
    """(grips that succeeded, durations, outcomes counted, worst gripper-point distance, worst
    heading error in degrees). PICK alternates between the conveyor output and input, PLACE
    goes onto the empty input (where workpieces are put in a game)."""
    good, durations, outcomes = 0, [], dict[str, int]()
    worst_d = worst_yaw = 0.0
    for trial in range(trials):
        point = StationPoint.CONVEYOR_OUTPUT if trial % 2 == 0 else StationPoint.CONVEYOR_INPUT
        if action is GripAction.PLACE:
            point = StationPoint.CONVEYOR_INPUT
        ok, outcome, seconds, d, yaw = grip_trial(seed * 1000 + trial, point, action)
        good += ok
        durations.append(seconds)
        outcomes[outcome] = outcomes.get(outcome, 0) + 1
        worst_d, worst_yaw = max(worst_d, d), max(worst_yaw, yaw)
    return good, durations, outcomes, worst_d, worst_yaw


def navigation(goals: int, seed: int) -> tuple[int, int, float, float]:
    """(goals reached without a collision, collisions, agent CPU, simulated seconds)."""
    rng = np.random.default_rng(seed)
    poses = {
        n: Pose2D(*zone_center(z), float(rng.uniform(-math.pi, math.pi))) for n, z in F16.items()
    }
    world = World(SimConfig(seed=seed))
    for name, pose in poses.items():
        world.place_machine(name, pose)
    truth_map = {t: known_map(t, poses.values()) for t in Team}

    def map_of(team: Team) -> Callable[[], OccupancyGrid]:
        return lambda: truth_map[team]

    def random_goal(team: Team) -> NavigationGoal:
        while True:
            x, y = rng.uniform(-5.5, 5.5), rng.uniform(0.4, 5.6)
            if truth_map[team].free(x, y):
                return NavigationGoal(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))

    # The robot under test learns the machines from its own tags; the others know them.
    low = LowLevel(Team.CYAN)
    table = low.bind(SkillTable())
    me = world.add_robot(Team.CYAN, 1)
    others = {world.add_robot(t, n): t for t in Team for n in (1, 2, 3) if (t, n) != (Team.CYAN, 1)}
    traffic = {r: WaypointNavigation(random_goal(t), map_of(t)) for r, t in others.items()}
    scans: dict[object, LaserScan] = {}
    reached = collisions = 0
    cpu, t0 = 0.0, world.time
    for _ in range(goals):
        goal = random_goal(Team.CYAN)
        name = f"goal-{goal.x:.2f}-{goal.y:.2f}"
        low.waypoints.define(name, goal)
        call = table.start("move_to_waypoint", (name,), world.time)
        status, touched, deadline = SkillStatus.RUNNING, False, world.time + 90.0
        while status is SkillStatus.RUNNING and world.time < deadline:
            world.step()
            for out in world.drain_outputs():
                if not isinstance(out, SensorFrame):
                    continue
                if out.ranges is not None:
                    scans[out.robot] = _scan(world, out.ranges)
                now = out.time_ns / 1e9
                if out.robot == me:
                    touched |= out.in_contact
                    c = time.process_time()
                    tags = [TagSighting(t.tag_id, t.x, t.y, t.yaw) for t in out.tags or ()]
                    low.perceive(now, out.localisation, scans.get(me), tags)
                    status = table.poll(call, now).status
                    d = low.drive
                    cpu += time.process_time() - c
                    world.apply(me, Drive(d.vx, d.vy, d.omega))
                else:
                    nav = traffic[out.robot]
                    cmd, state = nav.step(out.localisation, scans.get(out.robot), now)
                    if state.status is not SkillStatus.RUNNING:
                        traffic[out.robot] = WaypointNavigation(
                            random_goal(others[out.robot]), map_of(others[out.robot])
                        )
                    world.apply(out.robot, Drive(cmd.vx, cmd.vy, cmd.omega))
        if status is SkillStatus.RUNNING:
            table.cancel(call, world.time)
        collisions += touched
        reached += status is SkillStatus.SUCCESS and not touched
    return reached, collisions, cpu, world.time - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--goals", type=int, default=20)
    args = parser.parse_args()
    good, durations, a_cpu, a_sim = alignment(args.trials, args.seed)
    print(
        f"fine alignment: {good}/{args.trials} within 1 cm and 1 deg "
        f"({100 * good / args.trials:.0f} %, target >= 95 %); "
        f"{np.mean(durations):.1f} s mean, {max(durations):.1f} s max for the three stages; "
        f"{1000 * a_cpu / a_sim:.1f} ms CPU per simulated s"
    )
    for action, what in (
        (GripAction.PICK, "pick, output and input alternately"),
        (GripAction.PLACE, "place onto the empty input"),
    ):
        n, g_durations, outcomes, worst_d, worst_yaw = grip(args.trials, args.seed, action)
        target = ", target >= 95 %" if action is GripAction.PICK else ""
        print(
            f"grip at a conveyor ({what}, one attempt): {n}/{args.trials} SUCCEEDED "
            f"({100 * n / args.trials:.0f} %{target}); outcomes {outcomes}; "
            f"{np.mean(g_durations):.1f} s mean, {max(g_durations):.1f} s max from the start; "
            f"worst {100 * worst_d:.2f} cm / {worst_yaw:.2f} deg off when gripping "
            f"(the gripper accepts 2.5 cm / 6 deg)"
        )
    reached, collisions, n_cpu, n_sim = navigation(args.goals, args.seed)
    print(
        f"navigation among 12 machines and 5 moving robots: {reached}/{args.goals} goals "
        f"reached without a collision (target >= 19/20), {collisions} with contact; "
        f"{n_sim:.0f} simulated s"
    )
    print(
        f"agent CPU while driving and scanning: {1000 * n_cpu / n_sim:.1f} ms per simulated s "
        f"(budget 30 ms)"
    )


if __name__ == "__main__":
    main()
