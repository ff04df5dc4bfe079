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
station is taken from its output and put on a slide too, so that the station is free again. A
carrier step tried before whose cap station shows IDLE is done: the carrier left the output
(taken and lost), and a cap step given up while its station was DOWN is done once the station
shows our RETRIEVE_CAP processed.
Carriers and workpieces of no product go to the slide with the fewest bases (a slide breaks its
station above ``slide_capacity``; each base fed scores 2).

Slides: the team channel does not say how many bases a slide holds (the 2016 refbox sends that
count to TCP clients only), so the scheduler counts its own: a base put on a slide is one more,
a mounted ring takes its cost, a ring station seen BROKEN holds none (the refbox voids them).
No feed goes onto a slide whose count and running puts reach ``slide_capacity``; a feed for a
ring whose slide is already full is not needed and counts as done; a carrier bound for a full
slide goes to the other one if it has room (else it goes on: the station breaks and its slide is
emptied, which frees the cap station; waiting could stall every product). A ring is mounted only
on a slide that holds its cost; one that lost its bases (a break) gets its feeds again.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import count

from field_model import MACHINE_NAMES, MachineState
from field_model.products import SHELF_CAP_COLORS
from teamserver.machines import Prepare
from teamserver.referee_view import Order, RefereeView
from teamserver.schedulers.base import Decision, ReportEntry
from teamserver.schedulers.product_graph import (
    OUTPUT_SIDE,
    READY,
    RED_BASE,
    Product,
    Step,
    StepState,
    order_points,
    product_steps,
)
from teamserver.tasks import FailureReason, MachinePoint, TaskKind, TaskResult, TaskSpec


def put_target(step: Step) -> str:
    """The slide a step puts a base on ("" for a step that puts none)."""
    if step.spec.kind is TaskKind.FEED_SLIDE:
        return step.spec.machine
    if step.spec.kind is TaskKind.DISPOSE:
        return step.spec.source
    return ""


