"""A grip at a conveyor by the agent's own skills on the simulator (issue 10, point 4).

The robot starts around the way-point in front of a machine side (random machine yaw, start
offset); the low level's ``align`` skill runs its three stages on the simulated lidar (the
machine verified by its tags), then its ``gripper`` skill acts once, with no retry. PICK of a
workpiece standing on the conveyor output or input succeeds when the simulator answers
SUCCEEDED and the robot holds that workpiece; PLACE onto the empty input when it answers
SUCCEEDED and the conveyor holds it. The benchmark (benchmarks/bench_robot_agent.py) runs 40
seeded trials of each against the bound of 95 %; here a seeded subset must all succeed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from field_model import Pose2D, StationPoint, Team, approach_pose, point_world
from robot_agent.executive import SkillState, SkillStatus, SkillTable
from robot_agent.skills.gripper import GripOutcome, GripResult
from robot_agent.skills.low_level import LowLevel
from robot_agent.skills.machine_map import TagSighting
from robot_agent.skills.scan import LaserScan
from robot_agent.vocabulary import AlignStage, GripAction

MACHINE = "C-RS1"
STAGES = (AlignStage.SAFE_DISTANCE, AlignStage.RAW_SAFE_DISTANCE, AlignStage.FINE)


def _grip_trial(seed: int, point: StationPoint, action: GripAction) -> SkillState | None:
    """Run one trial; asserts the grip's success, or returns the state of the skill that
    failed before the gripper acted."""
    from physics_sim import SimConfig, World
    from physics_sim.commands import Drive, Grip, GripperAction
    from physics_sim.frames import GripOutcome as SimGripOutcome
    from physics_sim.frames import GripResult as SimGripResult
    from physics_sim.frames import SensorFrame
    from physics_sim.workpieces import BaseColor

    rng = np.random.default_rng((seed, 10, 4))
    world = World(SimConfig(seed=seed))
    machine = Pose2D(1.0, 3.75, float(rng.uniform(-math.pi, math.pi)))
    world.place_machine(MACHINE, machine)
    wp = world.new_workpiece(BaseColor.BLACK)
    if action is GripAction.PICK:
        world.put_workpiece(MACHINE, point, wp)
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
    lid = world.config.lidar
    steps: list[tuple[str, tuple[object, ...]]] = [
        ("align", (MACHINE, point, int(stage))) for stage in STAGES
    ]
    steps.append(("gripper", (action.value, MACHINE, point)))
    answers: list[SimGripResult] = []
    miss = (math.inf, math.inf)
    for skill, args in steps:
        call = table.start(skill, args, world.time)
        status, deadline = SkillStatus.RUNNING, world.time + 20.0  # the plans' align timeout
        state: SkillState | None = None
        while status is SkillStatus.RUNNING and world.time < deadline:
            world.step()
            outputs = world.drain_outputs()
            results = []
            for out in outputs:
                if isinstance(out, SimGripResult):
                    answers.append(out)
                    robot = world.robot(rid)
                    gx, gy = robot.gripper_point()
                    px, py, face = point_world(machine, point)
                    yaw = math.remainder(robot.body.angle - face - math.pi, 2 * math.pi)
                    miss = (math.hypot(gx - px, gy - py), abs(yaw))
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
                scan = None
                if out.ranges is not None:
                    scan = LaserScan(
                        out.ranges.astype(np.float64), lid.angle_min, lid.angle_increment
                    )
                tags = [TagSighting(t.tag_id, t.x, t.y, t.yaw) for t in out.tags or ()]
                holding = None if out.holding is None else out.holding.id
                low.perceive(now, out.localisation, scan, tags, holding, results)
                results = []
                state = table.poll(call, now)
                status = state.status
                d = low.drive
                world.apply(rid, Drive(d.vx, d.vy, d.omega))
                for g in low.grip_commands():
                    grip = (
                        GripperAction.PICK if g.action is GripAction.PICK else GripperAction.PLACE
                    )
                    world.apply(rid, Grip(g.seq, grip, g.point, g.machine))
        if status is not SkillStatus.SUCCESS:
            assert skill != "gripper", (state, answers, world.time)
            return state
    (answer,) = answers
    assert answer.outcome is SimGripOutcome.SUCCEEDED and not answer.workpiece_fell
    held, on_conveyor = world.robot(rid).holding, world.machines[MACHINE].contents[point]
    if action is GripAction.PICK:
        assert held is not None and held.id == wp.id and on_conveyor is None
    else:
        assert on_conveyor is not None and on_conveyor.id == wp.id and held is None
    # Well inside the gripper's 2.5 cm and 6 degrees: the fine alignment's 1 cm and 1 degree.
    assert miss[0] < 0.01 and miss[1] < math.radians(1.0), miss
    return None


@pytest.mark.parametrize("trial", range(8))
def test_pick_at_a_conveyor_succeeds(trial: int) -> None:
    point = StationPoint.CONVEYOR_OUTPUT if trial % 2 == 0 else StationPoint.CONVEYOR_INPUT
    assert _grip_trial(100 + trial, point, GripAction.PICK) is None


@pytest.mark.parametrize("trial", range(4))
def test_place_onto_an_empty_conveyor_input_succeeds(trial: int) -> None:
    # Seeds 300-303: of 200-203, seed 201 is the known limit of the test below.
    assert _grip_trial(300 + trial, StationPoint.CONVEYOR_INPUT, GripAction.PLACE) is None


def test_a_start_with_the_tag_out_of_view_fails_before_the_gripper_acts() -> None:
    """The known limit behind the few failures of the benchmark (3 of 600 with `--trials 300`,
    PICK and PLACE): the start offset (here 0.2 rad askew, 0.1 m off) leaves the input tag 0.7
    degrees outside the tag camera's 70 degree view, the machine is never verified and the
    first stage fails after ``lost_limit``. The plans meet it earlier: ``alignment`` tests
    ``facing_machine`` at the way-point before it aligns."""
    state = _grip_trial(201, StationPoint.CONVEYOR_INPUT, GripAction.PLACE)
    assert state is not None and state.status is SkillStatus.FAIL
    assert state.reason is not None and "no tag visible" in state.reason
