"""The production scheduler on fixture F16's orders, without sockets."""

from __future__ import annotations

from field_model import MachineState, Team
from teamserver.machines import Prepare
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
    s = ProductionScheduler(f16_view(ORDER6), max_products=1, max_complexity=3)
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
    s = ProductionScheduler(view, max_products=1, max_complexity=3)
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


# --- play strength: what to build, failures, workpieces of no product (issue 11 point 7) ------

ORDER2 = Order(2, 0, RED_BASE, (), CAP_BLACK, 1, 0, 300.0, 400.0, 1)
ORDER7 = Order(7, 3, RED_BASE, (BLUE, GREEN, YELLOW), CAP_GREY, 1, 0, 650.0, 800.0, 3)


def first_base(s: ProductionScheduler, now: float) -> str:
    """The order of the product a robot starts now (the key of its first step)."""
    d = s.next_task(1, now)
    assert d is not None
    return d.key.split("-")[1]


def test_a_c0_goes_before_a_c3_that_pays_more_and_c2_c3_only_when_allowed() -> None:
    assert first_base(ProductionScheduler(f16_view(ORDER7, ORDER1)), 0.0) == "o1"
    s = ProductionScheduler(f16_view(ORDER7, ORDER6))
    assert s.next_task(1, 0.0) is None  # only C2 and C3 active: nothing within max_complexity 1
    assert first_base(ProductionScheduler(f16_view(ORDER7), max_complexity=3), 500.0) == "o7"


def test_an_order_on_time_goes_before_a_late_one_then_the_earlier_deadline() -> None:
    s = ProductionScheduler(f16_view(ORDER1, ORDER2, ORDER5))
    assert first_base(s, 200.0) == "o2"  # the earliest deadline among those on time
    s = ProductionScheduler(f16_view(ORDER1, ORDER2))
    assert first_base(s, 390.0) == "o1"  # order 2 would be late


def test_an_order_whose_window_opens_long_after_the_finish_waits() -> None:
    view = f16_view(ORDER5)
    s = ProductionScheduler(view, step_duration=45.0, max_wait=150.0)
    assert s.next_task(1, 0.0) is None  # finish 270 s + 150 s < start 533 s
    assert first_base(s, 200.0) == "o5"


def test_a_product_is_never_delivered_before_its_window_opens() -> None:
    s = ProductionScheduler(f16_view(ORDER2))
    product = s.plan(ORDER2, "C-CS2")
    assert product.steps[f"p{product.number}-o2-deliver"].not_before == 300.0


def _finish(s: ProductionScheduler, d: object, ok: bool, **kw: object) -> None:
    from teamserver.schedulers.base import Decision

    assert isinstance(d, Decision)
    s.task_done(d, TaskResult(0, d.robot or 1, ok, **kw), 0.0)  # type: ignore[arg-type]


def test_a_machine_robots_cannot_reach_is_avoided_after_two_navigation_failures() -> None:
    from teamserver.tasks import FailureReason

    nav = FailureReason.NAVIGATION_FAILED
    s = ProductionScheduler(f16_view(ORDER2, ORDER1), max_products=1)
    for _ in range(2):
        d = s.next_task(1, 100.0)
        assert d is not None and d.key.endswith("o2-cap") and d.spec.machine == "C-CS2"
        _finish(s, d, False, reason=nav)
    assert not s.reachable("C-CS2")
    d = s.next_task(1, 100.0)
    assert d is not None and "-o1-" in d.key  # grey caps at C-CS1 instead
    assert [p.order.id for p in s.products] == [1]  # the black-cap product was abandoned
    s2 = ProductionScheduler(f16_view(ORDER2))
    d = s2.next_task(1, 100.0)
    _finish(s2, d, False, reason=nav)
    _finish(s2, s2.next_task(1, 100.0), True)  # one failure, then a success: still reachable
    assert s2.reachable("C-CS2")


def _holder_with_base(s: ProductionScheduler) -> tuple[int, int]:
    """Let robots 1 and 2 work until one holds the base; (holder, product number)."""
    for robot in (1, 2, 1, 2):
        d = s.next_task(robot, 0.0)
        if d is not None:
            _finish(s, d, True)
    [product] = s.products
    assert product.holder is not None
    return product.holder, product.number


