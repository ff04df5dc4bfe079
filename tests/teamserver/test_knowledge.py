"""The knowledge base with hand-made observation sequences, conflicting ones included."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from field_model import MACHINE_NAMES, Team
from teamserver.field import RCLL2016_LAYOUT, FieldLayout
from teamserver.knowledge import (
    EmptyZoneSighting,
    KnowledgeBase,
    LightSighting,
    MachineSighting,
    ZoneState,
    integrity_violations,
)
from teamserver.lights import LampPattern, LampState

ON, OFF = LampState.ON, LampState.OFF
RED_GREEN = LampPattern(ON, OFF, ON)


def seen(kb: KnowledgeBase, machine: str, zone: int, times: int = 1, robot: int = 1) -> None:
    for _ in range(times):
        kb.add(MachineSighting(robot, zone, machine))


def test_layout_neighbours_mirror_and_centres() -> None:
    layout = RCLL2016_LAYOUT
    assert layout.mirror(1) == 13 and layout.mirror(24) == 12
    assert layout.neighbours[1] == (2, 5, 13)  # up, right, across the centre line
    assert 5 not in layout.neighbours[4] and layout.neighbours[4] == (3, 8, 16)
    assert layout.centres[22] == (-5.0, 2.25)
    big = FieldLayout.grid(5, 10)
    assert len(big.zones) == 100 and big.mirror(3) == 53
    assert all(z in big.neighbours[n] for z in big.zones for n in big.neighbours[z])


def test_algorithm_2_merges_the_mirrored_half() -> None:
    kb = KnowledgeBase(Team.CYAN)
    seen(kb, "C-RS1", 3, 2)
    seen(kb, "M-RS1", 15, 3)  # the same fact, seen from the other half
    merged = kb.merged_counts()
    assert merged["C-RS1"] == {3: 5.0} and merged["M-RS1"] == {15: 5.0}
    assert kb.conflict_free()["C-RS1"].zone == 3 and kb.conflict_free()["M-RS1"].zone == 15


def test_algorithm_3_conflicting_zones_for_one_machine_and_machines_for_one_zone() -> None:
    kb = KnowledgeBase(Team.CYAN)
    seen(kb, "C-CS1", 7, 4)
    seen(kb, "C-CS1", 11, 6)  # more votes: Z11 wins for C-CS1
    seen(kb, "C-CS2", 11, 5)  # Z11 is taken: CS2 goes to its next best zone
    seen(kb, "C-CS2", 6, 1)
    placed = kb.conflict_free()
    assert placed["C-CS1"].zone == 11 and placed["C-CS1"].count == 6
    assert placed["C-CS2"].zone == 6
    assert placed["M-CS2"].zone == 18
    assert integrity_violations(placed) == []


def test_algorithm_3_ties_are_broken_by_pair_name_then_zone() -> None:
    kb = KnowledgeBase(Team.CYAN)
    seen(kb, "C-RS2", 5, 2)
    seen(kb, "C-BS", 5, 2)  # same count in the same zone: BS < RS2 by name
    seen(kb, "C-DS", 2, 3)
    seen(kb, "C-DS", 1, 3)  # same count in two zones: the lower zone number
    placed = kb.conflict_free()
    assert placed["C-BS"].zone == 5 and "C-RS2" not in placed
    assert placed["C-DS"].zone == 1


def test_decay_factor_k_penalises_a_zone_found_empty() -> None:
    kb = KnowledgeBase(Team.CYAN, decay=0.5)
    seen(kb, "C-RS1", 3, 8)
    kb.add(EmptyZoneSighting(2, 3))
    assert kb.zones[3].counts["C-RS1"] == 4.0
    kb_full = KnowledgeBase(Team.CYAN, decay=1.0)
    seen(kb_full, "C-RS1", 3, 8)
    kb_full.add(EmptyZoneSighting(2, 3))
    assert "C-RS1" not in kb_full.conflict_free()
    with pytest.raises(ValueError):
        KnowledgeBase(Team.CYAN, decay=1.5)


def test_exploration_info_restricts_a_teams_machines_to_its_zones() -> None:
    kb = KnowledgeBase(Team.CYAN)
    cyan = [1, 2, 3, 4, 5, 6, 7, 8, 9, 22, 11, 24]
    kb.set_exploration_info(
        {Team.CYAN: cyan, Team.MAGENTA: [RCLL2016_LAYOUT.mirror(z) for z in cyan]}, {}
    )
    seen(kb, "C-RS2", 10, 5)  # Z10 is not in cyan's list: C-RS2 cannot stand there
    seen(kb, "M-RS2", 10, 1)  # ... but M-RS2 can, so C-RS2 is in Z22
    assert kb.conflict_free()["C-RS2"].zone == 22
    assert kb.swapped_zones() == [22, 24]


def test_the_share_is_the_part_of_the_merged_count_and_certainty_wins() -> None:
    kb = KnowledgeBase(Team.CYAN)
    for _ in range(3):
        kb.add(MachineSighting(1, 3, "C-RS1", confidence=0.9))
    kb.add(MachineSighting(1, 7, "C-RS1", confidence=0.9))
    assert (kb.share("C-RS1", 3), kb.share("C-RS1", 7), kb.share("C-RS1", 1)) == (0.75, 0.25, 0.0)
    kb.add(EmptyZoneSighting(2, 3))  # k = 0.5: 1.5 left in Z3, 1 in Z7
    assert math.isclose(kb.share("C-RS1", 3), 0.6)
    kb.set_certain("C-RS1", 8)
    assert kb.share("C-RS1", 8) == 1.0 and kb.share("M-RS1", 20) == 1.0
    assert kb.share("C-RS1", 3) == 0.0
    assert kb.conflict_free()["C-RS1"].zone == 8 and kb.conflict_free()["C-RS1"].certain


def test_light_counts_only_in_the_believed_zone_and_gives_the_type_string() -> None:
    kb = KnowledgeBase(Team.CYAN)
    kb.set_exploration_info({}, {"C1type01": RED_GREEN, "R1type01": LampPattern(OFF, ON, ON)})
    seen(kb, "C-CS1", 12, 5)
    kb.add(LightSighting(1, 7, "C-CS1", LampPattern(OFF, ON, ON)))  # wrong zone: ignored
    assert kb.type_of("C-CS1") is None
    kb.add(LightSighting(1, 24, "M-CS1", RED_GREEN))  # the counterpart shows the same pattern
    assert kb.type_of("C-CS1") == "C1type01"
    assert kb.zones[24].state is ZoneState.LIGHT_FOUND


def test_zone_states_through_schedule_and_unschedule() -> None:
    kb = KnowledgeBase(Team.CYAN)
    kb.schedule(5)
    assert kb.zones[5].state is ZoneState.SCHEDULED
    kb.unschedule(5, searched=False)
    assert kb.states()[5] is ZoneState.UNEXPLORED
    kb.schedule(5)
    kb.add(LightSighting(1, 5, "C-BS", RED_GREEN))
    kb.unschedule(5, searched=True)
    assert kb.states()[5] is ZoneState.LIGHT_FOUND
    kb.mark_reported(5)
    assert kb.states()[5] is ZoneState.REPORTED


observations = st.lists(
    st.tuples(st.sampled_from(MACHINE_NAMES), st.integers(1, 24), st.booleans()), max_size=60
)


@given(observations)
def test_the_conflict_free_field_always_satisfies_3_24_and_3_25(
    obs: list[tuple[str, int, bool]],
) -> None:
    kb = KnowledgeBase(Team.MAGENTA)
    for machine, zone, empty in obs:
        kb.add(EmptyZoneSighting(1, zone) if empty else MachineSighting(1, zone, machine))
    assert integrity_violations(kb.conflict_free()) == []


def test_measured_poses_are_averaged_in_the_believed_zone_and_mirrored() -> None:
    kb = KnowledgeBase(Team.CYAN)
    kb.add(MachineSighting(1, 3, "C-RS1", pose=(1.0, 3.5, 0.1)))
    kb.add(MachineSighting(2, 3, "C-RS1", pose=(1.2, 3.7, -0.1)))
    kb.add(MachineSighting(2, 7, "C-RS1"))  # no pose, other zone
    x, y, yaw = kb.pose_of("C-RS1") or (0.0, 0.0, 9.0)
    assert math.isclose(x, 1.1) and math.isclose(y, 3.6) and abs(yaw) < 1e-9
    mx, my, myaw = kb.pose_of("M-RS1") or (0.0, 0.0, 9.0)
    assert math.isclose(mx, -1.1) and math.isclose(my, 3.6) and math.isclose(myaw, math.pi)
    assert kb.pose_of("C-BS") is None
