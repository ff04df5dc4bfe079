"""One product's task graph for the production scheduler: steps, products, the 2016 points.

A step is one robot task with the machines it prepares, the steps it must come after, whether
the robot holding the product does it, and its earliest time. ``product_steps`` builds the
graph of an order (the layout is described in ``teamserver.schedulers.production``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from field_model import MachineState
from teamserver.machines import CsOperation, Prepare
from teamserver.referee_view import Order
from teamserver.tasks import MachinePoint, TaskKind, TaskSpec

RING_POINTS = {0: 5, 1: 10, 2: 20}
PRECAP_POINTS = {0: 0, 1: 10, 2: 30, 3: 80}
OUTPUT_SIDE = 2  # llsf_msgs.MachineSide.OUTPUT
RED_BASE = 1
READY = MachineState.READY_AT_OUTPUT


class StepState(enum.StrEnum):
    PENDING = "pending"
    RUNNING = "running"
    DONE = "done"


@dataclass
class Step:
    key: str
    spec: TaskSpec
    prepares: tuple[Prepare, ...] = ()
    after: tuple[str, ...] = ()
    held: bool = False  # done by the robot holding the product
    not_before: float = 0.0
    state: StepState = StepState.PENDING
    tries: int = 0


@dataclass
class Product:
    number: int
    order: Order
    cap_station: str
    steps: dict[str, Step] = field(default_factory=dict)
    holder: int | None = None

    @property
    def done(self) -> bool:
        return all(s.state is StepState.DONE for s in self.steps.values())


def order_points(order: Order, ring_costs: dict[int, int], late: bool) -> int:
    costs = [ring_costs.get(r, 0) for r in order.rings]
    rings = sum(RING_POINTS.get(c, 0) for c in costs)
    return (
        (5 if late else 20) + 10 + rings + PRECAP_POINTS.get(len(order.rings), 0) + 2 * sum(costs)
    )


def product_steps(
    tag: str,
    order: Order,
    stations: tuple[str, str, str],
    rings: list[tuple[int, str, int]],
    paying: str,
    carrier_slide: str,
    not_before: float,
) -> list[Step]:
    """The task graph of one product (see ``production``): ``stations`` are BS, DS and the
    cap station; ``rings`` (colour, ring station, cost) in mounting order; ``paying`` the ring
    station whose first additional base the cap carrier pays ("" if none); ``carrier_slide``
    where the carrier goes; ``not_before`` the delivery's earliest time."""
    bs, ds, cs = stations
    steps: list[Step] = []
    steps.append(
        Step(
            f"{tag}-cap",
            TaskSpec(TaskKind.PREPARE_CAP, machine=cs, color=order.cap),
            (Prepare(cs, cs_operation=CsOperation.RETRIEVE_CAP),),
        )
    )
    steps.append(
        Step(
            f"{tag}-carrier",
            TaskSpec(TaskKind.DISPOSE, machine=cs, source=carrier_slide),
            after=(f"{tag}-cap",),
        )
    )
    steps.append(
        Step(
            f"{tag}-base",
            TaskSpec(
                TaskKind.GET_WORKPIECE, machine=bs, point=MachinePoint.OUTPUT, color=order.base
            ),
            (Prepare(bs, bs_side=OUTPUT_SIDE, bs_color=order.base),),
        )
    )
    previous = f"{tag}-base"
    carrier_paid = False
    for i, (color, rs, cost) in enumerate(rings, start=1):
        feeds: list[str] = []
        for j in range(cost):
            if rs == paying and not carrier_paid:
                carrier_paid = True
                feeds.append(f"{tag}-carrier")
                continue
            key = f"{tag}-feed-{i}-{j}"
            spec = TaskSpec(
                TaskKind.FEED_SLIDE,
                machine=rs,
                source=bs,
                point=MachinePoint.OUTPUT,
                color=RED_BASE,
            )
            steps.append(Step(key, spec, (Prepare(bs, bs_side=OUTPUT_SIDE, bs_color=RED_BASE),)))
            feeds.append(key)
        key = f"{tag}-ring-{i}"
        spec = TaskSpec(TaskKind.MOUNT_RING, machine=rs, color=color)
        steps.append(Step(key, spec, (Prepare(rs, rs_ring=color),), (previous, *feeds), held=True))
        previous = key
    steps.append(
        Step(
            f"{tag}-capping",
            TaskSpec(TaskKind.MOUNT_CAP, machine=cs, color=order.cap),
            (Prepare(cs, cs_operation=CsOperation.MOUNT_CAP),),
            (previous, f"{tag}-carrier"),
            held=True,
        )
    )
    steps.append(
        Step(
            f"{tag}-deliver",
            TaskSpec(TaskKind.DELIVER, machine=ds, point=MachinePoint.INPUT, gate=order.gate),
            (Prepare(ds, ds_gate=order.gate),),
            (f"{tag}-capping",),
            held=True,
            not_before=not_before,
        )
    )
    return steps