def test_a_holder_still_holding_after_a_failure_tries_again_else_the_product_is_dropped() -> None:
    s = ProductionScheduler(f16_view(ORDER1), max_products=1)
    holder, n = _holder_with_base(s)
    d = s.next_task(holder, 0.0)
    assert d is not None and d.key == f"p{n}-o1-capping"
    _finish(s, d, False, holding=True)
    d = s.next_task(holder, 0.0)
    assert d is not None and d.key == f"p{n}-o1-capping"  # retried by the holder
    _finish(s, d, False, holding=False)  # the workpiece is in the cap station now
    assert s.products == [] and s.ownerless_in_stations == {"C-CS1"}


def test_a_station_an_abandoned_product_left_a_workpiece_in_is_cleared_onto_a_slide() -> None:
    view = f16_view(ORDER1)
    s = ProductionScheduler(view, max_products=1)
    s.ownerless_in_stations.add("C-CS1")
    s.slide_loads["C-RS1"] = 1
    view.machines["C-CS1"].state = MachineState.PROCESSING
    d = s.next_task(3, 0.0)
    assert d is not None and not d.key.startswith("dispose-")  # nothing at the output yet
    view.machines["C-CS1"].state = MachineState.READY_AT_OUTPUT
    d = s.next_task(2, 0.0)
    assert d is not None and d.key.startswith("dispose-")
    assert d.spec.kind is TaskKind.DISPOSE and d.spec.machine == "C-CS1"
    assert d.spec.source == "C-RS2"  # the emptier slide
    _finish(s, d, True)
    assert s.ownerless_in_stations == set() and s.slide_loads == {"C-RS1": 1, "C-RS2": 1}


def test_a_robot_left_holding_a_workpiece_of_no_product_puts_it_on_a_slide_first() -> None:
    s = ProductionScheduler(f16_view(ORDER1), max_products=1)
    d = s.next_task(1, 0.0)
    assert d is not None and d.spec.kind is TaskKind.PREPARE_CAP
    _finish(s, d, False, holding=True)  # the carrier from the shelf is still in the gripper
    d = s.next_task(1, 0.0)
    assert d is not None and d.key.startswith("dispose-r1")
    assert d.spec.kind is TaskKind.DISPOSE and d.spec.machine == d.spec.source == "C-RS1"
    _finish(s, d, True)
    assert s.ownerless_held == {}
    d = s.next_task(1, 0.0)
    assert d is not None and d.spec.kind is TaskKind.PREPARE_CAP  # the cap is retried


def test_cap_carriers_go_to_the_slide_with_room() -> None:
    s = ProductionScheduler(f16_view(ORDER1))
    s.slide_loads = {"C-RS1": 3, "C-RS2": 1}
    product = s.plan(ORDER1, "C-CS1")
    assert product.steps[f"p{product.number}-o1-carrier"].spec.source == "C-RS2"
    s.slide_loads = {"C-RS1": 3, "C-RS2": 3}
    assert s.choose_order(0.0) is None  # no slide can take a carrier without breaking


def test_a_retry_uses_the_prepare_the_machine_still_holds_instead_of_waiting_for_idle() -> None:
    from teamserver.tasks import FailureReason

    view = f16_view(ORDER1)
    s = ProductionScheduler(view, max_products=1)
    d = s.next_task(1, 0.0)
    assert d is not None and d.spec.kind is TaskKind.PREPARE_CAP and d.prepares
    view.machines["C-CS1"].state = MachineState.PREPARED  # and it waits indefinitely
    _finish(s, d, False, reason=FailureReason.NAVIGATION_FAILED)
    d = s.next_task(1, 0.0)
    assert d is not None and d.spec.kind is TaskKind.PREPARE_CAP
    assert d.prepares == ()  # not prepared again, and not waiting for an IDLE that never comes
    s2 = ProductionScheduler(f16_view(ORDER1))
    s2.view.machines["C-CS1"].state = MachineState.PREPARED  # not by a prepare of ours
    product = s2.plan(ORDER1, "C-CS1")
    assert not s2.ready(product, product.steps[f"p{product.number}-o1-cap"], 0.0)


