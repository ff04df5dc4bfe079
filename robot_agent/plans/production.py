"""Production: get a workpiece (figure 6.8), prepare a cap, mount a ring or a cap, feed a
ring station's slide, dispose of a workpiece, deliver.

Every plan ends in SUCCESS or FAIL with a reason. Machines are prepared only when the robot is
aligned in front of them and about to put the workpiece in, since a 2016 machine that sees a
workpiece while not prepared breaks, and a prepared one waits indefinitely.
"""

from __future__ import annotations

from collections.abc import Hashable

from field_model import MachineState, MachineType, Side, StationPoint, machine_type
from field_model.machine_frame import SHELF_POINTS
from field_model.products import BaseColor
from robot_agent.executive import (
    Bindings,
    Body,
    Outcome,
    Var,
    achieve,
    act,
    assert_,
    failure,
    plan,
    retract,
    success,
    test,
    wait,
)
from robot_agent.plans.task import TaskKind
from robot_agent.plans.timing import PREPARE_TIMEOUT, READY_TIMEOUT
from robot_agent.plans.variables import MACHINE, RETRIES, TASK, WORKPIECE
from robot_agent.vocabulary import (
    HOLDING,
    MACHINE_STATE,
    NOTHING_THERE,
    PREPARE_MACHINE,
    SHELF_EMPTY,
    GripAction,
)

BASE = Var[BaseColor | None]("BASE")
INSTRUCTION = Var[tuple[Hashable, ...]]("INSTRUCTION")
READY = MachineState.READY_AT_OUTPUT.value


@plan(achieve("fetch", MACHINE, BASE, RETRIES))
def fetch(b: Bindings) -> Body:
    """Figure 6.8, e.g. (retrieve_base C-BS RED 10): go to the output of a machine; at a base
    station, have it dispense a base of the colour asked for; wait until a workpiece is at the
    output, pick it up and back off. The result is the workpiece held."""
    station = b[MACHINE]
    holding = yield test(HOLDING, WORKPIECE)
    if holding:
        return failure("already holding a workpiece")
    kind = machine_type(station)
    if kind is MachineType.BS and b[BASE] is None:
        return failure("a base station needs the base colour to dispense")
    aligned = yield achieve("align", station, Side.OUTPUT, StationPoint.CONVEYOR_OUTPUT, RETRIES)
    if not aligned:
        return failure(aligned.reason)
    if kind is MachineType.BS:
        instruction = ("BS", Side.OUTPUT, b[BASE])
        prepared = yield act(PREPARE_MACHINE, station, instruction, timeout=PREPARE_TIMEOUT)
        if not prepared:
            return failure(prepared.reason)
    return (yield from _pick_when_ready(station))


def _prepare_and_place(station: str, instruction: Hashable, retries: Hashable) -> Body:
    """Align at the station's input conveyor, prepare the station with ``instruction`` and
    put the held workpiece on the conveyor (FAIL with the first step's reason that failed)."""
    aligned = yield achieve("align", station, Side.INPUT, StationPoint.CONVEYOR_INPUT, retries)
    if not aligned:
        return failure(aligned.reason)
    prepared = yield act(PREPARE_MACHINE, station, instruction, timeout=PREPARE_TIMEOUT)
    if not prepared:
        return failure(prepared.reason)
    placed = yield achieve("grip_here", GripAction.PLACE, station, StationPoint.CONVEYOR_INPUT)
    if not placed:
        return failure(placed.reason)
    return success()


def _pick_when_ready(station: str) -> Body:
    """The end of ``fetch`` and ``process_at``, at the station's output: wait until the
    workpiece is ready there and pick it up; the result is the workpiece held."""
    ready = yield wait(MACHINE_STATE, station, READY, timeout=READY_TIMEOUT[machine_type(station)])
    if not ready:
        return failure(ready.reason)
    picked = yield achieve("grip_here", GripAction.PICK, station, StationPoint.CONVEYOR_OUTPUT)
    if not picked:
        return failure(picked.reason)
    return success(result=picked.result)


@plan(achieve("process_at", MACHINE, INSTRUCTION, RETRIES))
def process_at(b: Bindings) -> Body:
    """Bring the held workpiece to a machine's input, prepare the machine, put the workpiece
    on the conveyor, go round to the output while it works, wait for the product and pick it
    up. The result is the workpiece held."""
    station = b[MACHINE]
    holding = yield test(HOLDING, WORKPIECE)
    if not holding:
        return failure("not holding a workpiece")
    placed = yield from _prepare_and_place(station, INSTRUCTION, RETRIES)
    if not placed:
        return placed
    aligned = yield achieve("align", station, Side.OUTPUT, StationPoint.CONVEYOR_OUTPUT, RETRIES)
    if not aligned:
        return failure(aligned.reason)
    return (yield from _pick_when_ready(station))


@plan(achieve("put_on_slide", MACHINE, RETRIES))
def put_on_slide(b: Bindings) -> Body:
    """Put the held workpiece on a ring station's slide, where it pays for rings."""
    holding = yield test(HOLDING, WORKPIECE)
    if not holding:
        return failure("not holding a workpiece")
    aligned = yield achieve("align", MACHINE, Side.INPUT, StationPoint.RING_SLIDE, RETRIES)
    if not aligned:
        return failure(aligned.reason)
    placed = yield achieve("grip_here", GripAction.PLACE, MACHINE, StationPoint.RING_SLIDE)
    if not placed:
        return failure(placed.reason)
    return success()