@dataclass(frozen=True)
class Disposal:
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
        self.ownerless_held: dict[int, int] = {}  # robot holding a workpiece of no product -> tries
        self.stuck: set[int] = set()  # robots that could not get rid of a workpiece of no product
        self.bs_clearings = 0  # disposals to clear the BS output in a row (reset by a base taken)
        self.ownerless_in_stations: set[str] = (
            set()
        )  # stations holding a workpiece of an abandoned product
        self.disposals: dict[str, Disposal] = {}  # running disposals by decision key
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
        names.sort(key=lambda n: (not self.reachable(n), n == avoid, self.slide_load(n)))
        return names[0]

    def slide_load(self, slide: str) -> int:
        """Bases on ``slide`` by our count, plus those running tasks are putting there."""
        return self.slide_loads.get(slide, 0) + sum(
            1 for target in self._running_puts() if target == slide
        )

    def slide_full(self, slide: str) -> bool:
        return self.slide_load(slide) >= self.slide_capacity

    def slide_has_room(self) -> bool:
        return any(
            self.reachable(n) and not self.slide_full(n)
            for n in (self.machine("RS1"), self.machine("RS2"))
        )

    def _running_puts(self) -> list[str]:
        """The slide each running task that puts a base on a slide puts it on."""
        puts = [c.slide for c in self.disposals.values()]
        for product in self.products:
            for step in product.steps.values():
                if step.state is StepState.RUNNING and (target := put_target(step)):
                    puts.append(target)
        return puts

    def _void_broken_slides(self) -> None:
        """A ring station seen BROKEN loses the bases on its slide (2016 refbox: on recovery
        ``bases-used`` becomes ``bases-added``)."""
        for short in ("RS1", "RS2"):
            name = self.machine(short)
            if self.state_of(name) is MachineState.BROKEN:
                self.slide_loads[name] = 0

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
        if step.spec.kind is TaskKind.FEED_SLIDE and self.slide_full(step.spec.machine):
            return False
        if step.spec.kind is TaskKind.MOUNT_RING:
            cost = self.view.ring_costs.get(step.spec.color or 0, 0)
            if self.slide_loads.get(step.spec.machine, 0) < cost:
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
        self._note_retrieved_caps()
        self._void_broken_slides()
        self._settle_slides()
        disposal = self._disposal(robot)
        if disposal is not None or robot in self.ownerless_held or robot in self.stuck:
            return disposal  # a robot with a workpiece of no product in hand can do nothing else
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

    # -- disposals: workpieces of no product ----------------------------------------------------
    def _disposal(self, robot: int) -> Decision | None:
        """A robot holding a workpiece of no product puts it on a slide; a free robot clears the
        output of a station an abandoned product left a workpiece in."""
        if any(c.robot == robot for c in self.disposals.values()):
            return None
        if robot in self.stuck:
            return None
        if robot in self.ownerless_held:
            return self._dispose_held(robot)
        if any(p.holder == robot for p in self.products):
            return None
        taken = {c.station for c in self.disposals.values()} | self.busy_machines()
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
            slide = self.slide()
            if self.slide_full(slide):
                return None  # no room on any slide: the base waits at the output
            self.bs_clearings += 1
            key = f"dispose-{bs}-{next(self._numbers)}"
            self.disposals[key] = Disposal(robot, bs, slide)
            spec = TaskSpec(
                TaskKind.FEED_SLIDE, machine=slide, source=bs, point=MachinePoint.OUTPUT,
                color=left.bs_color,
            )  # fmt: skip
            return Decision(spec, f"clear the output of {bs}", key=key, robot=robot)
        for station in sorted(self.ownerless_in_stations - taken):
            if not self.usable(station) or self.state_of(station) is not READY:
                continue
            slide = self.slide(avoid=station)
            if self.slide_full(slide):
                continue
            key = f"dispose-{station}-{next(self._numbers)}"
            self.disposals[key] = Disposal(robot, station, slide)
            spec = TaskSpec(TaskKind.DISPOSE, machine=station, source=slide)
            return Decision(spec, f"clear the output of {station}", key=key, robot=robot)
        return None

    def _dispose_held(self, robot: int) -> Decision | None:
        """Onto a slide (``retries`` + 1 tries), then into the delivery station (no order has
        a lone base: no points), then the robot is stuck and gets no more tasks."""
        tries = self.ownerless_held[robot]
        ds = self.machine("DS")
        prepares: tuple[Prepare, ...] = ()
        target = self.slide()
        if tries <= self.retries and not self.slide_full(target):
            spec = TaskSpec(TaskKind.DISPOSE, machine=target, source=target)
            self.ownerless_held[robot] = tries + 1
        elif tries <= self.retries + 1:  # tried, or both slides are full
            if ds in self.busy_machines() or self.state_of(ds) not in (MachineState.IDLE, None):
                return None  # wait for the delivery station
            target = ds
            spec = TaskSpec(TaskKind.DELIVER, machine=ds, point=MachinePoint.INPUT, gate=0)
            prepares = (Prepare(ds, ds_gate=0),)
            tries = self.retries + 1
            self.ownerless_held[robot] = tries + 1
        else:
            self.stuck.add(robot)
            return None
        key = f"dispose-r{robot}-{tries + 1}"
        self.disposals[key] = Disposal(robot, "", target)
        why = f"put a stray workpiece {'into' if target == ds else 'on the slide of'} {target}"
        return Decision(spec, why, key=key, prepares=prepares, robot=robot)

    def _wanted(self, prepare: Prepare) -> bool:
        """Whether a step of a product under way will use this prepare."""
        return any(
            prepare in step.prepares and step.state is not StepState.DONE
            for product in self.products
            for step in product.steps.values()
        )

    def _disposal_done(self, key: str, result: TaskResult | None) -> None:
        disposal = self.disposals.pop(key)
        if result is not None and result.success:
            if disposal.station == self.machine("BS"):
                self.bs_clearings = 0
            self.ownerless_held.pop(disposal.robot, None)
            self.ownerless_in_stations.discard(disposal.station)
            self._fed(disposal.slide)
        elif result is not None and result.holding:
            self.ownerless_held.setdefault(
                disposal.robot, 0
            )  # it has the workpiece: the station is clear
            self.ownerless_in_stations.discard(disposal.station)
        elif result is not None and result.holding is False and not disposal.station:
            del self.ownerless_held[disposal.robot]  # nothing in hand after all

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
                        self.ownerless_held.setdefault(product.holder, 0)
                    self._abandon(product)
                    break

    def _settle_slides(self) -> None:
        """Feeds against the slide's count: a pending feed at a full slide is not needed (a
        full slide holds more than any ring costs); a pending carrier bound for a full slide
        goes to the other one if it has room; a ring whose slide lost its bases (a break)
        gets as many feeds again as it is short."""
        for product in self.products:
            for step in list(product.steps.values()):
                if step.state is not StepState.PENDING:
                    continue
                target = put_target(step)
                if (
                    step.spec.kind is TaskKind.FEED_SLIDE
                    and self.slide_loads.get(target, 0) >= self.slide_capacity
                ):
                    step.state = StepState.DONE  # a full slide holds enough for any ring
                elif step.spec.kind is TaskKind.DISPOSE and target and self.slide_full(target):
                    other = self.slide(avoid=target)
                    if other != target and not self.slide_full(other):
                        step.spec = replace(step.spec, source=other)
                elif step.spec.kind is TaskKind.MOUNT_RING:
                    self._refeed(product, step)
                if step.state is StepState.PENDING:
                    self._carrier_gone(step)

    def _refeed(self, product: Product, ring: Step) -> None:
        """Feeds again for a ring whose slide holds less than its cost and gets nothing."""
        rs = ring.spec.machine
        cost = self.view.ring_costs.get(ring.spec.color or 0, 0)
        short = cost - self.slide_load(rs)
        feeds = [product.steps[k] for k in ring.after if put_target(product.steps[k]) == rs]
        if short <= 0 or any(f.state is not StepState.DONE for f in feeds):
            return  # enough, or feeds still to come
        bs = self.machine("BS")
        spec = TaskSpec(
            TaskKind.FEED_SLIDE, machine=rs, source=bs, point=MachinePoint.OUTPUT, color=RED_BASE
        )
        prepares = (Prepare(bs, bs_side=OUTPUT_SIDE, bs_color=RED_BASE),)
        for n in range(short):
            key = f"{ring.key}-refeed-{len(product.steps)}-{n}"
            product.steps[key] = Step(key, spec, prepares)
            ring.after = (*ring.after, key)

    def _carrier_gone(self, step: Step) -> bool:
        """A carrier step tried before whose cap station is IDLE: the carrier left the output
        (a robot took it and lost it) and there is nothing to take. Retried, the step would
        fail for ever, and every later product at that cap station with it."""
        cs = step.spec.machine
        is_carrier = step.spec.kind is TaskKind.DISPOSE and cs in self.cap_stations()
        if not is_carrier or step.tries == 0 or self.state_of(cs) is not MachineState.IDLE:
            return False
        step.state = StepState.DONE
        self.carriers.discard(cs)
        return True

    def cap_stations(self) -> tuple[str, ...]:
        return tuple(self.machine(short) for short in sorted(self.cap_colors))

    def _note_retrieved_caps(self) -> None:
        """A cap step whose task failed after the carrier went in (the robot gave up waiting
        while the cap station was DOWN, or its view lagged) is done all the same once the
        station shows our RETRIEVE_CAP processed: the cap is on the shelf, the carrier at the
        output. Left PENDING, the step would wait for an IDLE the station never reaches with
        the carrier at its output, and the product with it."""
        consumed = (MachineState.PROCESSING, MachineState.PROCESSED, READY)
        for product in self.products:
            for step in product.steps.values():
                if (
                    step.state is not StepState.PENDING
                    or step.spec.kind is not TaskKind.PREPARE_CAP
                ):
                    continue
                cs = step.spec.machine
                ours = any(self.prepared.get(p.machine) == p for p in step.prepares)
                if ours and step.tries > 0 and self.state_of(cs) in consumed:
                    step.state = StepState.DONE
                    for p in step.prepares:
                        self.prepared.pop(p.machine, None)
                    self.loaded_caps.add(cs)
                    self.carriers.add(cs)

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
        if decision.key in self.disposals:
            self._disposal_done(decision.key, result)
            return
        found = self._find(decision.key)
        if found is None:  # its product was abandoned meanwhile
            if result.holding:
                self.ownerless_held.setdefault(result.robot, 0)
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
                self.ownerless_in_stations.add(
                    step.spec.machine
                )  # the workpiece went into the station
                if step.spec.kind is TaskKind.MOUNT_CAP:
                    self.loaded_caps.discard(step.spec.machine)
            if holding and robot is not None:
                self.ownerless_held.setdefault(robot, 0)
            self._abandon(product)
            return
        if holding and robot is not None:
            self.ownerless_held.setdefault(robot, 0)
            if step.spec.kind is TaskKind.DISPOSE:
                step.state = StepState.DONE  # the carrier is off the output: the robot has it
                self.carriers.discard(step.spec.machine)
                return
        if self._carrier_gone(step):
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
        if decision.key in self.disposals:
            self._disposal_done(decision.key, None)
            return None
        found = self._find(decision.key)
        if found is not None:
            self._failed(*found, None)
        return None  # handed out again through next_task

    def reports(self, now: float) -> list[ReportEntry]:
        return []