def test_a_base_dispensed_for_an_abandoned_product_is_put_on_a_slide() -> None:
    view = f16_view(ORDER1)
    s = ProductionScheduler(view, max_products=1)
    decisions = [s.next_task(r, 0.0) for r in (1, 2)]
    base = next(d for d in decisions if d is not None and d.key.endswith("-base"))
    view.machines["C-BS"].state = MachineState.READY_AT_OUTPUT  # dispensed at once
    assert base.robot is not None
    _finish(s, base, False, holding=True)  # the robot holds something else: product dropped
    assert s.products == []
    d = s.next_task(3, 0.0)
    assert d is not None and d.key.startswith("dispose-C-BS")
    assert d.spec.kind is TaskKind.FEED_SLIDE and d.spec.color == BLACK_BASE and not d.prepares


def test_a_dispense_taken_by_its_step_is_not_cleared_even_if_the_view_lags() -> None:
    view = f16_view(ORDER1)
    s = ProductionScheduler(view, max_products=1)
    decisions = [s.next_task(r, 0.0) for r in (1, 2)]
    base = next(d for d in decisions if d is not None and d.key.endswith("-base"))
    view.machines["C-BS"].state = MachineState.READY_AT_OUTPUT  # MachineInfo not updated yet
    _finish(s, base, True)
    s.products.clear()  # whatever becomes of the product, the base was taken
    d = s.next_task(3, 0.0)
    assert d is None or not d.key.startswith("dispose-")


def test_a_base_taken_for_a_product_abandoned_meanwhile_goes_on_a_slide() -> None:
    s = ProductionScheduler(f16_view(ORDER1), max_products=1)
    decisions = [s.next_task(r, 0.0) for r in (1, 2)]
    base = next(d for d in decisions if d is not None and d.key.endswith("-base"))
    s._abandon(s.products[0])
    _finish(s, base, True, holding=True)
    d = s.next_task(base.robot or 0, 0.0)
    assert d is not None and d.key.startswith(f"dispose-r{base.robot}")


def test_arriving_in_front_of_another_machine_twice_counts_as_unreachable_too() -> None:
    from teamserver.tasks import FailureReason

    s = ProductionScheduler(f16_view(ORDER1), max_products=1)
    for _ in range(2):
        d = s.next_task(1, 0.0)
        assert d is not None and d.key.endswith("-cap")
        text = "the machine in front is not C-CS1"
        _finish(s, d, False, reason=FailureReason.ALIGNMENT_FAILED, text=text)
    assert not s.reachable("C-CS1")
    s2 = ProductionScheduler(f16_view(ORDER1))
    d = s2.next_task(1, 0.0)
    _finish(s2, d, False, reason=FailureReason.ALIGNMENT_FAILED, text="gripper out of tolerance")
    _finish(s2, s2.next_task(1, 0.0), False, reason=FailureReason.ALIGNMENT_FAILED)
    assert s2.reachable("C-CS1")  # other alignment failures say nothing about reach


def test_a_held_workpiece_goes_to_a_reachable_slide_then_the_delivery_station_then_rests() -> None:
    from teamserver.tasks import FailureReason

    s = ProductionScheduler(f16_view(ORDER1), max_products=1)
    s.ownerless_held[1] = 0
    targets = []
    for _ in range(6):
        d = s.next_task(1, 0.0)
        if d is None:
            break
        assert d.key.startswith("dispose-r1")
        targets.append(d.spec.machine)
        text = f"could not reach {d.spec.machine}-input in 10 tries"
        _finish(s, d, False, reason=FailureReason.NAVIGATION_FAILED, text=text, holding=True)
    assert targets == ["C-RS1", "C-RS1", "C-RS2", "C-DS"]  # RS1 out of reach after two
    assert s.stuck == {1} and s.next_task(1, 0.0) is None  # no endless rejected tasks
    assert s.next_task(2, 0.0) is not None  # the others play on


