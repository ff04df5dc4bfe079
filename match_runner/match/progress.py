"""Live progress of a match: phase, game time, points and machines reported per team (from the
referee box's TCP port), and what each robot is doing (from its teamserver's log, with the state
the referee box gives the robot)."""

from __future__ import annotations

from match_runner.match.settings import MatchSettings
from match_runner.match.team_logs import TeamLog
from match_runner.referee.view import RefereeView


class MatchProgress:
    """A view over the referee's and the teamservers' news, rendered as text."""

    def __init__(
        self, settings: MatchSettings, view: RefereeView, team_logs: dict[str, TeamLog]
    ) -> None:
        self.settings, self.view, self.team_logs = settings, view, team_logs

    def line(self) -> str:
        """One line: phase, state, game time, and per team points and machines reported."""
        v = self.view
        teams = "  ".join(
            f"{t.color} {t.name} {v.points[t.color]} pts, {v.machines_reported(t.color)}/6 reported"
            + (f", {v.delivered[t.color]} delivered" if v.phase == "PRODUCTION" else "")
            for t in self.settings.teams
        )
        return f"{v.phase:<11} {v.state:<8} t={v.game_time:7.1f}s  {teams}"

    def robot_lines(self) -> list[str]:
        """Per robot: what its teamserver last gave it to do and how it ended."""
        lines = []
        for t in self.settings.teams:
            activity = self.team_logs[t.color].activity
            for n in range(1, t.robots + 1):
                doing = activity.doing.get(n, "not attached")
                refbox = self.view.robots.get((t.color, n), "-")
                lines.append(f"  {t.color:<7} R{n}  {doing:<48} refbox: {refbox}")
        return lines

    def text(self) -> str:
        """The line and the robots, for a periodic print."""
        return "\n".join([self.line(), *self.robot_lines()])
