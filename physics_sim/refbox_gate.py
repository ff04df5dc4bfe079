"""Whether the simulator may send its clock to a referee box it just connected to. No I/O.

A real 2016 refbox with time sync takes each SimTimeSync as its clock and adds the difference
to the last one to the game time on its next 40 ms tick, backwards too. When a simulator stops,
that clock stands at the stopped simulator's last time T (the game freezes); a new simulator
starting at 0 would move the game time back by T (5.2 s -> -280.5 s). No message tells T (the
GameState has the per-phase game time only, which is not the refbox's clock), so the simulator
learns from GameState whether T can matter before it sends any sync:

* not RUNNING in SETUP, EXPLORATION or PRODUCTION: the refbox's game clock does not advance; it
  takes our time as its new last time, and the game goes on from where it stood once it runs;
* RUNNING at game time 0: no simulator has driven this game yet (the clock is 0 as well).
  Not told apart: a referee who switched the phase while no simulator was attached (game time
  0, clock at the stopped simulator's time); that game loses the stopped simulator's time once;
* RUNNING with a game time that moves between two GameStates while we send nothing: the refbox
  runs on its own clock (time sync off, or the emulator, which keeps its clock continuous);
* this simulator already sent its clock to a referee box at this address (a reconnect): our
  clock only went on since, so it is not behind what we sent;
* otherwise (RUNNING, game time > 0 and frozen): the game waits for a stopped simulator's
  clock. The simulator refuses to start and says how to go on: pause the game, start the
  simulator, resume (paused, the refbox follows the new clock without counting the jump).

Then the first sync goes out, and the world waits for its echo (the emulator's acknowledgement)
so that it knows before the next step whether the referee box paces it (see time_sync).
A referee box that sends no GameState at all (the emulator waiting for a simulator sends none
before the first sync) gets the clock after ``game_state_timeout`` wall seconds.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from wireformat.msgs.llsf_msgs import GameState_pb2
from wireformat.timestamps import time_ns

_GS = GameState_pb2.GameState
_TIMED_PHASES = (_GS.SETUP, _GS.EXPLORATION, _GS.PRODUCTION)


class GateState(enum.Enum):
    NO_REFBOX = "no referee box"  # not connected: the world runs, syncs are dropped
    AWAIT_GAME_STATE = "waiting for the referee box's GameState"
    AWAIT_ECHO = "waiting for the echo of the first sync"
    OPEN = "open"
    REFUSED = "refused"


@dataclass(frozen=True, slots=True)
class GateConfig:
    game_state_timeout: float = 3.0  # wall s; a 2016 refbox sends GameState every 1 s
    echo_timeout: float = 2.0  # wall s; the emulator echoes within milliseconds
    check_game_clock: bool = True  # False: the caller knows the referee box is fresh
    # Whether the referee box echoes SimTimeSync: None: find out, waiting up to echo_timeout
    # (a wall-clock guess: on a loaded machine a late echo looks like none); True / False: the
    # caller knows (its own emulator with / without the extensions), so no guess at all.
    echoes: bool | None = None


class RefboxClockGate:
    """One referee box link's start: ``connected``, ``on_game_state``, ``first_sync_sent``,
    ``on_echo``, ``lost``; ``poll(now)`` applies the timeouts. The world may step only while
    ``holds_world`` is False; a sync may go out only while ``may_sync``."""

    def __init__(self, config: GateConfig | None = None) -> None:
        self.config = config or GateConfig()
        self.state = GateState.NO_REFBOX
        self.refusal: str | None = None
        self.notes: list[str] = []  # decisions worth a log line, drained by the hub
        self._deadline: float | None = None
        self._first_game_time: int | None = None
        self._synced_before = False
        self._first_sent = False  # this link's first sync is out

    @property
    def holds_world(self) -> bool:
        return self.state in (
            GateState.AWAIT_GAME_STATE,
            GateState.AWAIT_ECHO,
            GateState.REFUSED,
        )

    @property
    def wants_first_sync(self) -> bool:
        """Open for the first sync of this link: the hub sends it, then ``first_sync_sent``."""
        return self.state is GateState.AWAIT_ECHO and not self._first_sent

    @property
    def may_sync(self) -> bool:
        return self.state is GateState.OPEN

    @property
    def deadline(self) -> float | None:
        return self._deadline

    def connected(self, now: float) -> None:
        self._first_game_time = None
        self.refusal = None
        if self.config.check_game_clock:
            self.state = GateState.AWAIT_GAME_STATE
            self._deadline = now + self.config.game_state_timeout
        else:
            self._to_first_sync("referee box known to be fresh")

    def lost(self) -> None:
        if self.state is not GateState.REFUSED:
            self.state = GateState.NO_REFBOX
        self._deadline = None

    def on_game_state(self, msg: GameState_pb2.GameState, world_time_ns: int, now: float) -> None:
        if self.state is not GateState.AWAIT_GAME_STATE:
            return
        game_ns = time_ns(msg.game_time)
        running = msg.state == GameState_pb2.GameState.RUNNING and msg.phase in _TIMED_PHASES
        if not running:
            self._to_first_sync("game clock not running")
        elif game_ns == 0:
            self._to_first_sync("game running at game time 0")
        elif self._synced_before:
            self._to_first_sync("reconnected: our clock only went on")
        elif self._first_game_time is None:
            # frozen or moving? the next GameState tells
            self._first_game_time = game_ns
            self._deadline = now + self.config.game_state_timeout
        elif game_ns != self._first_game_time:
            self._to_first_sync("the referee box's game clock runs by itself")
        else:
            phase = GameState_pb2.GameState.Phase.Name(msg.phase)
            self._refuse(
                f"the referee box's game is RUNNING in {phase} at game time {game_ns / 1e9:.1f} s"
                " and stands still: its clock is a stopped simulator's last time, and this"
                f" simulator's clock ({world_time_ns / 1e9:.1f} s) would set the game time back"
            )

    def _refuse(self, why: str) -> None:
        self.state, self._deadline = GateState.REFUSED, None
        self.refusal = (
            f"{why}. Pause the game (rcll referee pause), start the simulator, then resume"
            " (rcll referee start); or restart the referee box."
        )

    def first_sync_sent(self, now: float) -> None:
        self._synced_before = True
        self._first_sent = True
        if self.config.echoes is None:
            self._deadline = now + self.config.echo_timeout
        elif not self.config.echoes:
            self.state, self._deadline = GateState.OPEN, None
            self.notes.append("the referee box does not echo (told): it does not pace us")

    def on_echo(self) -> None:
        if self.state is GateState.AWAIT_ECHO:
            self.state, self._deadline = GateState.OPEN, None

    def poll(self, now: float) -> None:
        """Apply a timeout that has passed."""
        if self._deadline is None or now < self._deadline:
            return
        if self.state is GateState.AWAIT_GAME_STATE and self._first_game_time is None:
            self._to_first_sync(f"no GameState in {self.config.game_state_timeout:g} s")
        elif self.state is GateState.AWAIT_GAME_STATE:
            self._refuse(
                "the referee box's game is RUNNING with a game time above 0, and no second"
                " GameState came to tell whether its clock stands at a stopped simulator's time"
            )
        elif self.state is GateState.AWAIT_ECHO:
            self.state, self._deadline = GateState.OPEN, None
            self.notes.append("no echo of the first sync: the referee box does not pace us")

    def _to_first_sync(self, why: str) -> None:
        self.state, self._deadline = GateState.AWAIT_ECHO, None
        self._first_sent = False
        self.notes.append(f"sending the clock: {why}")