def _ended(outcome: Outcome) -> Outcome:
    """A task plan's end: the sub-goal's outcome, as SUCCESS (with its result) or FAIL."""
    return success(result=outcome.result) if outcome else failure(outcome.reason)


@plan(achieve("perform", TaskKind.GET_WORKPIECE, TASK))
def get_workpiece(b: Bindings) -> Body:
    """Task: fetch a workpiece from a station's output (a base of a colour from a BS)."""
    task = b[TASK]
    return _ended((yield achieve("fetch", task.station, task.base_color, task.retries)))


@plan(achieve("perform", TaskKind.PREPARE_CAP, TASK))
def prepare_cap(b: Bindings) -> Body:
    """Task: take a cap carrier from the cap station's shelf (left, middle, right, whichever
    holds one; places this robot emptied or found empty are skipped until all three are, when
    the station has refilled them), prepare the station to retrieve the cap, put the carrier
    on the input and wait until the cap is buffered. The capless base stays at the output for a
    dispose task."""
    task = b[TASK]
    station = task.station
    holding = yield test(HOLDING, WORKPIECE)
    if holding:
        return failure("already holding a workpiece")
    places = []  # the shelf places not known to be empty, in shelf order
    for point in SHELF_POINTS:
        if not (yield test(SHELF_EMPTY, station, point)):
            places.append(point)
    if not places:  # all three taken: the station has refilled its shelf
        for point in SHELF_POINTS:
            yield retract(SHELF_EMPTY, station, point)
        places = list(SHELF_POINTS)
    picked: Outcome = failure("no shelf place tried")
    for point in places:
        aligned = yield achieve("align", station, Side.INPUT, point, task.retries)
        if not aligned:
            return failure(aligned.reason)
        picked = yield achieve("grip_here", GripAction.PICK, station, point)
        if picked or picked.reason.endswith(NOTHING_THERE):
            yield assert_(SHELF_EMPTY, station, point)  # taken now, or another robot took it
        if picked:
            break
    if not picked:
        return failure(f"no cap carrier taken from the shelf: {picked.reason}")
    placed = yield from _prepare_and_place(station, ("CS", "RETRIEVE_CAP"), task.retries)
    if not placed:
        return placed
    ready = yield wait(MACHINE_STATE, station, READY, timeout=READY_TIMEOUT[MachineType.CS])
    if not ready:
        return failure(ready.reason)
    return success()


@plan(achieve("perform", TaskKind.MOUNT_RING, TASK))
def mount_ring(b: Bindings) -> Body:
    """Task: have a ring of the task's colour mounted on the held workpiece."""
    task = b[TASK]
    instruction = ("RS", task.ring_color)
    return _ended((yield achieve("process_at", task.station, instruction, task.retries)))


@plan(achieve("perform", TaskKind.MOUNT_CAP, TASK))
def mount_cap(b: Bindings) -> Body:
    """Task: have the buffered cap mounted on the held workpiece."""
    task = b[TASK]
    instruction = ("CS", "MOUNT_CAP")
    return _ended((yield achieve("process_at", task.station, instruction, task.retries)))


@plan(achieve("perform", TaskKind.FEED_SLIDE, TASK))
def feed_slide(b: Bindings) -> Body:
    """Task: put a base on a ring station's slide; fetch one from the team's base station
    first (of the task's colour, red if none) unless the robot already holds a workpiece."""
    task = b[TASK]
    holding = yield test(HOLDING, WORKPIECE)
    if not holding:
        base_station = task.station[:2] + "BS"
        colour = task.base_color or BaseColor.RED
        fetched = yield achieve("fetch", base_station, colour, task.retries)
        if not fetched:
            return failure(fetched.reason)
    return _ended((yield achieve("put_on_slide", task.station, task.retries)))


@plan(achieve("perform", TaskKind.DISPOSE_WORKPIECE, TASK))
def dispose_workpiece(b: Bindings) -> Body:
    """Task: clear the named station's output (the carrier a cap station leaves after
    RETRIEVE_CAP) and get rid of the workpiece on a ring station's slide: the task's ring
    station, the named station itself if it is one, else the team's RS1 (a conveyor of an
    unprepared machine would break it; on a slide the workpiece still pays for rings). A robot
    that already holds a workpiece puts that one on the slide."""
    task = b[TASK]
    holding = yield test(HOLDING, WORKPIECE)
    if not holding:
        fetched = yield achieve("fetch", task.station, None, task.retries)
        if not fetched:
            return failure(fetched.reason)
    slide = task.ring_station
    if slide is None:
        rs = machine_type(task.station) is MachineType.RS
        slide = task.station if rs else f"{task.station[:2]}RS1"
    return _ended((yield achieve("put_on_slide", slide, task.retries)))


@plan(achieve("perform", TaskKind.DELIVER_WORKPIECE, TASK))
def deliver_workpiece(b: Bindings) -> Body:
    """Task: prepare the delivery station's gate (0, the wildcard, if the task names none)
    and put the held product on its input."""
    task = b[TASK]
    station = task.station
    holding = yield test(HOLDING, WORKPIECE)
    if not holding:
        return failure("not holding a workpiece")
    return (yield from _prepare_and_place(station, ("DS", task.gate or 0), task.retries))


PRODUCTION_PLANS = (
    fetch,
    process_at,
    put_on_slide,
    get_workpiece,
    prepare_cap,
    mount_ring,
    mount_cap,
    feed_slide,
    dispose_workpiece,
    deliver_workpiece,
)
