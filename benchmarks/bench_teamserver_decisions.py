"""Teamserver decision latency: one free robot asks, one task comes back (issue 9 point 6).

Run: ``python benchmarks/bench_teamserver_decisions.py [--decisions N]``. A field of 100 zones
(5 columns x 10 rows per half) and 30 robots; between decisions the robots report observations
(machine sightings, lights, empty zones) so that the knowledge base keeps changing, as in a game.
A decision is the dispatcher's tick for one freed robot: the scheduler's next task plus the
report check. Target: p99 <= 5 ms for every scheduler. The baseline is the same decision on the
2016 field (24 zones, 3 robots), measured in the same run. Each decision is timed in CPU time of
this thread (what the decision costs) and in wall time (which on a shared machine also holds
other processes' time slices); the verdict is on CPU time.
"""

from __future__ import annotations

import argparse
import random
import statistics
import time
from collections.abc import Callable

from field_model import MACHINE_NAMES, Team
from teamserver.dispatch import Dispatcher
from teamserver.field import RCLL2016_LAYOUT, FieldLayout
from teamserver.knowledge import EmptyZoneSighting, KnowledgeBase, LightSighting, MachineSighting
from teamserver.lights import LampPattern, LampState
from teamserver.referee_view import MachineView, Order, RefereeView
from teamserver.schedulers.base import Scheduler
from teamserver.schedulers.exploration import ExplorationScheduler
from teamserver.schedulers.production import ProductionScheduler
from teamserver.schedulers.random_baseline import RandomBaselineScheduler
from teamserver.tasks import TaskResult

Factory = Callable[[KnowledgeBase], Scheduler]


def production_factory(kb: KnowledgeBase) -> Scheduler:
    view = RefereeView(Team.CYAN, "bench")
    view.ring_costs = {1: 2, 2: 1, 3: 0, 4: 0}
    for name in ("C-BS", "C-DS", "C-CS1", "C-CS2", "C-RS1", "C-RS2"):
        view.machines[name] = MachineView(name, name[2:4])
    view.machines["C-RS1"].rings, view.machines["C-RS2"].rings = (1, 3), (2, 4)
    for i in range(1, 41):  # many orders, so that choosing what to build has work to do
        rings = tuple(range(1, 1 + i % 4))
        view.orders[i] = Order(i, len(rings), 1 + i % 3, rings, 1 + i % 2, 2, 0, 0.0, 900.0, 1)
    return ProductionScheduler(view, max_products=30)


SCHEDULERS: dict[str, Factory] = {
    "exploration": lambda kb: ExplorationScheduler(kb, o_min=25, rng=random.Random(1)),
    "random": lambda kb: RandomBaselineScheduler(kb, rng=random.Random(1)),
    "production": production_factory,
}


def measure(
    factory: Factory, layout: FieldLayout, robots: int, decisions: int
) -> tuple[list[float], list[float]]:
    rng = random.Random(7)
    kb = KnowledgeBase(Team.CYAN, layout=layout, decay=0.5)
    own = [z for z in layout.zones if z <= layout.half]
    kb.set_exploration_info({Team.CYAN: own, Team.MAGENTA: [layout.mirror(z) for z in own]}, {})
    dispatcher = Dispatcher(factory(kb), robot_timeout=1e9)
    for r in range(1, robots + 1):
        dispatcher.link_up(r, 0.0)
        dispatcher.beacon(r, 0.0)
    running = {a.task.robot: a.task for a in dispatcher.tick(0.0).assignments}
    pattern = LampPattern(LampState.ON, LampState.OFF, LampState.ON)
    cpu: list[float] = []
    wall: list[float] = []
    now = 0.0
    for i in range(decisions):
        now += 0.05
        for _ in range(20):  # the fleet's observations since the last decision
            zone = rng.choice(layout.zones)
            kind = rng.random()
            if kind < 0.8:
                kb.add(MachineSighting(rng.randint(1, robots), zone, rng.choice(MACHINE_NAMES)))
            elif kind < 0.9:
                kb.add(LightSighting(1, zone, rng.choice(MACHINE_NAMES), pattern))
            else:
                kb.add(EmptyZoneSighting(1, zone))
        robot = 1 + i % robots
        task = running.pop(robot, None)
        if task is not None:
            dispatcher.result(TaskResult(task.task_id, robot, rng.random() < 0.9), now)
        start, start_cpu = time.perf_counter(), time.thread_time()
        events = dispatcher.tick(now)
        dispatcher.scheduler.reports(now)
        cpu.append(time.thread_time() - start_cpu)
        wall.append(time.perf_counter() - start)
        for a in events.assignments:
            running[a.task.robot] = a.task
    return cpu, wall


def p99(values: list[float]) -> float:
    return statistics.quantiles(values, n=100)[98]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--decisions", type=int, default=3000)
    args = parser.parse_args()
    big = FieldLayout.grid(5, 10)
    print(
        f"{'scheduler':<12} {'field':<22} {'cpu p50 ms':>10} {'cpu p99 ms':>10} "
        f"{'wall p50 ms':>11} {'wall p99 ms':>11}"
    )
    worst = 0.0
    for name, factory in SCHEDULERS.items():
        for label, layout, robots in (
            ("24 zones, 3 robots", RCLL2016_LAYOUT, 3),
            ("100 zones, 30 robots", big, 30),
        ):
            cpu, wall = measure(factory, layout, robots, args.decisions)
            c, w = [t * 1000 for t in cpu], [t * 1000 for t in wall]
            print(
                f"{name:<12} {label:<22} {statistics.median(c):10.3f} {p99(c):10.3f} "
                f"{statistics.median(w):11.3f} {p99(w):11.3f}"
            )
            if robots == 30:
                worst = max(worst, p99(c))
    verdict = "meets" if worst <= 5.0 else "MISSES"
    print(f"worst CPU p99 at 100 zones / 30 robots: {worst:.3f} ms ({verdict} the 5 ms target)")


if __name__ == "__main__":
    main()
