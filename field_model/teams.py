"""Teams and their colours."""

from __future__ import annotations

import enum


class Team(enum.IntEnum):
    """Team colour; values equal ``llsf_msgs.Team``."""

    CYAN = 0
    MAGENTA = 1

    @property
    def other(self) -> Team:
        return Team.MAGENTA if self is Team.CYAN else Team.CYAN

    @property
    def prefix(self) -> str:
        """Machine-name prefix of the team (``C`` or ``M``)."""
        return "C" if self is Team.CYAN else "M"
