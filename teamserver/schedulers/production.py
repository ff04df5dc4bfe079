"""A production scheduler (the thesis's future work, section 9.1): orders split into robot tasks.

Choosing what to build: every active order with quantity left whose rings our ring stations offer
and whose cap colour a cap station holds gets a point estimate (2016 scoring: delivery 20, cap
10, rings 5/10/20 by cost, pre-cap 10/30/80 for C1/C2/C3, 2 per additional base; only 5 for the
delivery if the estimated finish is after the window) divided by its estimated duration (waiting
for the window counts); the best goes first (ties: earlier deadline, then lower id). At most
``max_products`` products are under way, each with its own cap station.

A product is a small task graph (precedences in ``after``):

    cap:      PREPARE_CAP at CS (prepare RETRIEVE_CAP)       carrier: DISPOSE CS output (feeds
    base:     GET_WORKPIECE at BS (prepare BS OUTPUT colour)          a slide if rings need bases)
    feed-i-j: FEED_SLIDE ring station i from BS (a base per unit of ring cost not paid otherwise)
    ring-i:   MOUNT_RING (prepare RS colour)     after base / ring-(i-1) and feed-i-*
    capping:  MOUNT_CAP (prepare MOUNT_CAP)      after the last ring (or base) and carrier
    deliver:  DELIVER at DS (prepare DS gate)    after capping, not before window start - lead

Steps from ``base`` on are done by the robot that took the base (it holds the workpiece). Among
ready steps the one of the order with the earliest deadline goes first. Machines are prepared
just in time, when the step that uses them goes out, and only when the machine is IDLE; a step
whose machine is BROKEN or DOWN waits (and a product none of whose machines can serve it is not
chosen). A failed or lost step without a workpiece in hand is retried (``retries``); a failure
with the workpiece in hand abandons the product.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from itertools import count

from field_model import MachineState
from teamserver.machines import CsOperation, Prepare
from teamserver.referee_view import Order, RefereeView
from teamserver.schedulers.base import Decision, ReportEntry
from teamserver.tasks import MachinePoint, TaskKind, TaskResult, TaskSpec

RING_POINTS = {0: 5, 1: 10, 2: 20}
PRECAP_POINTS = {0: 0, 1: 10, 2: 30, 3: 80}
OUTPUT_SIDE = 2  # llsf_msgs.MachineSide.OUTPUT
RED_BASE = 1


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


class ProductionScheduler:
    name = "production"

    def __init__(
        self,
        view: RefereeView,
        cap_colors: dict[str, int] | None = None,
        step_duration: float = 30.0,
        delivery_lead: float = 20.0,
        max_products: int = 2,
        retries: int = 2,
    ) -> None:
        self.view = view
        self.prefix = view.team.prefix
        # which cap colour each cap station's shelf holds (2016 simulation: CS1 GREY, CS2 BLACK)
        self.cap_colors = cap_colors or {"CS1": 2, "CS2": 1}
        self.step_duration = step_duration
        self.delivery_lead = delivery_lead
        self.max_products = max_products
        self.retries = retries
        self.products: list[Product] = []
        self.finished: list[tuple[Product, bool]] = []
        self.completed: dict[int, int] = {}  # order id -> products we delivered
        self.loaded_caps: set[str] = set()  # cap stations that hold a retrieved cap
        self.carriers: set[str] = set()  # cap stations with a carrier at the output
        self._numbers = count(1)

    # -- machines --------------------------------------------------------------------------
    def machine(self, short: str) -> str:
        return f"{self.prefix}-{short}"

    def state_of(self, name: str) -> MachineState | None:
        view = self.view.machines.get(name)
        return None if view is None else view.state

    def usable(self, name: str) -> bool:
        return self.state_of(name) not in (MachineState.BROKEN, MachineState.DOWN)

    def ring_station(self, color: int) -> str | None:
        for short in ("RS1", "RS2"):
            view = self.view.machines.get(self.machine(short))
            if view is not None and color in view.rings:
                return view.name
        return None

    # -- choosing what to build ------------------------------------------------------------
    def estimate(self, order: Order, now: float) -> tuple[float, float] | None:
        """(points per second, points) of building the order now, or None if we cannot."""
        stations = [self.ring_station(r) for r in order.rings]
        if any(s is None for s in stations):
            return None
        costs = sum(self.view.ring_costs.get(r, 0) for r in order.rings)
        steps = 4 + len(order.rings) + max(0, costs - 1)  # base, rings, capping, deliver, feeds
        duration = self.step_duration * steps
        finish = max(now + duration, order.start)
        late = finish > order.end
        points = order_points(order, self.view.ring_costs, late)
        return points / max(finish - now, 1.0), points

    def choose_order(self, now: float) -> tuple[Order, str, str] | None:
        busy_cs = {p.cap_station for p in self.products}
        building: dict[int, int] = {}
        for p in self.products:
            building[p.order.id] = building.get(p.order.id, 0) + 1
        best: tuple[tuple[float, float, int], Order, str] | None = None
        for order in self.view.orders.values():
            done = max(order.delivered, self.completed.get(order.id, 0))
            left = order.requested - done - building.get(order.id, 0)
            if left <= 0 or now > order.end:
                continue
            cs = [
                self.machine(short)
                for short, color in sorted(self.cap_colors.items())
                if color == order.cap and self.machine(short) not in busy_cs
            ]
            if not cs or not self.usable(cs[0]):
                continue
            needed = [self.machine("BS"), self.machine("DS"), cs[0]]
            needed += [s for r in order.rings if (s := self.ring_station(r)) is not None]
            if not all(self.usable(m) for m in needed):
                continue
            estimate = self.estimate(order, now)
            if estimate is None:
                continue
            rate, _points = estimate
            key = (-rate, order.end, order.id)
            if best is None or key < best[0]:
                best = (key, order, cs[0])
        if best is None:
            return None
        _key, order, cs_name = best
        return order, cs_name, f"rate {-best[0][0]:.2f} points/s"

    def plan(self, order: Order, cs: str) -> Product:
        product = Product(next(self._numbers), order, cs)
        tag = f"p{product.number}-o{order.id}"
        bs, ds = self.machine("BS"), self.machine("DS")
        steps: list[Step] = []
        rings = [
            (r, self.ring_station(r) or "", self.view.ring_costs.get(r, 0)) for r in order.rings
        ]
        carrier_due = cs not in self.loaded_caps or cs in self.carriers
        paying = next((rs for _r, rs, cost in rings if cost > 0), "") if carrier_due else ""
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
                TaskSpec(TaskKind.DISPOSE, machine=cs, source=paying),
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
                steps.append(
                    Step(key, spec, (Prepare(bs, bs_side=OUTPUT_SIDE, bs_color=RED_BASE),))
                )
                feeds.append(key)
            key = f"{tag}-ring-{i}"
            spec = TaskSpec(TaskKind.MOUNT_RING, machine=rs, color=color)
            steps.append(
                Step(key, spec, (Prepare(rs, rs_ring=color),), (previous, *feeds), held=True)
            )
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
                not_before=order.start - self.delivery_lead,
            )
        )
        product.steps = {s.key: s for s in steps}
        if cs in self.loaded_caps:  # left by an abandoned product: no second retrieval
            product.steps[f"{tag}-cap"].state = StepState.DONE
            if not carrier_due:
                product.steps[f"{tag}-carrier"].state = StepState.DONE
        return product

    # -- the scheduler interface -----------------------------------------------------------
    def busy_machines(self) -> set[str]:
        """Machines a running step uses or prepares."""
        return {
            m
            for p in self.products
            for s in p.steps.values()
            if s.state is StepState.RUNNING
            for m in (s.spec.machine, *(q.machine for q in s.prepares))
        }

    def ready(self, product: Product, step: Step, now: float, busy: set[str] | None = None) -> bool:
        if step.state is not StepState.PENDING or now < step.not_before:
            return False
        if any(product.steps[k].state is not StepState.DONE for k in step.after):
            return False
        if not all(self.usable(p.machine) for p in step.prepares) or not self.usable(
            step.spec.machine
        ):
            return False
        running = self.busy_machines() if busy is None else busy
        if any(p.machine in running for p in step.prepares):
            return False
        # prepare only an IDLE machine, so that any later busy state shows the prepare took; a
        # delivery station left PREPARED by a prepare no step uses any more is taken as it is
        # (the 2016 referee box has no cancel; the delivery then uses that gate)
        ok = (MachineState.IDLE, None)
        for p in step.prepares:
            state = self.state_of(p.machine)
            stale_ds = p.ds_gate is not None and state is MachineState.PREPARED
            if state not in ok and not stale_ds:
                return False
        return True

    def next_task(self, robot: int, now: float) -> Decision | None:
        holding = [p for p in self.products if p.holder == robot]
        candidates = holding or sorted(self.products, key=lambda p: (p.order.end, p.number))
        busy = self.busy_machines()
        for product in candidates:
            for step in product.steps.values():
                if step.held and product.holder not in (None, robot):
                    continue
                if not step.held and holding:
                    continue  # a robot holding a product does only that product's steps
                if self.ready(product, step, now, busy):
                    return self._start(product, step, robot, f"order {product.order.id} (EDF)")
        if holding or len(self.products) >= self.max_products:
            return None
        chosen = self.choose_order(now)
        if chosen is None:
            return None
        order, cs, why = chosen
        product = self.plan(order, cs)
        self.products.append(product)
        for step in product.steps.values():
            if not step.held and self.ready(product, step, now):
                return self._start(product, step, robot, f"new product for order {order.id}: {why}")
        return None

    def _start(self, product: Product, step: Step, robot: int, reason: str) -> Decision:
        step.state = StepState.RUNNING
        step.tries += 1
        if step.key.endswith("-base"):
            product.holder = robot
        pin = product.holder if step.held or step.key.endswith("-base") else None
        return Decision(step.spec, reason, key=step.key, prepares=step.prepares, robot=pin)

    def _find(self, key: str) -> tuple[Product, Step] | None:
        for product in self.products:
            if key in product.steps:
                return product, product.steps[key]
        return None

    def _abandon(self, product: Product) -> None:
        self.products.remove(product)
        self.finished.append((product, False))

    def task_done(self, decision: Decision, result: TaskResult, now: float) -> None:
        found = self._find(decision.key)
        if found is None:
            return
        product, step = found
        if result.success:
            step.state = StepState.DONE
            kind, cs = step.spec.kind, step.spec.machine
            if kind is TaskKind.PREPARE_CAP:
                self.loaded_caps.add(cs)
                self.carriers.add(cs)
            elif kind is TaskKind.DISPOSE:
                self.carriers.discard(cs)
            elif kind is TaskKind.MOUNT_CAP:
                self.loaded_caps.discard(cs)
            if product.done:
                self.products.remove(product)
                self.finished.append((product, True))
                self.completed[product.order.id] = self.completed.get(product.order.id, 0) + 1
            return
        self._failed(product, step)

    def _failed(self, product: Product, step: Step) -> None:
        if step.held or step.key.endswith("-base") or step.tries > self.retries:
            self._abandon(product)
        else:
            step.state = StepState.PENDING

    def task_returned(self, decision: Decision, now: float) -> Decision | None:
        found = self._find(decision.key)
        if found is not None:
            self._failed(*found)
        return None  # handed out again through next_task

    def reports(self, now: float) -> list[ReportEntry]:
        return []
