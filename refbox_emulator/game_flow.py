"""The game state machine (rules-2016.md section 3.2): game time per phase, continuous time,
the time-driven phase transitions and overtime. Entry actions of a phase are the engine's job;
this class only says which phase is entered."""

from __future__ import annotations

from dataclasses import dataclass

from field_model import RulesProfile
from refbox_emulator.game_state import TIMED_PHASES, GameState, Phase


@dataclass(frozen=True, slots=True)
class PhaseChange:
    """A transition decided by the clock."""

    phase: Phase
    overtime_started: bool = False
    game_over: bool = False


class GameFlow:
    """State, phase, game time and the transitions the clock triggers."""

    def __init__(self, rules: RulesProfile, overtime_on_zero_tie: bool = True) -> None:
        self.rules = rules
        # The refbox goes to overtime on any tie, 0:0 included; the rulebook excludes 0:0.
        self.overtime_on_zero_tie = overtime_on_zero_tie
        self.state = GameState.WAIT_START  # INIT goes to WAIT_START at once (section 3.1)
        self.phase = Phase.PRE_GAME
        self.game_time = 0.0
        self.continuous_time = 0.0
        """Never reset, frozen while paused; robot maintenance is timed on it."""
        self.overtime = False
        self.setup_warning_sent = False
        self._last_now: float | None = None

    @property
    def running(self) -> bool:
        """True while the game state is RUNNING."""
        return self.state is GameState.RUNNING

    def advance(self, now: float) -> float:
        """Add the clock difference since the previous tick to game time if the game runs in a
        timed phase; return the amount added."""
        dt = 0.0 if self._last_now is None else max(0.0, now - self._last_now)
        self._last_now = now
        if self.state is not GameState.RUNNING or self.phase not in TIMED_PHASES:
            return 0.0
        self.game_time += dt
        self.continuous_time += dt
        return dt

    def enter(self, phase: Phase) -> None:
        """Switch phase; EXPLORATION and PRODUCTION start their game time at 0."""
        self.phase = phase
        if phase in (Phase.EXPLORATION, Phase.PRODUCTION):
            self.game_time = 0.0
        if phase is Phase.PRODUCTION:
            self.overtime = False

    def due_change(self, points_cyan: int, points_magenta: int) -> PhaseChange | None:
        """The transition the current game time calls for, if any (applied by the caller)."""
        r, t = self.rules, self.game_time
        if self.state is not GameState.RUNNING:
            return None
        if self.phase is Phase.SETUP and t >= r.setup_duration:
            return PhaseChange(Phase.EXPLORATION)
        if self.phase is Phase.EXPLORATION and t >= r.exploration_duration:
            return PhaseChange(Phase.PRODUCTION)
        if self.phase is Phase.PRODUCTION:
            if self.overtime and t >= r.overtime_end:
                return PhaseChange(Phase.POST_GAME, game_over=True)
            if not self.overtime and t >= r.production_duration:
                zero_tie = points_cyan == points_magenta == 0
                if points_cyan != points_magenta or (zero_tie and not self.overtime_on_zero_tie):
                    return PhaseChange(Phase.POST_GAME, game_over=True)
                return PhaseChange(Phase.PRODUCTION, overtime_started=True)
        return None
