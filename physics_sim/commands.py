"""Robot commands as the world takes them (the robot link converts its messages to these)."""

from __future__ import annotations

import enum
from dataclasses import dataclass

from physics_sim.geometry import StationPoint


@dataclass(frozen=True, slots=True)
class Drive:
    """Velocity set-point in the robot frame: x forward, y left (m/s), omega (rad/s)."""

    vx: float
    vy: float
    omega: float


class GripperAction(enum.IntEnum):
    """Values equal ``rcll_sim.SimGripperCommand.Action``."""

    PICK = 1
    PLACE = 2
    RELEASE = 3


@dataclass(frozen=True, slots=True)
class Grip:
    """A gripper action at a station point; ``machine`` None means the nearest machine."""

    seq: int
    action: GripperAction
    point: StationPoint | None = None
    machine: str | None = None


@dataclass(frozen=True, slots=True)
class CameraSettings:
    """Stream configuration of the robot's front camera; None keeps the current value."""

    enabled: bool
    rate_hz: float | None = None
    width: int | None = None
    height: int | None = None
    jpeg: bool | None = None
    jpeg_quality: int | None = None


@dataclass(frozen=True, slots=True)
class CameraShot:
    """One image at the next step, answered with ``request_seq = seq``."""

    seq: int


RobotCommand = Drive | Grip | CameraSettings | CameraShot
