"""The plan library of the mid level: one plan per sub-task of the team link and the plans
they share (way-point movement with retries, alignment, gripping, processing at a machine).

The shell turns a task from the teamserver into ``RobotTask`` and posts ``task_goal(task)``;
the intention ends in SUCCESS or FAIL with a reason, which goes back as the task's result.
"""

from __future__ import annotations

from robot_agent.executive import Achieve, PlanLibrary, achieve
from robot_agent.plans.exploration import EXPLORATION_PLANS
from robot_agent.plans.machine import MACHINE_PLANS
from robot_agent.plans.movement import fail_safe_waypoint, move
from robot_agent.plans.production import PRODUCTION_PLANS
from robot_agent.plans.task import RobotTask, TaskError, TaskKind

__all__ = ["RobotTask", "TaskError", "TaskKind", "plan_library", "task_goal"]


def plan_library() -> PlanLibrary:
    """Every plan of the agent."""
    return PlanLibrary(
        [fail_safe_waypoint, move, *MACHINE_PLANS, *EXPLORATION_PLANS, *PRODUCTION_PLANS]
    )


def task_goal(task: RobotTask) -> Achieve:
    """The goal that performs a task: (! (perform KIND TASK))."""
    return achieve("perform", task.kind, task)
