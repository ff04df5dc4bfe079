"""Settings of a teamserver process: defaults for a local match, then a file, the environment
(prefix ``RCLL_TEAMSERVER_``) and the command line, each overriding the one before.

Ports mirror the referee box's local-mode pairs (rules-2016.md section 3.4): the refbox sends the
public channel to 4445 and listens on 4444, so a team program listens on 4444 and sends to 4445;
cyan's channel is 4441/4446, magenta's 4442/4447. Robots of cyan connect to 4460, of magenta to
4461, so both teams' servers run on one host with defaults.
"""

from __future__ import annotations

import contextvars
import json
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field
from pydantic.fields import FieldInfo
from pydantic_settings import (
    BaseSettings,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
)

from field_model import Team
from wireformat.team_auth import TEAM_LINK_PORTS
from wireformat.team_channel import TEAM_CHANNEL_PORTS as TEAM_PORTS

_FILE_VALUES: contextvars.ContextVar[dict[str, Any] | None] = contextvars.ContextVar(
    "file", default=None
)


class _FileSource(PydanticBaseSettingsSource):
    """Values read from a settings file (YAML or JSON)."""

    def get_field_value(self, field: FieldInfo, field_name: str) -> tuple[Any, str, bool]:
        return (_FILE_VALUES.get() or {}).get(field_name), field_name, False

    def __call__(self) -> dict[str, Any]:
        return dict(_FILE_VALUES.get() or {})


class TeamserverSettings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="RCLL_TEAMSERVER_", extra="forbid")

    team_name: str = "Carologistics"
    color: Literal["cyan", "magenta"] = "cyan"
    key: str | None = "randomkey"
    """The team's key: the referee box's team channel (AES) and the team link's handshake and
    sealed frames (docs/team-link.md); None: both plaintext, and any peer may take a slot."""
    store_url: str = ""
    """SQLAlchemy URL; default: SQLite file teamserver-<color>.sqlite in the working folder."""
    match_name: str = ""
    """Match identity in the store; default <team_name>-<color>. A restart resumes it."""
    new_match: bool = False
    """Never resume: start a new match in the store."""
    resume_window: float = Field(default=900.0, gt=0)
    """Resume only a match that was active at most this many wall seconds ago."""
    store_give_up: float = Field(default=30.0, gt=0)
    """Wall seconds a store that does not take writes (unreachable, locked) is retried before
    the teamserver says the store is broken and exits with status 1."""
    scheduler: Literal["exploration", "random"] = "exploration"
    k: float = Field(default=0.5, ge=0.0, le=1.0)
    """Algorithm 4's decay factor: a zone found empty multiplies its counts by (1 - k)."""
    o_min: float = Field(default=25.0, ge=0.0)
    """Algorithm 4's report threshold: observations of a machine in its zone."""
    production: bool = True
    max_products: int = Field(default=2, ge=1)
    robot_timeout: float = Field(default=2.0, gt=0)
    """Game seconds without a beacon after which a robot is lost (its task is re-queued)."""
    robot_wall_silence: float = Field(default=0.5, ge=0)
    """And at least this many wall seconds without one: a teamserver starved of CPU reads
    queued GameStates before the robots' queued beacons (0: game time only)."""
    seed: int = 0
    refbox_host: str = "127.0.0.1"
    public_send: int = 4445
    public_recv: int = 4444
    team_send: int | None = None
    team_recv: int | None = None
    robot_host: str = "127.0.0.1"
    """Address the robot server binds (loopback by default; ``::`` for every interface)."""
    robot_port: int | None = None
    tick_period: float = Field(default=0.05, gt=0)
    """Wall seconds between decision rounds."""
    game_speed: float = Field(default=1.0, gt=0)
    """First guess of game seconds per wall second (learned from GameState afterwards)."""
    clock_extrapolation: float = Field(default=2.0, ge=0)
    """At most this many game seconds are extrapolated beyond the latest GameState (0: the
    clock moves only with GameState, for tests that drive game time exactly)."""

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,
        file_secret_settings: PydanticBaseSettingsSource,
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        return init_settings, env_settings, _FileSource(settings_cls)

    @property
    def team(self) -> Team:
        return Team.CYAN if self.color == "cyan" else Team.MAGENTA

    @property
    def team_ports(self) -> tuple[int, int]:
        send, recv = TEAM_PORTS[self.color]
        return self.team_send or send, self.team_recv or recv

    @property
    def robot_listen_port(self) -> int:
        return TEAM_LINK_PORTS[self.color] if self.robot_port is None else self.robot_port

    @property
    def store(self) -> str:
        return self.store_url or f"sqlite+aiosqlite:///teamserver-{self.color}.sqlite"

    @property
    def match(self) -> str:
        return self.match_name or f"{self.team_name}-{self.color}"


def load_settings(config_file: Path | None = None, **overrides: Any) -> TeamserverSettings:
    """Settings from defaults < file < environment < ``overrides``."""
    values: dict[str, Any] = {}
    if config_file is not None:
        text = config_file.read_text()
        loaded = json.loads(text) if config_file.suffix == ".json" else yaml.safe_load(text)
        if not isinstance(loaded, dict):
            raise ValueError(f"{config_file}: expected a mapping of settings")
        values = loaded
    token = _FILE_VALUES.set(values)
    try:
        return TeamserverSettings(**overrides)
    finally:
        _FILE_VALUES.reset(token)
