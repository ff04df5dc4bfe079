"""The production scheduler on fixture F16's orders, without sockets."""

from __future__ import annotations

from field_model import MachineState, Team
from teamserver.referee_view import MachineView, Order, RefereeView
from teamserver.schedulers.production import ProductionScheduler, StepState, order_points
from teamserver.tasks import TaskKind, TaskResult

BLUE, GREEN, ORANGE, YELLOW = 1, 2, 3, 4
BLACK_BASE, RED_BASE, SILVER_BASE = 2, 1, 3
CAP_BLACK, CAP_GREY = 1, 2


def f16_view(*orders: Order) -> RefereeView:
    view = RefereeView(Team.CYAN, "Carologistics")
    view.ring_costs = {BLUE: 2, GREEN: 1, ORANGE: 0, YELLOW: 0}
    for name in ("C-BS", "C-DS", "C-CS1", "C-CS2", "C-RS1", "C-RS2"):
        view.machines[name] = MachineView(name, name[2:4], MachineState.IDLE)
    view.machines["C-RS1"].rings = (BLUE, ORANGE)
    view.machines["C-RS2"].rings = (GREEN, YELLOW)
    view.orders = {o.id: o for o in orders}
    return view


ORDER1 = Order(1, 0, BLACK_BASE, (), CAP_GREY, 1, 0, 0.0, 900.0, 2)
ORDER5 = Order(5, 1, BLACK_BASE, (YELLOW,), CAP_GREY, 1, 0, 533.0, 674.0, 2)
ORDER6 = Order(6, 2, SILVER_BASE, (BLUE, YELLOW), CAP_BLACK, 1, 0, 658.0, 834.0, 2)


def run(s: ProductionScheduler, robots: int, now: float, rounds: int = 40) -> list[tuple[int, str]]:
    """Robots ask in turn and finish each task at once; machines go back to IDLE."""
    log: list[tuple[int, str]] = []
    for _ in range(rounds):
        for robot in range(1, robots + 1):
            d = s.next_task(robot, now)
            if d is None:
                continue
            log.append((robot, d.key.split("-", 2)[2]))
            s.task_done(d, TaskResult(0, robot, True), now)
        now += 10.0
    return log


def test_points_follow_the_2016_table() -> None:
    costs = {BLUE: 2, GREEN: 1, ORANGE: 0, YELLOW: 0}
    assert order_points(ORDER1, costs, late=False) == 30
    assert order_points(ORDER5, costs, late=False) == 45
    assert order_points(ORDER6, costs, late=False) == 20 + 10 + 20 + 5 + 30 + 4


def test_a_c0_order_becomes_its_task_graph_with_the_holder_doing_the_chain() -> None:
    s = ProductionScheduler(f16_view(ORDER1))
    log = run(s, 2, 0.0)
    steps = [step for _r, step in log]
    assert set(steps) == {"cap", "carrier", "base", "capping", "deliver"}
    assert steps.index("cap") < steps.index("carrier") < steps.index("capping")
    assert steps.index("base") < steps.index("capping") < steps.index("deliver")
    holder = dict((step, r) for r, step in log)
    assert holder["capping"] == holder["deliver"] == holder["base"]
    [(product, ok)] = s.finished
    assert ok and product.cap_station == "C-CS1"  # grey caps


def test_rings_need_their_bases_first_and_the_carrier_pays_one() -> None:
    s = ProductionScheduler(f16_view(ORDER6), max_products=1)
    log = run(s, 3, 600.0)
    steps = [step for _r, step in log]
    assert steps.count("feed-1-1") == 1 and "feed-1-0" not in steps  # BLUE costs 2: carrier + 1
    assert steps.index("carrier") < steps.index("ring-1")
    assert steps.index("feed-1-1") < steps.index("ring-1") < steps.index("ring-2")
    assert steps[-1] == "deliver"


def test_deliver_waits_for_the_window() -> None:
    s = ProductionScheduler(f16_view(ORDER5), delivery_lead=20.0)
    product = s.plan(ORDER5, "C-CS1")
    assert product.steps[f"p{product.number}-o5-deliver"].not_before == 513.0


def test_broken_machines_are_routed_around_and_prepares_wait_for_idle() -> None:
    view = f16_view(ORDER1, ORDER6)
    view.machines["C-CS1"].state = MachineState.BROKEN  # grey caps unavailable
    s = ProductionScheduler(view, max_products=1)
    d = s.next_task(1, 660.0)
    assert d is not None and "o6" in d.key  # order 1 needs C-CS1
    view.machines["C-BS"].state = MachineState.WAIT_IDLE
    assert s.next_task(2, 660.0) is None  # every ready step needs the base station
    view.machines["C-BS"].state = MachineState.IDLE
    d3 = s.next_task(2, 661.0)
    assert d3 is not None and d3.spec.kind is TaskKind.GET_WORKPIECE and d3.prepares


def test_a_failure_with_the_workpiece_in_hand_abandons_the_product() -> None:
    s = ProductionScheduler(f16_view(ORDER1), max_products=1)
    decisions = [s.next_task(r, 0.0) for r in (1, 2)]
    base = next(d for d in decisions if d is not None and d.key.endswith("-base"))
    assert base.robot is not None
    s.task_done(base, TaskResult(0, base.robot, True), 1.0)
    d = s.next_task(base.robot, 1.0)
    assert d is None  # the holder waits for the cap station's carrier
    assert s.task_returned(base, 2.0) is None


def test_a_delivery_station_left_prepared_does_not_block_the_next_delivery() -> None:
    view = f16_view(ORDER1)
    s = ProductionScheduler(view)
    product = s.plan(ORDER1, "C-CS1")
    for step in product.steps.values():
        if not step.key.endswith("-deliver"):
            step.state = StepState.DONE
    deliver = product.steps[f"p{product.number}-o1-deliver"]
    view.machines["C-DS"].state = MachineState.PREPARED  # by a prepare nobody needs now
    assert s.ready(product, deliver, 100.0)
    view.machines["C-BS"].state = MachineState.PREPARED  # other machines must be IDLE
    base = product.steps[f"p{product.number}-o1-base"]
    base.state = StepState.PENDING
    assert not s.ready(product, base, 100.0)
