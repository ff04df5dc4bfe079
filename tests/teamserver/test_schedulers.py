"""Exploration (Algorithm 4) and the random baseline, without sockets."""

from __future__ import annotations

import random

from field_model import Team
from teamserver.field import RCLL2016_LAYOUT
from teamserver.knowledge import EmptyZoneSighting, KnowledgeBase, LightSighting, MachineSighting
from teamserver.lights import LampPattern, LampState
from teamserver.schedulers.exploration import ExplorationScheduler
from teamserver.schedulers.random_baseline import RandomBaselineScheduler
from teamserver.tasks import FailureReason, TaskKind, TaskResult

ON, OFF = LampState.ON, LampState.OFF
CYAN_ZONES = [1, 2, 3, 4, 5, 6, 7, 8, 9, 22, 11, 24]  # fixture F16
SIGNALS = {
    "BStype01": LampPattern(OFF, ON, OFF),
    "R2type01": LampPattern(ON, OFF, OFF),
}


def f16_kb(decay: float = 0.5) -> KnowledgeBase:
    kb = KnowledgeBase(Team.CYAN, decay=decay)
    kb.set_exploration_info(
        {Team.CYAN: CYAN_ZONES, Team.MAGENTA: [RCLL2016_LAYOUT.mirror(z) for z in CYAN_ZONES]},
        SIGNALS,
    )
    return kb


def ok(task_id: int = 1) -> TaskResult:
    return TaskResult(task_id, 1, True)


def test_swapped_zones_go_first_then_zones_by_count_then_random() -> None:
    kb = f16_kb()
    s = ExplorationScheduler(kb, o_min=3, rng=random.Random(1))
    first = s.next_task(1, 0.0)
    second = s.next_task(2, 0.0)
    assert first is not None and second is not None
    assert (first.spec.zone, second.spec.zone) == (22, 24)
    assert first.spec.kind is TaskKind.EXPLORE and "swapped" in first.reason
    for _ in range(2):
        kb.add(MachineSighting(3, 3, "C-RS1"))
    kb.add(MachineSighting(3, 9, "C-BS"))
    third = s.next_task(3, 1.0)
    assert third is not None and third.spec.zone == 3 and third.spec.machine == "C-RS1"
    fourth = s.next_task(3, 1.0)
    assert fourth is not None and fourth.spec.zone == 9
    fifth = s.next_task(3, 1.0)  # nothing counted is left: a random unexplored zone of ours
    assert fifth is not None and fifth.spec.zone in CYAN_ZONES
    assert fifth.spec.zone not in (22, 24, 3, 9) and "random" in fifth.reason


def test_o_min_gates_the_zone_report_and_light_gives_the_type() -> None:
    kb = f16_kb()
    s = ExplorationScheduler(kb, o_min=3)
    kb.add(MachineSighting(1, 9, "C-BS"))
    kb.add(MachineSighting(1, 9, "C-BS"))
    assert s.reports(1.0) == []
    kb.add(LightSighting(1, 9, "C-BS", LampPattern(OFF, ON, OFF)))
    [typed] = s.reports(1.0)
    assert (typed.machine, typed.zone, typed.type) == ("C-BS", None, "BStype01")
    kb.add(MachineSighting(1, 9, "C-BS"))
    [zoned] = s.reports(2.0)
    assert (zoned.machine, zoned.zone, zoned.type) == ("C-BS", 9, None)
    assert s.reports(3.0) == []  # each field once
    assert kb.zones[9].state.value == "REPORTED"


def test_o_min_zero_still_needs_one_observation_and_opponent_sightings_count_mirrored() -> None:
    kb = f16_kb()
    s = ExplorationScheduler(kb, o_min=0)
    assert s.reports(0.0) == []
    kb.add(MachineSighting(1, 10, "M-RS2"))  # M-RS2 in Z10 => C-RS2 in Z22
    [entry] = s.reports(0.0)
    assert (entry.machine, entry.zone) == ("C-RS2", 22)


