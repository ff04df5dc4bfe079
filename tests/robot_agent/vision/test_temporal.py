"""ON/OFF/BLINK per lamp from timestamped per-frame decisions (no images: synthetic frames)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot_agent.vision import (
    Box,
    Lamp,
    LampState,
    LampStateFilter,
    LightFrame,
    TowerDetection,
    phase_covered,
)
from robot_agent.vision.patterns import code_of

TOWER = TowerDetection(Box(60.0, 30.0, 12.0, 36.0), 1.0)
NO_TOWER = LightFrame(None, (0.0,) * 8)


def frame(lit: set[Lamp], sure: float = 0.97) -> LightFrame:
    p = [(1.0 - sure) / 7] * 8
    p[code_of(lit)] = sure
    return LightFrame(TOWER, tuple(p))


def lit_at(states: dict[Lamp, LampState], t: float, blink_hz: float = 2.0) -> set[Lamp]:
    """As the simulator renders: BLINK is lit in the first half of each period."""
    on = math.floor(t * blink_hz * 2.0) % 2 == 0
    return {
        lamp for lamp, s in states.items() if s is LampState.ON or (s is LampState.BLINK and on)
    }


def run(
    states: dict[Lamp, LampState], rate_hz: float, seconds: float, start: float = 3.1
) -> LampStateFilter:
    f = LampStateFilter()
    n = int(seconds * rate_hz)
    for k in range(n):
        t = start + k / rate_hz
        f.add(t, frame(lit_at(states, t)))
    return f


CASES = [
    {Lamp.RED: LampState.ON, Lamp.YELLOW: LampState.OFF, Lamp.GREEN: LampState.ON},
    {Lamp.RED: LampState.OFF, Lamp.YELLOW: LampState.OFF, Lamp.GREEN: LampState.BLINK},
    {Lamp.RED: LampState.BLINK, Lamp.YELLOW: LampState.BLINK, Lamp.GREEN: LampState.OFF},
    {Lamp.RED: LampState.BLINK, Lamp.YELLOW: LampState.ON, Lamp.GREEN: LampState.OFF},
    {Lamp.RED: LampState.OFF, Lamp.YELLOW: LampState.OFF, Lamp.GREEN: LampState.OFF},
]


@pytest.mark.parametrize("states", CASES)
def test_five_hertz_for_a_second_decides_every_lamp(states: dict[Lamp, LampState]) -> None:
    est = run(states, 5.0, 1.0).estimate()
    assert est.decided and est.lamps == states
    steady = LampState.BLINK not in states.values() and LampState.ON in states.values()
    assert (est.steady_code is not None) == steady


def test_sampling_at_the_blink_rate_cannot_tell_blink_from_steady() -> None:
    # The simulator's default camera rate (2 Hz) against 2 Hz blinking: every frame sees the
    # same phase; the filter refuses to call a lamp ON or OFF.
    for states in CASES:
        est = run(states, 2.0, 3.0).estimate()
        assert not est.decided
        assert LampState.BLINK not in est.lamps.values()


def test_one_wrong_frame_does_not_make_a_blink() -> None:
    states = {Lamp.RED: LampState.ON, Lamp.YELLOW: LampState.OFF, Lamp.GREEN: LampState.OFF}
    f = run(states, 5.0, 1.0)
    f.add(4.2, frame({Lamp.YELLOW}))  # one misread frame
    est = f.estimate()
    assert est.lamps == states and est.steady_code == 4


def test_frames_without_a_tower_count_for_nothing() -> None:
    f = LampStateFilter()
    for k in range(10):
        f.add(k * 0.2, NO_TOWER)
    est = f.estimate()
    assert est.frames == 0 and not est.decided
    assert est.pattern_probabilities == (0.0,) * 7


def test_the_window_forgets_old_frames_and_a_clock_reset() -> None:
    f = run(
        {Lamp.RED: LampState.ON, Lamp.YELLOW: LampState.OFF, Lamp.GREEN: LampState.OFF}, 5.0, 1.0
    )
    green = {Lamp.RED: LampState.OFF, Lamp.YELLOW: LampState.OFF, Lamp.GREEN: LampState.ON}
    for k in range(15):  # 3 s later the machine shows green: the red frames fall out
        t = 7.0 + k / 5.0
        f.add(t, frame(lit_at(green, t)))
    assert f.estimate().lamps == green
    assert f.estimate(now=20.0).frames == 0  # nothing seen for longer than the window
    f.add(0.5, frame({Lamp.RED}))  # time went backwards: start again
    assert f.estimate().frames == 1


def test_pattern_probabilities_average_the_frames() -> None:
    est = run(CASES[0], 5.0, 1.0).estimate()
    assert max(range(7), key=lambda i: est.pattern_probabilities[i]) == 5 - 1
    assert math.isclose(sum(est.pattern_probabilities), 1.0, rel_tol=1e-6)


def test_phase_coverage() -> None:
    assert phase_covered([k * 0.2 for k in range(5)], 2.0, 0.45, 2)  # phases 0, .4, .8, .2, .6
    assert not phase_covered([k * 0.5 for k in range(8)], 2.0, 0.45, 1)  # all phase 0
    assert not phase_covered([0.0, 0.1], 2.0, 0.45, 1)  # phases 0, 0.2: a gap of 0.8
    assert phase_covered([0.0, 0.125, 0.25, 0.375], 2.0, 0.45, 1)
    with pytest.raises(ValueError):
        LampStateFilter(coverage=0.7)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.floats(0.0, 10.0, allow_nan=False), min_size=0, max_size=12),
    st.integers(1, 3),
)
def test_phase_coverage_matches_a_brute_force_check(times: list[float], min_each: int) -> None:
    arc, hz = 0.45, 2.0
    phases = [(t * hz) % 1.0 for t in times]

    def count(a: float) -> int:  # frames in the open arc (a, a + arc)
        return sum(1 for p in phases if 0.0 < (p - a) % 1.0 < arc)

    # The emptiest open arcs start at a frame's phase.
    starts = phases + [k / 200 for k in range(200)]
    brute = len(times) >= 2 * min_each and all(count(a) >= min_each for a in starts)
    assert phase_covered(times, hz, arc, min_each) == brute
