"""Working at a machine: align in front of it (figure 6.7) and grip at a station point.

A station point is reached in the thesis's order (section 6.3.2.1): way-point at a safe
distance, alignment at the safe distance, raw alignment, fine alignment, the gripper action,
and alignment at the safe distance again ("the first and last step").
"""

from __future__ import annotations

from field_model import Side, StationPoint
from robot_agent.executive import (
    Bindings,
    Body,
    Outcome,
    achieve,
    act,
    fact,
    failure,
    plan,
    success,
    test,
    wait,
)
from robot_agent.plans.timing import (
    ALIGN_TIMEOUT,
    BELIEF_WAITS,
    GRIP_ATTEMPTS,
    GRIP_TIMEOUT,
    LOOK_AROUND_TIMEOUT,
    RETRY_PAUSE,
)
from robot_agent.plans.variables import ACTION, MACHINE, POINT, RETRIES, SIDE, ZONE
from robot_agent.vocabulary import (
    ALIGN,
    BELIEVED_ZONE,
    FACING_MACHINE,
    GRIPPER,
    LOOK_AROUND,
    NOTHING_THERE,
    RUNNING,
    WAYPOINT_EXISTS,
    AlignStage,
    machine_waypoint,
    zone_waypoint,
)


def side_of(point: StationPoint) -> Side:
    """The machine side a station point is reached from."""
    return Side.OUTPUT if point is StationPoint.CONVEYOR_OUTPUT else Side.INPUT


@plan(achieve("align", MACHINE, SIDE, POINT, RETRIES), context=[fact(RUNNING)])
def alignment(b: Bindings) -> Body:
    """Figure 6.7, e.g. (! (align C-CS1 input SHELF_LEFT 10)): move to the way-point in front
    of the machine side (retrying RETRIES times), check that the machine in front is the one
    asked for, and align at a safe distance. Needs the game running.

    A machine whose way-point is unknown (nobody measured its pose; in production the referee
    box tells its zone only) is first looked for in the zone the team believes it in: go to
    the zone, look around, and go on if its tags were seen. A robot that arrives and does not
    see the machine in front looks around and goes to the way-point once more."""
    waypoint = machine_waypoint(b[MACHINE], b[SIDE])
    known = yield test(WAYPOINT_EXISTS, waypoint)
    for _ in range(BELIEF_WAITS):  # the team's belief may arrive a moment after the task
        if known:
            break
        zone = yield test(BELIEVED_ZONE, MACHINE, ZONE)
        if zone:
            moved = yield achieve("fail_safe_waypoint", zone_waypoint(zone[ZONE]), RETRIES)
            if not moved:
                return failure(moved.reason)
            yield act(LOOK_AROUND, timeout=LOOK_AROUND_TIMEOUT)  # a failed look is no failure
            break
        yield wait(timeout=RETRY_PAUSE)
        known = yield test(WAYPOINT_EXISTS, waypoint)
    moved = yield achieve("fail_safe_waypoint", waypoint, RETRIES)
    if not moved:
        return failure(moved.reason)
    facing = yield test(FACING_MACHINE, MACHINE)
    if not facing:  # a believed pose that is off, or a robot in the view: look, go again
        yield act(LOOK_AROUND, timeout=LOOK_AROUND_TIMEOUT)  # own sightings replace a belief
        moved = yield achieve("fail_safe_waypoint", waypoint, RETRIES)
        if not moved:
            return failure(moved.reason)
        facing = yield test(FACING_MACHINE, MACHINE)
    if not facing:
        return failure(f"the machine in front is not {b[MACHINE]}")
    aligned = yield act(ALIGN, MACHINE, POINT, AlignStage.SAFE_DISTANCE, timeout=ALIGN_TIMEOUT)
    if not aligned:
        return failure(aligned.reason)
    return success()


@plan(achieve("grip_here", ACTION, MACHINE, POINT))
def grip_here(b: Bindings) -> Body:
    """From the safe distance in front of a station point: raw and fine alignment, then pick
    or place. A grip that fails (e.g. out of tolerance) backs off, re-aligns and tries once
    more. Always ends at the safe distance; the result is what the gripper holds."""
    gripped: Outcome = failure("not tried")
    for _ in range(GRIP_ATTEMPTS):
        close = yield act(
            ALIGN, MACHINE, POINT, AlignStage.RAW_SAFE_DISTANCE, timeout=ALIGN_TIMEOUT
        )
        if close:
            close = yield act(ALIGN, MACHINE, POINT, AlignStage.FINE, timeout=ALIGN_TIMEOUT)
        if not close:
            gripped = close
            break
        gripped = yield act(GRIPPER, ACTION, MACHINE, POINT, timeout=GRIP_TIMEOUT)
        if gripped or gripped.reason.endswith(NOTHING_THERE):
            break  # a pick within tolerance that found nothing finds nothing the second time
        yield act(ALIGN, MACHINE, POINT, AlignStage.SAFE_DISTANCE, timeout=ALIGN_TIMEOUT)
    backed = yield act(ALIGN, MACHINE, POINT, AlignStage.SAFE_DISTANCE, timeout=ALIGN_TIMEOUT)
    what = f"{b[ACTION]} at {b[MACHINE]} {b[POINT].name}"
    if not gripped:
        return failure(f"{what} failed: {gripped.reason}")
    if not backed:
        return failure(f"{what} done, but backing off failed: {backed.reason}")
    return success(result=gripped.result)


MACHINE_PLANS = (alignment, grip_here)