def test_a_zone_found_empty_leaves_the_queue_and_a_failed_search_goes_back() -> None:
    kb = f16_kb(decay=1.0)
    s = ExplorationScheduler(kb, o_min=10)
    kb.add(MachineSighting(1, 5, "C-CS2"))
    d = s.next_task(1, 0.0)  # swapped zones first
    d2 = s.next_task(1, 0.0)
    d3 = s.next_task(1, 0.0)
    assert d is not None and d2 is not None and d3 is not None and d3.spec.zone == 5
    kb.add(EmptyZoneSighting(1, 5))
    s.task_done(d3, TaskResult(3, 1, False, FailureReason.MACHINE_NOT_FOUND), 1.0)
    assert kb.zones[5].state.value == "EXPLORED" and 5 not in s.queue()
    s.task_done(d, TaskResult(1, 1, False, FailureReason.NAVIGATION_FAILED), 1.0)
    assert kb.zones[22].state.value == "UNEXPLORED" and s.queue()[0] == 22


def test_random_baseline_reports_max_votes_mirrored_after_a_finished_task() -> None:
    kb = f16_kb(decay=0.0)
    s = RandomBaselineScheduler(kb, rng=random.Random(3))
    d = s.next_task(1, 0.0)
    assert d is not None and d.spec.zone in CYAN_ZONES and d.reason == "random zone"
    kb.add(MachineSighting(1, 10, "M-RS2"))
    kb.add(MachineSighting(1, 10, "M-RS2"))
    kb.add(LightSighting(1, 10, "M-RS2", LampPattern(ON, OFF, OFF)))
    assert s.reports(1.0) == []  # not before the task is finished
    d10 = s.next_task(1, 0.0)
    assert d10 is not None
    # the task that saw M-RS2 ends: pretend it was the task in Z10
    kb.schedule(10)
    from dataclasses import replace

    s.task_done(replace(d10, spec=replace(d10.spec, zone=10)), ok(), 2.0)
    [entry] = s.reports(2.0)
    assert (entry.machine, entry.zone, entry.type) == ("C-RS2", 22, "R2type01")
    assert "mirrored" in entry.reason


def test_random_baseline_runs_out_of_zones() -> None:
    kb = f16_kb()
    s = RandomBaselineScheduler(kb)
    zones = set()
    while (d := s.next_task(1, 0.0)) is not None:
        assert d.spec.zone is not None
        zones.add(d.spec.zone)
    assert zones == set(CYAN_ZONES)


def test_tasks_wait_a_little_for_the_first_exploration_info() -> None:
    kb = KnowledgeBase(Team.CYAN)
    s = ExplorationScheduler(kb)
    assert s.next_task(1, 10.0) is None and s.next_task(1, 12.9) is None
    d = s.next_task(1, 13.0)  # no ExplorationInfo after 3 s: every zone is a candidate
    assert d is not None
    kb2 = f16_kb()
    assert ExplorationScheduler(kb2).next_task(1, 0.0) is not None


def test_a_zone_whose_exploration_keeps_failing_unsearched_rests_longer_each_time() -> None:
    kb = f16_kb(decay=1.0)
    s = ExplorationScheduler(kb, o_min=10)
    kb.add(MachineSighting(1, 5, "C-CS2"))
    failed = TaskResult(1, 1, False, FailureReason.ALIGNMENT_FAILED, "the machine in front is not")
    zones = []
    for now in (0.0, 0.1, 0.2):
        d = s.next_task(1, now)
        assert d is not None and d.spec.zone is not None
        zones.append(d.spec.zone)
        s.task_done(d, failed, now)
    assert zones[0] != zones[1] != zones[2]  # no zone handed out again at once
    assert s.resting[zones[0]] == 5.0
    d = s.next_task(1, 5.0)
    assert d is not None and d.spec.zone == zones[0]  # back after its rest
    s.task_done(d, failed, 5.0)
    assert s.resting[zones[0]] == 15.0  # two failures in a row: 10 s
    d = s.next_task(1, 15.0)
    assert d is not None
    s.task_done(d, ok(), 15.0)
    assert s.failures[d.spec.zone or 0] == 0
