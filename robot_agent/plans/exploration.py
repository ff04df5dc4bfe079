"""Exploration: explore a machine (figure 6.9)."""

from __future__ import annotations

from field_model import Side
from robot_agent.executive import (
    Bindings,
    Body,
    achieve,
    act,
    assert_,
    failure,
    plan,
    success,
    test,
)
from robot_agent.plans.task import TaskKind
from robot_agent.plans.timing import (
    LIGHT_TIMEOUT,
    LOOK_AROUND_TIMEOUT,
    REPORT_TIMEOUT,
)
from robot_agent.plans.variables import MACHINE, RETRIES, SEEN, SIDE, TASK, ZONE
from robot_agent.vocabulary import (
    CLASSIFY_LIGHT,
    LOOK_AROUND,
    MACHINE_IN_ZONE,
    REPORT_OBSERVATION,
    WAYPOINT_EXISTS,
    ZONE_OF_WAYPOINT,
    machine_waypoint,
    zone_waypoint,
)

EXPLORED = "explored"  # (explored MACHINE ZONE LIGHT) after a successful exploration


@plan(achieve("perform", TaskKind.EXPLORE_MACHINE, TASK))
def explore_machine(b: Bindings) -> Body:
    """Figure 6.9, e.g. (explore_machine_at_waypoint C-CS1 Z10 10). The machine is only an
    initial guess: if its way-point is known the robot goes straight there, otherwise it goes
    to the zone, looks around and checks again, taking whichever machine it saw in the zone.
    In front of the machine it aligns, derives the zone again from the machine's way-point
    (the given zone is a guess too), classifies the light signal and sends the observation.
    A side it cannot reach is tried from the other side."""
    task = b[TASK]
    side = task.side or Side.INPUT
    machine = task.machine
    known = machine is not None and (yield test(WAYPOINT_EXISTS, machine_waypoint(machine, side)))
    if not known:
        if task.zone is None:
            return failure(f"way-point of {machine} unknown and no zone to look in")
        moved = yield achieve("fail_safe_waypoint", zone_waypoint(task.zone), task.retries)
        if not moved:
            return failure(moved.reason)
        yield act(LOOK_AROUND, timeout=LOOK_AROUND_TIMEOUT)  # a failed look is no failure
        known = machine is not None and (
            yield test(WAYPOINT_EXISTS, machine_waypoint(machine, side))
        )
        if not known:
            seen = yield test(MACHINE_IN_ZONE, task.zone, SEEN)
            if not seen:
                return failure(f"no machine found in Z{task.zone}")
            machine = seen[SEEN]
    assert machine is not None
    inspected = yield achieve("inspect_machine", machine, side, task.retries)
    if not inspected and inspected.reason.startswith(("could not reach", "the machine in front")):
        # a side may be out of reach (a machine in a corner, its face to a wall, may stand in
        # any orientation; the robot cannot get there, or gets near but does not face it):
        # the light and the zone can be seen from the other side as well
        other = Side.OUTPUT if side is Side.INPUT else Side.INPUT
        inspected = yield achieve("inspect_machine", machine, other, task.retries)
    if not inspected:
        return failure(inspected.reason)
    return success(result=inspected.result)


@plan(achieve("inspect_machine", MACHINE, SIDE, RETRIES))
def inspect_machine(b: Bindings) -> Body:
    """Align at the safe distance in front of a known machine side (figure 6.7), find its
    zone, classify its light signal and send the observation; the result is
    (machine, zone, light)."""
    aligned = yield achieve("align", MACHINE, SIDE, None, RETRIES)  # None: the face centre
    if not aligned:
        return failure(aligned.reason)
    waypoint = machine_waypoint(b[MACHINE], b[SIDE])
    zone = yield test(ZONE_OF_WAYPOINT, waypoint, ZONE)
    if not zone:
        return failure(f"the zone of {b[MACHINE]} is unknown")
    light = yield act(CLASSIFY_LIGHT, MACHINE, timeout=LIGHT_TIMEOUT)
    if not light:
        return failure(light.reason)
    sent = yield act(REPORT_OBSERVATION, MACHINE, zone[ZONE], light.result, timeout=REPORT_TIMEOUT)
    if not sent:
        return failure(sent.reason)
    yield assert_(EXPLORED, MACHINE, zone[ZONE], light.result)
    return success(result=(b[MACHINE], zone[ZONE], light.result))


EXPLORATION_PLANS = (explore_machine, inspect_machine)
