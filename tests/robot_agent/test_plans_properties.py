"""Whatever the skills do, every task ends in SUCCESS or FAIL with a reason, within the
plans' retries and timeouts, and leaves no skill running."""

from __future__ import annotations

import random
from collections.abc import Hashable

from hypothesis import given, settings
from hypothesis import strategies as st

from field_model import Side
from field_model.products import BaseColor, RingColor
from robot_agent.executive import SkillState, Status
from robot_agent.plans import RobotTask, TaskKind
from tests.support.fake_robot import FakeRobot
from tests.support.fake_skills import Behaviour

MACHINES = {"C-CS1": 10, "M-RS2": 10, "C-BS": 9, "C-RS1": 3, "C-DS": 4}

TASKS = [
    RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-CS1", zone=10),
    RobotTask(2, TaskKind.EXPLORE_MACHINE, zone=3, side=Side.OUTPUT),
    RobotTask(4, TaskKind.GET_WORKPIECE, machine="C-BS", base_color=BaseColor.RED),
    RobotTask(5, TaskKind.PREPARE_CAP, machine="C-CS1"),
    RobotTask(6, TaskKind.MOUNT_RING, machine="C-RS1", ring_color=RingColor.GREEN),
    RobotTask(7, TaskKind.MOUNT_CAP, machine="C-CS1"),
    RobotTask(8, TaskKind.FEED_SLIDE, machine="C-RS1"),
    RobotTask(9, TaskKind.DISPOSE_WORKPIECE, machine="C-RS1"),
    RobotTask(10, TaskKind.DELIVER_WORKPIECE, machine="C-DS", gate=1),
    RobotTask(11, TaskKind.MOVE, waypoint="Z7"),
]


def _chaos(rng: random.Random, fail_rate: float, slow_rate: float) -> Behaviour:
    """A skill behaviour that fails or hangs at random."""

    def behaviour(args: tuple[Hashable, ...], attempt: int) -> tuple[int, SkillState]:
        running = 10_000 if rng.random() < slow_rate else rng.randrange(4)
        if rng.random() < fail_rate:
            return running, SkillState.fail(rng.choice(["blocked", "OUT_OF_TOLERANCE", "lost"]))
        return running, SkillState.success(rng.choice([None, "wp-9", ("RED", "ON")]))

    return behaviour


@settings(max_examples=150, deadline=None)
@given(
    task=st.sampled_from(TASKS),
    rng=st.randoms(use_true_random=False),
    fail_rate=st.floats(0.0, 1.0),
    slow_rate=st.floats(0.0, 0.2),
    seen=st.sets(st.sampled_from(sorted(MACHINES))),
    holding=st.booleans(),
    ready=st.booleans(),
)
def test_every_task_ends_with_an_outcome_and_no_skill_left_running(
    task: RobotTask,
    rng: random.Random,
    fail_rate: float,
    slow_rate: float,
    seen: set[str],
    holding: bool,
    ready: bool,
) -> None:
    robot = FakeRobot(
        machines=MACHINES,
        seen=set(seen),
        hidden=set(MACHINES) - seen,
        holding=holding,
        ready_after_prepare=ready,
    )
    for skill in ("align", "gripper", "move_to_waypoint", "classify_light", "look_around"):
        if rng.random() < 0.5:
            robot.skills.script(skill, _chaos(rng, fail_rate, slow_rate))
    done = robot.run(task, dt=1.0, limit=20_000.0)
    assert done.status is not Status.RUNNING, "the task never ended"
    assert done.outcome is not None
    if done.status is Status.FAILURE:
        assert done.outcome.reason
    assert robot.skills.running_calls == 0
