"""Game states and phases (rules-2016.md section 3.1); values equal ``llsf_msgs.GameState``."""

from __future__ import annotations

import enum


class GameState(enum.IntEnum):
    """The refbox's game state."""

    INIT = 0
    WAIT_START = 1
    RUNNING = 2
    PAUSED = 3


class Phase(enum.IntEnum):
    """The game phase."""

    PRE_GAME = 0
    SETUP = 10
    EXPLORATION = 20
    PRODUCTION = 30
    POST_GAME = 40


TIMED_PHASES = frozenset({Phase.SETUP, Phase.EXPLORATION, Phase.PRODUCTION})
"""Phases in which game time advances (while RUNNING)."""