def test_the_base_and_delivery_stations_are_never_given_up_and_bs_clearing_is_bounded() -> None:
    from teamserver.tasks import FailureReason

    view = f16_view(ORDER1)
    s = ProductionScheduler(view, max_products=1)
    for _ in range(3):
        s._note_reach("C-DS", TaskResult(0, 1, False, FailureReason.NAVIGATION_FAILED))
    assert s.reachable("C-DS") and s.reachable("C-BS")  # nothing can replace them
    left = Prepare("C-BS", bs_side=2, bs_color=RED_BASE)
    s.prepared["C-BS"] = left
    view.machines["C-BS"].state = MachineState.READY_AT_OUTPUT
    disposals = []
    for robot in (1, 2, 3, 1, 2):
        d = s.next_task(robot, 0.0)
        if d is not None and d.key.startswith("dispose-C-BS"):
            disposals.append(d.key)
            text = "the machine in front is not C-BS"
            _finish(s, d, False, reason=FailureReason.ALIGNMENT_FAILED, text=text)
    assert len(disposals) == 3  # then left alone: no disposal every few seconds all game


def test_a_cap_step_given_up_while_the_station_was_down_counts_once_the_carrier_is_out() -> None:
    """Seen against the real refbox: C-CS2 went DOWN while it retrieved the cap, the robot gave
    up waiting (MACHINE_NOT_READY), the station came up READY-AT-OUTPUT with the carrier and
    stayed so; the cap step waited for an IDLE that never came and the team built nothing for
    the rest of the game."""
    from teamserver.tasks import FailureReason

    view = f16_view(ORDER1)
    s = ProductionScheduler(view, max_products=1)
    decisions = [s.next_task(r, 0.0) for r in (1, 2)]
    cap = next(d for d in decisions if d is not None and d.key.endswith("-cap"))
    base = next(d for d in decisions if d is not None and d.key.endswith("-base"))
    _finish(s, base, True)
    view.machines["C-CS1"].state = MachineState.DOWN
    _finish(s, cap, False, reason=FailureReason.MACHINE_NOT_READY, holding=False)
    assert s.next_task(1, 10.0) is None  # the station is DOWN: nothing to do there yet
    view.machines["C-CS1"].state = MachineState.READY_AT_OUTPUT  # the cap went in after all
    d = s.next_task(1, 20.0)
    assert d is not None and d.key.endswith("-carrier") and d.spec.kind is TaskKind.DISPOSE
    assert "C-CS1" in s.loaded_caps
    s.task_done(d, TaskResult(0, 1, True), 20.0)
    view.machines["C-CS1"].state = MachineState.IDLE
    d = s.next_task(base.robot or 2, 30.0)
    assert d is not None and d.key.endswith("-capping")


def test_a_station_ready_by_someone_elses_prepare_does_not_count_as_our_cap() -> None:
    view = f16_view(ORDER1)
    s = ProductionScheduler(view, max_products=1)
    view.machines["C-CS1"].state = MachineState.READY_AT_OUTPUT  # before we sent anything
    s.next_task(1, 0.0)
    assert "C-CS1" not in s.loaded_caps


BLUE_ORDER = Order(7, 1, BLACK_BASE, (BLUE,), CAP_GREY, 1, 0, 0.0, 900.0, 2)  # BLUE costs 2


def test_a_slide_that_is_full_gets_no_feed_and_its_bases_pay_the_ring() -> None:
    """Seen against the real refbox: a fourth base on M-RS2 ("too many additional bases
    loaded") while a prepared ring waited for its workpiece; the refbox then voided the bases
    and the ring broke the station again ("insufficient bases (0 < 2)")."""
    s = ProductionScheduler(f16_view(BLUE_ORDER))
    s.slide_loads["C-RS1"] = 3  # e.g. carriers and stray workpieces of earlier products
    log = run(s, 3, 0.0)
    steps = [step for _r, step in log]
    assert "ring-1" in steps and not any(step.startswith("feed") for step in steps)
    assert s.slide_loads["C-RS1"] == 1  # the ring took its 2 bases from the full slide
    assert s.slide_loads.get("C-RS2", 0) == 1  # the carrier went to the slide with room


