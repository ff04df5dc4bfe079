"""A production scheduler (the thesis's future work, section 9.1): orders split into robot tasks.

Choosing what to build (a robust order over a point rate: long chains fail more often than the
rate pays for; issue 11 point 7): every active order with quantity left, of complexity at most
``max_complexity``, whose rings our ring stations offer, whose cap colour a free cap station
holds and whose machines are usable (not BROKEN or DOWN, and reachable: see below) is a
candidate, unless its window opens more than ``max_wait`` after the estimated finish (the
product would wait in a robot's gripper). The estimate is ``step_duration`` per step of the
chain. Candidates go by: on time before late, lower complexity first, earlier deadline, lower
id. At most ``max_products`` products are under way, each with its own cap station.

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
chosen).

Failures: a step is retried ``retries`` times; a step of the holder is retried only while the
robot says it still holds the workpiece, else the product is abandoned. A machine at which
``nav_limit`` steps in a row failed with NAVIGATION_FAILED counts as unreachable (a machine may
stand in any orientation, a side facing a wall or corner); products that need it are abandoned
and no order that needs it is chosen. A robot left holding a workpiece of no product puts it on
a ring station's slide (DISPOSE); a workpiece an abandoned product left in a ring or cap
station is taken from its output and put on a slide too, so that the station is free again.
Carriers and stray workpieces go to the slide with the fewest bases (a slide breaks its station
above ``slide_capacity``; each base fed scores 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import count

from field_model import MACHINE_NAMES, MachineState
from field_model.products import SHELF_CAP_COLORS
from teamserver.machines import Prepare
from teamserver.referee_view import Order, RefereeView
from teamserver.schedulers.base import Decision, ReportEntry
from teamserver.schedulers.product_graph import (
    READY,
    Product,
    Step,
    StepState,
    order_points,
    product_steps,
)
from teamserver.tasks import FailureReason, MachinePoint, TaskKind, TaskResult, TaskSpec


@dataclass(frozen=True)
class Chore:
    """A task for a workpiece of no product: ``robot`` puts what it holds (or what it takes
    from ``station``'s output) on ``slide``."""

    robot: int
    station: str
    slide: str


class ProductionScheduler:
    name = "production"

    def __init__(
        self,
        view: RefereeView,
        cap_colors: dict[str, int] | None = None,
        step_duration: float = 45.0,
        delivery_lead: float = 0.0,
        max_products: int = 2,
        retries: int = 2,
        max_complexity: int = 1,
        max_wait: float = 150.0,
        nav_limit: int = 2,
        slide_capacity: int = 3,
    ) -> None:
        self.view = view
        self.prefix = view.team.prefix
        # which cap colour each cap station's shelf holds
        self.cap_colors = cap_colors or dict(SHELF_CAP_COLORS)
        self.step_duration = step_duration
        self.delivery_lead = delivery_lead
        self.max_products = max_products
        self.retries = retries
        self.max_complexity = max_complexity
        self.max_wait = max_wait
        self.nav_limit = nav_limit
        self.slide_capacity = slide_capacity
        self.nav_failures: dict[str, int] = {}  # machine -> failures to get there in a row
        self.slide_loads: dict[str, int] = {}  # ring station -> bases on its slide (ours)
        self.strays: dict[int, int] = {}  # robot holding a workpiece of no product -> tries
        self.stuck: set[int] = set()  # robots that could not get rid of a stray workpiece
        self.bs_clearings = 0  # chores to clear the BS output in a row (reset by a base taken)
        self.orphans: set[str] = set()  # stations holding a workpiece of an abandoned product
        self.chores: dict[str, Chore] = {}  # running chores by decision key
        self.prepared: dict[str, Prepare] = {}  # the last prepare we sent each machine
        self.epoch = 0.0
        """The teamserver's time at production time 0 (its clock runs on across phases; order
        windows and everything below ``next_task`` are production game time)."""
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

    def reachable(self, name: str) -> bool:
        """False for a ring or cap station robots failed to get in front of ``nav_limit``
        times in a row; the BS and DS, which nothing can replace, always count as reachable."""
        if name in (self.machine("BS"), self.machine("DS")):
            return True
        return self.nav_failures.get(name, 0) < self.nav_limit

    def usable(self, name: str) -> bool:
        state_ok = self.state_of(name) not in (MachineState.BROKEN, MachineState.DOWN)
        return state_ok and self.reachable(name)

    def slide(self, avoid: str = "") -> str:
        """The ring station slide with the fewest bases of ours (a reachable one if any)."""
        names = [self.machine(short) for short in ("RS1", "RS2")]
        names.sort(key=lambda n: (not self.reachable(n), n == avoid, self.slide_loads.get(n, 0)))
        return names[0]

    def slide_has_room(self) -> bool:
        return any(
            self.reachable(n) and self.slide_loads.get(n, 0) < self.slide_capacity
            for n in (self.machine("RS1"), self.machine("RS2"))
        )

    def ring_station(self, color: int) -> str | None:
        for short in ("RS1", "RS2"):
            view = self.view.machines.get(self.machine(short))
            if view is not None and color in view.rings:
                return view.name
        return None

    # -- choosing what to build ------------------------------------------------------------
    def steps_of(self, order: Order) -> int:
        """Steps on the chain: base, rings, capping, deliver, cap and the feeds not paid."""
        costs = sum(self.view.ring_costs.get(r, 0) for r in order.rings)
        return 4 + len(order.rings) + max(0, costs - 1)

    def finish_estimate(self, order: Order, now: float) -> float:
        return now + self.step_duration * self.steps_of(order)

    def choose_order(self, now: float) -> tuple[Order, str, str] | None:
        busy_cs = {p.cap_station for p in self.products}
        building: dict[int, int] = {}
        for p in self.products:
            building[p.order.id] = building.get(p.order.id, 0) + 1
        best: tuple[tuple[bool, int, float, int], Order, str] | None = None
        for order in self.view.orders.values():
            done = max(order.delivered, self.completed.get(order.id, 0))
            left = order.requested - done - building.get(order.id, 0)
            if left <= 0 or now > order.end or order.complexity > self.max_complexity:
                continue
            stations = [self.ring_station(r) for r in order.rings]
            if any(st is None for st in stations):
                continue
            cs = next(
                (
                    self.machine(short)
                    for short, color in sorted(self.cap_colors.items())
                    if color == order.cap
                    and self.machine(short) not in busy_cs
                    and self.usable(self.machine(short))
                ),
                None,
            )
            if cs is None:
                continue
            needed = [self.machine("BS"), self.machine("DS"), cs]
            needed += [st for st in stations if st is not None]
            if not all(self.usable(m) for m in needed):
                continue
            carrier_due = cs not in self.loaded_caps or cs in self.carriers
            paid = any(self.view.ring_costs.get(r, 0) > 0 for r in order.rings)
            if carrier_due and not paid and not self.slide_has_room():
                continue  # nowhere to put the cap carrier
            finish = self.finish_estimate(order, now)
            if finish + self.max_wait < order.start:
                continue  # too early: the product would wait long for its window
            key = (finish > order.end, order.complexity, order.end, order.id)
            if best is None or key < best[0]:
                best = (key, order, cs)
        if best is None:
            return None
        (late, _c, _e, _i), order, cs_name = best
        points = order_points(order, self.view.ring_costs, late)
        return (
            order,
            cs_name,
            f"C{order.complexity}, {'late' if late else 'on time'}, {points} points",
        )

    def plan(self, order: Order, cs: str) -> Product:
        product = Product(next(self._numbers), order, cs)
        tag = f"p{product.number}-o{order.id}"
        rings = [
            (r, self.ring_station(r) or "", self.view.ring_costs.get(r, 0)) for r in order.rings
        ]
        carrier_due = cs not in self.loaded_caps or cs in self.carriers
        paying = next((rs for _r, rs, cost in rings if cost > 0), "") if carrier_due else ""
        stations = (self.machine("BS"), self.machine("DS"), cs)
        not_before = order.start - self.delivery_lead
        steps = product_steps(
            tag, order, stations, rings, paying, paying or self.slide(), not_before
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
        # (the 2016 referee box has no cancel; the delivery then uses that gate); a machine
        # still holding our own prepare for this step (a try that failed before the workpiece
        # went in: a PREPARED machine waits indefinitely, a BS has dispensed) is used as it is
        ok = (MachineState.IDLE, None)
        for p in step.prepares:
            state = self.state_of(p.machine)
            stale_ds = p.ds_gate is not None and state is MachineState.PREPARED
            if state not in ok and not stale_ds and not self.in_effect(p):
                return False
        return True

    def in_effect(self, prepare: Prepare) -> bool:
        """Whether the machine still holds this prepare of ours, unused."""
        waiting = {MachineState.PREPARED}
        if prepare.bs_side is not None:  # a BS dispenses at once, the base waits at the output
            waiting |= {MachineState.PROCESSING, MachineState.PROCESSED, READY}
        state = self.state_of(prepare.machine)
        return state in waiting and self.prepared.get(prepare.machine) == prepare

    def next_task(self, robot: int, now: float) -> Decision | None:
        now -= self.epoch  # production game time, the time of the order windows
        self._drop_unreachable()
        chore = self._chore(robot)
        if chore is not None or robot in self.strays or robot in self.stuck:
            return chore  # a robot with a stray workpiece in its gripper can do nothing else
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

    # -- chores: workpieces of no product ----------------------------------------------------
    def _chore(self, robot: int) -> Decision | None:
        """A robot holding a stray workpiece puts it on a slide; a free robot clears the
        output of a station an abandoned product left a workpiece in."""
        if any(c.robot == robot for c in self.chores.values()):
            return None
        if robot in self.stuck:
            return None
        if robot in self.strays:
            return self._stray_chore(robot)
        if any(p.holder == robot for p in self.products):
            return None
        taken = {c.station for c in self.chores.values()} | self.busy_machines()
        bs = self.machine("BS")
        left = self.prepared.get(bs)
        tried = self.bs_clearings < self.retries + 1
        if (
            tried
            and bs not in taken
            and left is not None
            and self.in_effect(left)
            and not self._wanted(left)
        ):
            # a base dispensed for a step no product will take: onto a slide with it
            self.bs_clearings += 1
            key = f"chore-{bs}-{next(self._numbers)}"
            slide = self.slide()
            self.chores[key] = Chore(robot, bs, slide)
            spec = TaskSpec(
                TaskKind.FEED_SLIDE, machine=slide, source=bs, point=MachinePoint.OUTPUT,
                color=left.bs_color,
            )  # fmt: skip
            return Decision(spec, f"clear the output of {bs}", key=key, robot=robot)
        for station in sorted(self.orphans - taken):
            if not self.usable(station) or self.state_of(station) is not READY:
                continue
            key = f"chore-{station}-{next(self._numbers)}"
            slide = self.slide(avoid=station)
            self.chores[key] = Chore(robot, station, slide)
            spec = TaskSpec(TaskKind.DISPOSE, machine=station, source=slide)
            return Decision(spec, f"clear the output of {station}", key=key, robot=robot)
        return None

    def _stray_chore(self, robot: int) -> Decision | None:
        """Onto a slide (``retries`` + 1 tries), then into the delivery station (no order has
        a lone base: no points), then the robot is stuck and gets no more tasks."""
        tries = self.strays[robot]
        ds = self.machine("DS")
        prepares: tuple[Prepare, ...] = ()
        if tries <= self.retries:
            target = self.slide()
            spec = TaskSpec(TaskKind.DISPOSE, machine=target, source=target)
        elif tries == self.retries + 1:
            if ds in self.busy_machines() or self.state_of(ds) not in (MachineState.IDLE, None):
                return None  # wait for the delivery station
            target = ds
            spec = TaskSpec(TaskKind.DELIVER, machine=ds, point=MachinePoint.INPUT, gate=0)
            prepares = (Prepare(ds, ds_gate=0),)
        else:
            self.stuck.add(robot)
            return None
        self.strays[robot] = tries + 1
        key = f"chore-r{robot}-{tries + 1}"
        self.chores[key] = Chore(robot, "", target)
        why = f"put a stray workpiece {'into' if target == ds else 'on the slide of'} {target}"
        return Decision(spec, why, key=key, prepares=prepares, robot=robot)

    def _wanted(self, prepare: Prepare) -> bool:
        """Whether a step of a product under way will use this prepare."""
        return any(
            prepare in step.prepares and step.state is not StepState.DONE
            for product in self.products
            for step in product.steps.values()
        )

    def _chore_done(self, key: str, result: TaskResult | None) -> None:
        chore = self.chores.pop(key)
        if result is not None and result.success:
            if chore.station == self.machine("BS"):
                self.bs_clearings = 0
            self.strays.pop(chore.robot, None)
            self.orphans.discard(chore.station)
            self._fed(chore.slide)
        elif result is not None and result.holding:
            self.strays.setdefault(chore.robot, 0)  # it has the workpiece: the station is clear
            self.orphans.discard(chore.station)
        elif result is not None and result.holding is False and not chore.station:
            del self.strays[chore.robot]  # nothing in hand after all

    # -- bookkeeping ---------------------------------------------------------------------------
    def _fed(self, slide: str) -> None:
        if slide in (self.machine("RS1"), self.machine("RS2")):
            self.slide_loads[slide] = self.slide_loads.get(slide, 0) + 1

    def _note_reach(self, machine: str, result: TaskResult) -> None:
        """Count failures to get in front of a machine (no way there, or the robot arrived
        and its camera sees another machine or none: a side facing a wall); the machine is
        the one the failure names, else the task's."""
        if result.success:
            self.nav_failures.pop(machine, None)
            return
        text = result.text
        blocked = result.reason is FailureReason.NAVIGATION_FAILED or (
            result.reason is FailureReason.ALIGNMENT_FAILED and "machine in front is not" in text
        )
        if blocked:
            named = next((m for m in MACHINE_NAMES if m in text), machine)
            self.nav_failures[named] = self.nav_failures.get(named, 0) + 1

    def _drop_unreachable(self) -> None:
        """Abandon products waiting for a step at a machine the robots cannot reach."""
        for product in list(self.products):
            for step in product.steps.values():
                machines = (step.spec.machine, *(q.machine for q in step.prepares))
                if step.state is StepState.PENDING and not all(map(self.reachable, machines)):
                    base = next(v for k, v in product.steps.items() if k.endswith("-base"))
                    if product.holder is not None and base.state is StepState.DONE:
                        self.strays.setdefault(product.holder, 0)
                    self._abandon(product)
                    break

    def _start(self, product: Product, step: Step, robot: int, reason: str) -> Decision:
        step.state = StepState.RUNNING
        step.tries += 1
        if step.key.endswith("-base"):
            product.holder = robot
        pin = product.holder if step.held or step.key.endswith("-base") else None
        send = tuple(p for p in step.prepares if not self.in_effect(p))
        for p in step.prepares:
            self.prepared[p.machine] = p
        return Decision(step.spec, reason, key=step.key, prepares=send, robot=pin)

    def _find(self, key: str) -> tuple[Product, Step] | None:
        for product in self.products:
            if key in product.steps:
                return product, product.steps[key]
        return None

    def _abandon(self, product: Product) -> None:
        self.products.remove(product)
        self.finished.append((product, False))

    def task_done(self, decision: Decision, result: TaskResult, now: float) -> None:
        self._note_reach(decision.spec.machine, result)
        if decision.key in self.chores:
            self._chore_done(decision.key, result)
            return
        found = self._find(decision.key)
        if found is None:  # its product was abandoned meanwhile
            if result.holding:
                self.strays.setdefault(result.robot, 0)
            return
        product, step = found
        if result.success:
            step.state = StepState.DONE
            for p in step.prepares:  # used up (a state seen later may still show it)
                self.prepared.pop(p.machine, None)
            if self.machine("BS") in (q.machine for q in step.prepares):
                self.bs_clearings = 0
            kind, cs = step.spec.kind, step.spec.machine
            if kind is TaskKind.PREPARE_CAP:
                self.loaded_caps.add(cs)
                self.carriers.add(cs)
            elif kind is TaskKind.DISPOSE:
                self.carriers.discard(cs)
                self._fed(step.spec.source)
            elif kind is TaskKind.FEED_SLIDE:
                self._fed(step.spec.machine)
            elif kind is TaskKind.MOUNT_RING:
                cost = self.view.ring_costs.get(step.spec.color or 0, 0)
                self.slide_loads[cs] = max(0, self.slide_loads.get(cs, 0) - cost)
            elif kind is TaskKind.MOUNT_CAP:
                self.loaded_caps.discard(cs)
            if product.done:
                self.products.remove(product)
                self.finished.append((product, True))
                self.completed[product.order.id] = self.completed.get(product.order.id, 0) + 1
            return
        self._failed(product, step, result)

    def _failed(self, product: Product, step: Step, result: TaskResult | None) -> None:
        holding = None if result is None else result.holding
        robot = None if result is None else result.robot
        retry = step.tries <= self.retries
        if step.held:
            if retry and holding:
                step.state = StepState.PENDING  # the holder still has it: try again
                return
            if holding is False and step.spec.kind in (TaskKind.MOUNT_RING, TaskKind.MOUNT_CAP):
                self.orphans.add(step.spec.machine)  # the workpiece went into the station
                if step.spec.kind is TaskKind.MOUNT_CAP:
                    self.loaded_caps.discard(step.spec.machine)
            if holding and robot is not None:
                self.strays.setdefault(robot, 0)
            self._abandon(product)
            return
        if holding and robot is not None:
            self.strays.setdefault(robot, 0)
            if step.spec.kind is TaskKind.DISPOSE:
                step.state = StepState.DONE  # the carrier is off the output: the robot has it
                self.carriers.discard(step.spec.machine)
                return
        if step.key.endswith("-base"):
            if holding or not retry:
                self._abandon(product)
                return
            product.holder = None
        if not retry:
            self._abandon(product)
            return
        step.state = StepState.PENDING

    def task_returned(self, decision: Decision, now: float) -> Decision | None:
        if decision.key in self.chores:
            self._chore_done(decision.key, None)
            return None
        found = self._find(decision.key)
        if found is not None:
            self._failed(*found, None)
        return None  # handed out again through next_task

    def reports(self, now: float) -> list[ReportEntry]:
        return []
