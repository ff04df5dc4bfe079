"""A drive command, as the robot link's SimDriveCommand takes it."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Velocity:
    """A drive command in the robot frame."""

    vx: float
    vy: float
    omega: float

    @staticmethod
    def zero() -> Velocity:
        return Velocity(0.0, 0.0, 0.0)
