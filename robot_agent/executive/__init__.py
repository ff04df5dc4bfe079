"""The mid level: an I/O-free procedural reasoning executive in the spirit of OpenPRS.

A fact database (the belief), a library of plans (procedures with invocation condition,
context, body, effects and documentation) and a task graph of intentions, ticked with the
current time. Skills of the low level are started and polled through a ``SkillRunner``.
"""

from robot_agent.executive.context import (
    PLAN_FAILED,
    ROBOT_POSE,
    SKILL_FAILED,
    ExecutionEvent,
    Status,
)
from robot_agent.executive.database import DatabaseError, FactDatabase
from robot_agent.executive.goals import (
    Achieve,
    Goal,
    Outcome,
    achieve,
    act,
    assert_,
    failure,
    maintain,
    preserve,
    retract,
    success,
    test,
    wait,
)
from robot_agent.executive.kernel import Executive, Intention
from robot_agent.executive.plans import Body, Plan, PlanLibrary, plan
from robot_agent.executive.skills import (
    Skill,
    SkillRunner,
    SkillState,
    SkillStatus,
    SkillTable,
)
from robot_agent.executive.terms import Bindings, Fact, Var, fact, variables

__all__ = [
    "PLAN_FAILED",
    "ROBOT_POSE",
    "SKILL_FAILED",
    "Achieve",
    "Bindings",
    "Body",
    "DatabaseError",
    "ExecutionEvent",
    "Executive",
    "Fact",
    "FactDatabase",
    "Goal",
    "Intention",
    "Outcome",
    "Plan",
    "PlanLibrary",
    "Skill",
    "SkillRunner",
    "SkillState",
    "SkillStatus",
    "SkillTable",
    "Status",
    "Var",
    "achieve",
    "act",
    "assert_",
    "fact",
    "failure",
    "maintain",
    "plan",
    "preserve",
    "retract",
    "success",
    "test",
    "variables",
    "wait",
]
