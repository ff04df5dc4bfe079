"""Settings of the referee-box process: network face, clock, where the report goes.

Defaults are the real refbox's local-mode configuration (wire-spec section 5.1): TCP 4444;
public peer send 4444 / receive 4445; cyan 4441/4446; magenta 4442/4447, all on 127.0.0.1.
Every field can be set from the environment (prefix ``RCLL_REFBOX_``, nested with ``__``) or
the command line.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class PeerSettings(BaseModel):
    """One UDP broadcast peer: the address it sends to, and its two ports."""

    model_config = ConfigDict(frozen=True)

    host: str = "127.0.0.1"
    send_port: int = Field(ge=1, le=65535)
    recv_port: int = Field(ge=1, le=65535)


class RefboxSettings(BaseSettings):
    """Everything the process needs besides the game configuration (EmulatorConfig)."""

    model_config = SettingsConfigDict(env_prefix="RCLL_REFBOX_", env_nested_delimiter="__")

    tcp_host: str = "::"
    tcp_port: int = Field(default=4444, ge=0, le=65535)
    public: PeerSettings = PeerSettings(send_port=4444, recv_port=4445)
    cyan: PeerSettings = PeerSettings(send_port=4441, recv_port=4446)
    magenta: PeerSettings = PeerSettings(send_port=4442, recv_port=4447)
    speed: float = Field(default=1.0, gt=0)
    """Wall-clock speed-up while no simulator drives the time."""
    wait_for_simulator: bool = False
    """Let time stand until a simulator's first SimTimeSync, then run on its time exactly."""
    tick_period: float = Field(default=0.04, gt=0)
    """Refbox tick in refbox seconds (the real refbox's CLIPS timer: 40 ms)."""
    report_path: Path | None = None
    """Where the JSON game report is written at the end (and on SIGUSR1)."""
    quit_after_game: bool = False
    """Stop the process once the game reaches POST_GAME (for unattended runs)."""
    max_sim_time: float = Field(default=1e6, gt=0)
    """Largest simulator time (s) a SimTimeSync may carry; later ones are dropped as absurd."""
    max_time_jump: float = Field(default=60.0, gt=0)
    """Largest step (s) one SimTimeSync may move a simulator-driven clock forward."""
    max_connections: int = Field(default=128, ge=1)
    """TCP clients accepted at once."""
    partial_frame_timeout: float = Field(default=10.0, gt=0)
    """Wall seconds a TCP client may take to send a frame it started."""
    max_partial_bytes: int = Field(default=64 * 1024 * 1024, ge=1024)
    """Bytes of unfinished frames held over all TCP clients."""
