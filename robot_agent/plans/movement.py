"""Way-point movement with retries (the ``failSafeWaypoint`` of figure 6.7) and the move task."""

from __future__ import annotations

from robot_agent.executive import (
    Bindings,
    Body,
    achieve,
    act,
    assert_,
    failure,
    plan,
    retract,
    success,
    wait,
)
from robot_agent.plans.task import TaskKind
from robot_agent.plans.timing import MOVE_ATTEMPT_TIMEOUT, MOVE_TIMEOUTS, RETRY_PAUSE
from robot_agent.plans.variables import RETRIES, TASK, WAYPOINT
from robot_agent.vocabulary import MOVE_TO_WAYPOINT

MOVE_FAILED = "moveToWayPoint"  # (moveToWayPoint failed WAYPOINT), as figure 6.7 asserts it


@plan(achieve("fail_safe_waypoint", WAYPOINT, RETRIES))
def fail_safe_waypoint(b: Bindings) -> Body:
    """Move to a way-point; when the way is blocked (another robot in the path, no plan),
    pause and try again, up to RETRIES times (ten in the thesis's plans), but give up after
    ``MOVE_TIMEOUTS`` attempts that ran out of time (a robot that drives without arriving, seen
    blocking a task for 600 s in a match, is better off reporting the failure). Giving up asserts
    (moveToWayPoint failed WAYPOINT) for execution observation."""
    reason = "no attempt"
    tries = timeouts = 0
    for attempt in range(b[RETRIES]):
        if attempt:
            yield wait(timeout=RETRY_PAUSE)
        tries += 1
        moved = yield act(MOVE_TO_WAYPOINT, WAYPOINT, timeout=MOVE_ATTEMPT_TIMEOUT)
        if moved:
            yield retract(MOVE_FAILED, "failed", WAYPOINT)
            return success()
        reason = moved.reason
        timeouts += "timed out" in reason
        if timeouts >= MOVE_TIMEOUTS:
            break  # driving on without arriving twice: ten tries would hold the robot 10 min
    yield assert_(MOVE_FAILED, "failed", WAYPOINT)
    return failure(f"could not reach {b[WAYPOINT]} in {tries} tries: {reason}")


@plan(achieve("perform", TaskKind.MOVE, TASK))
def move(b: Bindings) -> Body:
    """Task: move to the named way-point."""
    task = b[TASK]
    moved = yield achieve("fail_safe_waypoint", task.waypoint, task.retries)
    if not moved:
        return failure(moved.reason)
    return success()