def test_bases_on_their_way_count_and_a_carrier_goes_to_the_slide_with_room() -> None:
    view = f16_view(BLUE_ORDER)
    s = ProductionScheduler(view, max_products=1)
    s.slide_loads["C-RS1"] = 2
    decisions = {d.key.split("-", 2)[2]: d for r in (1, 2) if (d := s.next_task(r, 0.0))}
    assert set(decisions) == {"cap", "base"}
    s.task_done(decisions["base"], TaskResult(0, decisions["base"].robot or 2, True), 0.0)
    feed = s.next_task(3, 0.0)
    assert feed is not None and feed.key.endswith("-feed-1-1")
    assert s.slide_full("C-RS1") and s.slide_load("C-RS1") == 3
    s.task_done(decisions["cap"], TaskResult(0, decisions["cap"].robot or 1, True), 0.0)
    carrier = s.next_task(1, 10.0)
    assert carrier is not None and carrier.key.endswith("-carrier")
    assert carrier.spec.source == "C-RS2"  # not a fourth base on RS1


def test_a_slide_emptied_by_a_break_is_fed_again_before_the_ring() -> None:
    view = f16_view(BLUE_ORDER)
    s = ProductionScheduler(view, max_products=1)
    ring = None
    for _ in range(20):
        for robot in (1, 2, 3):
            d = s.next_task(robot, 0.0)
            if d is None:
                continue
            if d.spec.kind is TaskKind.MOUNT_RING:
                ring = d
                break
            s.task_done(d, TaskResult(0, d.robot or robot, True), 0.0)
        if ring is not None:
            break
    assert ring is not None and s.slide_loads["C-RS1"] == 2
    s.task_done(ring, TaskResult(0, ring.robot or 1, False, holding=True), 0.0)  # try again
    view.machines["C-RS1"].state = MachineState.BROKEN  # a break voids the slide
    s.next_task(3, 0.0)
    assert s.slide_loads["C-RS1"] == 0
    view.machines["C-RS1"].state = MachineState.IDLE
    kinds = []
    for _ in range(10):
        for robot in (1, 2, 3):
            d = s.next_task(robot, 0.0)
            if d is not None:
                kinds.append((d.spec.kind, d.spec.machine))
                s.task_done(d, TaskResult(0, d.robot or robot, True), 0.0)
    assert kinds[:2] == [(TaskKind.FEED_SLIDE, "C-RS1")] * 2
    assert (TaskKind.MOUNT_RING, "C-RS1") in kinds


def test_a_carrier_taken_and_lost_does_not_block_the_cap_station_for_ever() -> None:
    """Seen against the real refbox (paced, seed 2): the robot took the carrier off M-CS1
    (RETRIEVED), lost it, and every later try and every later product at M-CS1 failed with
    MACHINE_NOT_READY at an empty output: magenta delivered nothing in 900 s."""
    from teamserver.tasks import FailureReason

    view = f16_view(ORDER1)
    s = ProductionScheduler(view, max_products=1)
    cap = s.next_task(1, 0.0)
    assert cap is not None and cap.key.endswith("-cap")
    s.task_done(cap, TaskResult(0, 1, True), 0.0)
    view.machines["C-CS1"].state = MachineState.READY_AT_OUTPUT
    carrier = s.next_task(1, 10.0)
    assert carrier is not None and carrier.key.endswith("-carrier")
    view.machines["C-CS1"].state = MachineState.IDLE  # taken off the output, then it fell
    _finish(s, carrier, False, reason=FailureReason.FAILURE_UNSPECIFIED, holding=False)
    assert "C-CS1" not in s.carriers
    decisions = [d for r in (1, 2) if (d := s.next_task(r, 20.0)) is not None]
    assert not any(d.key.endswith("-carrier") for d in decisions)
    assert any(d.key.endswith("-base") for d in decisions)


def test_a_carrier_still_at_the_output_is_tried_again() -> None:
    from teamserver.tasks import FailureReason

    view = f16_view(ORDER1)
    s = ProductionScheduler(view, max_products=1)
    cap = s.next_task(1, 0.0)
    assert cap is not None
    s.task_done(cap, TaskResult(0, 1, True), 0.0)
    view.machines["C-CS1"].state = MachineState.READY_AT_OUTPUT
    carrier = s.next_task(1, 10.0)
    assert carrier is not None
    _finish(s, carrier, False, reason=FailureReason.NAVIGATION_FAILED, holding=False)
    again = s.next_task(1, 20.0)
    assert again is not None and again.key == carrier.key and "C-CS1" in s.carriers
