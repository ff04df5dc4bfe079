"""What each robot is doing, read from its teamserver's structured log (JSON lines) as the file
grows: the tasks handed out, their results, robots attached and lost, reports sent. The runner
reads the file only; it never talks to the teamserver."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


class LogFollower:
    """Reads the complete JSON lines appended to a file since the last call."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._offset = 0

    def new_entries(self) -> list[dict[str, Any]]:
        try:
            with self.path.open("rb") as log:
                log.seek(self._offset)
                data = log.read()
        except OSError:
            return []
        end = data.rfind(b"\n") + 1  # a line being written waits for the next call
        self._offset += end
        entries = []
        for line in data[:end].splitlines():
            try:
                entry = json.loads(line)
            except ValueError:
                continue
            if isinstance(entry, dict):
                entries.append(entry)
        return entries


@dataclass
class TeamActivity:
    """One team as its teamserver's log tells it."""

    ready: bool = False
    attached: set[int] = field(default_factory=set)
    doing: dict[int, str] = field(default_factory=dict)  # robot -> what it does now
    tasks: int = 0
    failed: int = 0
    reports: int = 0
    errors: list[str] = field(default_factory=list)
    heard: set[str] = field(default_factory=set)  # referee box channels heard: public, team
    undecryptable: int = 0  # team-channel datagrams that did not decrypt with the team's key
    lost_playing: int = 0  # "robot lost" while its link was up and the game not over: a robot
    # taken away that was still there (an agent stopped at the end is lost after link down)
    links_down: set[int] = field(default_factory=set)
    over: bool = False  # the teamserver saw POST_GAME

    def take(self, entry: dict[str, Any]) -> None:
        """Apply one log entry."""
        event, robot = entry.get("event"), entry.get("robot")
        if event == "teamserver ready":  # a (re)started teamserver has no robots yet
            self.ready = True
            self.attached.clear()
            self.doing.clear()
        elif event == "robot attached" and isinstance(robot, int):
            self.attached.add(robot)
            self.links_down.discard(robot)
            self.doing.setdefault(robot, "idle")
        elif event in ("robot lost", "robot link down") and isinstance(robot, int):
            self.attached.discard(robot)
            self.doing[robot] = "lost" if event == "robot lost" else "link down"
            if event == "robot link down":
                self.links_down.add(robot)
            elif robot not in self.links_down and not self.over:
                self.lost_playing += 1
        elif event == "phase":
            self.over = self.over or entry.get("phase") == "POST_GAME"
        elif event == "task" and isinstance(robot, int):
            self.tasks += 1
            self.doing[robot] = str(entry.get("what", "?"))
        elif event == "task result" and isinstance(robot, int):
            ok = bool(entry.get("success"))
            self.failed += 0 if ok else 1
            what = self.doing.get(robot, "task")
            verdict = "done" if ok else f"failed {entry.get('reason', '')}".strip()
            self.doing[robot] = f"idle ({what}: {verdict})"
        elif event == "report":
            self.reports += 1
        elif event == "referee box heard":
            self.heard.add(str(entry.get("channel")))
        elif event == "team channel undecryptable":
            self.undecryptable = max(self.undecryptable, int(entry.get("count", 1)))
        elif entry.get("level") in ("error", "critical"):
            self.errors.append(str(event))


class TeamLog:
    """A follower and the activity it feeds."""

    def __init__(self, path: Path) -> None:
        self.follower = LogFollower(path)
        self.activity = TeamActivity()

    def poll(self) -> TeamActivity:
        for entry in self.follower.new_entries():
            self.activity.take(entry)
        return self.activity
