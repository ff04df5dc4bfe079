"""Point events and the per-phase floored score (rules-2016.md 3.3)."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from field_model import Team
from refbox_emulator import Phase
from refbox_emulator.scoring import PointEvent, Scoreboard

CYAN, MAGENTA = Team.CYAN, Team.MAGENTA
E, P = Phase.EXPLORATION, Phase.PRODUCTION


def test_each_phase_is_floored_separately() -> None:
    board = Scoreboard()
    board.award(PointEvent(CYAN, E, 1.0, -6, "wrong"))
    board.award(PointEvent(CYAN, P, 1.0, 30, "delivery"))
    board.award(PointEvent(MAGENTA, P, 1.0, -2, "x"))
    assert board.score(CYAN) == 30
    assert board.score(MAGENTA) == 0
    assert board.phase_totals(CYAN) == {E: -6, P: 30}


def test_identical_events_collapse() -> None:
    board = Scoreboard()
    event = PointEvent(CYAN, P, 700.0, 5, "Mounted CC0 ring for order 7")
    assert board.award(event)
    assert not board.award(event)
    assert board.award(PointEvent(CYAN, P, 700.04, 5, "Mounted CC0 ring for order 7"))
    assert board.score(CYAN) == 10
    assert len(board.events) == 2


def test_distinct_mode_counts_identical_events() -> None:
    board = Scoreboard(collapse_identical_events=False)
    event = PointEvent(CYAN, P, 700.0, 5, "r")
    board.award(event)
    board.award(event)
    assert board.score(CYAN) == 10


events = st.builds(
    PointEvent,
    st.sampled_from(Team),
    st.sampled_from([E, P]),
    st.floats(0, 900, allow_nan=False),
    st.integers(-10, 20),
    st.sampled_from(["a", "b", "c"]),
)


@settings(deadline=None)
@given(st.lists(events, max_size=30))
def test_score_never_negative_and_floored_per_phase(evs: list[PointEvent]) -> None:
    board = Scoreboard()
    for e in evs:
        board.award(e)
    unique = list(dict.fromkeys(evs))
    for team in Team:
        assert board.score(team) >= 0
        expected = sum(
            max(0, sum(e.points for e in unique if e.team is team and e.phase is phase))
            for phase in (E, P)
        )
        assert board.score(team) == expected
