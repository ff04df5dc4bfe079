"""The match clock against a referee box that sends GameState once per wall second whatever the
game speed (the real 2016-1 refbox), and the dispatcher's view of it: a robot that beacons is
never lost because game time jumped between two GameStates."""

from __future__ import annotations

from field_model import Team
from teamserver.clock import MatchClock
from teamserver.dispatch import Dispatcher
from teamserver.knowledge import KnowledgeBase
from teamserver.schedulers.exploration import ExplorationScheduler
from wireformat.msgs.llsf_msgs import GameState_pb2

GS = GameState_pb2.GameState


def real_refbox_clock(speed: float, seconds: int) -> tuple[MatchClock, list[float]]:
    """A clock fed one GameState per wall second at ``speed`` game s per wall s."""
    wall = [0.0]
    clock = MatchClock(wall=lambda: wall[0], rate=1.0, max_extrapolation=2.0)
    for i in range(seconds):
        wall[0] = float(i)
        clock.update(GS.EXPLORATION, i * speed, True)
    return clock, wall


def test_the_clock_runs_on_between_game_states_a_wall_second_apart() -> None:
    clock, wall = real_refbox_clock(9.0, 6)
    assert abs(clock.rate - 9.0) < 1e-9 and abs(clock.period - 1.0) < 1e-9  # type: ignore[operator]
    assert clock.extrapolation == 13.5  # 1.5 periods of 9 game s
    wall[0] += 0.5
    assert abs(clock.now() - (45.0 + 4.5)) < 1e-9  # not stuck at 45 + 2
    wall[0] += 0.5
    assert abs(clock.update(GS.EXPLORATION, 54.0, True) - 54.0) < 1e-9
    _, shown, now = clock.last_update
    assert abs(now - shown) < 1e-9  # nothing unforeseen


def test_at_one_game_state_per_game_second_the_bound_stays_as_configured() -> None:
    wall = [0.0]
    clock = MatchClock(wall=lambda: wall[0], rate=1.0, max_extrapolation=2.0)
    for i in range(40):  # the emulator at 8x: GameState every 0.125 wall s
        wall[0] = i * 0.125
        clock.update(GS.EXPLORATION, float(i), True)
    assert clock.extrapolation == 2.0


def test_a_jump_the_clock_could_not_foresee_is_told_with_the_update() -> None:
    clock, wall = real_refbox_clock(1.0, 4)  # 1x: extrapolates 2 s at most
    before = clock.now()
    wall[0] = 4.0
    clock.update(GS.EXPLORATION, 12.0, True)  # the game suddenly went 9 s in one wall s
    since, shown, now = clock.last_update
    assert since == before and now == 12.0
    assert abs(now - shown - 8.0) < 1e-9  # 3 + 1 shown before


def dispatcher() -> Dispatcher:
    return Dispatcher(ExplorationScheduler(KnowledgeBase(Team.CYAN), o_min=1), robot_timeout=2.0)


def test_a_robot_that_beaconed_just_before_a_jump_is_not_lost() -> None:
    d = dispatcher()
    d.link_up(1, 0.0)
    d.game_state(9.0, 10.0, 10.0)
    d.beacon(1, 10.4)
    d.game_state(10.0, 10.5, 17.5)  # GameState: the clock jumps from 10.5 to 17.5
    d.beacon(2, 17.5)  # another robot's beacon runs the check
    assert d.is_live(d.robot(1), 17.5)  # its beacon really came at 16.6
    assert not d.robot(1).lost


def test_a_robot_silent_since_before_the_last_game_state_is_lost() -> None:
    d = dispatcher()
    d.link_up(1, 0.0)
    d.beacon(1, 9.9)
    d.game_state(9.0, 10.0, 10.0)
    d.game_state(10.0, 10.5, 17.5)  # its beacon came before the GameState at 10.0
    assert not d.is_live(d.robot(1), 17.5)


def test_beacons_while_the_clock_stood_still_are_as_fresh_as_the_game_state_after() -> None:
    """PRE_GAME to EXPLORATION: the clock stands at 0 until the first EXPLORATION GameState,
    which the real refbox sends up to a wall second (9 game s in lockstep) into the phase."""
    d = dispatcher()
    d.link_up(1, 0.0)
    d.game_state(0.0, 0.0, 0.0)  # PRE_GAME
    d.beacon(1, 0.0)
    d.game_state(0.0, 0.0, 2.1)  # EXPLORATION at 2.1
    d.beacon(2, 2.1)
    assert d.is_live(d.robot(1), 2.1) and not d.robot(1).lost


def test_a_robot_is_not_silent_on_extrapolated_time_a_game_state_did_not_confirm() -> None:
    """The clock ran on at 9x, but the game slowed down (a lockstep world waiting for a slow
    robot): the robot's silence counts from the time the last GameState confirmed."""
    d = dispatcher()
    d.link_up(1, 0.0)
    d.game_state(9.0, 9.0, 10.0)
    d.beacon(1, 10.5)
    assert d.is_live(d.robot(1), 14.0)  # the clock says 14, confirmed is 10
    d.game_state(10.0, 14.0, 14.0)  # confirmed: 14 - 10.5 > 2
    assert not d.is_live(d.robot(1), 14.0)


def test_jumps_do_not_keep_a_silent_robot_alive() -> None:
    """GameStates that each come as a small jump (a fast game whose speed the clock has not
    learnt yet): a robot that stopped beaconing is lost after its timeout all the same."""
    d = dispatcher()
    d.link_up(1, 0.0)
    d.beacon(1, 10.0)
    d.game_state(9.5, 10.0, 10.0)
    since, t = 10.0, 10.0
    while t < 13.0:
        t += 0.5
        d.game_state(since, since + 0.05, t)  # showed 0.05 on, the GameState says 0.5
        since = t
    assert not d.is_live(d.robot(1), t)


def test_a_clock_that_moves_only_with_game_states_loses_a_silent_robot() -> None:
    d = dispatcher()
    d.link_up(1, 0.0)
    d.game_state(9.5, 10.0, 10.0)
    d.beacon(1, 10.0)
    t = 10.0
    while t < 13.0:
        d.game_state(t, t, t + 0.5)  # stood still, then the GameState
        t += 0.5
    assert not d.is_live(d.robot(1), t)


def test_a_robot_silent_in_game_time_but_heard_a_moment_ago_in_wall_time_is_not_lost() -> None:
    """A teamserver starved of CPU reads a burst of queued GameStates before the robots' queued
    beacons: with ``min_wall_silence`` a robot is lost only when also silent in wall time."""
    wall = [100.0]
    d = Dispatcher(
        ExplorationScheduler(KnowledgeBase(Team.CYAN), o_min=1),
        robot_timeout=2.0,
        wall=lambda: wall[0],
        min_wall_silence=0.5,
    )
    d.link_up(1, 0.0)
    d.beacon(1, 10.0)
    wall[0] = 100.1
    d.game_state(10.0, 10.5, 17.5)  # the burst: 7 game s in 0.1 wall s
    assert d.is_live(d.robot(1), 17.5)
    wall[0] = 100.6  # silent in wall time too
    assert not d.is_live(d.robot(1), 17.5)
